"""The book's chapter-5 controllers and, per vehicle, a baseline policy with SB3's `predict`."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from inertial_gym.controllers.base import BaselinePolicy
from inertial_gym.controllers.helicopter import HelicopterBaseline
from inertial_gym.controllers.hexarotor import HexarotorBaseline
from inertial_gym.controllers.parallelepiped import ParallelepipedBaseline
from inertial_gym.controllers.quadrotor import QuadrotorBaseline
from inertial_gym.controllers.rolling_disk import RollingDiskBaseline
from inertial_gym.controllers.torpedo import TorpedoBaseline

BASELINES: dict[str, type[BaselinePolicy]] = {
    "quadrotor": QuadrotorBaseline,
    "helicopter": HelicopterBaseline,
    "hexarotor": HexarotorBaseline,
    "parallelepiped": ParallelepipedBaseline,
    "rolling_disk": RollingDiskBaseline,
    "torpedo": TorpedoBaseline,
}


def make_baseline(env: gym.Env, **kwargs: Any) -> BaselinePolicy:
    """The book's controller for `env` (a registered inertial_gym env, wrapped or not, single or
    batched: its `act` takes observations with any leading axes).

    It reads only observations and writes only actions of `env`'s spaces, like an RL policy, and
    is designed with the vehicle's nominal parameters (pass `params=` to design with others).
    """
    vehicle = getattr(getattr(env, "unwrapped", None), "vehicle", None)
    if vehicle not in BASELINES:
        raise ValueError(f"no baseline for {env!r}; known vehicles: {sorted(BASELINES)}")
    return BASELINES[vehicle](getattr(env, "single_action_space", env.action_space), **kwargs)


__all__ = ["BASELINES", "BaselinePolicy", "make_baseline"]
