"""The torpedo AUV "Riptide" of ex. 23: parameters, fin geometry, the book's models, MJCF loading.

Book frames (z down, see `frames`): body x forward along the hull axis, y right, z down. One
propeller at the stern pushes along +x; three fins at the stern, spaced 2π/3 around the x axis,
deflect the flow. `TorpedoParams` is the one source of every number; `torpedo.xml` holds the same
values so that it can be opened on its own, and `build_model` writes the parameters into it.

Two levels of model live here:

* the course's models of ex. 23 on the state x = (p, φ, θ, ψ, v) (..., 7): the kinematic model
  (23.1) with inputs ω_r and a_rx, and the dynamic model (23.2) with inputs u = (u0, u1, u2, u3),
  ω_r = v|v|·B·sin(u1:3) and v' = p1·u0|u0| − p2·v|v| (`kinematic_derivative`,
  `dynamic_derivative`);
* the rigid body that MuJoCo simulates, eq. (4.2) with the forces that produce (23.2) in steady
  state (`rigid_wrench`): the propeller's thrust, the fins' lift forces applied where the fins
  are (4.3), the hull's axial drag, a stiff lateral (sway/heave) damping that makes "no side slip"
  nearly true, and a rotational damping −D·ω_r (§4.2, damping torque) that balances the fins'
  torque so that ω_r settles on v|v|·B·sin(u) within `turn_time_constant_s`.

The agreement checks between the two (MuJoCo vs (4.2) with the same force laws, vs (23.2), side
slip, neutral buoyancy) are at the end (`simulate_mujoco`, `rigid_body_errors`, `course_errors`,
`simulate_turn`, `neutral_buoyancy_drift`); tests/test_torpedo.py asserts them and
``scripts/agreement.py --vehicle torpedo`` prints them.

Fin geometry (derived, tested): fin i sits at the angle α_i = 2π(i−1)/3 around +x, counted from
the "up" direction (−z) towards +y (right): fin 1 points up, fin 2 down-right, fin 3 down-left
(seen from behind). Its radial direction is r_i = (0, sin α_i, −cos α_i), its plate contains x and
r_i, its normal is n_i = x ∧ r_i = (0, cos α_i, sin α_i). A deflection u_i > 0 turns the plate by
u_i about r_i (right-hand rule): the leading edge moves towards −n_i, the oncoming water (speed v
along −x) pushes the plate along −n_i with the lift force f_i = −k·v|v|·sin(u_i)·n_i, applied at
q_i = (−ℓ, 0, 0) + ρ·r_i. By (4.3) its torque is q_i ∧ f_i = −k·v|v|·sin(u_i)·(ℓ·r_i + ρ·x).
So a positive u1 (top fin) pushes the tail left: the nose turns right (ω_z > 0) and the vehicle
rolls left (ω_x < 0). With D chosen below, B = D⁻¹·K has columns −(p3·x + p4·r_i):

    B = [[−p3, −p3, −p3], [0, −p4·√3/2, p4·√3/2], [p4, −p4/2, −p4/2]].
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import mujoco
import numba
import numpy as np
from numba.extending import register_jitable

from inertial_gym.models import so3
from inertial_gym.models.frames import (
    RigidState,
    flip_vector,
    unit_quat_matrix_components,
)
from inertial_gym.models.mjcf import vehicle_spec
from inertial_gym.models.rigid_body import RigidBodyMixin, Wrench, rk4

XML_PATH = Path(__file__).with_name("torpedo.xml")
FIN_ANGLES_RAD = np.array([0.0, 2.0 * np.pi / 3.0, -2.0 * np.pi / 3.0])
"""α_i: angle of fin i around the body x axis from "up" (−z) towards "right" (+y)."""


@dataclass(frozen=True)
class TorpedoParams(RigidBodyMixin):
    """Parameters of the Riptide of ex. 23 (SI units, book frames). See models/README.md.

    Course values (shared/book/README.md): p1 (thrust, m/s² per propeller unit²), p2 (hull drag,
    1/m), p3 (fin roll effectiveness, rad s/m²), p4 (fin pitch/yaw effectiveness, rad s/m²),
    fin_max_rad, hull_radius_m, hull_length_m. Ours: water_density (kg/m³, fresh water),
    gravity (m/s²), fin_arm_m ℓ (fins' centre of pressure behind the centre of mass, m),
    fin_radius_m ρ (its distance from the hull axis, m), propeller_max (largest |u0|, i.e. a
    top speed of sqrt(p1/p2)·propeller_max m/s), turn_time_constant_s (I_yy/D_yy: how fast ω_r
    settles on v|v|·B·sin(u), s), sway_time_constant_s (m/c: how fast a lateral speed dies, s).
    """

    p1: float = 1.0
    p2: float = 1.0
    p3: float = 1.0
    p4: float = 1.0
    fin_max_rad: float = 0.35
    hull_radius_m: float = 1.0
    hull_length_m: float = 10.0
    water_density: float = 1000.0
    gravity: float = 9.81
    fin_arm_m: float = 4.5
    fin_radius_m: float = 1.5
    propeller_max: float = 2.0
    turn_time_constant_s: float = 0.25
    sway_time_constant_s: float = 0.0125
    rigid_attributes: ClassVar[tuple[str, str, str]] = ("mass_kg", "inertia_diag", "gravity")

    @property
    def hull_mass_kg(self) -> float:
        """Neutral buoyancy: the hull weighs the water it displaces, ρ·π·r²·L (kg)."""
        return self.water_density * np.pi * self.hull_radius_m**2 * self.hull_length_m

    @property
    def mass_kg(self) -> float:
        """Mass of (4.2): hull mass plus an added mass equal to it (ex. 23.2), kg."""
        return 2.0 * self.hull_mass_kg

    @property
    def inertia_diag(self) -> tuple[float, float, float]:
        """Inertia of (4.2), kg m²: the solid cylinder's, doubled like the mass (our choice: the
        water moving with the hull counted as a second hull; only the time constants depend
        on it, since D is scaled with it)."""
        m, r, length = self.hull_mass_kg, self.hull_radius_m, self.hull_length_m
        axial = 0.5 * m * r**2
        transverse = m * (3.0 * r**2 + length**2) / 12.0
        return (2.0 * axial, 2.0 * transverse, 2.0 * transverse)

    @property
    def fin_lift_coefficient(self) -> float:
        """k (N s²/m²) in f_i = −k·v|v|·sin(u_i)·n_i, so that B's yaw/pitch entries are p4."""
        return self.rotational_damping[1] * self.p4 / self.fin_arm_m

    @property
    def rotational_damping(self) -> np.ndarray:
        """D = diag(D_x, D_y, D_z) (N m s): D_y = D_z = I_yy / turn_time_constant_s, and D_x makes
        the roll entries of B equal to p3 (D_x = k·ρ / p3)."""
        d_yz = self.inertia_diag[1] / self.turn_time_constant_s
        k = d_yz * self.p4 / self.fin_arm_m
        return np.array([k * self.fin_radius_m / self.p3, d_yz, d_yz])

    @property
    def sway_damping(self) -> float:
        """c (N s/m) of the lateral hull force (−c·v_y, −c·v_z): m / sway_time_constant_s."""
        return self.mass_kg / self.sway_time_constant_s

    @property
    def thrust_gain(self) -> float:
        """Propeller thrust per u0|u0| (N): m·p1, so that v' = p1·u0|u0| in (23.2)."""
        return self.mass_kg * self.p1

    @property
    def drag_gain(self) -> float:
        """Axial hull drag per v|v| (N s²/m²): m·p2, so that v' = −p2·v|v| in (23.2)."""
        return self.mass_kg * self.p2

    @property
    def fin_radial(self) -> np.ndarray:
        """r_i, unit radial direction of fin i in the body frame (3 fins, 3)."""
        a = FIN_ANGLES_RAD
        return np.stack([np.zeros(3), np.sin(a), -np.cos(a)], axis=-1)

    @property
    def fin_normals(self) -> np.ndarray:
        """n_i = x ∧ r_i, the normal of fin i's plate at zero deflection (3, 3)."""
        return so3.cross(np.array([1.0, 0.0, 0.0]), self.fin_radial)

    @property
    def fin_positions(self) -> np.ndarray:
        """q_i = (−ℓ, 0, 0) + ρ·r_i, fin i's centre of pressure in the body frame (3, 3), m."""
        return np.array([-self.fin_arm_m, 0.0, 0.0]) + self.fin_radius_m * self.fin_radial

    @property
    def propeller_position(self) -> np.ndarray:
        """The propeller at the stern, on the axis (m, body frame)."""
        return np.array([-0.5 * self.hull_length_m, 0.0, 0.0])

    @property
    def fin_torque_matrix(self) -> np.ndarray:
        """K (N m s²/m², 3x3): τ_r = v|v|·K·sin(u1:3), column i = q_i ∧ (−k·n_i) by (4.3)."""
        return so3.cross(self.fin_positions, -self.fin_lift_coefficient * self.fin_normals).T

    @property
    def B(self) -> np.ndarray:
        """B = D⁻¹·K (rad s/m²) of (23.2): the steady ω_r = v|v|·B·sin(u1:3)."""
        return self.fin_torque_matrix / self.rotational_damping[:, None]

    @property
    def top_speed(self) -> float:
        """Terminal speed at u0 = propeller_max: p1·u0² = p2·v² (m/s)."""
        return float(np.sqrt(self.p1 / self.p2) * self.propeller_max)


