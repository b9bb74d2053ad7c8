"""Chapter 5: acceleration control, positioner and orientator, each on its own."""

import gymnasium as gym
import numpy as np
import pytest

from inertial_gym.controllers import inertial
from inertial_gym.controllers.base import (
    OBSERVATION_DIM,
    TrackingObservation,
    pack_observation,
    unpack_observation,
)
from inertial_gym.controllers.quadrotor import QuadrotorBaseline, limit_tilt, thrust_attitude
from inertial_gym.models import rigid_body, so3
from inertial_gym.models.frames import RigidState
from inertial_gym.models.quadrotor import QuadrotorParams, body_wrench

PARAMS = rigid_body.RigidBodyParams(3.0, np.diag([1.0, 2.0, 2.5]), 9.81)
_rk4 = rigid_body.rk4


def test_acceleration_control_gives_wanted_accelerations():
    """§5.1 plugged into (4.2) gives v_r' = v_r'^d and omega_r' = omega_r'^d."""
    rng = np.random.default_rng(0)
    state = RigidState(
        rng.normal(size=3), so3.exp(rng.normal(size=3)), rng.normal(size=3), rng.normal(size=3)
    )
    dv, dw = rng.normal(size=3), rng.normal(size=3)
    f_r, tau_r = inertial.acceleration_control(
        PARAMS.mass, PARAMS.inertia, PARAMS.g_world, state.R, state.v_r, state.omega_r, dv, dw
    )
    d = rigid_body.derivative(state, f_r, tau_r, PARAMS)
    assert np.allclose(d.v_r, dv, atol=1e-12) and np.allclose(d.omega_r, dw, atol=1e-12)


def test_positioner_error_obeys_linear_ode():
    """§5.2 on the kinematic model: e(t) = (e0 + (e0' + e0) t) exp(-t) for alpha = (1, 2)."""
    alpha0, alpha1 = 1.0, 2.0

    def p_d(t):
        return np.array([np.sin(0.3 * t), np.cos(0.4 * t), 0.1 * np.sin(0.3 * t)])

    def dp_d(t):
        return np.array([0.3 * np.cos(0.3 * t), -0.4 * np.sin(0.4 * t), 0.03 * np.cos(0.3 * t)])

    def ddp_d(t):
        return np.array(
            [-0.09 * np.sin(0.3 * t), -0.16 * np.cos(0.4 * t), -0.009 * np.sin(0.3 * t)]
        )

    omega_r = np.array([0.2, -0.3, 0.5])  # the body keeps turning: the frames must not matter

    def f(x):  # x = (t, p, R (9), v_r)
        t, p, R, v = x[0], x[1:4], x[4:13].reshape(3, 3), x[13:16]
        dv = inertial.positioner(
            R.T @ (p_d(t) - p), v, omega_r, R.T @ dp_d(t), R.T @ ddp_d(t), alpha0, alpha1
        )
        return np.concatenate([[1.0], R @ v, (R @ so3.hat(omega_r)).ravel(), dv])

    R0 = so3.exp(np.array([0.1, 0.2, 0.3]))
    x = np.concatenate([[0.0], [2.0, -1.0, 0.5], R0.ravel(), [0.3, 0.0, -0.2]])
    e0, de0 = p_d(0) - x[1:4], dp_d(0) - R0 @ x[13:16]
    h = 1e-3
    for _ in range(5000):
        x = _rk4(f, x, h)
    t = x[0]
    expected = (e0 + (de0 + e0) * t) * np.exp(-t)
    # RK4 at h = 1e-3 over 5 s: global error ~1e-12; the law is exact, so 1e-9 is ample.
    assert np.allclose(p_d(t) - x[1:4], expected, atol=1e-9)


def _moving_target(t):
    """Ex. 26.3's R_d(t) = Exp(sin t, cos 2t, t), with numerical derivatives (h = 1e-4)."""
    R = lambda s: so3.exp(np.array([np.sin(s), np.cos(2 * s), s]))  # noqa: E731
    h = 1e-4
    return R(t), (R(t + h) - R(t - h)) / (2 * h), (R(t + h) - 2 * R(t) + R(t - h)) / h**2


