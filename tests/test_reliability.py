"""The defects fuzzing found (issue "Defects found by fuzzing"), each reproducer a test.

D1 per-world plants cost what differs; D2 a divergence in an episode's first MuJoCo step is seen
by the batched env; D3 a forked child steps; D4/D5 the SB3 adapter answers per world, as a
DummyVecEnv of single envs; D6 a copy in mid-episode carries the episode over; D7 bad arguments
get ValueError/TypeError at construction, and bad seeds before any world changes.
"""

from __future__ import annotations

import copy
import multiprocessing
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded

import inertial_gym.envs  # noqa: F401  (registers the env ids)
from inertial_gym.envs import ENV_IDS

IDS = sorted(ENV_IDS)
VEC = {"vectorization_mode": "vector_entry_point"}


def _rss_mb() -> float:
    with open("/proc/self/status") as status:
        line = next(line for line in status if line.startswith("VmRSS"))
    return int(line.split()[1]) / 1024


# -- D1 ----------------------------------------------------------------------------------------
def test_per_world_plants_cost_what_differs():
    """256 quadrotors with drawn masses: each world's model holds its own mass (mj_setConst's
    derived subtree mass too), and the process grows by far less than one scene's 5.5 MB of
    textures per world (the defect: 2.2 GB; the bound, 64 MB, is 35x below it and 3x above the
    nominal env's own growth of about 20 MB)."""
    before = _rss_mb()
    envs = gym.make_vec(
        "inertial_gym/Quadrotor-v1", num_envs=256, mismatch={"mass": (0.8, 1.2)}, **VEC
    )
    envs.reset(seed=0)
    envs.reset(seed=1)
    envs.step(np.zeros((256, 4)))  # derived constants are set before a world's next step
    assert _rss_mb() - before < 64
    u = envs.unwrapped
    body = u.sampler.model.body("vehicle").id
    nominal = u.sampler._nominal_plant["mass"]
    for world in (0, 100, 255):
        model = u.backend._batch.get_model(world)
        assert model.body_mass[body] == nominal * u.plants[world]["mass"]
        assert model.body_subtreemass[body] == model.body_mass[body]
    envs.close()


# -- D2 ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", IDS)
def test_divergence_in_the_first_mujoco_step_is_seen(env_id):
    """A plant that blows up at once: MuJoCo resets the state inside the episode's first
    mj_step (so the clock reads one timestep, as expected); both envs flag it."""
    kw = {"frame_skip": 1, "mismatch": {"mass": 1e-6, "inertia": 1e-6, "actuator_gain": 1e6}}
    single = gym.make(env_id, **kw)
    single.reset(seed=0)
    shape = single.action_space.shape
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, _, terminated, _, info = single.step(np.ones(shape))
    assert info["diverged"] and terminated
    envs = gym.make_vec(env_id, num_envs=2, **kw, **VEC)
    envs.reset(seed=0)
    _, rewards, terminated, _, info = envs.step(np.ones((2, *shape)))
    assert info["diverged"].all() and terminated.all() and (rewards == 0).all()
    obs, _, terminated, _, info = envs.step(np.zeros((2, *shape)))  # NEXT_STEP: reset clean
    assert not terminated.any() and not info["diverged"].any() and np.isfinite(obs).all()
    single.close()
    envs.close()


# -- D3 ----------------------------------------------------------------------------------------
def _step_in_child(envs, actions, queue):
    queue.put(envs.step(actions)[0])


def test_forked_child_steps_as_its_parent():
    """After the thread pool ran, a forked child steps (within 60 s, not a hang) and its step
    is the parent's own next step, bit for bit."""
    envs = gym.make_vec("inertial_gym/Quadrotor-v1", num_envs=64, mismatch={"mass": 1.1}, **VEC)
    envs.reset(seed=0)
    actions = np.full((64, 4), 0.1)
    envs.step(actions)
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    child = context.Process(target=_step_in_child, args=(envs, actions, queue))
    child.start()
    child.join(60)
    hung = child.is_alive()
    if hung:
        child.kill()
    assert not hung and child.exitcode == 0
    np.testing.assert_array_equal(queue.get(timeout=10), envs.step(actions)[0])
    envs.close()