# ----------------------------------------------------------------------------------------------
# the course's models of ex. 23 on x = (p, φ, θ, ψ, v)


def kinematic_derivative(x: np.ndarray, omega_r: np.ndarray, a_rx: np.ndarray) -> np.ndarray:
    """(23.1): ẋ for x = (p, φ, θ, ψ, v) (..., 7), inputs ω_r (..., 3) rad/s and a_rx (...) m/s².

    No side slip: v_r = (v, 0, 0), so ṗ = R·v_r = v·(first column of R(φ, θ, ψ)) (3.3); the
    Euler angles follow (2.4); and v̇ = a_rx, since the x component of ω_r ∧ v_r is zero in
    v̇_r = a_r − ω_r ∧ v_r.
    """
    x = np.asarray(x, dtype=float)
    angles, v = x[..., 3:6], x[..., 6]
    R = so3.euler_to_matrix(angles)  # (2.1)
    p_dot = v[..., None] * R[..., :, 0]
    angles_dot = np.einsum("...ij,...j->...i", so3.euler_rate_matrix(angles), omega_r)  # (2.4)
    return np.concatenate([p_dot, angles_dot, np.asarray(a_rx, dtype=float)[..., None]], axis=-1)


def course_rates(v: np.ndarray, u: np.ndarray, params: TorpedoParams) -> tuple[np.ndarray, ...]:
    """The inputs (23.1) receives in the dynamic model (23.2): ω_r (..., 3) and a_rx (...).

    ω_r = v|v|·B·sin(u1:3) and a_rx = p1·u0|u0| − p2·v|v|. The course writes v² (forward motion);
    v|v| keeps the law right when the vehicle backs (water then meets the fins from behind).
    """
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    vv = v * np.abs(v)
    omega_r = vv[..., None] * np.einsum("ij,...j->...i", params.B, np.sin(u[..., 1:4]))
    a_rx = params.p1 * u[..., 0] * np.abs(u[..., 0]) - params.p2 * vv
    return omega_r, a_rx


