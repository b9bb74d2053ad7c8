"""The baselines with integral action (`make_baseline(env, integral=True)`): each effect pinned to
a closed form or an invariant.

The book's law under a plant whose acceleration is k (a_d - g) + g (mass m̂/k, or actuators k
times as strong) sags by (1 - k) g / (k alpha0) on a steady target; the integral baseline's error
tends to 0, at the rate of s^3 + k alpha1 s^2 + k alpha0 s + k alpha_i (`IntegralPositioner`).
Episodes are cut where the figure asked for has settled, to keep the file short; the figures
over full episodes are in results/integral_baseline.md (scripts/integral_baseline.py).
"""

import pickle

import gymnasium as gym
import numpy as np
import pytest

from inertial_gym.controllers import make_baseline
from inertial_gym.controllers.base import unpack_observation
from inertial_gym.envs.perturbations import AIR_DENSITY
from inertial_gym.evaluation import run_episode, run_episodes_batched
from inertial_gym.models import so3
from inertial_gym.models.frames import RigidState, state_to_mujoco

QUAD = "inertial_gym/Quadrotor-v2"
HEX = "inertial_gym/Hexarotor-v2"
HELI = "inertial_gym/Helicopter-v2"
G = 9.81


def _integral(env_id: str, **settings):
    return make_baseline(gym.make(env_id), integral=True, **settings)


def _episodes(env_id: str, policy, mismatch, seconds: float, seeds, **env_kwargs):
    """Final position errors (m) and failures of `seeds`' episodes (single env: for a few
    worlds it steps faster than the batched one), cut after `seconds`."""
    env = gym.make(env_id, mismatch=mismatch, **env_kwargs)
    records = [run_episode(env, policy, seed, max_seconds=seconds) for seed in seeds]
    return (
        np.array([r["final_position_error_m"] for r in records]),
        np.array([r["failed"] for r in records]),
    )


