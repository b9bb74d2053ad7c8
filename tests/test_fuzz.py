"""Property-based fuzzing of every env: constructor arguments, actions, determinism, batched seeds.

Two Hypothesis profiles, chosen with the environment variable ``INERTIAL_GYM_FUZZ``: "ci" (the
default: a few examples per test, derandomized so CI is reproducible, a few seconds in all) and
"dev" (hundreds of examples per test, random, for a developer hunting defects)::

    INERTIAL_GYM_FUZZ=dev python3 -m pytest tests/test_fuzz.py

The profile is applied per test (``@FUZZ``), not loaded globally, so other test modules keep
their own Hypothesis settings.
"""

from __future__ import annotations

import functools
import math
import os
import warnings

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("hypothesis")

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import inertial_gym.envs
from inertial_gym.envs.base import COMMON_ARGUMENTS, MISMATCH_KEYS
from inertial_gym.envs.perturbations import FLOW_KEYS, PUSH_KEYS, SENSOR_GROUPS
from inertial_gym.envs.tracking import DEFAULT_REWARD_WEIGHTS

settings.register_profile(
    "ci",
    max_examples=12,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "dev", max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
FUZZ = settings.get_profile(os.environ.get("INERTIAL_GYM_FUZZ", "ci"))

ENV_IDS = sorted(inertial_gym.envs.ENV_IDS)
BAD = [math.nan, math.inf, -math.inf, "1.0"]  # wrong for every number below

# -- strategies --------------------------------------------------------------------------------
lengths = st.one_of(st.floats(0.01, 100.0), st.sampled_from([0.0, -1.0, *BAD]))
weights = st.one_of(st.floats(-10.0, 10.0), st.sampled_from(BAD))
factors = st.one_of(
    st.floats(0.5, 2.0),
    st.tuples(st.floats(0.5, 1.0), st.floats(1.0, 2.0)),
    st.sampled_from([0.0, -1.0, *BAD, (1.2, 0.8), (1.0,), (0.5, 1.0, 2.0), (0.5, math.nan)]),
)
ARGUMENT_VALUES = {
    "scenario": st.sampled_from(["default", "book", "bogus", ""]),
    "frame_skip": st.one_of(st.integers(-2, 4), st.sampled_from([1.5, 2.0, True, False, "2"])),
    "width": st.integers(-8, 800),
    "height": st.integers(-8, 800),
    "camera_name": st.sampled_from([None, "track", "bogus", "", 0, 1, 99, -1]),
    "reward_weights": st.one_of(
        st.none(),
        st.dictionaries(st.sampled_from([*DEFAULT_REWARD_WEIGHTS, "bogus"]), weights, max_size=3),
    ),
    "success_position_m": lengths,
    "success_attitude_rad": lengths,
    "max_distance_m": lengths,
    "mismatch": st.one_of(
        st.none(),
        st.dictionaries(st.sampled_from([*MISMATCH_KEYS, "bogus"]), factors, max_size=2),
        st.sampled_from([1.2, "mass", [1.2]]),
    ),
    "version": st.sampled_from([None, 0, 1, 2, -1, True, 1.0, "1"]),
}
flows = st.one_of(
    st.none(),
    st.dictionaries(
        st.sampled_from([*FLOW_KEYS, "bogus"]), st.one_of(lengths, factors), max_size=3
    ),
    st.sampled_from([1.0, "wind"]),
)
delays = st.one_of(
    st.none(),
    st.integers(-1, 3),
    st.tuples(st.integers(0, 2), st.integers(0, 3)),
    st.sampled_from([1.5, True, (2, 1), (0, 1, 2), "1"]),
)
sigmas = st.one_of(
    st.none(),
    st.dictionaries(st.sampled_from([*SENSOR_GROUPS, "bogus"]), lengths, max_size=2),
    st.sampled_from([0.1, [0.1]]),
)
ARGUMENT_VALUES |= {
    "wind": flows,
    "current": flows,
    "push": st.one_of(
        st.none(),
        st.dictionaries(st.sampled_from([*PUSH_KEYS, "bogus"]), lengths, max_size=3),
    ),
    "actuator_lag": st.one_of(st.none(), lengths, factors),
    "action_delay": delays,
    "observation_delay": delays,
    "sensor_noise": sigmas,
    "sensor_bias": sigmas,
    "bias_walk": sigmas,
    "imu": st.sampled_from([False, True, None, 1]),
}
# a KeyError here: a new common argument needs its strategy (render_mode="human" needs a display)
CONSTRUCTOR_ARGUMENTS = {
    **{name: ARGUMENT_VALUES[name] for name in COMMON_ARGUMENTS if name != "render_mode"},
    "params": st.sampled_from([None, 0, 3, "params"]),
}

ELEMENTS = {
    "float64": st.one_of(st.floats(-1.0, 1.0), st.floats(width=64)),
    "float32": st.one_of(st.floats(-1.0, 1.0, width=32), st.floats(width=32)),
    "int64": st.integers(-3, 3),
    "bool": st.booleans(),
    "complex128": st.complex_numbers(max_magnitude=2.0),
    "str": st.floats(-2.0, 2.0).map(str),
    "object": st.floats(-2.0, 2.0).map(str),
}


@st.composite
def actions(draw, shape: tuple[int, ...]):
    """An action array (or a list) of the right or a wrong shape, of any dtype and value."""
    (n,) = shape
    shape = draw(st.sampled_from([shape, (), (n - 1,), (n + 1,), (1, n), (n, 1), (0,)]))
    dtype = draw(st.sampled_from([*ELEMENTS, "list"]))
    elements = ELEMENTS["float64" if dtype == "list" else dtype]
    values = draw(st.lists(elements, min_size=math.prod(shape), max_size=math.prod(shape)))
    array = np.array(values, dtype=float if dtype == "list" else dtype).reshape(shape)
    return array.tolist() if dtype == "list" else array


def is_valid_action(action, shape: tuple[int, ...]) -> bool:
    """A finite real action of the right shape; lists are read as float64 arrays."""
    a = np.asarray(action)
    return a.shape == shape and a.dtype.kind in "biuf" and bool(np.isfinite(a).all())


@st.composite
def batched_seeds(draw, n: int):
    """(seed, good): None, an int or a list of n ints/None are good; a negative int, a list with
    a negative, string or float entry, or a list of the wrong length are not."""
    seed = st.integers(0, 2**31 - 1)
    kind = draw(st.sampled_from(["none", "int", "list", "negative", "bad entry", "length"]))
    if kind == "none":
        return None, True
    if kind == "int":
        return draw(seed), True
    if kind == "negative":
        return draw(st.integers(-(2**31), -1)), False
    length = draw(st.sampled_from([0, n + 1, 2 * n + 1])) if kind == "length" else n
    seeds = draw(st.lists(st.one_of(st.none(), seed), min_size=length, max_size=length))
    if kind == "bad entry":
        seeds[draw(st.integers(0, n - 1))] = draw(st.sampled_from([-1, "0", 1.5]))
    return seeds, kind == "list"


# -- helpers -----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def cached():
    """get(key, make): one env per key for the whole module, closed at its end."""
    envs = {}

    def get(key, make):
        if key not in envs:
            envs[key] = make()
        return envs[key]

    yield get
    for env in envs.values():
        env.close()


def snapshot(env) -> list[np.ndarray]:
    u = env.unwrapped
    data = u.data
    fields = (data.qpos, data.qvel, data.time, data.ctrl, data.mocap_pos, u._steps)
    return [np.array(field, copy=True) for field in fields]


def assert_unchanged(before: list[np.ndarray], after: list[np.ndarray]) -> None:
    names = ("qpos", "qvel", "time", "ctrl", "mocap_pos", "_steps")
    changed = [n for n, b, a in zip(names, before, after, strict=True) if not np.array_equal(b, a)]
    assert not changed, f"a rejected action changed {changed}"


def assert_sane(obs, reward=0.0) -> None:
    assert np.isfinite(obs).all(), f"observation not finite: {obs}"
    assert isinstance(reward, float) and math.isfinite(reward), f"reward {reward!r}"


def zero_action(env) -> np.ndarray:
    return np.zeros(env.action_space.shape, env.action_space.dtype)


# -- properties --------------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", ENV_IDS)
@FUZZ
@given(kwargs=st.fixed_dictionaries({}, optional=CONSTRUCTOR_ARGUMENTS))
def test_constructor_rejects_or_works(env_id, kwargs):
    """Bad arguments raise ValueError/TypeError at construction; any env that is built runs."""
    try:
        env = gym.make(env_id, **kwargs)
    except (ValueError, TypeError):
        return
    try:
        obs, _ = env.reset(seed=0)
        assert_sane(obs)
        for _ in range(3):
            obs, reward, terminated, truncated, _ = env.step(zero_action(env))
            assert_sane(obs, reward)
            if terminated or truncated:
                break
    finally:
        env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
@FUZZ
@given(data=st.data())
def test_actions_are_clipped_or_rejected_untouched(env_id, cached, data):
    """A finite real action of the right shape steps; anything else raises and changes nothing."""
    env = cached(env_id, lambda: gym.make(env_id))
    env.reset(seed=0)
    shape = env.action_space.shape
    for action in data.draw(st.lists(actions(shape), min_size=1, max_size=4), label="actions"):
        if is_valid_action(action, shape):
            obs, reward, terminated, truncated, _ = env.step(action)
            assert_sane(obs, reward)
            if terminated or truncated:
                env.reset(seed=0)
            continue
        before = snapshot(env)
        with warnings.catch_warnings():  # a complex action must raise, not warn and cast
            warnings.simplefilter("error", np.exceptions.ComplexWarning)
            with pytest.raises((ValueError, TypeError)):
                env.step(action)
        assert_unchanged(before, snapshot(env))


@FUZZ
@given(env_id=st.sampled_from(ENV_IDS), seed=st.integers(0, 2**32 - 1), data=st.data())
def test_same_seed_same_actions_bit_identical(env_id, seed, data):
    """Two fresh envs, one seed, one action sequence: bit-identical observations and rewards."""
    envs = [gym.make(env_id), gym.make(env_id)]
    try:
        shape = (20, *envs[0].action_space.shape)
        elements = st.floats(-1.5, 1.5, width=32)
        sequence = data.draw(hnp.arrays(np.float32, shape, elements=elements), label="actions")
        scenario = data.draw(st.sampled_from(envs[0].unwrapped.scenarios), label="scenario")
        traces = []
        for env in envs:
            obs, _ = env.reset(seed=seed, options={"scenario": scenario})
            trace = [obs.tobytes()]
            for action in sequence:
                obs, reward, terminated, truncated, _ = env.step(action)
                trace.append((obs.tobytes(), np.float64(reward).tobytes(), terminated, truncated))
                if terminated or truncated:
                    break
            traces.append(trace)
        assert traces[0] == traces[1]
    finally:
        for env in envs:
            env.close()


@FUZZ
@given(env_id=st.sampled_from(ENV_IDS), n=st.integers(1, 4), data=st.data())
def test_batched_seeds_and_actions_rejected_before_any_world_changes(env_id, n, cached, data):
    """Bad seeds and bad actions raise ValueError/TypeError and leave every world as it was."""
    make = functools.partial(
        gym.make_vec, env_id, num_envs=n, vectorization_mode="vector_entry_point"
    )
    envs = cached((env_id, n), make)
    envs.reset(seed=0)
    seed, good = data.draw(batched_seeds(n), label="seed")
    before = envs.unwrapped._state.copy()
    if good:
        obs, _ = envs.reset(seed=seed)
        assert obs.shape == (n, *envs.single_observation_space.shape) and np.isfinite(obs).all()
    else:
        with pytest.raises((ValueError, TypeError)):
            envs.reset(seed=seed)
        assert np.array_equal(envs.unwrapped._state, before), "a bad seed changed a world"
    nu = envs.single_action_space.shape[0]
    shape = data.draw(
        st.sampled_from([(n, nu), (nu,), (n + 1, nu), (n, nu + 1), ()]), label="shape"
    )
    elements = st.one_of(st.floats(-2.0, 2.0), st.sampled_from([math.nan, math.inf]))
    action = data.draw(hnp.arrays(np.float64, shape, elements=elements), label="actions")
    before = envs.unwrapped._state.copy()
    if shape == (n, nu) and np.isfinite(action).all():
        obs, rewards, *_ = envs.step(action)
        assert np.isfinite(obs).all() and np.isfinite(rewards).all()
    else:
        with pytest.raises(ValueError):
            envs.step(action)
        assert np.array_equal(envs.unwrapped._state, before), "a bad action changed a world"


# -- perturbation keywords (issue 23) ------------------------------------------------------------
_perturbations = inertial_gym.envs.perturbations
_MAX_DELAY = _perturbations.MAX_DELAY_STEPS
extreme = st.one_of(
    st.floats(0.0, 5.0),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 1e-17, 1e-300, 5e-324, 1e20, 1e50, 1e51, 1e300, -1.0, math.nan]),
    st.sampled_from(["1", None, True, [1.0], (1.0, 2.0, 3.0)]),
)
extreme_or_range = st.one_of(extreme, st.tuples(extreme, extreme))
extreme_delays = st.one_of(
    st.integers(-1, 4),
    st.sampled_from([_MAX_DELAY, _MAX_DELAY + 1, 10**7, 10**9, 1.5, math.nan, "1", True]),
    st.tuples(st.integers(0, 3), st.sampled_from([2, _MAX_DELAY, _MAX_DELAY + 1, 10**9])),
)