def dynamic_derivative(x: np.ndarray, u: np.ndarray, params: TorpedoParams) -> np.ndarray:
    """(23.2): ẋ for x = (p, φ, θ, ψ, v) (..., 7) and u = (u0, u1, u2, u3) (..., 4)."""
    omega_r, a_rx = course_rates(np.asarray(x)[..., 6], u, params)
    return kinematic_derivative(x, omega_r, a_rx)


def simulate_course(
    x0: np.ndarray, controls: np.ndarray, hold_s: float, dt: float, params: TorpedoParams
) -> np.ndarray:
    """RK4 on (23.2), each row of controls (n, 4) held for hold_s; states (n·hold_s/dt + 1, 7)."""
    steps = round(hold_s / dt)
    x = np.asarray(x0, dtype=float)
    out = [x]
    for u in controls:
        for _ in range(steps):
            x = rk4(lambda y, u=u: dynamic_derivative(y, u, params), x, dt)
            out.append(x)
    return np.stack(out)


def course_state(state: RigidState) -> np.ndarray:
    """x = (p, φ, θ, ψ, v) of a rigid state (v = forward speed v_r,x; lateral speed dropped)."""
    angles = so3.matrix_to_euler(state.R)
    return np.concatenate([state.p, angles, state.v_r[..., :1]], axis=-1)


