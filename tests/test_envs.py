"""Tests every registered env passes: API conformance, determinism, bad input, pickling,
divergence, rendering, and the book's baseline solving the task."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import inertial_gym.envs
import inertial_gym.envs.tracking
from inertial_gym.controllers import make_baseline
from inertial_gym.envs.base import draw_uniform, draw_uniforms
from inertial_gym.envs.targets import TargetTrack
from inertial_gym.models.frames import flip_rotation, flip_vector, quat_to_matrix

ENV_IDS = list(inertial_gym.envs.ENV_IDS)
INFO_KEYS = set(inertial_gym.envs.tracking.INFO_KEYS)


@pytest.fixture(params=ENV_IDS)
def env_id(request):
    return request.param


def _rollout(env, seed, n_steps, actions_seed=0):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(actions_seed)
    trace = [obs]
    for _ in range(n_steps):
        action = rng.uniform(-1, 1, env.action_space.shape)
        obs, reward, terminated, truncated, _ = env.step(action)
        trace.append(np.append(obs, reward))
        if terminated or truncated:
            break
    return trace


def test_gymnasium_env_checker(env_id):
    # Built without gym.make: with a spec, check_env would also open render_mode="human", which
    # needs a display; here it checks the offscreen mode (test_rendering covers depth too).
    env_class = gym.envs.registration.load_env_creator(gym.spec(env_id).entry_point)
    env = env_class(render_mode="rgb_array", width=64, height=48)
    with pytest.warns(UserWarning, match="alternative render modes"):
        check_env(env)
    env.close()


def test_human_rendering_without_display_is_a_clear_error(env_id, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(RuntimeError, match="no display"):
        gym.make(env_id, render_mode="human")


def test_sb3_env_checker(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id)
    sb3_check_env(env, warn=True)


def test_seeded_runs_are_bit_identical(env_id):
    a = _rollout(gym.make(env_id), seed=123, n_steps=60)
    b = _rollout(gym.make(env_id), seed=123, n_steps=60)
    c = _rollout(gym.make(env_id), seed=124, n_steps=60)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[0], c[0])


def test_reset_info_and_spaces(env_id):
    env = gym.make(env_id)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert INFO_KEYS <= set(info)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert INFO_KEYS <= set(info)


@pytest.mark.parametrize("bad", ["nan", "inf", "short", "long", "matrix"])
def test_bad_actions_raise_and_leave_state(env_id, bad):
    env = gym.make(env_id)
    env.reset(seed=0)
    inner = env.unwrapped
    n = env.action_space.shape[0]
    action = {
        "nan": np.full(n, np.nan),
        "inf": np.r_[np.inf, np.zeros(n - 1)],
        "short": np.zeros(n - 1),
        "long": np.zeros(n + 1),
        "matrix": np.zeros((1, n)),
    }[bad]
    before = (inner.data.qpos.copy(), inner.data.qvel.copy(), inner.data.time)
    with pytest.raises(ValueError, match="actions must"):
        env.step(action)
    assert np.array_equal(inner.data.qpos, before[0]) and np.array_equal(inner.data.qvel, before[1])
    assert inner.data.time == before[2]
    env.step(np.zeros(n))  # the env still works


def test_out_of_range_actions_are_clipped(env_id):
    a, b = gym.make(env_id), gym.make(env_id)
    a.reset(seed=5)
    b.reset(seed=5)
    n = a.action_space.shape[0]
    obs_a = a.step(np.full(n, 7.0))[0]
    obs_b = b.step(np.ones(n))[0]
    assert np.array_equal(obs_a, obs_b)


def test_unknown_options_and_arguments(env_id):
    env = gym.make(env_id)
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(seed=0, options={"gravity": 0})
    with pytest.raises(ValueError, match="unknown scenario"):
        env.reset(seed=0, options={"scenario": "moon"})
    with pytest.raises(ValueError, match="unknown scenario"):
        gym.make(env_id, scenario="moon")
    with pytest.raises(TypeError, match="unknown arguments"):
        gym.make(env_id, colour="red")
    with pytest.raises(ValueError, match="unknown camera"):
        gym.make(env_id, camera_name="nope")
    with pytest.raises(ValueError, match="unknown reward weights"):
        gym.make(env_id, reward_weights={"speed": 1.0})
    obs, _ = env.reset(seed=0, options={"scenario": "book"})
    assert env.observation_space.contains(obs)


def test_pickle_round_trip(env_id):
    env = gym.make(env_id)
    clone = pickle.loads(pickle.dumps(env))
    a = _rollout(env, seed=9, n_steps=20)
    b = _rollout(clone, seed=9, n_steps=20)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


@pytest.mark.slow
def test_subproc_vec_env(env_id):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    # "module:id" makes gym.make import inertial_gym.envs in the fresh worker processes.
    venv = make_vec_env(f"inertial_gym.envs:{env_id}", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv)
    try:
        obs = venv.reset()
        policy = make_baseline(gym.make(env_id))
        for _ in range(5):
            obs, rewards, dones, infos = venv.step(policy.predict(obs)[0])
        assert obs.shape == (2, *venv.observation_space.shape) and np.all(np.isfinite(rewards))
    finally:
        venv.close()


def test_diverging_physics_ends_episode_and_reset_is_clean(env_id, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its warning to ./MUJOCO_LOG.TXT
    env = gym.make(env_id)
    env.reset(seed=0)
    env.unwrapped.data.qvel[:] = 1e12  # beyond MuJoCo's mjMAXVAL: it flags and resets the state
    obs, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
    assert terminated and info["diverged"] and np.all(np.isfinite(obs))
    obs, info = env.reset(seed=0)
    assert not info["diverged"] and np.all(np.isfinite(obs))
    _, _, terminated, _, info = env.step(np.zeros(env.action_space.shape))
    assert not info["diverged"] and not terminated


def test_rendering(env_id):
    env = gym.make(env_id, render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 5  # a scene, not a blank buffer
    env.close()
    depth = gym.make(env_id, render_mode="depth_array", width=160, height=120)
    depth.reset(seed=0)
    assert depth.render().shape == (120, 160)
    depth.close()


def test_rendered_frames_show_the_observed_target(env_id):
    """A step does not move the target marker; a frame moves it first to `target()`, the pose
    the last observation compared the state with (book frames; the marker is MuJoCo's)."""
    env = gym.make(env_id, render_mode="rgb_array", width=32, height=24)
    env.reset(seed=1)
    u = env.unwrapped
    for _ in range(5):
        env.step(np.zeros(env.action_space.shape))
    env.render()
    marker = u.model.body("target").mocapid[0]
    np.testing.assert_allclose(flip_vector(u.data.mocap_pos[marker]), u.target().p, atol=1e-12)
    R = flip_rotation(quat_to_matrix(u.data.mocap_quat[marker]))
    np.testing.assert_allclose(R, u.target().R, atol=1e-12)
    env.close()


@pytest.mark.slow
def test_baseline_solves_default_task(env_id):
    """The book's controller reaches the target on random starts (all seeds, no crash)."""
    env = gym.make(env_id)
    policy = make_baseline(env)
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
            done = terminated or truncated
        assert truncated and not terminated, info
        assert info["is_success"], info


def test_baseline_book_scenario(env_id):
    """The baseline brings the book's setting's pose error (m + rad) down by 10x or more; the sum
    serves vehicles whose task is mostly a position (quadrotor) or an attitude (parallelepiped)."""
    env = gym.make(env_id, scenario="book")
    policy = make_baseline(env)
    obs, info = env.reset(seed=0)
    errors = []
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        errors.append(info["position_error"] + info["attitude_error"])
        done = terminated or truncated
    assert not terminated
    assert errors[-1] < 0.1 * errors[0]


@pytest.mark.slow
def test_sb3_ppo_trains(env_id):
    from stable_baselines3 import PPO

    env = gym.make(env_id)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=128)
    action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
    assert env.action_space.contains(action)


