"""What every baseline shares: the observation layout it reads and SB3's `predict` face.

The envs build their observations with `pack_observation` and the controllers read them with
`unpack_observation`, so both sides use one definition. All quantities are in the book's frames
(z down, see `inertial_gym.models.frames`) and expressed in the body frame where marked `_body`.
"""

from __future__ import annotations

import weakref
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
e/(‖e‖ + s) (`inertial_gym.envs.tracking.tracking`), for learners; the baselines read the
first OBSERVATION_DIM values only."""
OBSERVATION_DIMS = (OBSERVATION_DIM, OBSERVATION_DIM + SCALED_ERRORS_DIM)
"""The sizes of the envs' observations: v0 and v1's, v2's."""
ACCELEROMETER_DIM = 3
"""With the env's `imu=True`, the observation ends with the accelerometer's reading (3 more
values, `inertial_gym.envs.perturbations`); the baselines do not read it."""
_READABLE_DIMS = (*OBSERVATION_DIMS, *(d + ACCELEROMETER_DIM for d in OBSERVATION_DIMS))
_ENDS = np.cumsum(OBSERVATION_SIZES).tolist()
_SLICES = tuple(slice(a, b) for a, b in zip([0, *_ENDS[:-1]], _ENDS, strict=True))


def pack_observation(obs: TrackingObservation) -> np.ndarray:
    """Concatenate the fields (R flattened row-major) into one (..., OBSERVATION_DIM) array."""
    R = np.asarray(obs.R)
    return np.concatenate((obs[0], R.reshape(R.shape[:-2] + (9,)), *obs[2:]), axis=-1)


def unpack_observation(obs: np.ndarray) -> TrackingObservation:
    """Split a (..., OBSERVATION_DIM) observation, or a v2 one (the scaled errors after it, left
    out), or either with an accelerometer's reading after it (`imu=True`, left out), into its
    fields (views, R as (..., 3, 3))."""
    obs = np.asarray(obs, dtype=float)
    if obs.shape[-1] not in _READABLE_DIMS:
        raise ValueError(f"expected observations of size {_READABLE_DIMS}, got shape {obs.shape}")
    parts = [obs[..., part] for part in _SLICES]  # views; np.split costs ~10x more
    parts[1] = parts[1].reshape(obs.shape[:-1] + (3, 3))
    return TrackingObservation(*parts)


