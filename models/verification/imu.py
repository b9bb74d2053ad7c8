"""The inertial unit of chapter 3: MuJoCo's gyro and accelerometer read along a run, and the
mechanization equations (3.3) integrated from them (dead reckoning, §3.3's schemes).

Part of `inertial_gym.models.verification` (see its docstring).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from inertial_gym.models import (
    so3,
)
from inertial_gym.models.frames import (
    RigidState,
    flip_rotation,
    flip_vector,
)
from inertial_gym.models.verification.metrics import observed_order
from inertial_gym.models.verification.reference import (
    prepare_model,
    set_free_state,
    steps_per_hold,
    world_velocity,
)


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
    set_free_state(m, d, start_state, body)
    k = steps_per_hold(hold_s, m.opt.timestep)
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
