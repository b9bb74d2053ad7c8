"""What every inertial_gym vehicle must do, as one check a new vehicle runs on itself.

    from inertial_gym.envs.conformance import check_vehicle
    check_vehicle("inertial_gym/Name-v0")   # raises AssertionError naming the check that fails

`check_vehicle` runs, on a registered env id (`inertial_gym.envs.register_vehicle`):

- ``check_env``: Gymnasium's env checker on the single env;
- ``determinism``: the same seed and actions give the same observations and rewards, bit for
  bit, and another seed another episode;
- ``copies``: `copy.deepcopy` and `pickle` in mid-episode carry on bit for bit;
- ``bad input``: NaN, infinite and wrong-shaped actions are a ValueError that leaves the state
  as it was; an unknown keyword is a TypeError, an unknown reset option a ValueError;
- ``single = batched``: N batched worlds against N single envs in Gymnasium's SyncVectorEnv,
  random actions and a short time limit (auto-resets): the physics states bit for bit, the
  observations, rewards and infos (reward terms included) to `ATOL`;
- ``baseline``: the vehicle's baseline (`make_baseline`) ends episodes of the default task at
  the time limit, on the target (``is_success``), without a crash.

docs/new_vehicle.md's recipe ends with it; tests/test_new_vehicle.py defines a small vehicle of
its own in the test file and passes it.
"""

from __future__ import annotations

import copy
import pickle
import warnings
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

from inertial_gym.controllers import make_baseline
from inertial_gym.envs.physics import get_state

ATOL = 1e-10
"""Observations, rewards and infos of batched against single worlds: the same formulas on
arrays of another shape round differently (~1e-15 of quantities of order 1-100); the physics
states are compared bit for bit."""


def _rollout(env: gym.Env, seed: int, steps: int) -> list[np.ndarray]:
    """Observations with the reward appended, from `reset(seed)` under seeded random actions."""
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    trace = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
        trace.append(np.append(obs, reward))
        if terminated or truncated:
            break
    return trace


def _same(a: list[np.ndarray], b: list[np.ndarray]) -> bool:
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def check_gymnasium(env_id: str) -> None:
    """Gymnasium's env checker (its render check is left out: it needs a display)."""
    env = gym.make(env_id).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # its advice on unbounded spaces and render modes
        check_env(env, skip_render_check=True)
    env.close()


def check_determinism(env_id: str, steps: int = 60) -> None:
    a = _rollout(gym.make(env_id), 123, steps)
    assert _same(a, _rollout(gym.make(env_id), 123, steps)), "the same seed, another episode"
    assert not np.array_equal(a[0], _rollout(gym.make(env_id), 124, 0)[0]), "seeds are ignored"


def check_copies(env_id: str, steps: int = 20) -> None:
    env = gym.make(env_id)
    env.reset(seed=9)
    rng = np.random.default_rng(9)
    for _ in range(5):
        env.step(rng.uniform(-1, 1, env.action_space.shape))
    for make_copy in (copy.deepcopy, lambda e: pickle.loads(pickle.dumps(e))):
        clone = make_copy(env)
        actions = np.random.default_rng(1).uniform(-1, 1, (steps, *env.action_space.shape))
        original = copy.deepcopy(env)  # the reference run leaves `env` as it was
        for action in actions:
            ours, theirs = original.step(action), clone.step(action)
            assert np.array_equal(ours[0], theirs[0]) and ours[1] == theirs[1], "a copy diverged"
            if ours[2] or ours[3]:
                break


def check_bad_input(env_id: str) -> None:
    env = gym.make(env_id)
    env.reset(seed=0)
    data = env.unwrapped.data
    n = env.action_space.shape[0]
    bad = [np.full(n, np.nan), np.r_[np.inf, np.zeros(n - 1)], np.zeros(n + 1), np.zeros((1, n))]
    for action in bad:
        before = (data.qpos.copy(), data.qvel.copy(), data.time)
        try:
            env.step(action)
        except ValueError:
            pass
        else:
            raise AssertionError(f"the action {action!r} was taken")
        assert np.array_equal(data.qpos, before[0]) and np.array_equal(data.qvel, before[1])
        assert data.time == before[2], "a refused action changed the state"
    env.step(np.zeros(n))  # the env still works
    _raises(TypeError, lambda: gym.make(env_id, colour="red"), "an unknown keyword")
    _raises(ValueError, lambda: env.reset(options={"gravity": 0}), "an unknown reset option")


def _raises(error: type[Exception], call: Callable[[], Any], what: str) -> None:
    try:
        call()
    except error:
        return
    raise AssertionError(f"{what} was accepted")


def batched_and_single(
    env_id: str, n: int, autoreset_mode: AutoresetMode = AutoresetMode.NEXT_STEP, **kwargs: Any
) -> tuple[gym.vector.VectorEnv, gym.vector.VectorEnv]:
    """`n` batched worlds of `env_id` and `n` single envs in Gymnasium's SyncVectorEnv, with the
    same autoreset mode and keywords (``max_episode_steps``, env keywords)."""
    batched = gym.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        autoreset_mode=autoreset_mode,
        **kwargs,
    )
    single = gym.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": autoreset_mode},
        **kwargs,
    )
    return batched, single