def test_target_rates_match_numerical_derivative():
    """Step 2 corrected: omega_d' equals the time derivative of step 1's omega_d."""
    t, h = 0.7, 1e-4
    omega = lambda s: inertial.target_rates(*_moving_target(s))[0]  # noqa: E731
    _, domega = inertial.target_rates(*_moving_target(t))
    numerical = (omega(t + h) - omega(t - h)) / (2 * h)
    # Nested central differences: truncation O(h^2) and rounding O(eps/h^3) ~ 1e-4 at worst.
    assert np.allclose(domega, numerical, atol=1e-4)
    # The printed step 2 adds vee(R_d' R_d^T) = omega_d to this: not a derivative.
    R_d, dR_d, ddR_d = _moving_target(t)
    misprint = so3.vee(dR_d @ R_d.T + ddR_d @ R_d.T)
    assert np.linalg.norm(misprint - numerical) > 0.5


def test_target_rates_are_the_vees_of_steps_1_and_2():
    """The compiled `target_rates` (`rates_into`) against §5.3's steps in numpy, omega_d =
    vee(R_d' R_d^T) and omega_d' = vee(R_d'' R_d^T) (step 2 corrected), on one target, a batch
    and a broadcast R_d: sums of three products of entries below 3, so a few ulps of 10."""
    rng = np.random.default_rng(4)
    R = so3.exp(rng.normal(size=(4, 2, 3)))
    dR, ddR = rng.normal(size=(2, 4, 2, 3, 3))
    for args in ((R[0, 0], dR[0, 0], ddR[0, 0]), (R, dR, ddR), (R[1, 1], dR, ddR)):
        R_d = np.broadcast_to(args[0], args[1].shape)
        omega, domega = inertial.target_rates(*args)
        assert omega.shape == domega.shape == args[1].shape[:-1]
        R_t = np.swapaxes(R_d, -1, -2)
        np.testing.assert_allclose(omega, so3.vee(args[1] @ R_t), rtol=0, atol=1e-14)
        np.testing.assert_allclose(domega, so3.vee(args[2] @ R_t), rtol=0, atol=1e-14)


def test_orientator_body_form_equals_listing():
    """The dropped term R_d'^T omega_d of step 5 is zero, so both forms agree."""
    R_d, dR_d, ddR_d = _moving_target(1.3)
    R = so3.exp(np.array([0.3, -0.5, 0.2]))
    w = np.array([0.4, 0.1, -0.7])
    omega_d, domega_d = inertial.target_rates(R_d, dR_d, ddR_d)
    e_r = R.T @ so3.log(R_d @ R.T)
    full = (
        (so3.hat(w) @ R_d.T + dR_d.T) @ omega_d
        + R_d.T @ domega_d
        + 2.0 * (-w + R_d.T @ omega_d)
        + 1.0 * e_r
    )
    assert np.allclose(inertial.orientator(R, w, R_d, dR_d, ddR_d, 1.0, 2.0), full, atol=1e-10)


def _track_attitude(domega_fn, seconds=15.0, h=1e-2):
    """Kinematic model R' = R (w^), w' = orientator output, RK4; returns the final error."""

    def f(x):
        t, R, w = x[0], x[1:10].reshape(3, 3), x[10:13]
        return np.concatenate([[1.0], (R @ so3.hat(w)).ravel(), domega_fn(t, R, w)])

    x = np.concatenate([[0.0], so3.exp(np.array([2.0, 0.5, -1.0])).ravel(), np.zeros(3)])
    for _ in range(int(seconds / h)):
        x = _rk4(f, x, h)
        x[1:10] = so3.project(x[1:10].reshape(3, 3)).ravel()
    R_d = _moving_target(x[0])[0]
    return float(so3.geodesic_distance(x[1:10].reshape(3, 3), R_d))


def test_orientator_tracks_moving_target_without_steady_error():
    """§5.3 with the corrected step 2 tracks Exp(sin t, cos 2t, t) from a large initial error."""
    error = _track_attitude(lambda t, R, w: inertial.orientator(R, w, *_moving_target(t), 1.0, 2.0))
    # The (s+1)^2 law from e0 ~ 2 rad predicts e0 (1 + t) e^-t ~ 1e-5 rad at t = 15 s; measured
    # 9.9e-6 (RK4 at h = 1e-2 adds < 1e-8). A residual steady error would show as >> 3e-5.
    assert error < 3e-5