def _keyed(keys) -> st.SearchStrategy:
    return st.one_of(
        st.dictionaries(st.sampled_from([*keys, "bogus"]), extreme_or_range, max_size=4),
        st.sampled_from([None, 1.0, "wind"]),
    )


PERTURBATION_VALUES = {
    "wind": _keyed(FLOW_KEYS),
    "current": _keyed(FLOW_KEYS),
    "push": _keyed(PUSH_KEYS),
    "actuator_lag": extreme_or_range,
    "action_delay": extreme_delays,
    "observation_delay": extreme_delays,
    "sensor_noise": _keyed(SENSOR_GROUPS),
    "sensor_bias": _keyed(SENSOR_GROUPS),
    "bias_walk": _keyed(SENSOR_GROUPS),
    "imu": st.sampled_from([False, True, None, 1]),
}
assert set(PERTURBATION_VALUES) == set(_perturbations.PERTURBATION_ARGUMENTS)


@settings(FUZZ, max_examples=max(30, FUZZ.max_examples))
@given(
    env_id=st.sampled_from(ENV_IDS),
    batched=st.booleans(),
    kwargs=st.fixed_dictionaries({}, optional=PERTURBATION_VALUES),
)
def test_perturbation_keywords_are_refused_by_name_or_step_sanely(env_id, batched, kwargs):
    """Any perturbation keywords, huge, tiny, NaN or of the wrong type: a ValueError/TypeError
    at construction that names one of them, or an env (single or 2 batched worlds) whose 20
    steps give finite observations and rewards (an overwhelmed vehicle ends its episode with
    the divergence flag, and the batched env resets it), with no float64 overflow."""
    make = (
        functools.partial(gym.make_vec, env_id, num_envs=2, vectorization_mode="vector_entry_point")
        if batched
        else functools.partial(gym.make, env_id)
    )
    try:
        env = make(**kwargs)
    except (ValueError, TypeError) as error:
        assert any(name in str(error) for name in kwargs), f"{error} names none of {kwargs}"
        return
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            obs, _ = env.reset(seed=0)
            assert np.isfinite(obs).all()
            action = np.zeros(env.action_space.shape)
            for _ in range(20):
                obs, reward, terminated, truncated, info = env.step(action)
                assert np.isfinite(obs).all() and np.isfinite(reward).all()
                if not batched and (terminated or truncated):
                    break
    finally:
        env.close()