def _world_errors(obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """e = p_d - p and e' in the world frame (book's, z down) from an observation."""
    o = unpack_observation(obs)
    return o.R @ o.pos_error_body, o.R @ (o.target_vel_body - o.v_body)


def _place_on_target(env: gym.Env, obs: np.ndarray) -> None:
    """Put the vehicle at rest on its (still) target's pose."""
    o = unpack_observation(obs)
    p_d = env.unwrapped.rigid_state().p + o.R @ o.pos_error_body
    R_d = so3.exp(o.R @ o.att_error_body) @ o.R  # inverts §5.3 step 3
    qpos, qvel = state_to_mujoco(RigidState(p_d, R_d, np.zeros(3), np.zeros(3)))
    env.unwrapped.set_state(qpos, qvel)


# each plant's mismatch, k (the acceleration's factor), the integral's seed and the book's (for
# the sag, one on which the book's quadrotor does not crash; on 1004 and 1008 the book's crashes
# and earlier integral designs did too)
PLANTS = {
    "nominal": (None, 1.0, 1009, 1009),
    "heavy": ({"mass": 1.2}, 1 / 1.2, 1004, 1002),
    "light": ({"mass": 0.8}, 1 / 0.8, 1001, 1003),
    "weak": ({"actuator_gain": 0.8}, 0.8, 1008, 1007),
}
ROTORCRAFT = {  # env: (the book's alpha0, its settling time (s), the integral's settings)
    QUAD: (1.0, 14.0, {}),
    HEX: (1.0, 14.0, {"hold_compensation": True}),
    HELI: (2.25, 14.0, {}),
}


@pytest.mark.slow
@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("env_id", ROTORCRAFT)
def test_integral_removes_the_sag(env_id, plant):
    """The book's law keeps the sag (1 - k) g / (k alpha0) (1.96 m at ±20 % mass, 2.45 m with
    rotors 20 % weak, 0.87 and 1.09 m on the helicopter); the integral baseline ends within
    1 cm, without a crash, on every plant, and within 2 mm of the book's law on the nominal.

    Tolerances: the quadrotor's and the helicopter's targets are still at the end (the
    helicopter's level leg), so the book's final error is the sag once its loop has settled
    (started within 0.5 m per axis, 14 s: its slowest mode, e^{-0.65 t} with the attitude loop
    in series, leaves < 3 mm); the hexarotor's platform moves, and its book error carries the
    2-5 cm it has on the nominal plant. The integral's slowest modes (e^{-0.44 t} on the
    quadrotor's horizontal axes) leave < 2 mm of the start's offset after 20 s
    (results/integral_baseline.md: at most 0.9 mm over 10 seeds per plant).
    """
    mismatch, k, seed, book_seed = PLANTS[plant]
    alpha0, settling_s, settings = ROTORCRAFT[env_id]
    final, failed = _episodes(env_id, _integral(env_id, **settings), mismatch, 20.0, [seed])
    assert not failed.any() and np.all(final <= 0.01)
    book_policy = make_baseline(gym.make(env_id))
    if plant == "nominal":
        book, _ = _episodes(env_id, book_policy, None, 20.0, [seed])
        assert np.all(final <= book + 0.002)
    else:
        book, _ = _episodes(
            env_id, book_policy, mismatch, settling_s, [book_seed], start_offset_m=0.5
        )
        sag = abs(1 - k) * G / (k * alpha0)
        np.testing.assert_allclose(book, sag, atol=0.06 if env_id == HEX else 0.01)


@pytest.mark.slow
def test_hexarotor_integral_alone_keeps_the_book_precision():
    """Without the hold's compensation the hexarotor's integral baseline still removes the
    2 m sag, down to its own tracking floor on the turning platform, which is below the book's
    on the nominal plant (2-5 cm, the held force turning with the body: `hold_compensation`)."""
    mismatch = {"mass": 1.2}
    final, failed = _episodes(HEX, _integral(HEX), mismatch, 20.0, [1000])
    nominal, _ = _episodes(HEX, make_baseline(gym.make(HEX)), None, 20.0, [1000])
    assert not failed.any() and np.all(final <= np.maximum(nominal, 0.01))


def test_vertical_error_follows_the_designed_polynomial():
    """Quadrotor 10 % heavy, started at rest on its target: the vertical error is that of the
    loop e'' = -k (alpha_i xi + alpha0 e + alpha1 e') - (1 - k) g (z down, k = 1/1.1, the
    vertical (alpha0, alpha1, alpha_i) = (3, 3, 1)), the control held over each env step and
    xi += dt e after it, and it decays at the rate of the slowest root of the designed
    s^3 + k alpha1 s^2 + k alpha0 s + k alpha_i (-0.68 rad/s: k moves the triple root at -1).

    The level vehicle's vertical channel is the thrust alone, and MuJoCo integrates held forces
    exactly, so the sampled model matches to 1e-6 of the peak. Holding the control over dt
    shifts the roots by O(dt |s|): the measured rate is within 5 % of the designed root's.
    """
    env = gym.make(QUAD, mismatch={"mass": 1.1})
    obs, _ = env.reset(seed=3)
    _place_on_target(env, obs)
    params = env.unwrapped.params
    hover = np.full(4, 2 * params.hover_speed / params.omega_max - 1)  # nominal hover
    obs, *_ = env.step(hover.astype(np.float32))
    policy = make_baseline(env, integral=True)
    alpha0, alpha1, alpha_i = policy.vertical_integral_gains
    k, dt = 1 / 1.1, env.unwrapped.dt
    e, de = _world_errors(obs)
    xi, e, de = 0.0, e[2], de[2]
    state, measured, model = None, [], []
    for step in range(800):
        action, state = policy.predict(obs, state, np.array([step == 0]))
        obs, *_ = env.step(action)
        measured.append(_world_errors(obs)[0][2])
        dde = -k * (alpha_i * xi + alpha0 * e + alpha1 * de) - (1 - k) * G  # held over dt
        xi, e, de = xi + dt * e, e + dt * de + 0.5 * dt * dt * dde, de + dt * dde
        model.append(e)
    peak = np.max(np.abs(model))
    assert 0.1 < peak < 0.5  # it sags, within the integrand's ±0.5 m clip (linear regime)
    np.testing.assert_allclose(measured, model, rtol=0, atol=1e-6 * peak)
    # from 10 s on the slowest root dominates (the pair at -1.02 is e^{-3.4} below it)
    slowest = max(np.roots([1, k * alpha1, k * alpha0, k * alpha_i]).real)
    rate = np.log(measured[-1] / measured[499]) / 6.0  # from 10 s to 16 s
    assert rate == pytest.approx(slowest, rel=0.05)
    assert abs(measured[-1]) < 1e-3 * peak


@pytest.mark.slow
def test_steady_wind_leaves_no_offset():
    """A steady 5 m/s wind on the hovering quadrotor: the drag ½ρ C_D A w² (7.7 N) holds the
    book's law F / (m alpha0) = 0.77 m downwind; the integral baseline ends within 1 cm.
    Started within 0.5 m, the book's offset is reached to 3 mm after 14 s (as in
    `test_integral_removes_the_sag`); the vehicle then stands still, so the drag is the wind's."""
    wind = {"wind": {"speed": 5.0, "direction": 0.5}}
    force = 0.5 * AIR_DENSITY * gym.make(QUAD).unwrapped.drag_area_m2 * 5.0**2
    book_policy = make_baseline(gym.make(QUAD))
    book, _ = _episodes(QUAD, book_policy, None, 14.0, [1000], start_offset_m=0.5, **wind)
    final, failed = _episodes(QUAD, _integral(QUAD), None, 20.0, [1004], **wind)
    np.testing.assert_allclose(book, force / 10.0, atol=0.003)
    assert not failed.any() and np.all(final <= 0.01)


def test_box_disturbance_torque_is_integrated_out():
    """The parallelepiped held on its target under a constant body torque τ: the book's law
    holds e_r = -I^-1 τ / alpha0 (first order in e_r); the integral baseline follows
    xi''' + 3 xi'' + 3 xi' + xi = -I^-1 τ per axis, i.e. e_r(t) = -I^-1 τ t² e^{-t} / 2 from
    rest on the target, and ends below 1e-4 rad. Tolerances: the torque is applied fixed in
    the world, so its body components move by up to |e_r| ≤ 0.012 rad of it, and Log's error
    is second order: 2 %, and 3 % of the integral's peak."""
    torque = np.array([0.01, -0.005, 0.001])  # N m, book body frame at the target
    env_id = "inertial_gym/Parallelepiped-v2"
    results = {}
    for integral in (False, True):
        env = gym.make(env_id)
        obs, _ = env.reset(seed=0)
        _place_on_target(env, obs)
        unwrapped = env.unwrapped
        body = unwrapped.model.body("vehicle").id
        R = unwrapped.rigid_state().R
        # xfrc_applied is MuJoCo's world frame: z up, the book's body torque rotated by R, flipped
        unwrapped.data.xfrc_applied[body, 3:] = np.diag([1.0, -1.0, -1.0]) @ (R @ torque)
        obs, *_ = env.step(np.zeros(3, dtype=np.float32))
        policy = make_baseline(env, integral=integral)
        state, errors = None, []
        for step in range(800):
            action, state = policy.predict(obs, state, np.array([step == 0]))
            obs, *_ = env.step(action)
            errors.append(unpack_observation(obs).att_error_body.copy())
        results[integral] = np.array(errors)
    steady = -torque / np.asarray(unwrapped.params.inertia_diag)
    np.testing.assert_allclose(results[False][-1], steady, rtol=0.02)
    t = env.unwrapped.dt * np.arange(2, 802)  # the first step held no control
    model = steady[None] * (t**2 * np.exp(-t) / 2)[:, None]
    peak = np.max(np.abs(model))
    np.testing.assert_allclose(results[True], model, atol=0.03 * peak)
    assert np.max(np.abs(results[True][-1])) < 1e-4


@pytest.mark.slow
def test_torpedo_weak_propeller_lag_is_removed():
    """Propeller 20 % weak: the book's law trails the leader by (1 - κ) p2 v² / (κ alpha0)
    along its path (v the leader's speed, 0.8-1.2 m/s: 0.6-1.6 m at alpha0 = 0.16); the
    integral baseline ends within 1 cm. Tolerance of the book's lag: the leader's arc (yaw rate
    ≤ 0.05 rad/s) and the fins' small side force, 5 %."""
    env_id = "inertial_gym/Torpedo-v2"
    mismatch = {"actuator_gain": 0.8}
    env, seeds = gym.make(env_id), [1001]
    obs, _ = env.reset(seed=seeds[0])
    speed = np.linalg.norm(unpack_observation(obs).target_vel_body)
    lag = 0.25 * speed**2 / 0.16
    book, _ = _episodes(env_id, make_baseline(env), mismatch, 60.0, seeds)
    final, failed = _episodes(env_id, _integral(env_id), mismatch, 60.0, seeds)
    np.testing.assert_allclose(book, lag, rtol=0.05)
    assert not failed.any() and np.all(final <= 0.01)


@pytest.mark.slow
def test_rolling_disk_heavy_disk_error_is_removed():
    """20 % mass on the disk (the inertia kept: no longer (20.5)'s uniform disk): the book's
    guidance holds 15-40 cm off its circle (from 12 s on); the integral baseline (turn-rate
    integral) ends within 1 cm."""
    env_id = "inertial_gym/RollingDisk-v2"
    mismatch = {"mass": 1.2}
    book, _ = _episodes(env_id, make_baseline(gym.make(env_id)), mismatch, 12.0, [1000])
    final, failed = _episodes(env_id, _integral(env_id), mismatch, 20.0, [1000])
    assert np.all(book > 0.15)
    assert not failed.any() and np.all(final <= 0.01)


def test_episode_start_resets_the_integral_and_shapes():
    """The state is one integral per observation; episode_start zeroes it (and None is zero),
    so an episode's first action is the law's with no integral term; the state returned is
    dt times the clipped error."""
    env = gym.make(QUAD, mismatch={"mass": 1.2})
    policy = make_baseline(env, integral=True)
    obs, _ = env.reset(seed=0)
    _place_on_target(env, obs)  # near hover: no rotor at its limit
    obs, *_ = env.step(np.zeros(4, dtype=np.float32))
    fresh, state = policy.predict(obs)
    assert state.shape == (3,)
    e, _ = _world_errors(obs)
    # atol: the errors are differences of positions of a few metres, so each holds rounding of
    # ~1e-15 m, and the horizontal ones are that rounding alone here (1e-39 to 1e-20 by machine
    # and build): 1e-12 m of error, dt times, is a thousand times that and far below any real
    # integral (the vertical term is 6.6e-6 here)
    np.testing.assert_allclose(
        state, policy.dt * np.clip(e, -0.5, 0.5), rtol=1e-12, atol=1e-12 * policy.dt
    )
    wound = np.array([0.5, -0.5, 0.3])
    restarted, _ = policy.predict(obs, wound, np.array([True]))
    carried, _ = policy.predict(obs, wound, np.array([False]))
    np.testing.assert_array_equal(restarted, fresh)
    assert not np.allclose(carried, fresh)
    batch = np.stack([obs, obs])
    actions, states = policy.predict(batch, np.stack([wound, wound]), np.array([True, False]))
    assert states.shape == (2, 3)
    np.testing.assert_array_equal(actions[0], fresh)
    np.testing.assert_array_equal(actions[1], carried)
    bound = policy.integral_bound()
    _, clamped = policy.predict(obs, 100 * bound, np.array([False]))
    np.testing.assert_array_equal(np.abs(clamped), bound)  # the anti-windup clamp
    book = make_baseline(env)
    marker = object()
    assert book.predict(obs, marker, np.array([True]))[1] is marker  # memoryless: passed on


def test_batched_actions_equal_single_envs():
    """The integral baseline on the batched env (one state row per world) gives the actions it
    gives on each world's single env with its own state: ~1e-12 apart, as the observations."""
    mismatch, seeds, steps = {"mass": 1.2}, [7, 8], 100
    envs = gym.make_vec(
        QUAD, num_envs=2, vectorization_mode="vector_entry_point", mismatch=mismatch
    )
    policy = make_baseline(envs, integral=True)
    obs, _ = envs.reset(seed=seeds)
    batched, state, start = [], None, np.ones(2, dtype=bool)
    for _ in range(steps):
        action, state = policy.predict(obs, state, start)
        start = np.zeros(2, dtype=bool)
        batched.append(action)
        obs, *_ = envs.step(action)
    for i, seed in enumerate(seeds):
        env = gym.make(QUAD, mismatch=mismatch)
        obs, _ = env.reset(seed=seed)
        state = None
        for step in range(steps):
            action, state = policy.predict(obs, state, np.array([step == 0]))
            np.testing.assert_allclose(action, batched[step][i], atol=1e-6)
            obs, *_ = env.step(action)


def test_evaluation_loops_thread_the_state():
    """run_episode passes the state back and flags only the first step; a memoryless policy
    sees state None throughout (as before); the integral baseline then ends on target."""
    env = gym.make(QUAD, mismatch={"mass": 1.2}, max_episode_steps=1000)

    class Recorder:
        def __init__(self, policy):
            self.policy, self.calls = policy, []

        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            self.calls.append((state, bool(np.all(episode_start))))
            return self.policy.predict(observation, state, episode_start, deterministic)

    book = Recorder(make_baseline(env))
    run_episode(env, book, seed=1000, max_seconds=0.1)
    assert [c[0] for c in book.calls] == [None] * 5
    assert [c[1] for c in book.calls] == [True, False, False, False, False]
    record = run_episode(env, make_baseline(env, integral=True), seed=1000)
    assert record["final_position_error_m"] <= 0.01 and not record["failed"]
    batched = Recorder(make_baseline(env))
    run_episodes_batched(QUAD, batched, [1, 2], max_episode_steps=3)
    assert [c[0] for c in batched.calls] == [None] * 3
    assert [c[1] for c in batched.calls] == [True, False, False]


def _explicit_actions(env, policy, seed: int) -> list[np.ndarray]:
    """One episode's actions with the state threaded and the first step flagged (SB3's face)."""
    obs, _ = env.reset(seed=seed)
    actions, state, start, done = [], None, np.array([True]), False
    while not done:
        action, state = policy.predict(obs, state, start)
        start = np.array([False])
        actions.append(action)
        obs, _, terminated, truncated, _ = env.step(action)
        done = terminated or truncated
    return actions


def test_plain_loop_keeps_the_integral_and_resets_it_per_episode():
    """The README's loop, `action, _ = policy.predict(obs)` with no state, integrates: under a
    20 % heavier quadrotor both episodes end within 2 mm (0.45 and 0.28 mm measured; with the
    state dropped, as before, 0.654 m), and their actions are those of the loop that threads
    the state and flags each episode's first step, to the bit, so the second episode starts
    from a zero integral."""
    env = gym.make(QUAD, mismatch={"mass": 1.2})
    policy = make_baseline(env, integral=True)
    plain, finals = [], []
    for seed in (0, 1):
        obs, info = env.reset(seed=seed)
        done, actions = False, []
        while not done:
            action, _ = policy.predict(obs, deterministic=True)
            actions.append(action)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        plain.append(actions)
        finals.append(info["position_error"])
    assert np.all(np.array(finals) < 2e-3), finals
    reference = make_baseline(env, integral=True)
    for seed, actions in zip((0, 1), plain, strict=True):
        np.testing.assert_array_equal(actions, _explicit_actions(env, reference, seed))


def test_plain_loop_on_the_batched_env_resets_the_worlds_that_restart():
    """On the batched env (NEXT_STEP autoreset, 30-step episodes: every world restarts twice in
    70 steps) the plain loop zeroes each world's integral where its episode restarts: the
    actions are the threaded loop's, to the bit."""
    kwargs = dict(num_envs=3, vectorization_mode="vector_entry_point", max_episode_steps=30)
    envs = gym.make_vec(QUAD, mismatch={"mass": 1.2}, **kwargs)
    plain_policy, threaded_policy = (make_baseline(envs, integral=True) for _ in range(2))
    runs = []
    for threaded in (False, True):
        obs, _ = envs.reset(seed=[3, 4, 5])
        state, start, done, actions = None, np.ones(3, dtype=bool), np.zeros(3, bool), []
        for _ in range(70):
            if threaded:
                action, state = threaded_policy.predict(obs, state, start)
            else:
                action, _ = plain_policy.predict(obs)
            actions.append(action)
            obs, _, terminated, truncated, _ = envs.step(action)
            start, done = done, terminated | truncated  # the step after a done resets
        runs.append(np.array(actions))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_plain_loop_refuses_what_it_cannot_follow():
    """Without a state the policy says so where it cannot tell an episode's start: a policy
    made from another env (never stepped), observations of another batch shape, a policy that
    follows no env (constructed directly, or a copy) past its first call. `reset()` starts
    over; a passed state needs none of it."""
    env, other = gym.make(QUAD), gym.make(QUAD)
    obs, _ = other.reset(seed=0)
    policy = make_baseline(env, integral=True)
    policy.predict(obs)
    with pytest.raises(ValueError, match="not stepped since the last predict"):
        policy.predict(obs)
    policy.reset()
    policy.predict(obs)  # after reset(), a first call again
    with pytest.raises(ValueError, match="batch shape"):
        policy.predict(np.stack([obs, obs]))
    _, state = policy.predict(obs, None, np.array([True]))  # episode_start: env not read
    policy.predict(obs, state, np.array([False]))
    unbound = type(policy)(env.action_space, dt=policy.dt, integral=True)
    copy = pickle.loads(pickle.dumps(policy))
    for lone in (unbound, copy):
        lone.predict(obs)
        with pytest.raises(ValueError, match="episode_start"):
            lone.predict(obs)
        lone.predict(obs, None, np.array([False]))  # told: goes on with its own state
