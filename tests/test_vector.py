"""The native batched envs behave as N single envs in Gymnasium's SyncVectorEnv.

Same seeds and actions: the physics states are bit-identical (the CPU backend runs mj_step
itself on states the env keeps; warm start off, see `models.mjcf.vehicle_spec`), terminations,
truncations and auto-resets are equal, and observations and rewards agree to 1e-10. They
differ at all only because the single env keeps scalar fast paths (MuJoCo's quaternion routine,
math.sqrt) where the batch runs numpy: a few ulps of values below ~1e3, i.e. < 1e-12; 1e-10
leaves room and still catches any real difference (a stale target, a wrong frame: >= 1e-3).
"""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import inertial_gym.envs  # noqa: F401  (registers the envs)
from inertial_gym import evaluation
from inertial_gym.controllers import make_baseline
from inertial_gym.envs import ENV_IDS
from inertial_gym.envs.conformance import (
    batched_and_single,
    run_side_by_side,
)
from inertial_gym.envs.physics import state_slices
from inertial_gym.envs.tracking import REWARD_TERMS
from inertial_gym.envs.vector import INFO_KEYS, InertialVectorEnv


@pytest.mark.slow
@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_batched_env_is_n_single_envs(env_id):
    """Random actions, short time limit: episodes end by crash, arena and truncation, and the
    worlds auto-reset (NEXT_STEP, SyncVectorEnv's default) with their own generators."""
    batched, sync = batched_and_single(env_id, 3, max_episode_steps=40)
    assert isinstance(batched.unwrapped, InertialVectorEnv)
    assert batched.single_observation_space == sync.single_observation_space
    assert batched.single_action_space == sync.single_action_space
    assert batched.observation_space == sync.observation_space
    assert batched.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    ended = run_side_by_side(batched, sync, steps=130, seed=7, scale=0.5)
    assert ended >= 6  # at least two episodes per world ended and were reset


def test_same_step_autoreset_and_mismatch_per_world():
    """SAME_STEP (what SB3 needs): final_obs/final_info as SyncVectorEnv's; each world draws
    its own plant (a model per world in the backend) and still matches bit for bit."""
    mismatch = {"mass": (0.7, 1.3), "actuator_gain": (0.8, 1.2), "drag": (0.5, 1.5)}
    batched, sync = batched_and_single(
        "inertial_gym/Torpedo-v0",
        3,
        AutoresetMode.SAME_STEP,
        max_episode_steps=25,
        mismatch=mismatch,
    )
    ended = run_side_by_side(batched, sync, steps=60, seed=2, scale=1.0)
    assert ended >= 6
    plants = batched.unwrapped.plants
    assert len({p["mass"] for p in plants}) == 3  # three different plants
    for plant, env in zip(plants, sync.envs, strict=True):
        assert plant == pytest.approx(env.unwrapped.plant, rel=0, abs=0)


def test_bad_input_is_refused_and_changes_nothing():
    envs = gym.make_vec(
        "inertial_gym/Quadrotor-v0", num_envs=4, vectorization_mode="vector_entry_point"
    )
    envs.reset(seed=0)
    state = envs.unwrapped._state.copy()
    actions = np.zeros((4, 4))
    actions[2, 1] = np.nan
    with pytest.raises(ValueError, match=r"finite.*worlds \[2\]"):
        envs.step(actions)
    with pytest.raises(ValueError, match="shape"):
        envs.step(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="unknown reset options"):
        envs.reset(options={"difficulty": 3})
    with pytest.raises(ValueError, match="reset_mask"):
        envs.reset(options={"reset_mask": np.ones(3, dtype=bool)})
    np.testing.assert_array_equal(envs.unwrapped._state, state)
    with pytest.raises(ValueError, match="unknown backend"):
        gym.make_vec(
            "inertial_gym/Quadrotor-v0",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            backend="tpu",
        )
    with pytest.raises(ValueError, match="num_envs"):
        gym.make_vec(
            "inertial_gym/Quadrotor-v0", num_envs=0, vectorization_mode="vector_entry_point"
        )


