"""What every baseline shares: the observation layout it reads and SB3's `predict` face.

The envs build their observations with `pack_observation` and the controllers read them with
`unpack_observation`, so both sides use one definition. All quantities are in the book's frames
(z down, see `inertial_gym.models.frames`) and expressed in the body frame where marked `_body`.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, ClassVar, NamedTuple

import gymnasium as gym
import numpy as np


class TrackingObservation(NamedTuple):
    """Fields of a pose-tracking observation; sizes in `OBSERVATION_SIZES`.

    pos_error_body: R^T (p_d - p) (m); R: world <- body rotation, row-major (9 values);
    v_body: v_r (m/s); omega_body: omega_r (rad/s); target_vel_body: R^T p_d' (m/s);
    target_acc_body: R^T p_d'' (m/s^2); att_error_body: R^T Log(R_d R^T) (rad, §5.3 step 3);
    target_omega: R_d^T omega_d (rad/s); target_domega: R_d^T omega_d' (rad/s^2).
    """

    pos_error_body: np.ndarray
    R: np.ndarray
    v_body: np.ndarray
    omega_body: np.ndarray
    target_vel_body: np.ndarray
    target_acc_body: np.ndarray
    att_error_body: np.ndarray
    target_omega: np.ndarray
    target_domega: np.ndarray


OBSERVATION_SIZES = (3, 9, 3, 3, 3, 3, 3, 3, 3)
OBSERVATION_DIM = sum(OBSERVATION_SIZES)
SCALED_ERRORS_DIM = 6
"""From env v2 on, the observation ends with the position and attitude errors scaled to
e/(‖e‖ + s) (`inertial_gym.envs.tracking.scaled_errors`), for learners; the baselines read the
first OBSERVATION_DIM values only."""
OBSERVATION_DIMS = (OBSERVATION_DIM, OBSERVATION_DIM + SCALED_ERRORS_DIM)
"""The sizes of the envs' observations: v0 and v1's, v2's."""
_ENDS = np.cumsum(OBSERVATION_SIZES).tolist()
_SLICES = tuple(slice(a, b) for a, b in zip([0, *_ENDS[:-1]], _ENDS, strict=True))


def pack_observation(obs: TrackingObservation) -> np.ndarray:
    """Concatenate the fields (R flattened row-major) into one (..., OBSERVATION_DIM) array."""
    R = np.asarray(obs.R)
    return np.concatenate((obs[0], R.reshape(R.shape[:-2] + (9,)), *obs[2:]), axis=-1)


def unpack_observation(obs: np.ndarray) -> TrackingObservation:
    """Split a (..., OBSERVATION_DIM) observation, or a v2 one (the scaled errors after it, left
    out), into its fields (views, R as (..., 3, 3))."""
    obs = np.asarray(obs, dtype=float)
    if obs.shape[-1] not in OBSERVATION_DIMS:
        raise ValueError(f"expected observations of size {OBSERVATION_DIMS}, got shape {obs.shape}")
    parts = [obs[..., part] for part in _SLICES]  # views; np.split costs ~10x more
    parts[1] = parts[1].reshape(obs.shape[:-1] + (3, 3))
    return TrackingObservation(*parts)


class BaselinePolicy:
    """An analytic controller with stable-baselines3's policy face.

    Subclasses implement `act(obs) -> action` on batched arrays (..., obs_dim) -> (..., act_dim);
    `predict` accepts one observation or a batch (as from a VecEnv) and clips to the action space.
    """

    params_class: ClassVar[type | None] = None
    """The vehicle's parameter dataclass; `params` defaults to its nominal instance."""
    default_gains: ClassVar[Mapping[str, Any]] = MappingProxyType({})
    """The controller's settings and their defaults: each is a keyword of the constructor and an
    attribute of the instance."""

    def __init__(
        self, action_space: gym.spaces.Box, params: Any | None = None, **gains: Any
    ) -> None:
        unknown = sorted(set(gains) - set(self.default_gains))
        if unknown:
            raise TypeError(
                f"{type(self).__name__} has no setting {', '.join(unknown)}; "
                f"its settings: {', '.join(self.default_gains) or 'none'}"
            )
        self.action_space = action_space
        if params is None and self.params_class is not None:
            params = self.params_class()
        self.params = params
        for name, default in self.default_gains.items():
            setattr(self, name, gains.get(name, default))

    def act(self, obs: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def predict(
        self,
        observation: np.ndarray,
        state: tuple | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, tuple | None]:
        """Return (action, state) like `stable_baselines3.common.base_class.BaseAlgorithm.predict`.

        The controller is memoryless: `state` is passed through and `episode_start` ignored.
        """
        action = self.act(np.asarray(observation, dtype=float))
        low, high = self.action_space.low, self.action_space.high
        return np.clip(action, low, high).astype(self.action_space.dtype), state


def residual_action(
    base: np.ndarray, correction: np.ndarray, scale: float, deadband: float = 0.0
) -> np.ndarray:
    """Residual RL's action: the baseline's `base` plus `scale` times a `correction` in [-1, 1],
    clipped to the envs' [-1, 1] actions. So the correction moves each actuator by at most
    `scale` (in the normalised units of the action space) from what the baseline commands.

    With a `deadband` δ in [0, 1), each component c of the clipped correction first becomes
    sign(c)·max(|c| − δ, 0)/(1 − δ): continuous, 0 on [−δ, δ], ±1 at ±1. A policy whose outputs
    stay within ±δ (as SB3's initial policy, whose last layer has gain 0.01) then adds exactly
    nothing, and keeps the baseline's precision where the baseline needs no help."""
    c = np.clip(correction, -1.0, 1.0)
    if deadband:
        c = np.sign(c) * np.maximum(np.abs(c) - deadband, 0.0) / (1.0 - deadband)
    return np.clip(base + scale * c, -1.0, 1.0)