# -- the training command line (issue 23) -------------------------------------------------------
TRAIN_KEYS = (
    "learning_rate", "n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "clip_range",
    "vf_coef", "max_grad_norm", "n_envs", "n_timesteps", "normalize", "critic_warmup",
    "normalize_until", "policy_kwargs", "env_kwargs",
)  # fmt: skip
"""--set keys for which every value of `bad_yaml` is wrong."""
bad_yaml = st.one_of(
    st.sampled_from(["abc", "'1'", "[a]", "[1, 2]", "{x: 1}", ".nan", "-.inf", "yes", "-0.5"]),
    st.integers(max_value=-1).map(str),
    st.floats(max_value=-1e-6, allow_infinity=False).map(repr),
)
bad_settings = st.one_of(
    st.tuples(st.sampled_from(TRAIN_KEYS), bad_yaml),
    st.tuples(
        st.just("env_kwargs"),
        st.sampled_from(
            ["{wnd: 1}", "{imu: 1}", "{action_delay: 1000000000}", "{mismatch: {mass: abc}}",
             "{wind: {speed: -1}}", "{push: 5}", "{scenario: bogus}", "{sensor_noise: [1]}"]
        ),
    ),
    st.tuples(
        st.just("policy_kwargs"),
        st.sampled_from(
            ["{net_arch: abc}", "{net_arch: [-1]}", "{net_arch: [8.5]}", "{net_arch: {pi: 8}}",
             "{activation_fn: relu}", "{log_std_init: abc}", "{ortho_init: 5, foo: 1}"]
        ),
    ),
)  # fmt: skip