# -- D4, D5 ------------------------------------------------------------------------------------
def test_sb3_adapter_answers_per_world_as_a_dummy_vec_env():
    """The same calls on the adapter and on SB3's DummyVecEnv of single envs (raw envs: a
    Gymnasium wrapper would swallow DummyVecEnv's set_attr) give the same answers."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import DummyVecEnv

    from inertial_gym.envs.quadrotor import QuadrotorEnv
    from inertial_gym.envs.sb3 import make_sb3_vec_env

    kw = {"mismatch": {"mass": (0.5, 1.5)}}
    ours = make_sb3_vec_env(QuadrotorEnv.env_id, 4, max_episode_steps=None, **kw)  # the latest
    dummy = DummyVecEnv([lambda: QuadrotorEnv(**kw)] * 4)
    for venv in (ours, dummy):
        venv.seed(0)
    obs = [venv.reset() for venv in (ours, dummy)]
    # the batched env computes the observations of all worlds at once: equal to a few ulp
    # (the states are bit-identical, tests/test_vector.py), as at every step
    np.testing.assert_allclose(obs[0], obs[1], rtol=0, atol=1e-12)
    assert obs[0].dtype == obs[1].dtype == ours.observation_space.dtype
    assert ours.get_attr("plant") == dummy.get_attr("plant")
    assert len({p["mass"] for p in ours.get_attr("plant")}) == 4
    assert ours.get_attr("plant", indices=[2]) == dummy.get_attr("plant", indices=[2])

    weights = dict(ours.get_attr("reward_weights")[0])
    weights["alive"] += 100
    zeros = np.zeros((4, 4), np.float32)
    for venv in (ours, dummy):
        venv.set_attr("reward_weights", weights, indices=[1, 3])
        venv.set_attr("max_distance_m", 1e-3, indices=[0])
    steps = [venv.step(zeros) for venv in (ours, dummy)]
    np.testing.assert_array_equal(steps[0][1], steps[1][1])  # rewards: +100 on worlds 1, 3
    assert steps[0][1][1] > 100 > steps[0][1][0]
    np.testing.assert_array_equal(steps[0][2], steps[1][2])  # only world 0 is out of its arena
    assert steps[0][2].tolist() == [True, False, False, False]
    assert ours.get_attr("max_distance_m") == dummy.get_attr("max_distance_m")

    a, b = (venv.env_method("rigid_state", indices=[1, 2]) for venv in (ours, dummy))
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.p, y.p)
        np.testing.assert_array_equal(x.R, y.R)

    for venv in (ours, dummy):
        venv.set_options([{}, {"scenario": "book"}, {}, {}])
        venv.seed(7)
    obs = [venv.reset() for venv in (ours, dummy)]
    # the batched env computes the observations of all worlds at once: equal to a few ulp
    # (the states are bit-identical, tests/test_vector.py), as at every step
    np.testing.assert_allclose(obs[0], obs[1], rtol=0, atol=1e-12)
    assert ours.get_attr("scenario") == ["default"] * 4  # the option held for one reset

    with pytest.raises(ValueError, match="shared by all worlds"):
        ours.set_attr("scenario", "book", indices=[0])
    with pytest.raises(AttributeError, match="fixed at construction"):
        ours.set_attr("frame_skip", 3)
    with pytest.raises(ValueError, match="max_distance_m"):
        ours.set_attr("max_distance_m", float("nan"))
    ours.close()
    dummy.close()


# -- D6 ----------------------------------------------------------------------------------------
COPIES = {"deepcopy": copy.deepcopy, "pickle": lambda env: pickle.loads(pickle.dumps(env))}


@pytest.mark.parametrize("how", sorted(COPIES))
@pytest.mark.parametrize("env_id", IDS)
def test_copy_in_mid_episode_carries_the_episode_over(env_id, how):
    """A copy after 60 steps steps as the original does, bit for bit (observation, reward,
    ends), and its next reset is the original's too (the generator came along)."""
    env = gym.make(env_id, mismatch={"mass": (0.8, 1.2)})
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(60):
        env.step(rng.uniform(-0.3, 0.3, env.action_space.shape))
    clone = COPIES[how](env)
    assert clone.unwrapped.data.time == env.unwrapped.data.time
    for action in rng.uniform(-0.3, 0.3, (30, *env.action_space.shape)):
        a, b = env.step(action), clone.step(action)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]
        if a[2] or a[3]:
            break
    np.testing.assert_array_equal(env.reset()[0], clone.reset()[0])
    env.close()
    clone.close()


