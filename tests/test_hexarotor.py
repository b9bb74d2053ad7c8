"""The hexarotor of ex. 26: wrench matrix (4.3), the MJCF that carries it, MuJoCo against the
book's (4.2), and the book's controller docking on the platform of ex. 26.3.

Agreement scenario (as in tests/test_agreement.py): `hexarotor_case()`, rotor forces f_i drawn
uniformly within ±15 N of hover with seed 0 and held for 0.02 s (the env's control period) over
10 s, start level at rest 500 m up, contacts off. Over that run the vehicle moves 255 m, turns by
up to 1.71 rad and spins at up to 0.60 rad/s. Results are deterministic (fixed seeds, no
threads): the margins on measured figures only absorb floating-point differences between
platforms; each tolerance says what it was measured at.
"""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import inertial_gym.envs  # noqa: F401 (registers the envs)
from inertial_gym.controllers import make_baseline
from inertial_gym.controllers.base import TrackingObservation, pack_observation
from inertial_gym.controllers.hexarotor import HexarotorBaseline
from inertial_gym.models import so3
from inertial_gym.models import verification as ag
from inertial_gym.models.frames import flip_vector
from inertial_gym.models.hexarotor import (
    HexarotorParams,
    body_wrench,
    build_model,
    forces_for,
)

PARAMS = HexarotorParams()
HOLD = 0.02  # s, control hold = the env's 2 steps of 0.01 s
N_HOLDS = 500  # 10 s
CONVERGENCE_DT = (0.02, 0.01, 0.005, 0.0025)


# ----------------------------------------------------------------------------------------------
# the wrench matrix (4.3)


def test_wrench_matrix_is_the_thruster_law():
    """Column i of W is (d(i), q(i) ∧ d(i)) of (4.3), checked against the cross products worked
    out by hand from the table of ex. 26 (arm ℓ = 1)."""
    # q ∧ d: 1 (0,1,0)∧(1,0,0) = (0,0,-1); 2 (-1,0,0)∧(0,0,1) = (0,1,0);
    # 3 (0,-1,0)∧(0,0,1) = (-1,0,0); 4 (1,0,0)∧(0,0,1) = (0,-1,0); 5, 6: q ∥ d, no torque.
    expected = np.array(
        [
            [1, 0, 0, 0, 1, 0],  # f_x
            [0, 0, 0, 0, 0, 1],  # f_y
            [0, 1, 1, 1, 0, 0],  # f_z
            [0, 0, -1, 0, 0, 0],  # τ_x
            [0, 1, 0, -1, 0, 0],  # τ_y
            [-1, 0, 0, 0, 0, 0],  # τ_z
        ],
        dtype=float,
    )
    np.testing.assert_array_equal(PARAMS.wrench_matrix, expected)
    for i in range(6):  # (4.3) one rotor at a time: f_r = d f, τ_r = q ∧ d f
        f = np.zeros(6)
        f[i] = 3.0
        f_r, tau_r = body_wrench(f, PARAMS)
        d, q = PARAMS.rotor_directions[i], PARAMS.rotor_positions[i]
        np.testing.assert_array_equal(f_r, 3.0 * d)
        np.testing.assert_array_equal(tau_r, 3.0 * np.cross(q, d))


def test_wrench_matrix_is_invertible():
    """Fully actuated: rank 6. Condition number 2.99 at ℓ = 1 (singular values 1.932..0.646):
    forces_for loses at most ~1 digit to rounding. The torque rows scale with the arm."""
    W = PARAMS.wrench_matrix
    assert np.linalg.matrix_rank(W) == 6
    assert np.linalg.cond(W) == pytest.approx(2.9897, abs=1e-4)
    long_arm = HexarotorParams(arm=1.5).wrench_matrix
    np.testing.assert_array_equal(long_arm[:3], W[:3])
    np.testing.assert_allclose(long_arm[3:], 1.5 * W[3:], rtol=1e-15)


def test_forces_for_inverts_body_wrench():
    rng = np.random.default_rng(0)
    forces = rng.uniform(-PARAMS.f_max, PARAMS.f_max, size=(50, 6))
    back = forces_for(*body_wrench(forces, PARAMS), PARAMS)
    # cond(W) ~ 3 times eps times |f| ~ 200 N: ~1e-13 N
    np.testing.assert_allclose(back, forces, rtol=0, atol=1e-12)
    f_r, tau_r = rng.normal(size=(2, 3))
    np.testing.assert_allclose(body_wrench(forces_for(f_r, tau_r, PARAMS), PARAMS), (f_r, tau_r))


