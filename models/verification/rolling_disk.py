"""The rolling disk's checks (ex. 20): MuJoCo's rolling contact against the Lagrangian
(20.5): ex. 20.6's run, the contact point's speed, ex. 20.7's steady circle, the actuators;
asserted by tests/test_rolling_disk.py, printed by ``scripts/agreement.py --vehicle
rolling_disk``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from inertial_gym.models.rolling_disk import (
    RollingDiskParams,
    SteadyCircle,
    build_model,
    from_mujoco,
    rk4_step,
    steady_heading_rate,
    to_mujoco,
)

START_20_6 = np.array([2.0, 0.0, 0.0, 0.1, 0.0, 2.5, 0.0, 0.0])
"""Ex. 20.6's initial state x = (c1, c2, phi, theta, psi, phi', theta', psi'): centre above
(2, 0) m, leaning by theta = 0.1 rad, spinning at phi' = 2.5 rad/s (rolling at ~2.5 m/s)."""
ACTUATOR_START = np.array([0.0, 0.0, 0.0, 0.05, 0.3, 3.0, 0.0, 0.2])
"""Start of the actuator check: upright (theta = 0.05 rad) rolling at phi' = 3 rad/s, turning
at psi' = 0.2 rad/s."""
ACTUATOR_TORQUES = np.array([2.0, 1.5])
"""(tau_drive, tau_steer) (N m) of the actuator check."""


@dataclass(frozen=True)
class MujocoRun:
    """MuJoCo's disk sampled every `every` timesteps from t = 0 (after `mj_forward`, so that the
    kinematics and contacts are those of the sampled state).

    t (n,) s; states (n, 8): x of ex. 20 (`from_mujoco`); contact_speed (n,): the largest speed
    (m/s) of the disk's material point at a contact, v + omega ^ (contact.pos - centre) in the
    world frame (0 for a rolling disk; nan where there is no contact); contacts (n,): ncon.
    """

    t: np.ndarray
    states: np.ndarray
    contact_speed: np.ndarray
    contacts: np.ndarray


def simulate_mujoco(
    x0: np.ndarray,
    seconds: float,
    ctrl: np.ndarray = (0.0, 0.0),
    every: int = 10,
    params: RollingDiskParams | None = None,
) -> MujocoRun:
    """MuJoCo (`build_model`: RK4 at 1 ms, contacts on) from x0 (8,) with ctrl = (tau_drive,
    tau_steer) (N m) held for `seconds` (s), sampled at t = 0, every·dt, ..., seconds.

    Ex. 20.6 (`START_20_6`, 10 s, every = 10) is the agreement run: its figures (the contact
    point's creep, the distance to (20.5)) are printed by ``scripts/agreement.py --vehicle
    rolling_disk`` and asserted by tests/test_rolling_disk.py.

    The extra `mj_forward` at the samples recomputes derived quantities only: the trajectory is
    bit for bit that of plain `mj_step`s.
    """
    params = params or RollingDiskParams()
    model = build_model(params)
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = to_mujoco(x0, params)
    data.ctrl[:] = ctrl
    body = model.body("vehicle").id
    n = round(seconds / model.opt.timestep)
    t, states, speeds, ncon = [], [], [], []
    for j in range(n + 1):
        if j:
            mujoco.mj_step(model, data)
        if j % every and j != n:
            continue
        mujoco.mj_forward(model, data)
        omega_world = data.xmat[body].reshape(3, 3) @ data.qvel[3:6]
        v = [
            np.linalg.norm(data.qvel[:3] + np.cross(omega_world, c.pos - data.xpos[body]))
            for c in data.contact[: data.ncon]
        ]
        t.append(j * model.opt.timestep)
        states.append(from_mujoco(data.qpos, data.qvel))
        speeds.append(max(v) if v else np.nan)
        ncon.append(data.ncon)
    return MujocoRun(np.array(t), np.array(states), np.array(speeds), np.array(ncon))