def test_step_before_reset_is_gymnasiums_error():
    raw = gym.make("inertial_gym/Quadrotor-v1").unwrapped
    with pytest.raises(ResetNeeded):
        raw.step(np.zeros(4))
    clone = copy.deepcopy(raw)  # a copy before any reset needs one too
    with pytest.raises(ResetNeeded):
        clone.step(np.zeros(4))
    raw.close()


# -- D7 ----------------------------------------------------------------------------------------
BAD_ARGUMENTS = [
    ({"frame_skip": 0}, ValueError, "frame_skip"),
    ({"frame_skip": -1}, ValueError, "frame_skip"),
    ({"frame_skip": 1.5}, TypeError, "frame_skip"),
    ({"frame_skip": True}, TypeError, "frame_skip"),
    ({"camera_name": 3}, TypeError, "camera_name"),
    ({"params": 3}, TypeError, "params"),
    ({"reward_weights": {"alive": "x"}}, TypeError, "alive"),
    ({"reward_weights": {"alive": float("nan")}}, ValueError, "alive"),
    ({"reward_weights": [1.0]}, TypeError, "reward_weights"),
    ({"success_position_m": -1}, ValueError, "success_position_m"),
    ({"success_attitude_rad": 0.0}, ValueError, "success_attitude_rad"),
    ({"max_distance_m": float("nan")}, ValueError, "max_distance_m"),
    ({"max_distance_m": "far"}, TypeError, "max_distance_m"),
    ({"width": 0}, ValueError, "width"),
    ({"render_mode": "video"}, ValueError, "render_mode"),
    ({"scenario": 3}, ValueError, "scenario"),
    ({"mismatch": {"mass": "heavy"}}, ValueError, "mass"),
    ({"start_offset_m": -1.0}, ValueError, "start_offset_m"),
]


@pytest.mark.filterwarnings("ignore:.*render_mode='video'")  # Gymnasium's own warning first
@pytest.mark.parametrize("env_id", IDS)
def test_bad_arguments_fail_at_construction(env_id):
    for kwargs, error, name in BAD_ARGUMENTS:
        if "start_offset_m" in kwargs and "Parallelepiped-v" in env_id:
            continue  # the free box has no start offset
        with pytest.raises(error, match=name):
            gym.make(env_id, **kwargs)


@pytest.mark.parametrize("env_id", IDS)
def test_complex_actions_are_rejected_without_a_cast(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    qpos = env.unwrapped.data.qpos.copy()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's ComplexWarning would be a silent cast
        with pytest.raises(TypeError, match="real numbers"):
            env.step(np.zeros(env.action_space.shape, dtype=complex))
    np.testing.assert_array_equal(env.unwrapped.data.qpos, qpos)
    env.close()


@pytest.mark.parametrize("seed", [[5, 6, -1], [5, 6], [5, "6", 7], [5, True, 7], -3, 2.5], ids=repr)
def test_bad_batched_seeds_change_no_world(seed):
    envs = gym.make_vec("inertial_gym/Quadrotor-v1", num_envs=3, **VEC)
    envs.reset(seed=0)
    state = envs.unwrapped._state.copy()
    with pytest.raises((ValueError, TypeError), match="seed"):
        envs.reset(seed=seed)
    np.testing.assert_array_equal(envs.unwrapped._state, state)
    envs.close()
