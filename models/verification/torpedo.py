"""The torpedo's checks (ex. 23): MuJoCo against (4.2) with the same force laws and against
the course's model (23.2), side slip, and neutral buoyancy; asserted by tests/test_torpedo.py,
printed by ``scripts/agreement.py --vehicle torpedo``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from inertial_gym.models import rigid_body, so3
from inertial_gym.models.frames import (
    RigidState,
    state_from_mujoco,
    state_to_mujoco,
)
from inertial_gym.models.torpedo import (
    TorpedoParams,
    build_model,
    course_state,
    rigid_wrench,
    simulate_course,
    step_mujoco,
)
from inertial_gym.models.verification.metrics import (
    HoverDrift,
    TrajectoryErrors,
    hover_drift,
    trajectory_errors,
)
from inertial_gym.models.verification.reference import prepare_model

AGREEMENT_START = RigidState(
    np.array([0.0, 0.0, 8.0]), np.eye(3), np.array([1.0, 0.0, 0.0]), np.zeros(3)
)
"""Start of the agreement runs (book frame, z down): level, heading north (x), 8 m deep, at
v_r = (1, 0, 0) m/s, not turning."""
AGREEMENT_HOLD_S = 0.5
"""Hold time of each random input (s)."""
AGREEMENT_SECONDS = 12.0
"""Length of the random-input run (s): 24 holds of 0.5 s."""
BOOK_TURN = (1.0, -0.1)
"""The left turn of fig. 5.6: speed 1 m/s, yaw rate −0.1 rad/s (z down: < 0 turns left), i.e. a
circle of radius 10 m."""


def random_inputs(
    rng: np.random.Generator,
    n_holds: int,
    params: TorpedoParams | None = None,
    propeller: tuple[float, float] = (0.5, 1.5),
) -> np.ndarray:
    """n_holds random inputs u = (u0, u1, u2, u3) (n_holds, 4) to hold one after the other.

    Fins u1:3 uniform in ±fin_max_rad (rad, the full range) drawn first, then the propeller u0
    uniform in `propeller` (u0 = 1 holds 1 m/s, the band 0.5-1.5 m/s in steady state).
    """
    params = params or TorpedoParams()
    fins = rng.uniform(-params.fin_max_rad, params.fin_max_rad, (n_holds, 3))
    return np.column_stack([rng.uniform(*propeller, n_holds), fins])


def side_slip(v_r: np.ndarray) -> np.ndarray:
    """Side-slip ratio ‖(v_y, v_z)‖ / v_x of body-frame velocities v_r (..., 3) m/s: the lateral
    over the forward speed, which (23.1) takes as 0."""
    v_r = np.asarray(v_r, dtype=float)
    return np.linalg.norm(v_r[..., 1:], axis=-1) / v_r[..., 0]


@dataclass(frozen=True)
class MujocoRun:
    """MuJoCo's torpedo under held inputs, sampled after every timestep.

    t (n,): time after each step (s, the first sample is one timestep in); states: book-frame
    `RigidState`s (p in m, R world <- body, v_r in m/s and ω_r in rad/s in the body frame, z
    down); side_slip (n,): `side_slip` of states.v_r; timestep (s); steps_per_hold.
    """

    t: np.ndarray
    states: RigidState
    side_slip: np.ndarray
    timestep: float
    steps_per_hold: int

    def at_holds(self) -> RigidState:
        """The states at the end of each hold (n_holds, ...)."""
        k = self.steps_per_hold
        return RigidState(*(x[k - 1 :: k] for x in self.states))


def simulate_mujoco(
    inputs: np.ndarray,
    hold_s: float = AGREEMENT_HOLD_S,
    params: TorpedoParams | None = None,
    start: RigidState = AGREEMENT_START,
) -> MujocoRun:
    """MuJoCo from `start` with inputs[i] = (u0, u1, u2, u3) (n, 4), rad for the fins, held on
    [i·hold_s, (i+1)·hold_s).

    The model of `build_model`, contacts off (`agreement.prepare_model`), its own timestep
    (0.01 s) and RK4; `step_mujoco` refreshes the state-dependent forces every step.
    """
    params = params or TorpedoParams()
    model = prepare_model(build_model(params))
    data = mujoco.MjData(model)
    data.qpos[:7], data.qvel[:6] = state_to_mujoco(start)
    dt = float(model.opt.timestep)
    k = round(hold_s / dt)
    qpos, qvel = [], []
    for u in np.asarray(inputs, dtype=float):
        for _ in range(k):
            step_mujoco(model, data, u, params, 1)
            qpos.append(data.qpos[:7].copy())
            qvel.append(data.qvel[:6].copy())
    states = state_from_mujoco(np.array(qpos), np.array(qvel))
    t = dt * np.arange(1, len(qpos) + 1)
    return MujocoRun(t, states, side_slip(states.v_r), dt, k)


def simulate_rigid_body(
    inputs: np.ndarray,
    hold_s: float = AGREEMENT_HOLD_S,
    params: TorpedoParams | None = None,
    start: RigidState = AGREEMENT_START,
    dt: float = 1e-3,
) -> RigidState:
    """(4.2) with the same force laws as MuJoCo (`rigid_wrench`), `rigid_body.simulate` (RK4) at
    dt (s), each input held for hold_s; the states at the end of each hold (n, ...)."""
    params = params or TorpedoParams()
    state, out = start, []
    for u in np.asarray(inputs, dtype=float):
        state = rigid_body.simulate(
            state, rigid_wrench(u, params), params.rigid, dt, round(hold_s / dt)
        )
        out.append(state)
    return RigidState(*(np.stack(x) for x in zip(*out, strict=True)))


def rigid_body_errors(
    run: MujocoRun,
    inputs: np.ndarray,
    hold_s: float = AGREEMENT_HOLD_S,
    params: TorpedoParams | None = None,
    start: RigidState = AGREEMENT_START,
    dt: float = 1e-3,
) -> TrajectoryErrors:
    """MuJoCo's `run` against `simulate_rigid_body` (reference: RK4 at dt = 1 ms), at the ends of
    the holds (`agreement.trajectory_errors`: m, rad, m/s in the world frame, rad/s).

    The hull and fin forces depend on the state and MuJoCo holds them over each 0.01 s step:
    first order, halving with the step (the figures: ``scripts/agreement.py --vehicle torpedo``,
    asserted by tests/test_torpedo.py).
    """
    ref = simulate_rigid_body(inputs, hold_s, params, start, dt)
    return trajectory_errors(run.at_holds(), ref)


@dataclass(frozen=True)
class CourseErrors:
    """MuJoCo against the course's dynamic model (23.2), max over every timestep of the run.

    position (m): ‖p − p_course‖; attitude (rad): geodesic ∠(R, R(φ, θ, ψ)); speed (m/s):
    |v_r,x − v|; lag_bound (rad): τ·max‖ω_r(t) − ω_r(0)‖ with τ = turn_time_constant_s, the
    heading error that a first-order lag of ω_r behind v|v|·B·sin(u) can build up; path (m):
    length of the course model's path; top_speed (m/s): the course model's largest |v|.
    """

    position: float
    attitude: float
    speed: float
    lag_bound: float
    path: float
    top_speed: float

    @property
    def rel_position(self) -> float:
        """position / path."""
        return self.position / self.path


def course_errors(
    run: MujocoRun,
    inputs: np.ndarray,
    hold_s: float = AGREEMENT_HOLD_S,
    params: TorpedoParams | None = None,
    start: RigidState = AGREEMENT_START,
) -> CourseErrors:
    """MuJoCo's `run` against (23.2) (`simulate_course`, RK4 at MuJoCo's timestep, same inputs).

    Where they differ: ω_r reaches v|v|·B·sin(u) after a first-order lag τ = 0.25 s, so the
    heading lags by at most τ·Δω (the integral of a first-order lag's error telescopes), and the
    side slip bends the path a little (the figures: ``scripts/agreement.py --vehicle torpedo``,
    asserted by tests/test_torpedo.py).
    """
    params = params or TorpedoParams()
    x = simulate_course(course_state(start), inputs, hold_s, run.timestep, params)[1:]
    s = run.states
    omega = s.omega_r
    return CourseErrors(
        position=float(np.max(np.linalg.norm(s.p - x[:, :3], axis=1))),
        attitude=float(np.max(so3.geodesic_distance(s.R, so3.euler_to_matrix(x[:, 3:6])))),
        speed=float(np.max(np.abs(s.v_r[:, 0] - x[:, 6]))),
        lag_bound=params.turn_time_constant_s
        * float(np.max(np.linalg.norm(omega - omega[0], axis=1))),
        path=float(np.sum(np.linalg.norm(np.diff(x[:, :3], axis=0), axis=1))),
        top_speed=float(np.max(np.abs(x[:, 6]))),
    )


def turn_inputs(speed: float, yaw_rate: float, params: TorpedoParams | None = None) -> np.ndarray:
    """The inputs u of (23.2) for a steady level turn at speed (m/s) and yaw rate (rad/s).

    u0 = speed·sqrt(p2/p1) (v̇ = 0) and sin(u1:3) = B⁻¹·(0, 0, yaw_rate)/(v|v|) (ω_r = v|v|·B·
    sin(u1:3) with no roll or pitch rate). For the book's turn (1 m/s, −0.1 rad/s) with the
    course's p1 = ... = p4 = 1: u = (1, asin(−1/15), asin(1/30), asin(1/30)), the top fin turning
    the nose left.
    """
    params = params or TorpedoParams()
    vv = speed * abs(speed)
    s = np.linalg.solve(params.B, np.array([0.0, 0.0, yaw_rate]) / vv)
    return np.r_[speed * np.sqrt(params.p2 / params.p1), np.arcsin(s)]


def simulate_turn(
    speed: float = BOOK_TURN[0],
    yaw_rate: float = BOOK_TURN[1],
    seconds: float = 30.0,
    params: TorpedoParams | None = None,
) -> MujocoRun:
    """MuJoCo with `turn_inputs` held for `seconds` (s), from AGREEMENT_START at `speed`: the
    course's open-loop turn. ω_r settles within ~1 s (4 turn time constants); the side slip then
    stays at the lateral speed the fins' side force needs, ≈ 0.095·|ω_yz| of the forward speed
    (test_side_slip_is_small in tests/test_torpedo.py, which holds the figures)."""
    params = params or TorpedoParams()
    start = AGREEMENT_START._replace(v_r=np.array([speed, 0.0, 0.0]))
    u = turn_inputs(speed, yaw_rate, params)
    return simulate_mujoco(u[None, :], seconds, params, start)


def neutral_buoyancy_drift(
    seconds: float = 10.0, params: TorpedoParams | None = None
) -> HoverDrift:
    """Drift from the "rest" keyframe (at rest, zero inputs) over `seconds` (s), the model as it
    is: gravity and gravcomp (buoyancy) cancel, so nothing should move."""
    return hover_drift(build_model(params), seconds, key="rest")