@functools.cache
def _train_script():
    from conftest import load_script

    return load_script("train")


@settings(FUZZ, max_examples=max(20, FUZZ.max_examples))
@given(setting=bad_settings, vec_env=st.sampled_from(["batched", "dummy"]))
def test_training_command_line_refuses_bad_values_in_one_line(setting, vec_env):
    """scripts/train.py with a bad --set value, in this process: exit status 2, one line
    `error: ...` on stderr, and no run directory."""
    import contextlib
    import io
    import tempfile
    from pathlib import Path

    pytest.importorskip("stable_baselines3")
    key, value = setting
    budget = ["n_timesteps=64", "n_envs=2", "n_steps=32", "batch_size=32"]
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "run"
        stderr = io.StringIO()
        argv = ["--vec-env", vec_env, "--set", *budget, f"{key}={value}", "--out", str(out)]
        with contextlib.redirect_stderr(stderr), pytest.raises(SystemExit) as exited:
            _train_script().main([*argv, "--no-progress"])
        lines = stderr.getvalue().strip().splitlines()
        assert exited.value.code == 2, lines
        assert len(lines) == 1 and lines[0].startswith("error: "), lines
        assert not out.exists()


POLICY_FILES = ("zip", "vecnormalize.pkl", "yml")
"""The three files of a committed policy that `load_policy` reads."""