# ----------------------------------------------------------------------------------------------
# the rigid body that MuJoCo simulates (4.2)


def propeller_ctrl(u0: np.ndarray) -> np.ndarray:
    """MuJoCo's propeller control u0|u0| (the thrust is thrust_gain times it)."""
    return u0 * np.abs(u0)


def fin_ctrl(v: np.ndarray, u_fins: np.ndarray) -> np.ndarray:
    """MuJoCo's fin controls v|v|·sin(u_i) (m²/s²); the lift is −k·n_i times each."""
    v = np.asarray(v, dtype=float)
    return (v * np.abs(v))[..., None] * np.sin(u_fins)


def hull_gains(params: TorpedoParams) -> tuple[float, float, float, float, float]:
    """(m·p2, c, D_x, D_y, D_z): the hull's gains of `hull_wrench`, as plain floats."""
    D = params.rotational_damping
    return params.drag_gain, params.sway_damping, float(D[0]), float(D[1]), float(D[2])


@register_jitable  # numba compiles it where a compiled function calls it (`_substep`)
def hull_components(
    v_r: Sequence[Any],
    omega_r: Sequence[Any],
    gains: tuple[float, float, float, float, float],
    drag_factor: Any = 1.0,
    damping_factor: Any = 1.0,
) -> tuple[tuple[Any, Any, Any], tuple[Any, Any, Any]]:
    """`hull_wrench` component by component: v_r, omega_r three floats (one world) or three
    arrays (a batch), gains from `hull_gains`; returns (f_r, τ_r) as component triples. Plain
    arithmetic only, so floats and arrays get the same bits."""
    drag, sway, dx, dy, dz = gains
    vx, vy, vz = v_r
    d, c = drag_factor * drag, drag_factor * sway
    f_r = (-d * vx * abs(vx), -c * vy, -c * vz)
    tau_r = (
        -damping_factor * dx * omega_r[0],
        -damping_factor * dy * omega_r[1],
        -damping_factor * dz * omega_r[2],
    )
    return f_r, tau_r


