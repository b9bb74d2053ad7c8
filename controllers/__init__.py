"""The book's chapter-5 controllers and, per vehicle, a baseline policy with SB3's `predict`."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from inertial_gym.controllers.base import BaselinePolicy


def make_baseline(env: gym.Env, **kwargs: Any) -> BaselinePolicy:
    """The book's controller for `env` (a registered inertial_gym env, wrapped or not, single or
    batched: its `act` takes observations with any leading axes), the env class's
    `baseline_class`.

    It reads only observations and writes only actions of `env`'s spaces, like an RL policy, and
    is designed with the vehicle's nominal parameters (pass `params=` to design with others).
    Every other keyword is a setting of the class (its `default_gains`). `integral=True` adds
    integral action on the vehicle's outer loop (each class's docstring says which loop, frame
    and gains), so that a constant mass or gain error or a steady disturbance leaves no steady
    error; the policy then keeps one integral per world in `predict`'s recurrent `state`
    (reset where `episode_start` is true), integrated over the env's control period `dt`,
    which this passes (`control_period`); called without a state, it keeps its own and takes
    the episode starts from `env` (`BaselinePolicy.follow_episodes`). The book's law, the
    default, is memoryless.
    """
    unwrapped = getattr(env, "unwrapped", None)
    baseline = getattr(unwrapped, "baseline_class", None)
    if not (isinstance(baseline, type) and issubclass(baseline, BaselinePolicy)):
        raise ValueError(f"no baseline for {env!r}: not an inertial_gym env")
    if kwargs.get("dt") is None:
        kwargs["dt"] = control_period(env)
    policy = baseline(getattr(env, "single_action_space", env.action_space), **kwargs)
    if policy.state_size():
        policy.follow_episodes(env)
    return policy


def control_period(env: gym.Env) -> float:
    """The env step (s) of an inertial_gym env, single (`dt`) or batched (its sampler's)."""
    unwrapped = env.unwrapped
    sampler = getattr(unwrapped, "sampler", unwrapped)
    return float(sampler.dt)


__all__ = ["BaselinePolicy", "control_period", "make_baseline"]