def test_a_mistyped_keyword_is_refused_with_the_nearest_name():
    """An unknown constructor keyword is a TypeError naming it, with the nearest known one."""
    with pytest.raises(TypeError, match=r"unknown arguments \['wnd'\] .*did you mean 'wind'\?"):
        gym.make("inertial_gym/Quadrotor-v2", wnd={"speed": 1.0})
    with pytest.raises(TypeError, match=r"unknown arguments \['zzz'\]") as refused:
        gym.make("inertial_gym/Quadrotor-v2", zzz=1)
    assert "did you mean" not in str(refused.value)  # nothing near it


def test_sane_state_decides_one_world_as_a_batch():
    """The one-world path of `sane_state` (Python floats) and the batch path agree on finite,
    out-of-bound, NaN, infinite and overflowing speeds and on a non-finite position."""
    from inertial_gym.envs.tracking import sane_state

    qpos = np.zeros(7)
    speeds = [
        [0, 0, 0, 0, 0, np.nan],
        [np.inf, 0, 0, 0, 0, 0],
        [0, 0, -np.inf, 0, 0, 0],
        [0, 0, -2e3, 0, 0, 0],
        [0, 0, 999, 0, 0, -999],
        [1e308, 1e308, 0, 0, 0, 0],
        [0.0] * 6,
    ]
    for v in speeds:
        v = np.array(v, dtype=float)
        assert sane_state(qpos, v, 1e3) == bool(sane_state(qpos[None], v[None], 1e3)[0]), v
    assert not sane_state(np.r_[np.nan, np.zeros(6)], np.zeros(6), 1e3)
    assert [sane_state(qpos, np.array(v, dtype=float), 1e3) for v in speeds] == [
        False,
        False,
        False,
        False,
        True,
        False,
        True,
    ]


