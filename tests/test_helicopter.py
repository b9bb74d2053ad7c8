"""The helicopter of ex. 25: input matrix, MJCF, MuJoCo vs (4.2), controllers 25.1 / 25.2, and
the looping of inertial_gym/Helicopter-v0.

The MuJoCo-vs-book runs use random inputs held for 0.02 s (the env's control period) over 10 s
(`agreement.helicopter_case()`, seed 0): the body moves 431 m, turns by up to 3.14 rad and spins at
up to 0.98 rad/s. Fixed seeds, no threads: the figures are deterministic, and each tolerance says
what it was measured at.
"""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import inertial_gym.envs  # noqa: F401 (registers the envs)
from inertial_gym.controllers import make_baseline
from inertial_gym.controllers.helicopter import (
    LoopPath,
    attitude_thrust_control,
    lateral_attitude,
)
from inertial_gym.controllers.inertial import target_rates
from inertial_gym.envs.targets import TrajectoryTarget
from inertial_gym.models import so3
from inertial_gym.models import verification as ag
from inertial_gym.models.frames import (
    RigidState,
    flip_rotation,
    flip_vector,
    matrix_to_quat,
    state_from_mujoco,
)
from inertial_gym.models.helicopter import (
    ACTUATORS,
    HelicopterParams,
    body_wrench,
    build_model,
    inputs_for,
    wrench,
)

PARAMS = HelicopterParams()
ENV_ID = "inertial_gym/Helicopter-v0"
HOLD = 0.02  # s, control hold = the env's 2 steps of 0.01 s
N_HOLDS = 500  # 10 s


# ----------------------------------------------------------------------------------------------
# the model of ex. 25


def test_input_matrix_is_ex25():
    """M of ex. 25 with omega1 = omega2 = 100, beta1 = 0.02, beta2 = beta3 = beta1/10,
    beta4 = 0.002, delta1 = beta1/5, l = 2 (exact binary products: compared with ==)."""
    assert (PARAMS.beta2, PARAMS.beta3, PARAMS.delta1) == pytest.approx(
        (PARAMS.beta1 / 10, PARAMS.beta1 / 10, PARAMS.beta1 / 5), rel=1e-15
    )
    expected = np.array(
        [
            [200.0, 0.0, 0.0, 0.0],  # beta1 w1^2
            [0.0, 20.0, 0.0, 0.0],  # beta2 w1^2
            [0.0, 0.0, 20.0, 0.0],  # beta3 w1^2
            [-40.0, 0.0, 0.0, -40.0],  # -delta1 w1^2, -beta4 l w2^2
        ]
    )
    assert np.array_equal(PARAMS.input_matrix, expected)


def test_inputs_for_inverts_body_wrench():
    rng = np.random.default_rng(0)
    u = rng.uniform(PARAMS.u_low, PARAMS.u_high, size=(50, 4))
    tau = wrench(u, PARAMS)
    np.testing.assert_allclose(inputs_for(tau, PARAMS), u, rtol=0, atol=1e-14)  # a 4x4 solve
    f_r, tau_r = body_wrench(u, PARAMS)
    assert np.all(f_r[:, :2] == 0) and np.array_equal(f_r[:, 2], -tau[:, 0])  # f_r = (0, 0, -tau0)
    assert np.array_equal(tau_r, tau[:, 1:])


def test_hover_inputs_carry_the_weight_without_torque():
    u = PARAMS.hover_inputs
    tau = wrench(u, PARAMS)
    assert tau[0] == pytest.approx(PARAMS.mass * PARAMS.gravity, rel=1e-15)
    assert np.allclose(tau[1:], 0.0, atol=1e-13)  # u4 cancels the main rotor's drag
    assert u[0] == pytest.approx(0.4905, rel=1e-15) and u[3] == pytest.approx(-0.4905, rel=1e-15)
    # inside the limits with margin: thrust-to-weight 4.1 at full collective
    assert PARAMS.u_high[0] * PARAMS.input_matrix[0, 0] / tau[0] == pytest.approx(4.08, abs=0.01)