def test_hover_forces_carry_the_weight():
    """Rotors 2 and 4 push up with m g / 2 each (f < 0: d points down), the rest idle."""
    mg = PARAMS.mass * PARAMS.gravity
    np.testing.assert_allclose(
        PARAMS.hover_forces, [0, -mg / 2, 0, -mg / 2, 0, 0], rtol=1e-15, atol=1e-14
    )
    f_r, tau_r = body_wrench(PARAMS.hover_forces, PARAMS)
    np.testing.assert_allclose(f_r, [0, 0, -mg], rtol=1e-15, atol=1e-13)
    np.testing.assert_allclose(tau_r, 0, atol=1e-13)
    assert np.max(np.abs(PARAMS.hover_forces)) < 0.25 * PARAMS.f_max  # 24.5 % of f_max
    assert PARAMS.f_max > mg  # rotor 6 alone carries the weight when the body's y is vertical


# ----------------------------------------------------------------------------------------------
# the MJCF


def _site_z_axes(model: mujoco.MjModel) -> np.ndarray:
    """The rotor sites' z axes in the body frame (MuJoCo's), from their compiled quaternions."""
    axes = np.empty((6, 3))
    for i in range(6):
        mat = np.empty(9)
        mujoco.mju_quat2Mat(mat, model.site(f"rotor{i + 1}").quat)
        axes[i] = mat.reshape(3, 3)[:, 2]
    return axes


def test_rotor_sites_are_the_table_of_ex26():
    """The compiled model carries HexarotorParams (the file agrees with it: tests/
    test_agreement_cases.py): mass, inertia, rotor positions q(i) and thrust directions d(i)."""
    model = build_model(PARAMS)
    assert model.body("vehicle").mass == PARAMS.mass
    np.testing.assert_array_equal(model.body("vehicle").inertia, PARAMS.inertia_diag)
    sites = np.stack([model.site(f"rotor{i}").pos for i in range(1, 7)])
    np.testing.assert_array_equal(sites, flip_vector(PARAMS.rotor_positions))
    # site z axis = T d(i): the thrust direction; quaternions from zaxis carry ~1e-16 rounding
    np.testing.assert_allclose(
        _site_z_axes(model), flip_vector(PARAMS.rotor_directions), rtol=0, atol=1e-15
    )
    np.testing.assert_array_equal(model.actuator_gear, np.tile([0, 0, 1, 0, 0, 0], (6, 1)))
    np.testing.assert_array_equal(model.actuator_ctrlrange, [[-200.0, 200.0]] * 6)


def test_parameters_change_the_plant():
    model = build_model(HexarotorParams(mass=12.0, arm=1.5, f_max=300.0))
    assert model.body("vehicle").mass == 12.0
    np.testing.assert_allclose(model.site("rotor5").pos, [0.75, 0, 0])
    np.testing.assert_array_equal(model.actuator_ctrlrange, [[-300.0, 300.0]] * 6)
    np.testing.assert_allclose(model.key("hover").ctrl, [0, -58.86, 0, -58.86, 0, 0], atol=1e-12)


# ----------------------------------------------------------------------------------------------
# MuJoCo vs (4.2)


@pytest.fixture(scope="module")
def case() -> ag.AgreementCase:
    return ag.hexarotor_case()


def test_actuator_wrench_equals_wrench_matrix(case):
    """MuJoCo's actuator wrench = W·f (4.3) for random forces of either sign and attitudes."""
    rng = np.random.default_rng(2)
    forces = rng.uniform(-PARAMS.f_max, PARAMS.f_max, size=(100, 6))
    attitudes = so3.exp(rng.uniform(-np.pi, np.pi, size=(100, 3)))
    check = ag.actuator_wrench_check(case.model, forces, case.wrench_fn, attitudes)
    # measured 1.1e-15 relative (seed 0 of the script: 5.7e-13 N of 532 N): MuJoCo sums 6 site
    # wrenches; a wrong sign or axis of a rotor would be O(1)
    assert check.max_rel_error <= 1e-12
    np.testing.assert_allclose(
        np.concatenate([check.mujoco_force, check.mujoco_torque], axis=1),
        forces @ PARAMS.wrench_matrix.T,
        rtol=0,
        atol=1e-12 * PARAMS.f_max * 6,
    )


# ----------------------------------------------------------------------------------------------
# the baseline (ex. 26.2) on the platform of ex. 26.3


def test_baseline_at_rest_on_target_asks_for_hover():
    """Zero errors, level, static target: (5.1)-(5.3) ask for the weight only, i.e. hover."""
    space = gym.spaces.Box(-1.0, 1.0, (6,), np.float32)
    zero = np.zeros(3)
    obs = pack_observation(TrackingObservation(zero, np.eye(3), *[zero] * 7))
    action = HexarotorBaseline(space).act(obs)
    np.testing.assert_allclose(action, PARAMS.hover_forces / PARAMS.f_max, rtol=0, atol=1e-15)