@pytest.mark.parametrize("n", [3, 1])  # N = 1: the one-world branch (`_step_worlds`)
def test_diverged_world_ends_with_a_flag_and_resets_clean(n):
    envs = gym.make_vec(
        "inertial_gym/Hexarotor-v0", num_envs=n, vectorization_mode="vector_entry_point"
    )
    obs0, _ = envs.reset(seed=1)
    u = envs.unwrapped
    qvel = state_slices(u.sampler.model)["qvel"]
    blown = n // 2
    u._state[blown, qvel] = 1e6  # a blown-up world
    last_obs = u._obs[blown].copy()
    only_blown = [i == blown for i in range(n)]
    obs, reward, terminated, truncated, info = envs.step(np.zeros((n, 6)))
    assert terminated.tolist() == only_blown and info["diverged"].tolist() == only_blown
    assert not info["crashed"].any() and not info["out_of_arena"].any()
    np.testing.assert_array_equal(obs[blown], last_obs)  # the last sane observation
    assert reward[blown] == 0.0
    assert all(info["reward_terms"][key][blown] == 0.0 for key in REWARD_TERMS)
    obs, reward, terminated, truncated, info = envs.step(np.zeros((n, 6)))
    assert not terminated.any() and info["time"][blown] == 0.0  # the world was reset, cleanly
    assert np.isfinite(u._state).all()
    assert "plant" in info and info["_plant"].tolist() == only_blown


@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_a_batch_of_one_is_the_single_env(env_id):
    """N = 1 steps its world through the one-world branch of every formula (`_step_worlds`,
    the single env's): the same physics states bit for bit, observations, rewards and infos,
    through crashes, arena exits, truncations and auto-resets."""
    batched, sync = batched_and_single(env_id, 1, max_episode_steps=40)
    ended = run_side_by_side(batched, sync, steps=130, seed=7, scale=0.5)
    assert ended >= 3  # 130 steps of at most 40 each