@functools.cache
def _quadrotor_env():
    return gym.make("inertial_gym/Quadrotor-v2")


@FUZZ
@given(
    ext=st.sampled_from(POLICY_FILES),
    cut=st.one_of(st.none(), st.floats(0.0, 1.0)),
    flips=st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(1, 255)), max_size=4),
)
def test_corrupt_policy_files_load_or_are_value_errors(ext, cut, flips):
    """One of a committed residual policy's files truncated at a fraction `cut` of its length
    and/or with bytes XOR-ed at fractions of it: loading and acting either work or raise a
    ValueError, never another exception."""
    import shutil
    import tempfile
    from pathlib import Path

    pytest.importorskip("stable_baselines3")
    from inertial_gym import policies

    committed = Path(__file__).resolve().parents[1] / "results" / "policies"
    env = _quadrotor_env()
    with tempfile.TemporaryDirectory() as folder:
        for name in POLICY_FILES:
            shutil.copy(committed / f"quadrotor_ppo_residual.{name}", Path(folder) / f"p.{name}")
        damaged = Path(folder) / f"p.{ext}"
        content = bytearray(damaged.read_bytes())
        for where, mask in flips:
            content[min(int(where * len(content)), len(content) - 1)] ^= mask
        if cut is not None:
            content = content[: int(cut * len(content))]
        damaged.write_bytes(bytes(content))
        try:
            policy = policies.load_policy(env, str(Path(folder) / "p.zip"))
            action, _ = policy.predict(env.reset(seed=0)[0])
        except ValueError:
            return
        assert action.shape == env.action_space.shape