def test_baseline_is_batched():
    """A batch of observations gives the rows' actions (no per-row Python loop needed)."""
    env = gym.make("inertial_gym/Hexarotor-v0")
    policy = make_baseline(env)
    obs = np.stack([env.reset(seed=s)[0] for s in range(5)])
    batched = policy.predict(obs)[0]
    rows = np.stack([policy.predict(o)[0] for o in obs])
    np.testing.assert_allclose(batched, rows, rtol=0, atol=1e-7)  # float32 actions


def _book_episode(frame_skip: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times (s), position (m) and attitude (rad) errors of the baseline on 20 s of ex. 26.3."""
    env = gym.make(
        "inertial_gym/Hexarotor-v0",
        scenario="book",
        frame_skip=frame_skip,
        max_episode_steps=round(20.0 / (0.01 * frame_skip)),
    )
    policy = make_baseline(env)
    obs, _ = env.reset(seed=0)
    log, done = [], False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        log.append((info["time"], info["position_error"], info["attitude_error"]))
        done = terminated or truncated
    assert truncated and not terminated, info
    return tuple(np.array(log).T)


@pytest.fixture(scope="module")
def book_episode() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return _book_episode(frame_skip=2)


def test_baseline_docks_on_the_book_platform(book_episode):
    """From p = (10, 0, -20), R = R_euler(0.2, 0.3, 0.4), 14.2 m and 0.76 rad off, the vehicle
    docks on the moving, turning platform and stays there.

    Measured, max over the last 5 s (15-20 s): 6.0e-3 m and 7.6e-4 rad. The transient of the
    (s + 1)^2 positioner is over by then (14.2 m·(1 + t)·e^-t = 7e-5 m at t = 15 s); what remains
    is the error of holding the control for 0.02 s while the body turns at up to 2.3 rad/s
    (next test). Bounds: 2x the measurement (1.2e-2 m, 1.5e-3 rad).
    """
    t, pos, att = book_episode
    assert pos[0] > 14.0 and att[0] > 0.7  # a real transient to remove (after the first step)
    last = t > 15.0 - 1e-9
    assert pos[last].max() <= 1.2e-2, pos[last].max()
    assert att[last].max() <= 1.5e-3, att[last].max()


def test_residual_error_is_the_control_hold(book_episode):
    """Halving the hold (frame_skip 1) halves the residual error: a first-order effect of the
    zero-order hold, not a modelling error (which would not shrink). Measured ratios 1.99
    (position) and 2.00 (attitude) over the last 5 s; band ±0.3."""
    t2, pos2, att2 = book_episode
    t1, pos1, att1 = _book_episode(frame_skip=1)
    ratio_pos = pos2[t2 > 15.0 - 1e-9].max() / pos1[t1 > 15.0 - 1e-9].max()
    ratio_att = att2[t2 > 15.0 - 1e-9].max() / att1[t1 > 15.0 - 1e-9].max()
    assert 1.7 <= ratio_pos <= 2.3 and 1.7 <= ratio_att <= 2.3, (ratio_pos, ratio_att)


def test_the_compiled_platform_is_its_formula():
    """`platform_target` (the random platform's pose, compiled) against its formula in numpy:
    positions bit for bit (the same operations), rotations to 4e-15 (`so3.exp`'s array path
    and the 3 x 3 products round in another order, each of some ten operations on entries of
    size 1 within an ulp, 2.2e-16; 1.2e-15 seen for angles up to 3 rad), at scalar times and
    arrays of times."""
    from inertial_gym.envs.hexarotor import platform_target

    rng = np.random.default_rng(5)
    for _ in range(20):
        centre, amplitude, nu, phase, b, mu, chi = rng.uniform(-3, 3, (7, 3))
        heading = so3.exp(rng.normal(size=3))
        target = platform_target(centre, amplitude, nu, phase, b, mu, chi, heading)
        t = rng.uniform(0, 60, 200)
        p = centre + amplitude * np.sin(nu * t[:, None] + phase)
        R = so3.exp(b * np.sin(mu * t[:, None] + chi)) @ heading
        ps, Rs = target.pose(t)
        np.testing.assert_array_equal(ps, p)
        np.testing.assert_allclose(Rs, R, rtol=0, atol=4e-15)
        np.testing.assert_array_equal(target.position(t[3]), p[3])
        np.testing.assert_array_equal(target.rotation(t[3]), Rs[3])
        np.testing.assert_array_equal(target.pose(t.reshape(20, 10))[1], Rs.reshape(20, 10, 3, 3))