def run_side_by_side(
    batched: gym.vector.VectorEnv,
    single: gym.vector.VectorEnv,
    steps: int,
    seed: int,
    scale: float,
    ends: list[int] | None = None,
    stagger: int = 0,
) -> int:
    """Reset both with `seed` and step them with the same clipped Gaussian actions (σ = `scale`),
    asserting after each step: the physics states bit for bit, observations, rewards and infos
    to `ATOL`, the same terminations and truncations. Returns how many episodes ended; `ends`,
    if given, gets each step's count. `stagger`: before each of the first `stagger` steps k,
    world k alone is reset again (``reset_mask``), so that time limits end the episodes of
    those worlds one step apart."""
    obs_b, info_b = batched.reset(seed=seed)
    obs_s, info_s = single.reset(seed=seed)
    np.testing.assert_allclose(obs_b, obs_s, rtol=0, atol=ATOL, err_msg="reset")
    assert_same_infos(info_b, info_s, "reset")
    rng = np.random.default_rng(seed)
    ended = 0
    for k in range(steps):
        if k < stagger:
            mask = np.arange(batched.num_envs) == k
            obs_b, info_b = batched.reset(options={"reset_mask": mask})
            obs_s, info_s = single.reset(options={"reset_mask": mask})
            np.testing.assert_allclose(obs_b, obs_s, rtol=0, atol=ATOL, err_msg=f"reset {k}")
            assert_same_infos(info_b, info_s, f"reset {k}")
        actions = np.clip(scale * rng.standard_normal(batched.action_space.shape), -1, 1)
        out_b, out_s = batched.step(actions), single.step(actions)
        states = batched.unwrapped.physics_states
        for i, env in enumerate(single.envs):
            e = env.unwrapped
            assert np.array_equal(states[i], get_state(e.model, e.data)), f"world {i}, step {k}"
        for name, x, y in zip(("obs", "reward"), out_b[:2], out_s[:2], strict=True):
            np.testing.assert_allclose(x, y, rtol=0, atol=ATOL, err_msg=f"{name}, step {k}")
        np.testing.assert_array_equal(out_b[2], out_s[2], err_msg=f"terminated, step {k}")
        np.testing.assert_array_equal(out_b[3], out_s[3], err_msg=f"truncated, step {k}")
        assert_same_infos(out_b[4], out_s[4], f"step {k}")
        ended_now = int(np.sum(out_b[2] | out_b[3]))
        ended += ended_now
        if ends is not None:
            ends.append(ended_now)
    return ended


def assert_same_infos(a: dict, b: dict, where: str) -> None:
    """Two vector infos with the same keys (nested dicts too) and values to `ATOL`."""
    assert set(a) == set(b), f"{where}: info keys {sorted(set(a) ^ set(b))}"
    for key, value in b.items():
        if isinstance(value, dict):
            assert_same_infos(a[key], value, f"{where}/{key}")
        elif value.dtype == object:  # final_obs
            for x, y in zip(a[key], value, strict=True):
                assert (x is None) == (y is None), where
                if y is not None:
                    np.testing.assert_allclose(x, y, rtol=0, atol=ATOL, err_msg=where)
        else:
            np.testing.assert_allclose(a[key], value, rtol=0, atol=ATOL, err_msg=f"{where}/{key}")


def check_single_is_batched(env_id: str, worlds: int = 3, steps: int = 80) -> None:
    batched, single = batched_and_single(env_id, worlds, max_episode_steps=30)
    run_side_by_side(batched, single, steps, seed=5, scale=0.5)
    batched.close()
    single.close()


def check_baseline(env_id: str, seeds: int = 3) -> None:
    env = gym.make(env_id)
    policy = make_baseline(env)
    for seed in range(seeds):
        obs, info = env.reset(seed=seed)
        terminated = truncated = False
        while not (terminated or truncated):
            obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        assert truncated and not terminated, f"seed {seed}: the episode ended early, {info}"
        assert info["is_success"], f"seed {seed}: off the target at the time limit, {info}"


CHECKS: dict[str, Callable[[str], None]] = {
    "check_env": check_gymnasium,
    "determinism": check_determinism,
    "copies": check_copies,
    "bad input": check_bad_input,
    "single = batched": check_single_is_batched,
    "baseline": check_baseline,
}


def check_vehicle(env_id: str) -> list[str]:
    """Run every check of `CHECKS` on `env_id`; the names of those passed (all of them), or an
    AssertionError naming the first that failed."""
    for name, check in CHECKS.items():
        try:
            check(env_id)
        except AssertionError as error:
            raise AssertionError(f"{env_id}: {name}: {error}") from error
    return list(CHECKS)