def test_draw_uniform_is_the_generators_own_uniform_calls_bit_for_bit():
    """`draw_uniform` (one `random(k)` call) gives what k calls of `rng.uniform(low, high)`
    give, and leaves the generator where they leave it: episode draws made with it are the
    draws made before it, bit for bit (the committed results' episodes)."""
    bounds = [(-2, 2), (1.5, 3.5), (-np.pi, np.pi), (0, 2 * np.pi), (0, 1), (-0.05, 0.05)] * 5
    bounds += [(-1e-3, 1e-3), (0.8, 1.2), (-7.25, 0.5)]
    for seed in range(300):
        a, b = np.random.default_rng(seed), np.random.default_rng(seed)
        one_by_one = np.array([a.uniform(low, high) for low, high in bounds])
        np.testing.assert_array_equal(draw_uniform(b, bounds), one_by_one)
        assert a.random() == b.random()
    # `draw_uniforms`: row i is `draw_uniform` of generator i, each left where it leaves it
    rngs = [np.random.default_rng(seed) for seed in range(7)]
    alone = [np.random.default_rng(seed) for seed in range(7)]
    rows = draw_uniforms(rngs, bounds)
    np.testing.assert_array_equal(rows, [draw_uniform(rng, bounds) for rng in alone])
    assert [rng.random() for rng in rngs] == [rng.random() for rng in alone]


@pytest.mark.parametrize("scenario", ["default", "book"])
def test_episodes_drawn_together_are_each_worlds_own_draws(env_id, scenario):
    """`draw_episodes` of W worlds at once (the batched env's resets; a vehicle's
    `_sample_tasks` may transform their draws on arrays) gives each world what `draw_episode`
    draws from its generator alone (a batch of one, the single env's reset), bit for bit: the
    start, the target's track rows, the plant, and the generator left at the same place."""
    env = gym.make(env_id, scenario=scenario, mismatch={"mass": (0.8, 1.2)}).unwrapped
    seeds = range(7)
    draws = env.draw_episodes(scenario, [np.random.default_rng(s) for s in seeds])
    alone = [np.random.default_rng(s) for s in seeds]
    for j, rng in enumerate(alone):
        one = env.draw_episode(scenario, rng)
        for together, single in zip(draws.starts, one.start, strict=True):
            np.testing.assert_array_equal(together[j], single)
        tracks = [TargetTrack(t, 0.01, 2) for t in (draws.targets[j], one.target)]
        np.testing.assert_array_equal(tracks[0].rows, tracks[1].rows)
        assert draws.plants[j] == one.plant
        assert draws.task_rng_states[j] == one.task_rng_state
    # the generators given to the batch were left where each world's own draw left its own
    batch_rngs = [np.random.default_rng(s) for s in seeds]
    env.draw_episodes(scenario, batch_rngs)
    assert [r.random() for r in batch_rngs] == [r.random() for r in alone]
