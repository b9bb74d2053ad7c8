"""Does MuJoCo integrate the book's equations? Checks of an MJCF vehicle against (3.3) and (4.2).

Generic over vehicles that are one free rigid body pushed by actuators whose body-frame wrench
depends on the control only. A vehicle plugs in through an `AgreementCase`: its compiled model, a
`ControlWrench` mapping a control vector to the book-frame body wrench (f_r, τ_r), its
`RigidBodyParams`, a random control sampler and a start state. The quadrotor of §4.3 is the first
user (`quadrotor_case`); ``scripts/agreement.py`` prints the tables and ``tests/test_agreement.py``
asserts them.

Frames and units follow `frames`: book world frame z down (g = (0, 0, +g)), body frame x forward,
z down; p in m, R world <- body, v_r in m/s (body), ω_r in rad/s (body), forces in N, torques
in N m, times in s. MuJoCo quantities are mapped with `frames.flip_vector` / `flip_rotation`.

What is checked:

* `simulate_mujoco` vs `simulate_book`: MuJoCo's integrators against an accurate solution of
  (4.2) with the same held controls (`trajectory_errors`, `convergence_table`).
* `actuator_wrench_check`: the generalised force MuJoCo's actuators apply vs the book's wrench.
* `hover_drift`: a keyframe that should be an equilibrium stays one.
* `dead_reckoning`: the inertial unit of ch. 3, i.e. the mechanization equations (3.3) integrated
  with the §3.3 Euler and RK-midpoint schemes from MuJoCo's own gyro and accelerometer.

MuJoCo facts this module relies on (verified by tests/test_agreement.py, not assumed):

* free joint: qpos = (world position, quaternion), qvel = (world linear velocity, body angular
  velocity), and likewise ``qfrc_*[0:3]`` is a world-frame force and ``qfrc_*[3:6]`` a torque in
  the body frame (about the body origin);
* ``mj_step`` evaluates the sensors in its initial ``mj_forward``, i.e. for the state and ctrl at
  the *start* of the step; RK4's later stages skip them;
* the accelerometer gives the specific force a − g of the site in the site frame, the gyro the
  angular velocity in the site frame;
* since MuJoCo 4.0.0 RK4 combines its stages with the Runge-Kutta-Munthe-Kaas correction, so it is
  fourth order for free-joint orientations too (changelog 4.0.0, item "RK4 ... is now
  fourth-order accurate for the orientations of ball and free joints"; before, the stage angular
  velocities were averaged without the correction and orientations converged at second order).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.integrate import solve_ivp

from inertial_gym.models import (
    helicopter,
    hexarotor,
    parallelepiped,
    quadrotor,
    rigid_body,
    so3,
)
from inertial_gym.models.frames import (
    RigidState,
    flip_rotation,
    flip_vector,
    quat_to_matrix,
    state_from_mujoco,
    state_to_mujoco,
)
from inertial_gym.models.rigid_body import RigidBodyParams

__all__ = [
    "INTEGRATORS",
    "AgreementCase",
    "ControlWrench",
    "ConvergenceRow",
    "DeadReckoningRow",
    "HoverDrift",
    "ImuLog",
    "TrajectoryErrors",
    "WrenchCheck",
    "actuator_wrench_check",
    "convergence_table",
    "dead_reckoning",
    "helicopter_case",
    "hexarotor_case",
    "hover_drift",
    "mechanization_rates",
    "mechanize",
    "model_consistency",
    "mujoco_body_wrench",
    "observed_order",
    "prepare_model",
    "quadrotor_case",
    "random_controls",
    "record_imu",
    "simulate_book",
    "simulate_mujoco",
    "trajectory_errors",
    "world_velocity",
]

ControlWrench = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""Maps a control vector (..., nu), as written to MuJoCo's ``data.ctrl``, to the book-frame body
resultant f_r (..., 3) in N and torque τ_r (..., 3) in N m about the centre of mass."""

INTEGRATORS: dict[str, mujoco.mjtIntegrator] = {
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
}
"""MuJoCo integrators by their MJCF names."""


# ----------------------------------------------------------------------------------------------
# vehicles


@dataclass(frozen=True)
class AgreementCase:
    """Everything the checks need about one vehicle.

    model: the compiled MJCF (never modified: the functions work on copies); wrench_fn: see
    `ControlWrench`; params: mass, inertia and gravity of (4.2); sample_controls(rng, n): n random
    control vectors (n, nu) to hold one after the other; start: book-frame start state of the
    random runs; body: the free body; imu_site: the site carrying the gyro and accelerometer;
    gyro / accelerometer: sensor names; hover_key: a keyframe that is an equilibrium (or None).
    """

    name: str
    model: mujoco.MjModel
    wrench_fn: ControlWrench
    params: RigidBodyParams
    sample_controls: Callable[[np.random.Generator, int], np.ndarray]
    start: RigidState
    body: str = "vehicle"
    imu_site: str = "imu"
    gyro: str = "gyro"
    accelerometer: str = "accelerometer"
    hover_key: str | None = "hover"