def test_actuators_and_sites_are_ex25s():
    """The compiled model carries HelicopterParams (the file agrees with it: tests/
    test_agreement_cases.py): mass, inertia, input ranges, rotor sites, actuator order."""
    model = build_model(PARAMS)
    assert model.body("vehicle").mass == PARAMS.mass
    np.testing.assert_array_equal(model.body("vehicle").inertia, PARAMS.inertia_diag)
    np.testing.assert_allclose(model.actuator_ctrlrange, np.c_[PARAMS.u_low, PARAMS.u_high])
    np.testing.assert_allclose(model.site("tail_rotor").pos, flip_vector([-PARAMS.tail_arm, 0, 0]))
    assert [model.actuator(i).name for i in range(model.nu)] == list(ACTUATORS)
    # the main rotor's thrust passes through the centre of mass: its site is on the body z axis
    assert np.allclose(model.site("main_rotor").pos[:2], 0.0)


def test_parameters_change_the_plant():
    model = build_model(HelicopterParams(mass=12.0, beta1=0.025, tail_arm=2.5))
    assert model.body("vehicle").mass == 12.0
    assert model.actuator("collective").gear[2] == pytest.approx(250.0)
    assert model.actuator("tail_rotor").gear[5] == pytest.approx(50.0)
    assert model.key("hover").ctrl[0] == pytest.approx(12.0 * 9.81 / 250.0)


# ----------------------------------------------------------------------------------------------
# MuJoCo vs (4.2)


@pytest.fixture(scope="module")
def case() -> ag.AgreementCase:
    return ag.helicopter_case()