class BaselinePolicy:
    """An analytic controller with stable-baselines3's policy face.

    Subclasses implement `act(obs, integral=None) -> action` on batched arrays (..., obs_dim) ->
    (..., act_dim); `predict` accepts one observation or a batch (as from a VecEnv) and clips
    to the action space. The book's law is memoryless. With the setting `integral=True` (a
    vehicle's `default_gains` lists it and the gains it brings) the controller adds integral
    action on its outer loop: it then keeps, per world, the integral of an error
    (`integral_error`, `integral_size` components), which `predict` carries in SB3's recurrent
    `state` and zeroes where `episode_start` is true; it needs the control period `dt` (s),
    which `make_baseline` takes from the env. A setting may also keep a memory of past
    observations (`memory_size` components per world, `next_memory`), carried after the
    integral in the same state and zeroed with it. Called without a `state`, such a policy
    keeps its own (see `predict`), so that the plain loop `action, _ = policy.predict(obs)`
    integrates too.
    """

    params_class: ClassVar[type | None] = None
    """The vehicle's parameter dataclass; `params` defaults to its nominal instance."""
    default_gains: ClassVar[Mapping[str, Any]] = MappingProxyType({})
    """The controller's settings and their defaults: each is a keyword of the constructor and an
    attribute of the instance."""
    integral_size: ClassVar[int] = 0
    """Components of the integral state that `integral=True` keeps per world."""

    def __init__(
        self,
        action_space: gym.spaces.Box,
        params: Any | None = None,
        dt: float | None = None,
        **gains: Any,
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
        self.integral = bool(getattr(self, "integral", False))
        if self.needs_dt() and not (dt is not None and dt > 0.0):
            raise ValueError(
                f"{type(self).__name__} with these settings needs the control period dt > 0 "
                f"(s), got {dt!r}; make_baseline(env, ...) takes it from the env"
            )
        self.dt = dt
        """The control period (s): the env step, over which `predict` integrates."""
        self._own_state: np.ndarray | None = None  # predict's state when none is passed
        self._seen_steps: np.ndarray | None = None  # the followed env's counts at that call
        self._episodes: weakref.ref | None = None  # the env whose episode starts it follows

    def follow_episodes(self, env: Any) -> None:
        """Take the episode starts from `env` (an inertial_gym env, single or batched, whose
        `unwrapped.episode_steps` counts each world's steps since its reset) where `predict` is
        given neither `state` nor `episode_start`: a world is at its episode's start when its
        count is 0. `make_baseline(env)` calls it. The env is held by a weak reference (a copy
        or pickle of the policy follows none)."""
        unwrapped = getattr(env, "unwrapped", env)
        if not hasattr(unwrapped, "episode_steps"):
            raise TypeError(f"{env!r} does not count its episodes' steps (episode_steps)")
        self._episodes = weakref.ref(unwrapped)
        self.reset()

    def reset(self) -> None:
        """Forget the state `predict` keeps when it is passed none: its next call starts
        every world's episode (the integral and memory at zero)."""
        self._own_state, self._seen_steps = None, None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_episodes"] = None  # a weak reference does not pickle; a copy follows no env
        return state

    def needs_dt(self) -> bool:
        """Whether the settings need the control period `dt`: `integral=True` does."""
        return self.integral

    def memory_size(self) -> int:
        """Components of memory that the settings keep per world besides the integral: none
        unless a vehicle's setting asks for it. With some, `predict` passes the memory (zero at
        an episode's start) to `act` as `memory=` and keeps `next_memory`'s."""
        return 0

    def next_memory(self, obs: np.ndarray, memory: np.ndarray) -> np.ndarray:
        """The memory (..., memory_size) for the next step, after observations `obs`."""
        raise NotImplementedError

    def state_size(self) -> int:
        """Components of `predict`'s state per world: the integral's (with `integral=True`),
        then the memory's."""
        return (self.integral_size if self.integral else 0) + self.memory_size()

    def act(self, obs: np.ndarray, integral: np.ndarray | None = None) -> np.ndarray:
        """Actions (unclipped) for observations (..., obs_dim) and, with `integral=True`, the
        integral states (..., integral_size) (None: zero; the book's law ignores it)."""
        raise NotImplementedError

    def integral_error(self, obs: np.ndarray) -> np.ndarray:
        """The error (..., integral_size) whose integral over time the integral state holds."""
        raise NotImplementedError

    def integral_bound(self) -> np.ndarray:
        """The largest |component| (integral_size,) of the integral state: the anti-windup
        clamp. By default `integral_limit` (the largest contribution, in the units of the
        quantity it adds to) over the integral gain, the last of `integral_gains`."""
        return np.broadcast_to(
            np.asarray(self.integral_limit, dtype=float) / self.integral_gains[-1],
            (self.integral_size,),
        )

    def initial_state(
        self, batch_shape: tuple[int, ...], state: Any, episode_start: Any
    ) -> np.ndarray:
        """The state (batch_shape + (state_size,)) to act with: `state` (None: zero), zeroed
        where `episode_start` (one flag per observation, or one for all) is true."""
        shape = (*batch_shape, self.state_size())
        initial = np.zeros(shape) if state is None else np.array(state, dtype=float)
        if initial.shape != shape:
            raise ValueError(
                f"{type(self).__name__}'s state must have shape {shape} for these "
                f"observations, got {initial.shape}"
            )
        if episode_start is not None:
            start = np.asarray(episode_start, dtype=bool)
            n = int(np.prod(batch_shape))
            if start.size not in (1, n):
                raise ValueError(
                    f"episode_start must be one flag, or one per observation ({n}), got "
                    f"shape {start.shape}"
                )
            start = start.reshape(batch_shape) if start.size > 1 else start.reshape(())
            initial = np.where(start[..., None], 0.0, initial)
        return initial

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return (action, state) like `stable_baselines3.common.base_class.BaseAlgorithm.predict`.

        The book's law is memoryless: `state` is passed through and `episode_start` ignored.
        With `integral=True`, `state` is the integral (one row per observation), zeroed where
        `episode_start` is true; the action uses it, and the state returned adds dt times
        this step's `integral_error` clipped to ±`integral_error_max`, the sum clamped to
        ±`integral_bound` (anti-windup). So an episode's first action has no integral term,
        and each world keeps its own. A setting with a memory (`memory_size`) appends it to
        each row, after the integral: the action uses it and the state returned holds
        `next_memory`'s.

        With `state=None` the policy uses the state it keeps from its last such call (zero
        at its first, after `reset()` and after a call that passed a state), zeroed where
        an episode starts: where `episode_start` is true, or, without `episode_start`,
        where the env it follows (`make_baseline(env)`, `follow_episodes`) is at step 0 of
        a world's episode. So `action, _ = policy.predict(obs)` once per env step integrates,
        episode after episode. ValueError where it cannot tell: no `episode_start` and no
        env followed after the first call; observations whose batch shape is not the
        followed env's; the followed env not stepped since the last call (a policy made from
        one env and used on another: pass `state` and `episode_start`, as SB3's
        `evaluate_policy` does; after an env reset without a step, call `reset()`).
        """
        obs = np.asarray(observation, dtype=float)
        if self.state_size():
            own = state is None
            if own:
                state, episode_start = self._own_state_for(obs.shape[:-1], episode_start)
            else:
                self.reset()  # the caller carries the state: the policy's own is stale
            action, state = self._recurrent_step(obs, state, episode_start)
            if own:
                self._own_state = state.copy()
        else:
            action = self.act(obs)
        low, high = self.action_space.low, self.action_space.high
        return np.clip(action, low, high).astype(self.action_space.dtype), state

    def _own_state_for(
        self, batch_shape: tuple[int, ...], episode_start: Any
    ) -> tuple[np.ndarray | None, Any]:
        """The state and episode starts `predict` acts with when it is passed no state."""
        name = type(self).__name__
        if episode_start is None:
            episode_start = self._followed_starts(batch_shape)
        state = self._own_state
        if state is not None and state.shape[:-1] != batch_shape:
            if not np.all(episode_start):
                raise ValueError(
                    f"{name} keeps its state for observations of batch shape "
                    f"{state.shape[:-1]}, got {batch_shape} where no episode starts; pass "
                    f"state= and episode_start=, or call reset() first"
                )
            state = None
        return state, episode_start

    def _followed_starts(self, batch_shape: tuple[int, ...]) -> Any:
        """Where the followed env's worlds are at their episode's first step (None: the
        policy's first call since `reset()`, every world starts)."""
        name = type(self).__name__
        env = None if self._episodes is None else self._episodes()
        if env is None:
            if self._own_state is None:
                return None
            raise ValueError(
                f"{name} keeps a state (integral action): without state=, pass "
                f"episode_start= (true at an episode's first observation), or make the policy "
                f"with make_baseline(env), which follows env's episodes"
            )
        steps = np.array(env.episode_steps)
        if steps.shape != batch_shape:
            raise ValueError(
                f"{name} follows the episodes of an env with batch shape {steps.shape}, got "
                f"observations of batch shape {batch_shape}; pass state= and episode_start="
            )
        if self._seen_steps is not None and np.array_equal(steps, self._seen_steps):
            raise ValueError(
                f"{name} follows the episodes of the env it was made from, which was not "
                f"stepped since the last predict: to act on another env's observations, pass "
                f"state= and episode_start=; after an env reset without a step, call reset()"
            )
        self._seen_steps = steps
        return steps == 0

    def _recurrent_step(
        self, obs: np.ndarray, state: Any, episode_start: Any
    ) -> tuple[np.ndarray, np.ndarray]:
        """`predict`'s action (unclipped) and next state where the settings keep a state. A
        world whose observation holds a NaN or an infinity keeps its integral unchanged that
        step (its action is not finite: an env refuses it), so that a world that goes on
        integrates from where it was, not from NaN until its episode ends."""
        initial = self.initial_state(obs.shape[:-1], state, episode_start)
        n = self.integral_size if self.integral else 0
        integral, memory = initial[..., :n], initial[..., n:]
        if self.memory_size():
            action = self.act(obs, integral if self.integral else None, memory=memory)
            memory = self.next_memory(obs, memory)
        else:
            action = self.act(obs, integral)
        if self.integral:
            clip = np.asarray(self.integral_error_max, dtype=float)
            error = np.clip(self.integral_error(obs), -clip, clip)
            bound = self.integral_bound()
            summed = np.clip(integral + self.dt * error, -bound, bound)
            # a world whose observation is not finite keeps its integral (its action is not
            # finite either): one bad sample would otherwise poison it until its episode ends
            finite = np.isfinite(obs).all(axis=-1, keepdims=True)
            integral = np.where(finite, summed, integral)
        return action, np.concatenate([integral, memory], axis=-1)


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
    return np.clip(base + scale * effective_correction(correction, deadband), -1.0, 1.0)


def effective_correction(correction: np.ndarray, deadband: float = 0.0) -> np.ndarray:
    """The correction in [-1, 1] that `residual_action` scales and adds: `correction` clipped
    to [-1, 1], then through the deadband δ (0 within ±δ, continuous, ±1 at ±1)."""
    c = np.clip(correction, -1.0, 1.0)
    if deadband:
        c = np.sign(c) * np.maximum(np.abs(c) - deadband, 0.0) / (1.0 - deadband)
    return c


def correction_cost(correction: np.ndarray, deadband: float = 0.0) -> np.ndarray:
    """The mean square (over the last axis) of the `effective_correction`: what a residual
    run's `penalty` weighs (0 for a correction within the deadband, 1 at full scale)."""
    return np.mean(effective_correction(correction, deadband) ** 2, axis=-1)