def quadrotor_case(
    params: quadrotor.QuadrotorParams | None = None,
    altitude_m: float = 500.0,
    speed_band: tuple[float, float] = (0.6, 1.4),
) -> AgreementCase:
    """The quadrotor of §4.3 with held random rotor speeds ω_i ∈ speed_band·ω_hover (rad/s).

    ctrl = ω|ω| (rad²/s², see `quadrotor.build_model`). With the default band the vehicle tumbles
    moderately (|ω_r| ≤ 1.3 rad/s over 10 s for seeds 0-5, turning by up to ~π) and, its thrust
    pointing anywhere, sinks by up to ~350 m in 10 s (seeds 0-5), so it starts 500 m up, above the
    floor plane for the whole run; the runs also disable contacts (`prepare_model`).
    """
    params = params or quadrotor.QuadrotorParams()
    w_hover = params.hover_speed
    lo, hi = speed_band[0] * w_hover, speed_band[1] * w_hover

    def wrench_fn(ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ctrl = np.asarray(ctrl, dtype=float)
        omega = np.sign(ctrl) * np.sqrt(np.abs(ctrl))  # invert ctrl = ω|ω|
        return quadrotor.body_wrench(omega, params)  # §4.3 mixing matrix, f_r = (0, 0, -τ0)

    def sample_controls(rng: np.random.Generator, n: int) -> np.ndarray:
        return random_controls(rng, n, np.full(4, lo), np.full(4, hi), lambda w: w * np.abs(w))

    return AgreementCase(
        name="quadrotor",
        model=quadrotor.build_model(params),
        wrench_fn=wrench_fn,
        params=params.rigid,
        sample_controls=sample_controls,
        start=rigid_body.level_state(altitude_m),
    )


def hexarotor_case(
    params: hexarotor.HexarotorParams | None = None,
    altitude_m: float = 500.0,
    force_spread_N: float = 15.0,
) -> AgreementCase:
    """The hexarotor of ex. 26 with held random rotor forces f_i ∈ f_hover,i ± force_spread_N (N).

    ctrl = f_i (N, see `hexarotor.build_model`), wrench by (4.3). With the default spread the
    torques reach ±15 N m (I = 10-20 kg m²), so the body tumbles moderately (|ω_r| ≤ 0.92 rad/s
    over 10 s, seeds 0-5) while the thrust keeps roughly the weight but points anywhere; it falls
    by up to ~300 m in 10 s (seeds 0-5), so it starts 500 m up; the runs disable contacts.
    """
    params = params or hexarotor.HexarotorParams()
    hover = params.hover_forces

    def wrench_fn(ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return hexarotor.body_wrench(ctrl, params)  # (4.3): (f_r, τ_r) = W·f

    def sample_controls(rng: np.random.Generator, n: int) -> np.ndarray:
        return random_controls(rng, n, hover - force_spread_N, hover + force_spread_N)

    return AgreementCase(
        name="hexarotor",
        model=hexarotor.build_model(params),
        wrench_fn=wrench_fn,
        params=params.rigid,
        sample_controls=sample_controls,
        start=rigid_body.level_state(altitude_m),
    )


def parallelepiped_case(torque_band: float = 0.3) -> AgreementCase:
    """Ex. 16's box with held random reaction torques in ±torque_band·torque_max per axis.

    No gravity and no force: the box stays where it starts while tumbling (|ω_r| up to a few
    rad/s in 10 s); there is no hover keyframe.
    """
    params = parallelepiped.ParallelepipedParams()

    def sample_controls(rng: np.random.Generator, n: int) -> np.ndarray:
        return random_controls(rng, n, np.full(3, -torque_band), np.full(3, torque_band))

    return AgreementCase(
        name="parallelepiped",
        model=parallelepiped.build_model(params),
        wrench_fn=lambda u: parallelepiped.body_wrench(u, params),
        params=params.rigid,
        sample_controls=sample_controls,
        start=parallelepiped.flip_state(),
        hover_key=None,
    )


def helicopter_case(
    params: helicopter.HelicopterParams | None = None,
    altitude_m: float = 500.0,
    cyclic_band: float = 2.0,
) -> AgreementCase:
    """The helicopter of ex. 25 with held random inputs u (ctrl = u, see `helicopter.build_model`).

    u1 ∈ [0.6, 1.4]·u1_hover (thrust 59-137 N), u2, u3 ∈ ±cyclic_band (±40 N m by default) and
    u4 ∈ u4_hover ± 0.5 (the yaw torque −40·(u1 + u4) N m then spans about ±28 N m). The body
    tumbles moderately (|ω_r| ≤ 1.74 rad/s over 10 s for seeds 0-5, turning by up to ~π) while
    its thrust points anywhere, so it falls by up to ~390 m in 10 s (seeds 0-5): it starts 500 m
    up; the runs disable contacts.
    """
    params = params or helicopter.HelicopterParams()
    u1, _, _, u4 = params.hover_inputs
    low = np.array([0.6 * u1, -cyclic_band, -cyclic_band, u4 - 0.5])
    high = np.array([1.4 * u1, cyclic_band, cyclic_band, u4 + 0.5])

    def sample_controls(rng: np.random.Generator, n: int) -> np.ndarray:
        return random_controls(rng, n, low, high)

    return AgreementCase(
        name="helicopter",
        model=helicopter.build_model(params),
        wrench_fn=lambda u: helicopter.body_wrench(u, params),  # ex. 25's input matrix
        params=params.rigid,
        sample_controls=sample_controls,
        start=rigid_body.level_state(altitude_m),
    )


def random_controls(
    rng: np.random.Generator,
    n_steps: int,
    ctrl_low: np.ndarray,
    ctrl_high: np.ndarray,
    transform: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """n_steps control vectors (n_steps, nu), uniform in [ctrl_low, ctrl_high] per component.

    With `transform`, the uniform draws are a physical input (e.g. rotor speeds, rad/s) mapped to
    MuJoCo's ctrl by it (e.g. ω ↦ ω|ω|).
    """
    low = np.asarray(ctrl_low, dtype=float)
    high = np.asarray(ctrl_high, dtype=float)
    u = rng.uniform(low, high, size=(n_steps, *low.shape))
    return transform(u) if transform is not None else u


def model_consistency(
    model: mujoco.MjModel, params: RigidBodyParams, body: str = "vehicle"
) -> dict:
    """Largest differences between the MJCF body and `params` (0 when they agree).

    mass (kg); inertia (kg m²: the body's inertia in its own frame, rebuilt from MuJoCo's principal
    moments and principal frame, then mapped to the book's body frame); com (m: the centre of mass
    must be the body origin, as (4.2) assumes); gravity (m/s²: MuJoCo's gravity vs the book's g).
    """
    bid = model.body(body).id
    Q = quat_to_matrix(model.body_iquat[bid])
    inertia_mj = Q @ np.diag(model.body_inertia[bid]) @ Q.T
    return {
        "mass": abs(float(model.body_mass[bid]) - params.mass),
        "inertia": float(np.max(np.abs(flip_rotation(inertia_mj) - params.inertia))),
        "com": float(np.max(np.abs(model.body_ipos[bid]))),
        "gravity": float(np.max(np.abs(flip_vector(model.opt.gravity) - params.g_world))),
    }


# ----------------------------------------------------------------------------------------------
# MuJoCo side


def prepare_model(
    model: mujoco.MjModel,
    timestep: float | None = None,
    integrator: str | None = None,
    contacts: bool = False,
) -> mujoco.MjModel:
    """A copy of `model` with the given timestep (s) and integrator (a key of `INTEGRATORS`).

    contacts=False sets mjDSBL_CONTACT on the copy: the random runs are about free flight, and a
    tumbling vehicle must not meet the floor plane.
    """
    m = copy.deepcopy(model)
    if timestep is not None:
        m.opt.timestep = timestep
    if integrator is not None:
        m.opt.integrator = INTEGRATORS[integrator]
    if not contacts:
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return m


def _free_joint(model: mujoco.MjModel, body: str) -> tuple[int, int]:
    """(qpos address, dof address) of the free joint of `body`."""
    bid = model.body(body).id
    jid = int(model.body_jntadr[bid])
    if jid < 0 or model.jnt_type[jid] != mujoco.mjtJoint.mjJNT_FREE:
        raise ValueError(f"body {body!r} has no free joint as its first joint")
    return int(model.jnt_qposadr[jid]), int(model.jnt_dofadr[jid])


def _steps_per_hold(hold_s: float, timestep: float) -> int:
    k = round(hold_s / timestep)
    if k < 1 or abs(k * timestep - hold_s) > 1e-9 * hold_s:
        raise ValueError(f"hold_s = {hold_s} s is not a multiple of the timestep {timestep} s")
    return k


def _set_free_state(model, data, state: RigidState, body: str) -> None:
    qadr, vadr = _free_joint(model, body)
    qpos, qvel = state_to_mujoco(state)
    data.qpos[qadr : qadr + 7] = qpos
    data.qvel[vadr : vadr + 6] = qvel


def _get_free_state(model, data, body: str) -> tuple[np.ndarray, np.ndarray]:
    qadr, vadr = _free_joint(model, body)
    return data.qpos[qadr : qadr + 7].copy(), data.qvel[vadr : vadr + 6].copy()


def simulate_mujoco(
    model: mujoco.MjModel,
    start_state: RigidState,
    ctrls: np.ndarray,
    hold_s: float,
    integrator: str = "RK4",
    timestep: float | None = None,
    body: str = "vehicle",
    contacts: bool = False,
) -> RigidState:
    """MuJoCo's trajectory with ctrls[i] (n, nu) held on [i·hold_s, (i+1)·hold_s).

    Works on a copy of `model` (`prepare_model`: timestep, integrator, contacts off by default);
    the free joint of `body` starts at the book-frame `start_state` (other joints at qpos0, zero
    velocity). hold_s must be a multiple of the timestep. Returns the book-frame states at the
    n + 1 hold boundaries t = 0, hold_s, ..., n·hold_s (leading axis n + 1).
    """
    m = prepare_model(model, timestep, integrator, contacts)
    d = mujoco.MjData(m)
    _set_free_state(m, d, start_state, body)
    k = _steps_per_hold(hold_s, m.opt.timestep)
    ctrls = np.asarray(ctrls, dtype=float)
    qpos = np.empty((len(ctrls) + 1, 7))
    qvel = np.empty((len(ctrls) + 1, 6))
    qpos[0], qvel[0] = _get_free_state(m, d, body)
    for i, c in enumerate(ctrls):
        d.ctrl[:] = c
        for _ in range(k):
            mujoco.mj_step(m, d)
        qpos[i + 1], qvel[i + 1] = _get_free_state(m, d, body)
    return state_from_mujoco(qpos, qvel)


# ----------------------------------------------------------------------------------------------
# book side


def _pack(state: RigidState) -> np.ndarray:
    return np.concatenate([state.p, state.R.ravel(), state.v_r, state.omega_r])


def simulate_book(
    start_state: RigidState,
    wrench_fn: ControlWrench,
    ctrls: np.ndarray,
    hold_s: float,
    params: RigidBodyParams,
    rtol: float = 1e-12,
    atol: float = 1e-12,
) -> RigidState:
    """Accurate reference solution of (4.2) for ctrls[i] held on [i·hold_s, (i+1)·hold_s).

    Returns the states at the n + 1 hold boundaries, like `simulate_mujoco`.

    Method: scipy's DOP853 (8th order, error-controlled) on the 18 numbers (p, R, v_r, ω_r) of
    (4.2), restarted at every hold boundary, where the wrench jumps (a single integration across
    the jumps would be only first-order accurate there). `rigid_body.derivative` gives the
    right-hand side, so the reference is the project's own statement of (4.2). Two details keep
    the roundoff floor low over thousands of segments: each segment integrates the displacement
    p − p(t_i) from 0 (rtol then acts on metres travelled in 0.02 s, not on a 500 m position),
    and R is projected back onto SO(3) (§1.6) at the segment's end.

    Why this and not RK4 with hold/64 substeps: it agrees with an independent RK4 solution at
    hold/128 (displacement form) to ~2e-12 m and ~4e-14 rad over 10 s of the quadrotor runs, i.e.
    ~5 orders of magnitude below MuJoCo's RK4 error at dt = 0.01 s, and needs ~26 evaluations per
    0.02 s hold (≈1 s for 10 s) where `rigid_body.step_rk4` at hold/64 takes ~9 s (and ~16 s at
    hold/128); step_rk4 on absolute positions also has a ~1e-10 m roundoff floor (|p| ~ 500 m,
    32000 steps) that would blur the finest rows of the convergence table (6.6e-10 m for RK4 at
    dt = 0.0025 s). tests/test_agreement.py re-checks it against `rigid_body.simulate`.
    """
    ctrls = np.asarray(ctrls, dtype=float)
    state = RigidState(*(np.asarray(x, dtype=float) for x in start_state))
    out = [state]
    for c in ctrls:
        f_r, tau_r = (np.asarray(x, dtype=float) for x in wrench_fn(c))

        def rhs(_t: float, y: np.ndarray, f_r=f_r, tau_r=tau_r) -> np.ndarray:
            s = RigidState(y[0:3], y[3:12].reshape(3, 3), y[12:15], y[15:18])
            return _pack(rigid_body.derivative(s, f_r, tau_r, params))  # (4.2)

        y0 = _pack(state._replace(p=np.zeros(3)))
        sol = solve_ivp(rhs, (0.0, hold_s), y0, method="DOP853", rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"reference integration failed: {sol.message}")
        y = sol.y[:, -1]
        state = RigidState(state.p + y[0:3], so3.project(y[3:12].reshape(3, 3)), y[12:15], y[15:18])
        out.append(state)
    return RigidState(*(np.stack(x) for x in zip(*out, strict=True)))


# ----------------------------------------------------------------------------------------------
# comparing trajectories


def world_velocity(state: RigidState) -> np.ndarray:
    """ṗ = R·v_r (4.2 i), the velocity in the book's world frame (m/s)."""
    return np.einsum("...ij,...j->...i", state.R, state.v_r)


@dataclass(frozen=True)
class TrajectoryErrors:
    """Largest differences between two trajectories over all samples, and the reference's scale.

    position (m), attitude (rad, geodesic ‖Log(R_aᵀ R_b)‖), velocity (m/s, world frame ṗ = R v_r:
    unlike v_r it does not mix the attitude error into the velocity error), angular_velocity
    (rad/s, body frame). The *_scale fields are the reference trajectory's excursion from its
    first sample: max‖p(t) − p(0)‖, max ∠(R(0), R(t)), max‖ṗ(t) − ṗ(0)‖, max‖ω(t) − ω(0)‖; the
    relative errors are the errors divided by them.
    """

    position: float
    attitude: float
    velocity: float
    angular_velocity: float
    position_scale: float
    attitude_scale: float
    velocity_scale: float
    angular_velocity_scale: float

    @property
    def rel_position(self) -> float:
        return self.position / self.position_scale

    @property
    def rel_attitude(self) -> float:
        return self.attitude / self.attitude_scale

    @property
    def rel_velocity(self) -> float:
        return self.velocity / self.velocity_scale

    @property
    def rel_angular_velocity(self) -> float:
        return self.angular_velocity / self.angular_velocity_scale


def _max_norm(x: np.ndarray) -> float:
    return float(np.max(np.linalg.norm(x, axis=-1)))


def trajectory_errors(a: RigidState, b: RigidState) -> TrajectoryErrors:
    """Errors of trajectory `a` against the reference `b` (same samples, time on axis 0)."""
    va, vb = world_velocity(a), world_velocity(b)
    tiny = np.finfo(float).tiny  # a motionless reference: relative errors become inf, not nan
    return TrajectoryErrors(
        position=_max_norm(a.p - b.p),
        attitude=float(np.max(so3.geodesic_distance(a.R, b.R))),
        velocity=_max_norm(va - vb),
        angular_velocity=_max_norm(a.omega_r - b.omega_r),
        position_scale=max(_max_norm(b.p - b.p[0]), tiny),
        attitude_scale=max(float(np.max(so3.geodesic_distance(b.R[0], b.R))), tiny),
        velocity_scale=max(_max_norm(vb - vb[0]), tiny),
        angular_velocity_scale=max(_max_norm(b.omega_r - b.omega_r[0]), tiny),
    )


def observed_order(err_coarse: float, err_fine: float, dt_coarse: float, dt_fine: float) -> float:
    """p in err ≈ C·dt^p from two runs: log(err_coarse/err_fine) / log(dt_coarse/dt_fine).

    NaN where an error is exactly 0 (e.g. the position of a body that no force moves)."""
    if err_coarse <= 0.0 or err_fine <= 0.0:
        return math.nan
    return math.log(err_coarse / err_fine) / math.log(dt_coarse / dt_fine)


@dataclass(frozen=True)
class ConvergenceRow:
    """One MuJoCo run against the reference. order_*: observed order from the previous row of the
    same integrator (None on its first row)."""

    integrator: str
    timestep: float
    errors: TrajectoryErrors
    order_position: float | None
    order_attitude: float | None


def convergence_table(
    model: mujoco.MjModel,
    start_state: RigidState,
    ctrls: np.ndarray,
    hold_s: float,
    reference: RigidState,
    timesteps: Sequence[float] = (0.02, 0.01, 0.005, 0.0025),
    integrators: Sequence[str] = ("RK4", "Euler", "implicitfast"),
    body: str = "vehicle",
) -> list[ConvergenceRow]:
    """MuJoCo's errors against `reference` (from `simulate_book`) for each integrator and dt (s).

    The observed order between consecutive timesteps is log(err(dt₁)/err(dt₂)) / log(dt₁/dt₂)
    (log2 of the error ratio for halved steps). Every dt must divide hold_s.
    """
    rows = []
    for name in integrators:
        prev: tuple[float, TrajectoryErrors] | None = None
        for dt in timesteps:
            traj = simulate_mujoco(model, start_state, ctrls, hold_s, name, dt, body)
            e = trajectory_errors(traj, reference)
            op = oa = None
            if prev is not None:
                op = observed_order(prev[1].position, e.position, prev[0], dt)
                oa = observed_order(prev[1].attitude, e.attitude, prev[0], dt)
            rows.append(ConvergenceRow(name, dt, e, op, oa))
            prev = (dt, e)
    return rows


# ----------------------------------------------------------------------------------------------
# actuators and equilibrium


def mujoco_body_wrench(
    model: mujoco.MjModel, data: mujoco.MjData, body: str = "vehicle", field: str = "qfrc_actuator"
) -> tuple[np.ndarray, np.ndarray]:
    """The generalised force `field` on the free joint of `body` as a book-frame body wrench.

    A free joint's qfrc[0:3] is a force in MuJoCo's world frame and qfrc[3:6] a torque in the body
    frame about the body origin (checked numerically in the tests). So
    f_r = T·(R_mjᵀ·qfrc[0:3]) and τ_r = T·qfrc[3:6], T = diag(1, -1, -1) (`frames`). The torque is
    about the centre of mass only if the body origin is there (`model_consistency`).
    """
    _, vadr = _free_joint(model, body)
    q = getattr(data, field)[vadr : vadr + 6]
    R_mj = data.xmat[model.body(body).id].reshape(3, 3)
    return flip_vector(R_mj.T @ q[0:3]), flip_vector(q[3:6])


@dataclass(frozen=True)
class WrenchCheck:
    """MuJoCo's actuator wrench vs `wrench_fn`, book body frame, one row per control sample.

    mujoco_force / book_force (n, 3) in N, mujoco_torque / book_torque (n, 3) in N m;
    max_abs_error: largest component difference (N or N m); max_rel_error: the same divided by the
    largest |component| of the book wrench in all samples.
    """

    mujoco_force: np.ndarray
    mujoco_torque: np.ndarray
    book_force: np.ndarray
    book_torque: np.ndarray

    @property
    def max_abs_error(self) -> float:
        return float(
            max(
                np.max(np.abs(self.mujoco_force - self.book_force)),
                np.max(np.abs(self.mujoco_torque - self.book_torque)),
            )
        )

    @property
    def max_rel_error(self) -> float:
        scale = max(np.max(np.abs(self.book_force)), np.max(np.abs(self.book_torque)))
        return self.max_abs_error / scale


def actuator_wrench_check(
    model: mujoco.MjModel,
    ctrl: np.ndarray,
    wrench_fn: ControlWrench,
    attitudes: np.ndarray | None = None,
    body: str = "vehicle",
) -> WrenchCheck:
    """Apply each row of ctrl (n, nu), `mj_forward`, read ``qfrc_actuator``, compare.

    attitudes (n, 3, 3): book-frame R of the body for each sample (default level); random
    attitudes make a wrong world/body frame of qfrc show up. ctrl must lie inside the actuators'
    ctrlrange: MuJoCo clamps it, the book does not (a clamped control rightly fails the check).
    """
    ctrl = np.atleast_2d(np.asarray(ctrl, dtype=float))
    n = len(ctrl)
    if attitudes is None:
        attitudes = np.broadcast_to(np.eye(3), (n, 3, 3))
    d = mujoco.MjData(model)
    fm, tm = np.empty((n, 3)), np.empty((n, 3))
    for i in range(n):
        mujoco.mj_resetData(model, d)
        state = RigidState(np.zeros(3), attitudes[i], np.zeros(3), np.zeros(3))
        _set_free_state(model, d, state, body)
        d.ctrl[:] = ctrl[i]
        mujoco.mj_forward(model, d)
        fm[i], tm[i] = mujoco_body_wrench(model, d, body)
    fb, tb = (np.broadcast_to(np.asarray(x, dtype=float), (n, 3)) for x in wrench_fn(ctrl))
    return WrenchCheck(fm, tm, np.array(fb), np.array(tb))


@dataclass(frozen=True)
class HoverDrift:
    """Largest departure from the keyframe's pose over the run: position (m), attitude (rad),
    world-frame speed (m/s)."""

    position: float
    attitude: float
    speed: float


def hover_drift(
    model: mujoco.MjModel, seconds: float = 10.0, key: str = "hover", body: str = "vehicle"
) -> HoverDrift:
    """Run the model as it is (its own timestep, integrator, contacts) from keyframe `key` with
    the keyframe's ctrl for `seconds` and report the drift of the free body."""
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key(key).id)
    q0, v0 = _get_free_state(model, d, body)
    s0 = state_from_mujoco(q0, v0)
    n = round(seconds / model.opt.timestep)
    qpos, qvel = np.empty((n, 7)), np.empty((n, 6))
    for i in range(n):
        mujoco.mj_step(model, d)
        qpos[i], qvel[i] = _get_free_state(model, d, body)
    s = state_from_mujoco(qpos, qvel)
    return HoverDrift(
        position=_max_norm(s.p - s0.p),
        attitude=float(np.max(so3.geodesic_distance(s0.R, s.R))),
        speed=_max_norm(world_velocity(s)),
    )


# ----------------------------------------------------------------------------------------------
# inertial unit (chapter 3)


@dataclass(frozen=True)
class ImuLog:
    """MuJoCo's IMU readings and the true motion of the IMU site, sample k at t_k = k·timestep.

    gyro (N+1, 3): ω_r of the site frame (rad/s); accel (N+1, 3): the specific force a_r^mes =
    a_r − Rᵀ·g of the site (m/s²); truth: the site frame's book-frame state (p of the site, R
    world <- site, v_r and ω_r in the site frame). All in the book's frames: a MuJoCo site frame
    and the book's IMU frame are joined by T like the body frames (`frames`). Samples are taken
    where ``mj_step`` itself evaluates the sensors: for the state and ctrl at the start of step k.
    """

    timestep: float
    gyro: np.ndarray
    accel: np.ndarray
    truth: RigidState


def record_imu(
    model: mujoco.MjModel,
    start_state: RigidState,
    ctrls: np.ndarray,
    hold_s: float,
    timestep: float,
    integrator: str = "RK4",
    site: str = "imu",
    gyro: str = "gyro",
    accelerometer: str = "accelerometer",
    body: str = "vehicle",
) -> ImuLog:
    """Simulate like `simulate_mujoco` and log the IMU and the site's true state at every step.

    Before each ``mj_step`` an ``mj_forward`` computes the sensors and the site pose/velocity for
    the state at the start of the step with the ctrl of the step: the same numbers ``mj_step``
    computes in its own first ``mj_forward`` (after the step, ``sensordata`` still holds them,
    while RK4's later stages have overwritten the kinematics). The last sample (t_N) has the last
    ctrl.
    """
    m = prepare_model(model, timestep, integrator)
    d = mujoco.MjData(m)
    _set_free_state(m, d, start_state, body)
    k = _steps_per_hold(hold_s, m.opt.timestep)
    sid = m.site(site).id
    ga, aa = int(m.sensor(gyro).adr[0]), int(m.sensor(accelerometer).adr[0])
    ctrls = np.asarray(ctrls, dtype=float)
    n = len(ctrls) * k + 1
    g_log, a_log = np.empty((n, 3)), np.empty((n, 3))
    pos, mat, vel = np.empty((n, 3)), np.empty((n, 3, 3)), np.empty((n, 6))

    def sample(j: int) -> None:
        mujoco.mj_forward(m, d)
        g_log[j] = d.sensordata[ga : ga + 3]
        a_log[j] = d.sensordata[aa : aa + 3]
        pos[j] = d.site_xpos[sid]
        mat[j] = d.site_xmat[sid].reshape(3, 3)
        # (ω, v) of the site origin in the site frame
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, sid, vel[j], 1)

    j = 0
    for c in ctrls:
        d.ctrl[:] = c
        for _ in range(k):
            sample(j)
            mujoco.mj_step(m, d)
            j += 1
    sample(j)
    truth = RigidState(
        flip_vector(pos), flip_rotation(mat), flip_vector(vel[:, 3:]), flip_vector(vel[:, :3])
    )
    return ImuLog(m.opt.timestep, flip_vector(g_log), flip_vector(a_log), truth)


def mechanization_rates(
    p: np.ndarray,
    R: np.ndarray,
    v_r: np.ndarray,
    omega_r: np.ndarray,
    a_mes: np.ndarray,
    g_world: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """f(x, R, u) of §3.3 for x = (p, v_r), u = (a_mes, ω_r): the (3.3) rates ṗ and v̇_r.

    ṗ   = R·v_r                              (3.3, first line)
    v̇_r = Rᵀ·g(p) + a_r^mes − ω_r ∧ v_r      (3.3, third line; g uniform here)
    """
    del p  # uniform gravity map: g(p) = g
    p_dot = np.einsum("...ij,...j->...i", R, v_r)
    v_dot = np.einsum("...ji,...j->...i", R, g_world) + a_mes - np.cross(omega_r, v_r)
    return p_dot, v_dot


def mechanize(
    log: ImuLog,
    g_world: np.ndarray,
    scheme: str = "euler",
    stride: int = 1,
    input_timing: str = "start",
) -> RigidState:
    """Dead reckoning: integrate (3.3) from log.truth[0] with the IMU samples of `log`.

    The step is dt = stride·log.timestep; the result holds the states at samples 0, stride,
    2·stride, ... (ω_r of the result is the gyro reading used there).

    scheme "euler" (§3.3): x ← x + dt·f(x, R, u(t)), R ← R·Exp(dt·ω_r(t)).
    scheme "rk_midpoint" (§3.3): x ← x + dt·f(x + dt/2·f(x, R, u), R·Exp(dt/2·ω_r), u'),
    R ← R·Exp(dt·ω_r'), with u' = u(t) as in the book (input_timing "start"), or, as a
    diagnostic, u' = u(t + dt/2), the sample half a step later (input_timing "midpoint", stride
    even). With inputs held over the step, both schemes are first order whatever their own order
    is: the input changes by O(dt) within the step. The "midpoint" timing shows the scheme's own
    second order.
    """
    if scheme not in ("euler", "rk_midpoint"):
        raise ValueError(f"unknown scheme {scheme!r}; use 'euler' or 'rk_midpoint'")
    if input_timing not in ("start", "midpoint"):
        raise ValueError(f"unknown input_timing {input_timing!r}; use 'start' or 'midpoint'")
    if input_timing == "midpoint" and (scheme != "rk_midpoint" or stride % 2):
        raise ValueError("input_timing='midpoint' needs scheme='rk_midpoint' and an even stride")
    g = np.asarray(g_world, dtype=float)
    dt = stride * log.timestep
    half = stride // 2 if input_timing == "midpoint" else 0
    t0 = log.truth
    p, R, v = t0.p[0], t0.R[0], t0.v_r[0]
    idx = np.arange(0, len(log.gyro), stride)
    ps, Rs, vs = [p], [R], [v]
    for i in idx[:-1]:
        w, a = log.gyro[i], log.accel[i]
        p_dot, v_dot = mechanization_rates(p, R, v, w, a, g)
        if scheme == "euler":
            R_next = R @ so3.exp(dt * w)
        else:
            wm, am = log.gyro[i + half], log.accel[i + half]
            R_mid = R @ so3.exp(0.5 * dt * w)
            p_dot, v_dot = mechanization_rates(
                p + 0.5 * dt * p_dot, R_mid, v + 0.5 * dt * v_dot, wm, am, g
            )
            R_next = R @ so3.exp(dt * wm)
        p, v, R = p + dt * p_dot, v + dt * v_dot, R_next
        ps.append(p)
        Rs.append(R)
        vs.append(v)
    return RigidState(np.stack(ps), np.stack(Rs), np.stack(vs), log.gyro[idx])


@dataclass(frozen=True)
class DeadReckoningRow:
    """Dead reckoning with one scheme and step dt (s) against MuJoCo's true IMU-site trajectory.

    final_*: errors at the end of the run (m, rad, m/s world frame); max_*: over the run;
    order_*: observed order of the final errors from the previous row of the same scheme/timing.
    """

    scheme: str
    input_timing: str
    timestep: float
    final_position: float
    final_attitude: float
    final_velocity: float
    max_position: float
    max_attitude: float
    order_position: float | None
    order_attitude: float | None


def dead_reckoning(
    model: mujoco.MjModel,
    start_state: RigidState,
    ctrls: np.ndarray,
    hold_s: float,
    g_world: np.ndarray,
    timesteps: Sequence[float] = (0.01, 0.005, 0.0025),
    variants: Sequence[tuple[str, str]] = (
        ("euler", "start"),
        ("rk_midpoint", "start"),
        ("rk_midpoint", "midpoint"),
    ),
    integrator: str = "RK4",
    site: str = "imu",
    gyro: str = "gyro",
    accelerometer: str = "accelerometer",
    body: str = "vehicle",
) -> list[DeadReckoningRow]:
    """The inertial unit of ch. 3 fed by MuJoCo's sensors, for each (scheme, input_timing) and dt.

    For timing "start" MuJoCo runs at dt and the unit uses every sample, as a real IMU sampled
    once per step. For "midpoint" MuJoCo runs at dt/2 and the unit steps by dt using the samples
    at t and t + dt/2 (see `mechanize`). Errors are against MuJoCo's own trajectory of the IMU
    site in that same run (MuJoCo's RK4 error, ~1e-7 m, is negligible next to these).
    """
    logs: dict[float, ImuLog] = {}

    def get_log(dt: float) -> ImuLog:
        if dt not in logs:
            logs[dt] = record_imu(
                model, start_state, ctrls, hold_s, dt, integrator, site, gyro, accelerometer, body
            )
        return logs[dt]

    rows = []
    for scheme, timing in variants:
        prev: DeadReckoningRow | None = None
        for dt in timesteps:
            stride = 2 if timing == "midpoint" else 1
            log = get_log(dt / stride)
            est = mechanize(log, g_world, scheme, stride, timing)
            truth = RigidState(*(x[::stride] for x in log.truth))
            ep = np.linalg.norm(est.p - truth.p, axis=-1)
            ea = so3.geodesic_distance(est.R, truth.R)
            ev = np.linalg.norm(world_velocity(est) - world_velocity(truth), axis=-1)
            op = oa = None
            if prev is not None:
                op = observed_order(prev.final_position, float(ep[-1]), prev.timestep, dt)
                oa = observed_order(prev.final_attitude, float(ea[-1]), prev.timestep, dt)
            row = DeadReckoningRow(
                scheme, timing, dt, float(ep[-1]), float(ea[-1]), float(ev[-1]),
                float(ep.max()), float(ea.max()), op, oa,
            )  # fmt: skip
            rows.append(row)
            prev = row
    return rows
