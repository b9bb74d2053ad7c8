"""Wrappers of the inertial_gym envs: residual RL on top of the book's baseline controllers."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from inertial_gym.controllers import make_baseline
from inertial_gym.controllers.base import BaselinePolicy, correction_cost, residual_action

DEFAULT_RESIDUAL_SCALE = 0.2


class ResidualAction(gym.Wrapper):
    """The policy's action becomes a bounded correction to the env's baseline controller.

    At every step the baseline (designed with the nominal parameters) reads the latest
    observation, and the env receives ``clip(baseline + scale * clip(a, -1, 1), -1, 1)``
    (`inertial_gym.controllers.base.residual_action`; the baseline's action is its `predict`'s,
    clipped to the action space): a zero action is the baseline, and no correction moves an
    actuator by more than `scale` in the action space's units. With a `deadband` δ, actions
    within ±δ add nothing (see `residual_action`). With a `penalty` λ the reward loses
    λ·`correction_cost` (the mean square of the correction after the deadband), a slope back
    to the baseline where the reward has none left (at sub-millimetre errors); λ = 1 did not
    move the torpedo's residual, a wider deadband did (results/README.md). `baseline_settings`
    are `make_baseline`'s keywords, e.g. ``{"integral": True}`` to correct the baseline with
    integral action, whose state the wrapper keeps (zeroed at each reset). Observations, the
    action space ([-1, 1]^n) and, without a penalty, rewards are the env's. Rejected actions
    (NaN, wrong shape) raise the env's ValueError before anything moves.
    """

    def __init__(
        self,
        env: gym.Env,
        scale: float = DEFAULT_RESIDUAL_SCALE,
        baseline: BaselinePolicy | None = None,
        deadband: float = 0.0,
        baseline_settings: dict[str, Any] | None = None,
        penalty: float = 0.0,
    ) -> None:
        if not 0.0 < scale <= 2.0:
            raise ValueError(f"scale must be in (0, 2], got {scale}")
        if not 0.0 <= deadband < 1.0:
            raise ValueError(f"deadband must be in [0, 1), got {deadband}")
        if not (np.isfinite(penalty) and penalty >= 0.0):
            raise ValueError(f"penalty must be finite and at least 0, got {penalty}")
        super().__init__(env)
        self.penalty = float(penalty)
        self.scale = float(scale)
        self.deadband = float(deadband)
        if baseline is not None and baseline_settings:
            raise ValueError("give a baseline or its settings, not both")
        self.baseline = baseline or make_baseline(env, **(baseline_settings or {}))
        self._obs: np.ndarray | None = None
        self._state: Any = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._obs, self._state = obs, None  # a stateful baseline starts from zero
        return obs, info

    def step(self, action: np.ndarray):
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        correction = np.asarray(action, dtype=np.float64)
        if correction.shape != self.action_space.shape or not np.all(np.isfinite(correction)):
            raise ValueError(
                f"action must be a finite array of shape {self.action_space.shape}, got {action!r}"
            )
        base, self._state = self.baseline.predict(self._obs, self._state)
        obs, reward, terminated, truncated, info = self.env.step(
            residual_action(base, correction, self.scale, self.deadband)
        )
        self._obs = obs
        if self.penalty:
            reward = float(reward) - self.penalty * float(
                correction_cost(correction, self.deadband)
            )
        return obs, reward, terminated, truncated, info