def test_actuator_wrench_equals_input_matrix(case):
    """MuJoCo's actuator wrench = ex. 25's M u for random inputs (within limits) and attitudes."""
    rng = np.random.default_rng(2)
    u = rng.uniform(PARAMS.u_low, PARAMS.u_high, size=(100, 4))
    attitudes = so3.exp(rng.uniform(-np.pi, np.pi, size=(100, 3)))
    check = ag.actuator_wrench_check(case.model, u, case.wrench_fn, attitudes)
    # measured 1e-15 relative: MuJoCo sums 4 site wrenches (a few roundings of ~400 N)
    assert check.max_rel_error <= 1e-12
    tau = wrench(u, PARAMS)  # and straight against the matrix: f_r = (0, 0, -tau0)
    scale = np.max(np.abs(tau))
    np.testing.assert_allclose(check.mujoco_force[:, :2], 0.0, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(check.mujoco_force[:, 2], -tau[:, 0], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(check.mujoco_torque, tau[:, 1:], rtol=0, atol=1e-12 * scale)


def test_each_input_moves_the_book_axis_it_should(case):
    """Signs through the frame map: u2 > 0 rolls right, u3 > 0 pitches nose up, u4 > 0 turns the
    nose left (tau3 = -40 u4 about the book's z, down), u1 alone turns it left (drag -40 u1)."""
    d = mujoco.MjData(case.model)
    for i, axis, sign in ((1, 0, 1.0), (2, 1, 1.0), (3, 2, -1.0), (0, 2, -1.0)):
        mujoco.mj_resetData(case.model, d)
        d.ctrl[i] = 1.0
        mujoco.mj_forward(case.model, d)
        domega_book = flip_vector(d.qacc[3:6])
        assert np.sign(domega_book[axis]) == sign, (ACTUATORS[i], domega_book)
        assert np.count_nonzero(np.abs(domega_book) > 1e-12) == 1


# ----------------------------------------------------------------------------------------------
# (25.1) orientation and thrust


def test_lateral_attitude():
    rng = np.random.default_rng(3)
    lateral = np.array([-np.sin(0.4), np.cos(0.4), 0.0])
    f = rng.normal(size=(20, 3))
    f -= np.outer(f @ lateral, lateral)  # in the loop plane
    R = lateral_attitude(f, lateral)
    assert np.allclose(R.swapaxes(-1, -2) @ R, np.eye(3), atol=1e-14)
    assert np.allclose(np.linalg.det(R), 1.0)
    assert np.allclose(R[..., :, 2], -f / np.linalg.norm(f, axis=-1, keepdims=True))  # z_d = -f
    assert np.allclose(R[..., :, 1], lateral)
    level = lateral_attitude(np.array([0.0, 0.0, -9.81]), lateral)  # hover: heading 0.4 rad
    assert np.allclose(level, so3.euler_to_matrix(np.array([0.0, 0.0, 0.4])))


def _run_attitude_controller(seconds: float):
    """MuJoCo (contacts off, 500 m up) under attitude_thrust_control at 50 Hz, tracking
    R_d(t) = Exp(0.3 sin 0.8t, 0.4 sin 0.5t, 0.5t) and tau0(t) = m g (1 + 0.3 sin t)."""

    def rotation(t: float) -> np.ndarray:
        return so3.exp(np.array([0.3 * np.sin(0.8 * t), 0.4 * np.sin(0.5 * t), 0.5 * t]))

    target = TrajectoryTarget(lambda t: np.zeros(3), rotation)
    model = ag.prepare_model(build_model(PARAMS))
    data = mujoco.MjData(model)
    start = so3.exp(np.array([0.4, -0.3, 0.2]))  # book frame
    data.qpos[:7] = [0.0, 0.0, 500.0, *matrix_to_quat(flip_rotation(start))]
    errors, thrust_errors = [], []
    for _ in range(round(seconds / HOLD)):
        s = state_from_mujoco(data.qpos[:7], data.qvel[:6])
        sample = target.at(data.time)
        tau0 = PARAMS.mass * PARAMS.gravity * (1.0 + 0.3 * np.sin(data.time))
        u = attitude_thrust_control(
            PARAMS, s.R, s.omega_r, sample.R, sample.R.T @ sample.omega,
            sample.R.T @ sample.domega, tau0, (36.0, 12.0),
        )  # fmt: skip
        errors.append(float(so3.geodesic_distance(s.R, sample.R)))
        thrust_errors.append(abs(wrench(u, PARAMS)[0] - tau0))
        data.ctrl[:] = u
        mujoco.mj_step(model, data, nstep=2)
    return np.array(errors), np.array(thrust_errors)


def test_attitude_thrust_controller_tracks_on_its_own():
    """(25.1): from 0.54 rad off, the orientation converges onto a moving R_d(t) (turning at up
    to 0.59 rad/s) and the thrust is the wanted one at every step."""
    errors, thrust_errors = _run_attitude_controller(6.0)
    assert errors[0] > 0.5
    # (s + 6)^2 settles in ~1.5 s; measured 3.1e-5 rad after 3 s, the residual of holding the
    # inputs for 0.02 s on a turning target; 3e-4 rad = 10x margin
    assert np.max(errors[150:]) < 3e-4, np.max(errors[150:])
    assert np.max(thrust_errors) < 1e-12  # u1 = tau0 / (beta1 w1^2): measured 1.4e-14 N


def test_target_rates_of_attitude_test_are_consistent():
    """The feed-forward R_d^T omega_d of `TrajectoryTarget` equals R_d^T R_d' (a numerical
    derivative of the same closed form, h = 1e-5 s: error ~1e-10)."""

    def rotation(t: float) -> np.ndarray:
        return so3.exp(np.array([0.3 * np.sin(0.8 * t), 0.4 * np.sin(0.5 * t), 0.5 * t]))

    t, h = 1.3, 1e-5
    dR = (rotation(t + h) - rotation(t - h)) / (2 * h)
    omega_d, _ = target_rates(rotation(t), dR, np.zeros((3, 3)))
    sample = TrajectoryTarget(lambda s: np.zeros(3), rotation).at(t)
    np.testing.assert_allclose(sample.omega, omega_d, atol=1e-8)


# ----------------------------------------------------------------------------------------------
# (25.2) the loop path


LOOP = LoopPath((0.0, 0.0, -10.0), 0.4, speed_mps=13.0, radius_m=10.0, n_loops=2)


def test_loop_path_acceleration_is_the_derivative_of_its_position():
    h = 1e-3
    for t in np.linspace(0.0, LOOP.loop_end_s + 1.0, 37):
        fd = (LOOP.position(t + h) - 2 * LOOP.position(t) + LOOP.position(t - h)) / h**2
        # central difference: O(h^2) p'''' ~ 1e-6 * 30 m/s^4, plus rounding 1e-16 * 100 / h^2
        np.testing.assert_allclose(LOOP.acceleration(t), fd, atol=1e-4)


def test_loop_path_geometry():
    """Level at 13 m/s before and after; on the loop a circle of radius 10 m flown at 13 m/s;
    back at the start altitude afterwards; R_d's thrust axis along p'' - g, y on the lateral."""
    target = TrajectoryTarget(LOOP.position, LOOP.rotation)
    steady = np.linspace(LOOP.loop_start_s + LOOP.ramp_s, LOOP.loop_end_s - LOOP.ramp_s, 50)
    # uniform circular motion: p'' points at the centre with |p''| = v^2 / r
    centres = [LOOP.position(t) + LOOP.acceleration(t) * 10.0**2 / 13.0**2 for t in steady]
    np.testing.assert_allclose(centres, np.broadcast_to(centres[0], (50, 3)), atol=1e-12)
    for t in steady:
        s = target.at(t)
        assert np.linalg.norm(s.p - centres[0]) == pytest.approx(10.0, abs=1e-12)
        assert np.linalg.norm(s.dp) == pytest.approx(13.0, abs=1e-6)  # FD of p: ~1e-8 m/s
    for t in (0.0, 1.0, LOOP.loop_end_s, LOOP.loop_end_s + 2.0):
        s = target.at(t)
        np.testing.assert_allclose(s.dp, 13.0 * np.array([np.cos(0.4), np.sin(0.4), 0]), atol=1e-6)
        assert s.p[2] == pytest.approx(-10.0, abs=1e-9)
        np.testing.assert_allclose(s.R, so3.euler_to_matrix(np.array([0, 0, 0.4])), atol=1e-9)
    for t in np.linspace(0.0, LOOP.loop_end_s, 40):
        R = LOOP.rotation(t)
        force = LOOP.acceleration(t) - np.array([0.0, 0.0, 9.81])
        np.testing.assert_allclose(R[:, 2], -force / np.linalg.norm(force), atol=1e-12)
        np.testing.assert_allclose(R[:, 1], LOOP.lateral, atol=1e-12)


def test_loop_reference_is_smooth():
    """The feed-forward omega_d' does not jump where phi' starts and stops ramping (the path is
    C^4): within 50 ms of each of those four instants it changes by at most 0.05 rad/s^2 between
    samples 1 ms apart (measured 0.024, the loop's own omega_d''; a quintic smooth step, which
    leaves the path only C^3, gives 0.94)."""
    target = TrajectoryTarget(LOOP.position, LOOP.rotation)
    loop_stop = LOOP.loop_end_s - LOOP.ramp_s
    for t0 in (LOOP.loop_start_s, LOOP.loop_start_s + LOOP.ramp_s, loop_stop, LOOP.loop_end_s):
        domega = np.array([target.at(t).domega for t in t0 + np.arange(-0.05, 0.05, 1e-3)])
        assert np.max(np.linalg.norm(np.diff(domega, axis=0), axis=-1)) < 0.05, t0


# ----------------------------------------------------------------------------------------------
# the looping in inertial_gym/Helicopter-v0


def _fly(n_loops: int, max_steps: int):
    """The baseline on the book scenario from its reset: times (s), states, and the unwrapped
    pitch angle of the body's x axis in the loop plane (rad, 0 = level along the heading, growing
    nose up)."""
    env = gym.make(ENV_ID, scenario="book", n_loops=n_loops, max_episode_steps=max_steps)
    policy = make_baseline(env)
    obs, info = env.reset(seed=0)
    inner = env.unwrapped
    times, states = [0.0], [inner.rigid_state()]
    terminated = truncated = False
    while not (terminated or truncated):
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        times.append(inner.data.time)
        states.append(inner.rigid_state())
    assert truncated and not terminated, info
    s = RigidState(*(np.stack(x) for x in zip(*states, strict=True)))
    path = inner.path
    heading = np.array([np.cos(path.heading_rad), np.sin(path.heading_rad), 0.0])
    x_body = s.R[:, :, 0]
    pitch = np.unwrap(np.arctan2(-x_body[:, 2], x_body @ heading))  # x . up, up = (0, 0, -1)
    return path, np.array(times), s, pitch


def test_book_looping():
    """Ex. 25.2/25.3 from the course's initial state: one full loop, back at the start altitude.

    The body starts pitched 0.2 rad up and ends level after one loop: its pitch in the loop plane
    sweeps 2 pi - 0.2 rad (measured to 3e-7 rad; it first dips ~0.7 rad nose down to catch the
    reference 4 m ahead). Measured: top 29.94 m up (loop of radius 10 m from 10 m), lowest
    9.72 m (the initial climb is caught in ~1 s), altitude 10.021 m and speed 13.001 m/s when the
    loop ends.
    """
    path, t, s, pitch = _fly(1, 1000)
    assert pitch[-1] - pitch[0] == pytest.approx(2 * np.pi - 0.2, abs=1e-4)
    assert np.max(pitch) - np.min(pitch) > 2 * np.pi - 0.25  # the nose goes all the way round
    altitude = -s.p[:, 2]
    assert np.max(altitude) == pytest.approx(30.0, abs=0.2)  # measured 29.94 m
    assert np.min(altitude) > 9.0  # measured 9.72 m, 9 m of floor clearance to spare
    end = np.argmin(np.abs(t - path.loop_end_s))
    assert altitude[end] == pytest.approx(10.0, abs=0.1)  # measured 0.021 m off: 5x
    assert np.linalg.norm(s.v_r[end]) == pytest.approx(13.0, abs=0.01)  # measured 1e-3 m/s


def test_repeated_loops_do_not_drift():
    """Four loops in a row: the altitude and speed errors at each loop's bottom do not grow.

    Measured at the bottoms of loops 1-3 and at the end of loop 4 (where phi' ramps down):
    altitude -0.023, -0.015, -0.015, +0.027 m, speed -0.016, +0.007, +0.006, +0.013 m/s; loop 1
    still carries the initial transient, from loop 2 on the change per loop is 5e-4 m and
    5e-4 m/s (the 0.02 s input hold sets the residual, not an accumulation). Bounds: 0.05 m and
    0.03 m/s at every bottom (~2x), 0.002 m and 0.002 m/s per loop from loop 2 to 3 (4x).
    """
    path, t, s, pitch = _fly(4, 1250)
    period = 2 * np.pi / path.loop_rate
    bottoms = [path.loop_start_s + path.ramp_s / 2 + k * period for k in (1, 2, 3)]
    idx = [int(np.argmin(np.abs(t - b))) for b in [*bottoms, path.loop_end_s]]
    alt_err = -s.p[idx, 2] - 10.0
    speed_err = np.linalg.norm(s.v_r[idx], axis=-1) - 13.0
    assert np.all(np.abs(alt_err) < 0.05) and np.all(np.abs(speed_err) < 0.03), (alt_err, speed_err)
    assert abs(alt_err[2] - alt_err[1]) < 0.002 and abs(speed_err[2] - speed_err[1]) < 0.002
    assert pitch[-1] - pitch[0] == pytest.approx(8 * np.pi - 0.2, abs=1e-3)


# ----------------------------------------------------------------------------------------------
# the env's own behaviour


def test_action_map_spans_the_input_limits():
    env = gym.make(ENV_ID).unwrapped
    assert np.allclose(env.action_to_ctrl(-np.ones(4)), PARAMS.u_low)
    assert np.allclose(env.action_to_ctrl(np.ones(4)), PARAMS.u_high)


def test_hover_action_holds_still():
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    inner = env.unwrapped
    inner.set_state(np.r_[0, 0, 10.0, 1, 0, 0, 0], np.zeros(6))
    low, high = np.asarray(PARAMS.u_low), np.asarray(PARAMS.u_high)
    a = 2 * (PARAMS.hover_inputs - low) / (high - low) - 1
    for _ in range(100):
        env.step(a)
    # a passes through float64 unchanged: thrust = weight to a rounding, drift ~1e-14 m in 2 s
    assert np.allclose(inner.data.qpos[:7], [0, 0, 10.0, 1, 0, 0, 0], atol=1e-9)


def test_baseline_is_batched():
    """One call on a batch of observations (leading axis) equals one call per observation."""
    env = gym.make(ENV_ID)
    policy = make_baseline(env)
    obs = np.stack([env.reset(seed=seed)[0] for seed in range(8)])
    batched, _ = policy.predict(obs)
    single = np.stack([policy.predict(o)[0] for o in obs])
    assert batched.shape == (8, 4)
    np.testing.assert_allclose(batched, single, rtol=0, atol=1e-6)  # float32 actions
