"""How far MuJoCo is from the book: trajectory errors, convergence orders, the actuator
wrench against the book's, the drift from a hover keyframe.

Part of `inertial_gym.models.verification` (see its docstring).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from inertial_gym.models import (
    so3,
)
from inertial_gym.models.frames import (
    RigidState,
    flip_vector,
    state_from_mujoco,
)
from inertial_gym.models.verification.reference import (
    ControlWrench,
    free_joint,
    get_free_state,
    set_free_state,
    simulate_mujoco,
    world_velocity,
)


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


def mujoco_body_wrench(
    model: mujoco.MjModel, data: mujoco.MjData, body: str = "vehicle", field: str = "qfrc_actuator"
) -> tuple[np.ndarray, np.ndarray]:
    """The generalised force `field` on the free joint of `body` as a book-frame body wrench.

    A free joint's qfrc[0:3] is a force in MuJoCo's world frame and qfrc[3:6] a torque in the body
    frame about the body origin (checked numerically in the tests). So
    f_r = T·(R_mjᵀ·qfrc[0:3]) and τ_r = T·qfrc[3:6], T = diag(1, -1, -1) (`frames`). The torque is
    about the centre of mass only if the body origin is there (`model_consistency`).
    """
    _, vadr = free_joint(model, body)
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
        set_free_state(model, d, state, body)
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
    q0, v0 = get_free_state(model, d, body)
    s0 = state_from_mujoco(q0, v0)
    n = round(seconds / model.opt.timestep)
    qpos, qvel = np.empty((n, 7)), np.empty((n, 6))
    for i in range(n):
        mujoco.mj_step(model, d)
        qpos[i], qvel[i] = get_free_state(model, d, body)
    s = state_from_mujoco(qpos, qvel)
    return HoverDrift(
        position=_max_norm(s.p - s0.p),
        attitude=float(np.max(so3.geodesic_distance(s0.R, s.R))),
        speed=_max_norm(world_velocity(s)),
    )
