"""Wrappers of the inertial_gym envs: residual RL on top of the book's baseline controllers."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from inertial_gym.controllers import make_baseline
from inertial_gym.controllers.base import BaselinePolicy, residual_action

DEFAULT_RESIDUAL_SCALE = 0.2


class ResidualAction(gym.Wrapper):
    """The policy's action becomes a bounded correction to the env's baseline controller.

    At every step the baseline (designed with the nominal parameters) reads the latest
    observation, and the env receives ``clip(baseline + scale * clip(a, -1, 1), -1, 1)``
    (`inertial_gym.controllers.base.residual_action`): a zero action is the baseline, and no
    correction moves an actuator by more than `scale` in the action space's units. With a
    `deadband` δ, actions within ±δ add nothing (see `residual_action`). Observations,
    rewards and the action space ([-1, 1]^n) are the env's. Rejected actions (NaN, wrong shape)
    raise the env's ValueError before anything moves.
    """

    def __init__(
        self,
        env: gym.Env,
        scale: float = DEFAULT_RESIDUAL_SCALE,
        baseline: BaselinePolicy | None = None,
        deadband: float = 0.0,
    ) -> None:
        if not 0.0 < scale <= 2.0:
            raise ValueError(f"scale must be in (0, 2], got {scale}")
        if not 0.0 <= deadband < 1.0:
            raise ValueError(f"deadband must be in [0, 1), got {deadband}")
        super().__init__(env)
        self.scale = float(scale)
        self.deadband = float(deadband)
        self.baseline = baseline or make_baseline(env)
        self._obs: np.ndarray | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._obs = obs
        return obs, info

    def step(self, action: np.ndarray):
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        correction = np.asarray(action, dtype=np.float64)
        if correction.shape != self.action_space.shape or not np.all(np.isfinite(correction)):
            raise ValueError(
                f"action must be a finite array of shape {self.action_space.shape}, got {action!r}"
            )
        base = self.baseline.act(self._obs)
        obs, reward, terminated, truncated, info = self.env.step(
            residual_action(base, correction, self.scale, self.deadband)
        )
        self._obs = obs
        return obs, reward, terminated, truncated, info