def simulate_book(
    x0: np.ndarray,
    seconds: float,
    u: np.ndarray = (0.0, 0.0),
    dt: float = 1e-3,
    every: int = 1,
    params: RollingDiskParams | None = None,
) -> np.ndarray:
    """(20.5) by RK4 at dt (s) from x0 (8,) with u = (tau_drive, tau_steer) (N m) held; the
    states (n, 8) at t = 0, every·dt, ..., seconds (the last one always included)."""
    params = params or RollingDiskParams()
    x, u = np.asarray(x0, dtype=float), np.asarray(u, dtype=float)
    n = round(seconds / dt)
    out = [x]
    for j in range(1, n + 1):
        x = rk4_step(x, u, dt, params)
        if j % every == 0 or j == n:
            out.append(x)
    return np.stack(out)


def angle_differences(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|phi_a − phi_b|, |theta_a − theta_b|, |psi_a − psi_b| (..., 3) of states (..., 8), rad,
    wrapped to [0, pi]."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return np.abs(np.angle(np.exp(1j * (a[..., 2:5] - b[..., 2:5]))))


def circle_20_7(
    params: RollingDiskParams | None = None,
    theta: float = 0.2,
    phi_dot: float = 3.0,
    centre: tuple[float, float] = (1.0, -2.0),
) -> SteadyCircle:
    """A steady circle of ex. 20.7: lean theta (rad) and spin phi' (rad/s) given, psi' from
    (20.7) (`steady_heading_rate`), the disk's centre circling `centre` (m)."""
    params = params or RollingDiskParams()
    return SteadyCircle(centre, theta, phi_dot, steady_heading_rate(theta, phi_dot, params))


@dataclass(frozen=True)
class CircleErrors:
    """How well states (n, 8) at times t (n,) keep a `SteadyCircle`: radius (n,): |distance of
    the centre from the circle's centre − the circle's radius| (m); lean (n,): |theta −
    circle.theta| (rad); position (n,): distance from the closed-form centre c(t) (m, i.e. the
    error along and across the circle)."""

    radius: np.ndarray
    lean: np.ndarray
    position: np.ndarray


def circle_errors(
    states: np.ndarray, t: np.ndarray, circle: SteadyCircle, params: RollingDiskParams | None = None
) -> CircleErrors:
    """`CircleErrors` of states (n, 8) at t (n,) s against `circle`."""
    params = params or RollingDiskParams()
    states = np.atleast_2d(states)
    rho = np.hypot(*(circle.state(0.0, params)[:2] - circle.centre))
    exact = np.array([circle.state(float(ti), params) for ti in np.atleast_1d(t)])
    return CircleErrors(
        radius=np.abs(np.hypot(*(states[:, :2] - circle.centre).T) - rho),
        lean=np.abs(states[:, 3] - circle.theta),
        position=np.linalg.norm(states[:, :2] - exact[:, :2], axis=1),
    )


@dataclass(frozen=True)
class ActuatorCheck:
    """Constant torques from `ACTUATOR_START`: mujoco, MuJoCo's run (`MujocoRun`); book, (20.5)'s
    final state with the same torques (its generalised forces J^T tau); free, (20.5)'s final
    state without torque (to show that the torques matter)."""

    mujoco: MujocoRun
    book: np.ndarray
    free: np.ndarray


def actuator_check(
    seconds: float = 1.0,
    x0: np.ndarray = ACTUATOR_START,
    u: np.ndarray = ACTUATOR_TORQUES,
    params: RollingDiskParams | None = None,
) -> ActuatorCheck:
    """MuJoCo's actuators (axle motor; world-z motor through refsite) vs (20.5) with the same
    constant torques u (N m) for `seconds` (s), from x0."""
    run = simulate_mujoco(x0, seconds, u, every=100, params=params)
    book = simulate_book(x0, seconds, u, params=params)[-1]
    free = simulate_book(x0, seconds, params=params)[-1]
    return ActuatorCheck(run, book, free)
