"""The quadrotor baseline's `feed_forward=True`: R_d's rates along the target's motion fed to the
orientator (5.3), against the book's law, which neglects them.

The book scenario's platform accelerates: the book's law ends 2.6 cm behind it, its attitude
lagging the tilt the platform's jerk asks for; with the rates fed forward the lag goes (the
figures over full episodes are in results/feed_forward.md, `python scripts/feed_forward.py`).
"""

import gymnasium as gym
import numpy as np
import pytest

from inertial_gym.controllers import make_baseline
from inertial_gym.controllers.base import (
    TrackingObservation,
    pack_observation,
    unpack_observation,
)
from inertial_gym.controllers.quadrotor import (
    FEED_FORWARD_MEMORY,
    QuadrotorBaseline,
    target_jerk_snap,
)
from inertial_gym.evaluation import run_episode
from inertial_gym.models import so3

QUAD = "inertial_gym/Quadrotor-v2"
G = np.array([0.0, 0.0, 9.81])


def _book_final_error(**settings) -> tuple[float, bool]:
    env = gym.make(QUAD, scenario="book")
    record = run_episode(env, make_baseline(env, **settings), seed=0)
    return record["final_position_error_m"], record["failed"]


@pytest.mark.parametrize(
    ("settings", "low", "high"),
    [
        ({}, 0.02, 0.03),
        ({"feed_forward": True}, 0.0, 2e-4),
        ({"feed_forward": True, "integral": True}, 0.0, 2e-3),
    ],
    ids=["book", "feed_forward", "feed_forward+integral"],
)
def test_book_scenario_final_error(settings, low, high):
    """After the book scenario's 20 s (results/feed_forward.md): the book's law 2.6 cm behind
    the platform (25.5 mm); with the feed-forward 0.02 mm, at the floor it keeps to 60 s
    (0.03 mm), where a first-order jerk without the snap ends at 0.94 mm: the bound, 0.2 mm,
    catches that; with the integral too 0.8 mm, its slow (s + 2/3)^3 still settling from the
    20 m start: the bound, 2 mm, is 14 times below the integral alone (28 mm). No crash."""
    final, failed = _book_final_error(**settings)
    assert not failed
    assert low < final < high


# unclipped actions of the book's law (HEAD eb84625's controller, before the option existed) on
# the book scenario, seed 0, at steps 0, 50 and 199, and the position error after 200 steps
BOOK_ACTIONS = {
    0: [0.5214549054688367, -1.0, 0.7095567067714943, -1.0],
    50: [-0.2545464997589274, 0.27913393438702294, -0.21154874038154603, -0.3612670108469841],
    199: [0.04271014365461889, 0.090217058113224, 0.039972228071178506, -0.009854439060653197],
}
BOOK_ERROR_AT_200 = 1.2641326581954342


def test_option_off_is_the_books_law():
    """The option off (the default, or named) gives the recorded actions of the book's law
    (against eb84625's module they were equal bit for bit over whole episodes, on one machine);
    on a still target the option on feeds forward exact zeros, so its actions equal the book's
    bit for bit (one process). The record comes from one machine and build: another CPU's or
    numpy's rounding (1e-16 a step, kept small by the stable loop) may move it, so the record
    holds to 1e-9 of an action in [-1, 1] and of the 1.26 m error: a million times a step's
    rounding, and still far finer than any change of a gain or a formula."""
    env = gym.make(QUAD, scenario="book")
    book, named = make_baseline(env), make_baseline(env, feed_forward=False)
    obs, _ = env.reset(seed=0)
    for step in range(200):
        if step in BOOK_ACTIONS:
            np.testing.assert_allclose(book.act(obs), BOOK_ACTIONS[step], rtol=0, atol=1e-9)
        action, _ = book.predict(obs)
        np.testing.assert_array_equal(named.predict(obs)[0], action)
        obs, _, _, _, info = env.step(action)
    assert info["position_error"] == pytest.approx(BOOK_ERROR_AT_200, rel=1e-9)
    env = gym.make(QUAD)  # the default scenario: a still target
    fed = make_baseline(env, feed_forward=True)
    obs, _ = env.reset(seed=1000)
    state = None
    for step in range(100):
        action, state = fed.predict(obs, state, np.array([step == 0]))
        np.testing.assert_array_equal(action, book.predict(obs)[0])
        obs, *_ = env.step(action)


A0, JERK, SNAP = np.array([0.8, -0.5, 0.3]), np.array([0.6, 0.4, -0.2]), np.array([-0.5, 0.3, 0.1])
"""A target's acceleration (m/s², world) at t = 0 and its (constant) jerk and snap."""


def _acceleration(t: float) -> np.ndarray:
    """The target acceleration A0 + JERK t + SNAP t²/2 (m/s², world)."""
    return A0 + JERK * t + 0.5 * SNAP * t**2