@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_a_few_worlds_resetting_while_the_rest_step(env_id):
    """When at most 1/64 of the worlds are being reset (NEXT_STEP), the batched env steps all
    of them and drops those few's results (`step`): the others' steps and the reset worlds'
    new episodes are still the single envs', bit for bit. Eight of 64 worlds start a step
    apart, so their time limits end them one at a time."""
    n, ends = 64, []
    batched, sync = batched_and_single(env_id, n, max_episode_steps=12)
    run_side_by_side(batched, sync, steps=30, seed=3, scale=0.5, ends=ends, stagger=8)
    assert sum(0 < k <= n // 64 for k in ends) >= 7, ends  # the next steps reset these few
    assert any(k > n // 64 for k in ends), ends  # and these many (the other worlds)


def test_reset_mask_resets_only_the_marked_worlds():
    envs = gym.make_vec(
        "inertial_gym/Quadrotor-v0", num_envs=3, vectorization_mode="vector_entry_point"
    )
    envs.reset(seed=5)
    for _ in range(3):
        envs.step(np.zeros((3, 4)))
    before = envs.unwrapped._state.copy()
    _, info = envs.reset(options={"reset_mask": np.array([False, True, False])})
    after = envs.unwrapped._state
    np.testing.assert_array_equal(after[[0, 2]], before[[0, 2]])
    assert after[1, 0] == 0.0 and before[1, 0] > 0  # time back to 0
    assert info["_time"].tolist() == [False, True, False]


@pytest.mark.parametrize(
    "n, kwargs",
    [
        (1, {}),  # the one-world branch
        (3, {}),
        (3, {"autoreset_mode": AutoresetMode.SAME_STEP}),
        (3, {"observation_delay": 2, "wind": {"speed": 1.0, "direction": 0.0}}),  # worlds apart
    ],
)
def test_an_observation_returned_is_never_written_again(n, kwargs):
    """`step` and `reset` return the env's own observation array, not a copy (`_returned_obs`):
    nothing the env does afterwards may write into it: steps over every world or over some
    (NEXT_STEP resets, perturbations), resets of some worlds, `call_world`."""
    envs = gym.make_vec(
        "inertial_gym/Quadrotor-v2",
        num_envs=n,
        vectorization_mode="vector_entry_point",
        max_episode_steps=4,
        **kwargs,
    )
    rng = np.random.default_rng(0)
    obs, _ = envs.reset(seed=1)
    kept = [(obs, obs.copy())]
    for k in range(12):
        obs = envs.step(rng.uniform(-1, 1, envs.action_space.shape))[0]
        kept.append((obs, obs.copy()))
        if k == 5:
            mask = np.zeros(n, dtype=bool)
            mask[-1] = True
            obs = envs.reset(options={"reset_mask": mask})[0]
            kept.append((obs, obs.copy()))
        if k == 8:
            envs.unwrapped.call_world("observation", [0])
    assert len({id(array) for array, _ in kept}) == len(kept)  # each a new array
    for array, copied in kept:
        np.testing.assert_array_equal(array, copied)


@pytest.mark.slow
def test_baseline_on_1000_worlds_at_once():
    """The quadrotor's baseline flies 1000 worlds at once from their (N, 33) observations: in
    7 s the random start offsets (up to 2 m per axis, median error ~2 m) shrink below the
    0.1 m success radius in 99 % of the worlds (its (s + 1)^2 position loop settles in ~6 s)."""
    n = 1000
    envs = gym.make_vec(
        "inertial_gym/Quadrotor-v0", num_envs=n, vectorization_mode="vector_entry_point"
    )
    baseline = make_baseline(envs)
    obs, info = envs.reset(seed=0)
    start_error = info["position_error"].copy()
    start_attitude = info["attitude_error"].copy()
    ended = np.zeros(n, dtype=bool)
    for _ in range(350):  # 7 s
        actions, _ = baseline.predict(obs)
        obs, _, terminated, truncated, info = envs.step(actions)
        ended |= terminated | truncated
    assert not ended.any()  # no crash, no divergence in 1000 worlds
    assert np.median(start_error) > 1.0
    assert np.percentile(info["position_error"], 99) < 0.1  # within the success radius
    assert np.median(info["attitude_error"]) < 0.5 * np.median(start_attitude)


def test_sb3_adapter_trains_and_reports_episode_ends():
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import VecMonitor

    from inertial_gym.envs.sb3 import SB3VecEnv, make_sb3_vec_env

    venv = make_sb3_vec_env("inertial_gym/Quadrotor-v0", 8, max_episode_steps=20)
    assert isinstance(venv, SB3VecEnv)
    venv.seed(3)
    obs = venv.reset()
    assert obs.shape == (8, 33) and obs.dtype == venv.observation_space.dtype == np.float64
    for _ in range(20):
        obs, rewards, dones, infos = venv.step(np.zeros((8, 4), dtype=np.float32))
    assert dones.all()  # the time limit, same step for all
    for info in infos:
        assert info["TimeLimit.truncated"] or info["crashed"]
        assert info["terminal_observation"].shape == (33,)
        assert set(INFO_KEYS) <= set(info)
    assert np.abs(obs - np.stack([i["terminal_observation"] for i in infos])).max() > 0  # reset
    model = sb3.PPO("MlpPolicy", VecMonitor(venv), n_steps=32, batch_size=64, n_epochs=1)
    model.learn(512)
    assert len(model.ep_info_buffer) >= 8  # VecMonitor saw the episodes end


@pytest.mark.slow
def test_batched_episodes_are_the_single_env_episodes():
    """inertial_gym.evaluation.run_episodes_batched (run_baseline.py --batched) gives each seed's
    episode as run_episode does one by one: the same metrics, successes and ends."""
    env = gym.make("inertial_gym/Quadrotor-v0")
    baseline = make_baseline(env)
    seeds = [3, 4, 5]
    one_by_one = [evaluation.run_episode(env, baseline, seed) for seed in seeds]
    at_once = evaluation.run_episodes_batched("inertial_gym/Quadrotor-v0", baseline, seeds)
    assert [r["success"] for r in at_once] == [True, True, True]
    for a, b in zip(at_once, one_by_one, strict=True):
        assert a.keys() == b.keys()
        for key, value in b.items():
            if isinstance(value, float):
                assert a[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
            else:
                assert a[key] == value, key


def test_render_shows_world_zero_with_its_target():
    envs = gym.make_vec(
        "inertial_gym/Quadrotor-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        render_mode="rgb_array",
        width=64,
        height=48,
    )
    envs.reset(seed=0)
    envs.step(np.zeros((2, 4)))
    frame = envs.render()
    assert frame.shape == (48, 64, 3) and frame.std() > 0
    sampler = envs.unwrapped.sampler
    target = sampler.model.body("target").mocapid[0]
    shown = sampler.data.mocap_pos[target].copy()
    world0 = envs.unwrapped.call_world("target", [0])[0].p * np.array([1.0, -1.0, -1.0])  # T p
    np.testing.assert_allclose(shown, world0)
    envs.close()


# -- issue 23: the time limit, copies, a baseline's state per world ---------------------------
def _make_vec(env_id: str = "inertial_gym/Quadrotor-v2", n: int = 2, **kwargs):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)


@pytest.mark.parametrize(
    "value, error", [(0, ValueError), (-5, ValueError), (2.5, TypeError), ("10", TypeError)]
)
def test_a_bad_time_limit_is_refused_at_construction_as_gym_make_refuses_it(value, error):
    """`max_episode_steps` as `gymnasium.make` (its TimeLimit) takes it: an error of the same
    class at construction, naming it, through `make_vec` and the class alike."""
    with pytest.raises(error):
        gym.make("inertial_gym/Quadrotor-v2", max_episode_steps=value)
    with pytest.raises(error, match="max_episode_steps"):
        _make_vec(max_episode_steps=value)
    vector_class = type(_make_vec().unwrapped)
    with pytest.raises(error, match="max_episode_steps"):
        vector_class(2, max_episode_steps=value)
    with pytest.raises(TypeError, match="max_episode_steps"):  # stricter than TimeLimit
        vector_class(2, max_episode_steps=True)


@pytest.mark.parametrize("value, limit", [(3, 3), (np.int64(3), 3), (-1, None), (None, None)])
def test_a_good_time_limit_truncates_as_gym_makes_does(value, limit):
    """A positive int truncates at that step, as gym.make's TimeLimit; -1 (gym.make's "no
    limit") and None never truncate; without the keyword make_vec passes the registration's."""
    assert (
        _make_vec().unwrapped.max_episode_steps
        == gym.spec("inertial_gym/Quadrotor-v2").max_episode_steps
    )
    envs = _make_vec(max_episode_steps=value)
    assert envs.unwrapped.max_episode_steps == limit
    envs.reset(seed=0)
    for step in range(1, 6):
        *_, truncated, _ = envs.step(np.zeros((2, 4)))
        assert truncated.all() == (step == limit), step


def test_a_batched_env_refuses_to_be_copied_or_pickled():
    """Its backend cannot be copied: a TypeError that says so, not a shallow copy that shares
    the worlds' arrays (copy.copy did) nor MuJoCo's "cannot pickle 'Batch'"."""
    envs = _make_vec()
    envs.reset(seed=0)
    for copier in (copy.copy, copy.deepcopy, pickle.dumps):
        with pytest.raises(TypeError, match=r"cannot be copied or pickled.*same seed"):
            copier(envs)


def test_a_non_finite_observation_holds_its_worlds_integral():
    """The integral baseline on 3 worlds, world 1's observation NaN for one step: world 1's
    integral stays as it was (not NaN for the rest of its episode), the others integrate as
    if alone."""
    envs = _make_vec(n=3, mismatch={"mass": 1.2})
    policy = make_baseline(envs, integral=True)
    obs, _ = envs.reset(seed=0)
    state, start = None, np.ones(3, dtype=bool)
    for _ in range(5):
        action, state = policy.predict(obs, state=state, episode_start=start)
        obs, *_ = envs.step(action)
        start = np.zeros(3, dtype=bool)
    assert np.abs(state).max() > 0
    bad = obs.copy()
    bad[1, 0] = np.nan
    action, after = policy.predict(bad, state=state, episode_start=start)
    assert np.isnan(action[1]).any() and np.isfinite(action[[0, 2]]).all()
    np.testing.assert_array_equal(after[1], state[1])
    _, alone = policy.predict(obs[[0, 2]], state=state[[0, 2]], episode_start=start[[0, 2]])
    np.testing.assert_array_equal(after[[0, 2]], alone)


def test_a_wrong_length_episode_start_is_a_clear_value_error():
    envs = _make_vec(n=3)
    policy = make_baseline(envs, integral=True)
    obs, _ = envs.reset(seed=0)
    state = np.zeros((3, policy.state_size()))
    with pytest.raises(ValueError, match=r"episode_start must be one flag, or one per obs.*\(2,\)"):
        policy.predict(obs, state=state, episode_start=np.array([True, False]))
    for flags in (True, [False], np.zeros(3, dtype=bool)):  # one for all, or one per world
        assert policy.predict(obs, state=state, episode_start=flags)[1].shape == state.shape