def test_orientator_with_printed_step_2_keeps_an_error():
    """The misprint makes omega_d' wrong by omega_d: a steady error remains (why it matters)."""

    def misprinted(t, R, w):
        R_d, dR_d, ddR_d = _moving_target(t)
        omega_d = so3.vee(dR_d @ R_d.T)
        domega_d = so3.vee(dR_d @ R_d.T + ddR_d @ R_d.T)
        e_r = R.T @ so3.log(R_d @ R.T)
        return inertial.orientator_body(e_r, w, R_d.T @ omega_d, R_d.T @ domega_d, 1.0, 2.0)

    assert _track_attitude(misprinted) > 0.1


def test_observation_pack_round_trip():
    rng = np.random.default_rng(3)
    fields = [rng.normal(size=(5, n)) for n in (3, 9, 3, 3, 3, 3, 3, 3, 3)]
    fields[1] = fields[1].reshape(5, 3, 3)
    obs = pack_observation(TrackingObservation(*fields))
    assert obs.shape == (5, OBSERVATION_DIM)
    for a, b in zip(unpack_observation(obs), fields, strict=True):
        assert np.array_equal(a, b)
    with pytest.raises(ValueError, match="size"):
        unpack_observation(np.zeros(5))


def test_thrust_attitude():
    f_world = np.array([1.0, -2.0, -9.0])  # mostly up (z down): thrust along -z_body
    R_d = thrust_attitude(f_world, np.array(0.4))
    assert np.allclose(R_d.T @ R_d, np.eye(3)) and np.linalg.det(R_d) == pytest.approx(1.0)
    assert np.allclose(R_d[:, 2], -f_world / np.linalg.norm(f_world))
    assert np.arctan2(R_d[1, 0], R_d[0, 0]) == pytest.approx(0.4, abs=0.1)
    level = thrust_attitude(np.array([0.0, 0.0, -1.0]), np.array(-2.0))
    assert np.allclose(level, so3.euler_to_matrix(np.array([0.0, 0.0, -2.0])))


def test_quadrotor_baseline_hovers_at_target():
    """At the target, at rest and level, the baseline asks for exactly the hover speeds."""
    params = QuadrotorParams()
    space = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
    policy = QuadrotorBaseline(space, params)
    zero = np.zeros(3)
    obs = pack_observation(
        TrackingObservation(zero, np.eye(3), zero, zero, zero, zero, zero, zero, zero)
    )
    action, state = policy.predict(obs)
    assert state is None and action.dtype == np.float32
    omega = params.omega_max * (action.astype(float) + 1) / 2
    f_r, tau_r = body_wrench(omega, params)
    assert f_r[2] == pytest.approx(-params.mass * params.gravity, rel=1e-6)  # float32 action
    assert np.allclose(tau_r, 0, atol=1e-4)
    batch, _ = policy.predict(np.stack([obs, obs, obs]))
    assert batch.shape == (3, 4) and np.allclose(batch, action)


def test_limit_tilt_keeps_force_in_cone():
    weight, max_tilt, min_lift = 98.1, 0.8, 0.3
    inside = np.array([5.0, -3.0, -90.0])  # up (z down), 3.8 deg from the vertical
    assert np.allclose(limit_tilt(inside, weight, max_tilt, min_lift), inside)
    down = np.array([40.0, 0.0, 50.0])  # wants to accelerate down faster than g
    limited = limit_tilt(down, weight, max_tilt, min_lift)
    assert limited[2] == pytest.approx(-min_lift * weight)
    tilt = np.arctan2(np.linalg.norm(limited[:2]), -limited[2])
    assert tilt == pytest.approx(max_tilt)
    assert np.allclose(limited[:2] / np.linalg.norm(limited[:2]), [1.0, 0.0])  # same direction
    batch = limit_tilt(np.stack([inside, down]), weight, max_tilt, min_lift)
    assert np.allclose(batch, [inside, limited])