def _tracking_observation(t: float, heading, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The observation and the feed-forward memory at time t (s) of a level vehicle with heading
    0 exactly on a target accelerating as `_acceleration`, whose heading is heading(t) ->
    (psi, psi', psi'')."""
    psi, dpsi, ddpsi = heading(t)
    zero = np.zeros(3)
    fields = TrackingObservation(
        zero,
        np.eye(3),
        zero,
        zero,
        zero,
        _acceleration(t),
        np.array([0.0, 0.0, psi]),  # R^T Log(R_d R^T), R = I
        np.array([0.0, 0.0, dpsi]),
        np.array([0.0, 0.0, ddpsi]),
    )
    memory = np.concatenate([_acceleration(t - dt), _acceleration(t - 2 * dt), [2.0]])
    return pack_observation(fields), memory


def test_fed_forward_rates_are_R_d_rates():
    """On a vehicle exactly on a target that accelerates and turns, the rates fed forward are
    R_d's own: R_d^T omega_d = vee(R_d^T R_d') (§5.3 step 1) and R_d^T omega_d' = its time
    derivative (step 2 as corrected: the book's printed vee(R_d' R_d^T + R_d'' R_d^T) would
    add omega_d, here 0.3 rad/s), both against central differences over 1 ms of
    `attitude_reference` at t ± 1 ms; the thrust axis turns as the wanted force does,
    z_d' = omega_d ^ z_d = -(I - z_d z_d^T) m p_d''' / |f|. While `max_heading_step` holds the
    heading command, the target's turn feeds nothing forward."""
    env = gym.make(QUAD)
    policy = make_baseline(env, feed_forward=True)
    m, dt, delta = policy.params.mass, policy.dt, 1e-3

    def turning(t):
        return 0.2 + 0.3 * t + 0.2 * t**2, 0.3 + 0.4 * t, 0.4

    def reference(t):
        obs, memory = _tracking_observation(t, turning, dt)
        return policy.attitude_reference(obs, None, memory)[1:]

    R_d, omega, domega = reference(0.0)
    (R_before, omega_before, _), (R_after, omega_after, _) = reference(-delta), reference(delta)
    dR_d = (R_after - R_before) / (2 * delta)
    np.testing.assert_allclose(omega, so3.vee(R_d.T @ dR_d), atol=1e-6)
    np.testing.assert_allclose(domega, (omega_after - omega_before) / (2 * delta), atol=1e-6)
    assert np.linalg.norm(omega) > 0.25  # what the misprint would add: far above the tolerance
    f = m * (_acceleration(0.0) - G)  # the wanted force on target, inside the tilt cone
    z_d = R_d[:, 2]
    np.testing.assert_allclose(z_d, -f / np.linalg.norm(f), atol=1e-15)
    dz_d = -(np.eye(3) - np.outer(z_d, z_d)) @ (m * JERK) / np.linalg.norm(f)
    np.testing.assert_allclose(np.cross(R_d @ omega, z_d), dz_d, atol=1e-8)

    def held(t):
        return 1.0, 0.3, 0.4  # 1 rad from the vehicle's heading: the command stays 0.5 ahead

    obs, _ = _tracking_observation(0.0, held, dt)
    a = _acceleration(0.0)
    still = np.concatenate([a, a, [2.0]])  # a target that turns without accelerating
    _, _, omega, domega = policy.attitude_reference(obs, None, still)
    np.testing.assert_array_equal(omega, np.zeros(3))
    np.testing.assert_array_equal(domega, np.zeros(3))


def test_target_jerk_snap():
    """Second-order backward differences, exact on a quadratic acceleration; with one past
    step known the first-order difference and no snap; with none, zeros."""
    dt = 0.02
    a = np.stack([_acceleration(t) for t in (0.0, -dt, -2 * dt)])
    memory = np.concatenate([a[1], a[2], [2.0]])
    jerk, snap = target_jerk_snap(a[0], memory, dt)
    np.testing.assert_allclose(jerk, JERK, atol=1e-12)
    np.testing.assert_allclose(snap, SNAP, atol=1e-10)
    jerk, snap = target_jerk_snap(a[0], np.concatenate([a[1], a[2], [1.0]]), dt)
    np.testing.assert_allclose(jerk, (a[0] - a[1]) / dt, rtol=1e-15)
    np.testing.assert_array_equal(snap, np.zeros(3))
    for fresh in (np.zeros(FEED_FORWARD_MEMORY), None):
        jerk, snap = target_jerk_snap(a[0], fresh, dt)
        np.testing.assert_array_equal(np.concatenate([jerk, snap]), np.zeros(6))


def test_episode_start_resets_the_memory_and_shapes():
    """The memory is 7 values per world (after the integral's 3 with integral=True): the
    target's last accelerations (world) and how many are known; episode_start zeroes it (as
    None does), so an episode's first action feeds no jerk forward; dt is required."""
    env = gym.make(QUAD, scenario="book")
    policy = make_baseline(env, feed_forward=True)
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step(np.zeros(4, dtype=np.float32))
    fresh, state = policy.predict(obs)
    assert state.shape == (FEED_FORWARD_MEMORY,)
    o = unpack_observation(obs)
    acc_world = o.R @ o.target_acc_body
    np.testing.assert_allclose(state[:3], acc_world, rtol=1e-12)
    np.testing.assert_array_equal(state[3:], [0.0, 0.0, 0.0, 1.0])
    _, state = policy.predict(obs, state, np.array([False]))
    assert state[6] == 2.0
    wound = np.concatenate([acc_world + 0.5, acc_world - 0.5, [2.0]])
    restarted, _ = policy.predict(obs, wound, np.array([True]))
    carried, _ = policy.predict(obs, wound, np.array([False]))
    np.testing.assert_array_equal(restarted, fresh)
    assert not np.allclose(carried, fresh)
    both = make_baseline(env, feed_forward=True, integral=True)
    _, state = both.predict(obs)
    assert state.shape == (3 + FEED_FORWARD_MEMORY,)
    integral_only = make_baseline(env, integral=True).predict(obs)[1]
    np.testing.assert_array_equal(state[:3], integral_only)
    actions, states = both.predict(np.stack([obs, obs]), np.stack([state, state]), [True, False])
    assert states.shape == (2, 3 + FEED_FORWARD_MEMORY)
    np.testing.assert_array_equal(actions[0], both.predict(obs)[0])
    with pytest.raises(ValueError, match="dt"):
        QuadrotorBaseline(env.action_space, feed_forward=True)
