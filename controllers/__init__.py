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
    """
    unwrapped = getattr(env, "unwrapped", None)
    baseline = getattr(unwrapped, "baseline_class", None)
    if not (isinstance(baseline, type) and issubclass(baseline, BaselinePolicy)):
        raise ValueError(f"no baseline for {env!r}: not an inertial_gym env")
    return baseline(getattr(env, "single_action_space", env.action_space), **kwargs)


__all__ = ["BaselinePolicy", "make_baseline"]