def hull_wrench(
    v_r: np.ndarray,
    omega_r: np.ndarray,
    params: TorpedoParams,
    drag_factor: float = 1.0,
    damping_factor: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """The hull's hydrodynamic force f_r (N) and torque τ_r (N m) about the centre of mass.

    f_r = (−m·p2·v_x|v_x|, −c·v_y, −c·v_z): axial drag of (23.2) and the stiff lateral reaction
    that keeps the side slip small; τ_r = −D·ω_r (§4.2, damping torque). `drag_factor` scales
    the drag and the lateral reaction, `damping_factor` scales D (a mismatched plant).
    Shapes (..., 3); the formula is `hull_components`'.
    """
    v_r, omega_r = np.asarray(v_r, dtype=float), np.asarray(omega_r, dtype=float)
    f_r, tau_r = hull_components(
        np.moveaxis(v_r, -1, 0),
        np.moveaxis(omega_r, -1, 0),
        hull_gains(params),
        drag_factor,
        damping_factor,
    )
    return np.stack(f_r, axis=-1), np.stack(tau_r, axis=-1)


def actuator_wrench(
    v: np.ndarray, u: np.ndarray, params: TorpedoParams
) -> tuple[np.ndarray, np.ndarray]:
    """Propeller thrust along x plus the three fin lifts at q_i, as f_r (N) and τ_r (N m), (4.3).

    The propeller sits on the axis: it adds no torque (the course neglects its reaction torque).
    """
    u = np.asarray(u, dtype=float)
    s = fin_ctrl(v, u[..., 1:4])
    fin_forces = -params.fin_lift_coefficient * s[..., :, None] * params.fin_normals  # (..., 3, 3)
    f_r = np.sum(fin_forces, axis=-2)
    f_r[..., 0] += params.thrust_gain * propeller_ctrl(u[..., 0])
    tau_r = np.sum(so3.cross(params.fin_positions, fin_forces), axis=-2)  # (4.3)
    return f_r, tau_r


def rigid_wrench(u: np.ndarray, params: TorpedoParams) -> Wrench:
    """The `rigid_body.Wrench` of the simulated torpedo with held inputs u = (u0, u1, u2, u3).

    Adds the buoyancy −m·Rᵀ·g, equal and opposite to the weight (neutral buoyancy, ex. 23.2;
    centre of buoyancy at the centre of mass, so no restoring torque, as in the course's model).
    """

    def wrench(state: RigidState) -> tuple[np.ndarray, np.ndarray]:
        f_a, tau_a = actuator_wrench(state.v_r[..., 0], u, params)
        f_h, tau_h = hull_wrench(state.v_r, state.omega_r, params)
        buoyancy = -params.mass_kg * np.einsum("...ji,j->...i", state.R, params.rigid.g_world)
        return f_a + f_h + buoyancy, tau_a + tau_h

    return wrench


@register_jitable
def substep_components(
    quat: Sequence[Any],
    v: Sequence[Any],
    omega: Sequence[Any],
    u0: Any,
    sin_fins: Sequence[Any],
    gains: tuple[float, float, float, float, float],
    drag_factor: Any,
    damping_factor: Any,
) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
    """MuJoCo's controls (4) and the hull's xfrc_applied (6) for the next mj_step, from the free
    joint's quaternion (w, x, y, z), world velocity v and body angular velocity omega (MuJoCo's
    frames), the inputs u0 and sin(u1:3), `hull_gains` and the plant's hull factors.

    Components are floats (one world: `step_mujoco`'s compiled `_substep`) or (n,) arrays (the
    batched env): plain arithmetic in one order (sqrt is exact to the bit everywhere), so both
    give the same bits. The fins' controls are `fin_ctrl`'s v|v|·sin(u_i) with the current
    forward speed; the hull forces
    (`hull_components`) go to xfrc_applied in the world frame at the centre of mass (the body
    origin). World (MuJoCo) <- book body is R_mj·T (T = diag(1, -1, -1), `frames`), so
    v_r = (R_mj T)^T v and a body vector x maps back as R_mj (x0, -x1, -x2).
    """
    q0, q1, q2, q3 = quat  # by name: numba cannot inline a call with *args
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = unit_quat_matrix_components(q0, q1, q2, q3)
    v0, v1, v2 = v
    v_r = (
        r00 * v0 + r10 * v1 + r20 * v2,
        -(r01 * v0 + r11 * v1 + r21 * v2),
        -(r02 * v0 + r12 * v1 + r22 * v2),
    )
    omega_r = (omega[0], -omega[1], -omega[2])
    speed2 = v_r[0] * abs(v_r[0])
    ctrl = (u0 * abs(u0), speed2 * sin_fins[0], speed2 * sin_fins[1], speed2 * sin_fins[2])
    f_r, tau_r = hull_components(v_r, omega_r, gains, drag_factor, damping_factor)

    def to_world(x: tuple[Any, Any, Any]) -> tuple[Any, Any, Any]:
        a, b, c = x[0], -x[1], -x[2]
        return (
            r00 * a + r01 * b + r02 * c,
            r10 * a + r11 * b + r12 * c,
            r20 * a + r21 * b + r22 * c,
        )

    return ctrl, to_world(f_r) + to_world(tau_r)


@numba.njit(cache=True)
def _substep(qpos, qvel, water, u0, sin_fins, gains, drag, damping, extra, ctrl, xfrc):
    """`substep_components` of one world, compiled, written into MjData's ctrl[:4] and the
    vehicle's xfrc_applied row (plus `extra`, if its first entry is not NaN: no push)."""
    v = (qvel[0] - water[0], qvel[1] - water[1], qvel[2] - water[2])
    quat, omega = (qpos[3], qpos[4], qpos[5], qpos[6]), (qvel[3], qvel[4], qvel[5])
    fins = (sin_fins[0], sin_fins[1], sin_fins[2])
    c, x = substep_components(quat, v, omega, u0, fins, gains, drag, damping)
    for k in range(4):
        ctrl[k] = c[k]
    push = not math.isnan(extra[0])
    for k in range(6):
        xfrc[k] = x[k] + extra[k] if push else x[k]


@numba.njit(cache=True)
def substep_rows(qpos, qvel, water, u0, sin_fins, gains, drag, damping, extra, control, xfrc_at):
    """`_substep` of n worlds (a leading axis on every argument but `gains` and `xfrc_at`)
    into `control` (n, ncontrol): the fins' controls in columns 0-3, the hull's wrench (plus
    `extra`, rows not NaN) in `xfrc_at` to `xfrc_at` + 6 (the batched env's control vector)."""
    for i in range(qpos.shape[0]):
        row = control[i]
        _substep(qpos[i], qvel[i], water[i], u0[i], sin_fins[i], gains, drag[i], damping[i],
                 extra[i], row[:4], row[xfrc_at : xfrc_at + 6])  # fmt: skip


_STILL_WATER, _NO_PUSH = np.zeros(3), np.full(6, np.nan)


def step_mujoco(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    u: np.ndarray,
    params: TorpedoParams,
    nstep: int,
    hull_factors: tuple[float, float] = (1.0, 1.0),
    water_velocity: np.ndarray | None = None,
    extra_wrench: np.ndarray | None = None,
    *,
    gains: tuple[float, float, float, float, float] | None = None,
    body: int | None = None,
) -> None:
    """nstep mj_steps with inputs u = (u0, u1, u2, u3) (rad) held, forces updated every step.

    Before each step the fins' controls and the hull forces are refreshed
    (`substep_components`, compiled: `_substep`). MuJoCo holds both over the step (its RK4
    stages included), so these state-dependent forces are integrated at first order in the
    timestep. `hull_factors` (drag, damping) scale the hull's gains (a mismatched plant).
    `water_velocity` (3,): a current (MuJoCo's world frame): the hull and the fins see the
    velocity relative to the water, v − c. `extra_wrench` (6,): a force and torque added to the
    hull's (world frame). `gains` (`hull_gains` of `params`) and `body` (the vehicle's body id)
    spare an env step looking them up again.
    """
    xfrc = data.xfrc_applied[model.body("vehicle").id if body is None else body]
    u = np.asarray(u, dtype=float)
    sin_fins = np.sin(u[None, 1:4])[0]  # as the batched env's np.sin(u[:, 1:4])
    water = _STILL_WATER if water_velocity is None else np.asarray(water_velocity, dtype=float)
    push = _NO_PUSH if extra_wrench is None else np.asarray(extra_wrench, dtype=float)
    gains = hull_gains(params) if gains is None else gains
    u0, (drag, damping) = float(u[0]), hull_factors
    qpos, qvel, ctrl = data.qpos, data.qvel, data.ctrl
    for _ in range(nstep):
        _substep(qpos, qvel, water, u0, sin_fins, gains, drag, damping, push, ctrl, xfrc)
        mujoco.mj_step(model, data)


# ----------------------------------------------------------------------------------------------
# MJCF


def build_model(params: TorpedoParams | None = None, xml_path: Path = XML_PATH) -> mujoco.MjModel:
    """Compile torpedo.xml with the given parameters written into it (MjSpec).

    The MJCF is in MuJoCo's frames (z up): the book's fin i at q_i is the site at T·q_i, and its
    motor pushes along T·(−k·n_i) (gear in the site frame, sites unrotated); the propeller's
    motor pushes along +x with gear m·p1. The body carries the mass and inertia of (4.2) and
    gravcomp = 1 (buoyancy; see `rigid_wrench`).
    """
    params = params or TorpedoParams()
    spec = vehicle_spec(xml_path, params.mass_kg, params.inertia_diag, params.gravity)
    spec.body("vehicle").gravcomp = 1.0
    spec.site("propeller").pos = flip_vector(params.propeller_position).tolist()
    prop = spec.actuator("propeller")
    prop.gear = [params.thrust_gain, 0.0, 0.0, 0.0, 0.0, 0.0]
    prop.ctrlrange = [-(params.propeller_max**2), params.propeller_max**2]
    fin_limit = fin_ctrl_limit(params)
    for i, (q, n) in enumerate(zip(params.fin_positions, params.fin_normals, strict=True)):
        spec.site(f"fin{i + 1}").pos = flip_vector(q).tolist()
        actuator = spec.actuator(f"fin{i + 1}")
        actuator.gear = [*flip_vector(-params.fin_lift_coefficient * n), 0.0, 0.0, 0.0]
        actuator.ctrlrange = [-fin_limit, fin_limit]
    return spec.compile()


def fin_ctrl_limit(params: TorpedoParams) -> float:
    """Bound on |v|v|·sin(u_i)| for speeds up to twice the top speed (m²/s²), the fins' ctrlrange:
    wide enough never to clamp in the envs, finite so that the benchmark's random controls are."""
    return float((2.0 * params.top_speed) ** 2 * np.sin(params.fin_max_rad))
