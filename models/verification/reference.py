"""MuJoCo and the book's equations (4.2) run side by side from the same start with the same
held controls: MuJoCo's integrators, and an accurate DOP853 solution of (4.2).

Part of `inertial_gym.models.verification` (see its docstring).
"""

from __future__ import annotations

import copy
from collections.abc import Callable

import mujoco
import numpy as np

from inertial_gym.models import (
    rigid_body,
    so3,
)
from inertial_gym.models.frames import (
    RigidState,
    state_from_mujoco,
    state_to_mujoco,
)
from inertial_gym.models.rigid_body import RigidBodyParams

INTEGRATORS: dict[str, mujoco.mjtIntegrator] = {
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
}
"""MuJoCo integrators by their MJCF names."""

ControlWrench = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""Maps a control vector (..., nu), as written to MuJoCo's ``data.ctrl``, to the book-frame body
resultant f_r (..., 3) in N and torque τ_r (..., 3) in N m about the centre of mass."""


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


def free_joint(model: mujoco.MjModel, body: str) -> tuple[int, int]:
    """(qpos address, dof address) of the free joint of `body`."""
    bid = model.body(body).id
    jid = int(model.body_jntadr[bid])
    if jid < 0 or model.jnt_type[jid] != mujoco.mjtJoint.mjJNT_FREE:
        raise ValueError(f"body {body!r} has no free joint as its first joint")
    return int(model.jnt_qposadr[jid]), int(model.jnt_dofadr[jid])


def steps_per_hold(hold_s: float, timestep: float) -> int:
    """The timesteps in one hold of the controls (`hold_s` a whole multiple of `timestep`)."""
    k = round(hold_s / timestep)
    if k < 1 or abs(k * timestep - hold_s) > 1e-9 * hold_s:
        raise ValueError(f"hold_s = {hold_s} s is not a multiple of the timestep {timestep} s")
    return k


def set_free_state(model, data, state: RigidState, body: str) -> None:
    """Put `state` (book frames) into `body`'s free joint of `data` (`state_to_mujoco`)."""
    qadr, vadr = free_joint(model, body)
    qpos, qvel = state_to_mujoco(state)
    data.qpos[qadr : qadr + 7] = qpos
    data.qvel[vadr : vadr + 6] = qvel


def get_free_state(model, data, body: str) -> tuple[np.ndarray, np.ndarray]:
    """Copies of `body`'s free-joint (qpos (7,), qvel (6,)) in `data`."""
    qadr, vadr = free_joint(model, body)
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
    set_free_state(m, d, start_state, body)
    k = steps_per_hold(hold_s, m.opt.timestep)
    ctrls = np.asarray(ctrls, dtype=float)
    qpos = np.empty((len(ctrls) + 1, 7))
    qvel = np.empty((len(ctrls) + 1, 6))
    qpos[0], qvel[0] = get_free_state(m, d, body)
    for i, c in enumerate(ctrls):
        d.ctrl[:] = c
        for _ in range(k):
            mujoco.mj_step(m, d)
        qpos[i + 1], qvel[i + 1] = get_free_state(m, d, body)
    return state_from_mujoco(qpos, qvel)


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
    from scipy.integrate import solve_ivp  # here, not above: the envs import this module

    ctrls = np.asarray(ctrls, dtype=float)
    state = RigidState(*(np.asarray(x, dtype=float) for x in start_state))
    out = [state]
    for c in ctrls:
        f_r, tau_r = (np.asarray(x, dtype=float) for x in wrench_fn(c))

        def rhs(_t: float, y: np.ndarray, f_r=f_r, tau_r=tau_r) -> np.ndarray:
            s = rigid_body.unpack_state(y)
            return rigid_body.pack_state(rigid_body.derivative(s, f_r, tau_r, params))  # (4.2)

        y0 = rigid_body.pack_state(state._replace(p=np.zeros(3)))
        sol = solve_ivp(rhs, (0.0, hold_s), y0, method="DOP853", rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"reference integration failed: {sol.message}")
        y = sol.y[:, -1]
        state = RigidState(state.p + y[0:3], so3.project(y[3:12].reshape(3, 3)), y[12:15], y[15:18])
        out.append(state)
    return RigidState(*(np.stack(x) for x in zip(*out, strict=True)))


def world_velocity(state: RigidState) -> np.ndarray:
    """ṗ = R·v_r (4.2 i), the velocity in the book's world frame (m/s)."""
    return np.einsum("...ij,...j->...i", state.R, state.v_r)
