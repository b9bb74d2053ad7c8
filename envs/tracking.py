"""The per-step formulas of every env, written once for one world (arrays without a world axis:
the single env) or n worlds (a leading axis n: the batched env): the observation, the reward,
the errors, the sanity of a state, success."""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from inertial_gym.controllers.base import TrackingObservation, pack_observation
from inertial_gym.envs.targets import TargetSample
from inertial_gym.models import so3
from inertial_gym.models.frames import RigidState

REWARD_WEIGHTS: dict[int, dict[str, float]] = {
    0: {
        "alive": 1.0,
        "position": 0.2,
        "attitude": 0.1,
        "rate": 0.01,
        "action": 0.01,
        "position_precision": 0.0,
        "attitude_precision": 0.0,
        "success": 0.0,
        "precision_scale": 0.2,
        "broad_scale": 0.2,
    },
    1: {
        "alive": 1.0,
        "position": 0.05,
        "attitude": 0.05,
        "rate": 0.01,
        "action": 0.02,
        "position_precision": 1.0,
        "attitude_precision": 1.0,
        "success": 1.0,
        "precision_scale": 0.2,
        "broad_scale": 0.2,
    },
    2: {
        "alive": 1.0,
        "position": 0.05,
        "attitude": 0.05,
        "rate": 0.01,
        "action": 0.02,
        "position_precision": 2.0,
        "attitude_precision": 1.0,
        "success": 1.0,
        "precision_scale": 0.2,
        "broad_scale": 1.0,
    },
}
"""The default `reward_weights` of each env version (see `tracking` for the formula). v0: a
linear penalty of the errors; the effort counted from a = 0. v1 adds precision terms that keep
a gradient close to the target, a bonus while the task's success criteria hold, and counts the
effort from the trim action (what the baseline commands on the target). v2 widens the
precision terms: half of each is the v1 kernel at `precision_scale`, half a broad one at
`broad_scale`, so that the pull towards the target stays strong 0.3-1 m (or rad) away, where
v1's policies settled, and doubles the position's (results/README.md). With `broad_scale` =
`precision_scale` (v0, v1) the two halves are the one kernel of v1, bit for bit."""
LATEST_VERSION = max(REWARD_WEIGHTS)
DEFAULT_REWARD_WEIGHTS = REWARD_WEIGHTS[LATEST_VERSION]

ERROR_SCALE = 0.1
"""s of the scaled errors e/(‖e‖ + s) that the observation ends with from v2 on (m for the
position, rad for the attitude; the multirotors' success thresholds): gain 1/s within s of the
target, a unit vector far from it (`scaled_errors`)."""


INFO_KEYS = (
    "time",
    "position_error",
    "attitude_error",
    "is_success",
    "crashed",
    "out_of_arena",
    "diverged",
)
"""The keys of every step's info (`InertialEnv._info`; the batched env's are (N,) arrays)."""


def _squared_norm(x: np.ndarray) -> np.ndarray | float:
    """|x|² over the last axis (a float for one vector: numpy's reductions cost more there)."""
    return float(x @ x) if x.ndim == 1 else np.einsum("...i,...i->...", x, x)


def _norm(x: np.ndarray) -> np.ndarray | float:
    """|x| over the last axis (a float for one vector)."""
    return math.sqrt(x @ x) if x.ndim == 1 else np.sqrt(_squared_norm(x))


def _transpose(R: np.ndarray) -> np.ndarray:
    """Rᵀ of one matrix or of a batch (the last two axes)."""
    return R.T if R.ndim == 2 else np.swapaxes(R, -1, -2)


def _rotate(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R v for one matrix and vector, or batches of them."""
    return R @ v if v.ndim == 1 else so3.rotate(R, v)


def precision(error: Any, scale: Any, broad_scale: Any = None) -> Any:
    """1 / (1 + (error/scale)²): 1 on the target, 1/2 at `scale`, with a slope that stays large
    close to the target (its steepest, 3√3/(8·scale), at error = scale/√3), unlike a linear
    penalty's constant one. With `broad_scale`: the mean of that kernel and the same kernel at
    `broad_scale`, whose slope carries on where the first has flattened (the first's falls as
    1/error³)."""
    x = error / scale
    near = 1.0 / (1.0 + x * x)
    if broad_scale is None:
        return near
    y = error / broad_scale
    return 0.5 * near + 0.5 / (1.0 + y * y)


def scaled_errors(
    pos_error_body: np.ndarray, att_error_body: np.ndarray, norms: tuple[Any, Any], scale: float
) -> list:
    """e/(‖e‖ + scale) of the body-frame position and attitude errors ((..., 3) each), given their
    norms (`tracking`'s errors: a rotation keeps them): what a learner's input normalisation
    cannot give it from the raw errors, whose spread over training (metres, up to the arena)
    hides the centimetres of the success criteria; the raw errors stay in the observation."""
    errors = zip((pos_error_body, att_error_body), norms, strict=True)
    if pos_error_body.ndim == 1:  # one world: the norms are floats
        return [e / (n + scale) for e, n in errors]
    return [e / (n[..., None] + scale) for e, n in errors]


REWARD_TERMS = (
    "alive",
    "position",
    "attitude",
    "position_precision",
    "attitude_precision",
    "success",
    "rate",
    "action",
)
"""The reward's terms, in the order `reward` sums them: each signed, as it enters the sum
(``info["reward_terms"]``; a penalty's term is negative)."""


class Tracking(NamedTuple):
    """What `tracking` returns for one world (floats) or n worlds ((n,) arrays)."""

    obs: np.ndarray
    reward: Any
    position_error: Any
    attitude_error: Any
    terms: dict[str, Any]
    """The reward's terms (`REWARD_TERMS`), whose sum is the reward."""


def observe(
    s: RigidState, sample: TargetSample, error_scale: float | None = None
) -> tuple[np.ndarray, Any, Any]:
    """The observation of state `s` tracking `sample` and its position (m) and attitude (rad,
    geodesic) errors, for one world (arrays without a world axis; floats) or n worlds (a leading
    axis n; (n,) arrays). With `error_scale`, the v2 observation: `scaled_errors` appended."""
    Rt = _transpose(s.R)
    att_world = so3.log(sample.R @ Rt)  # ||Log(R_d R^T)||: the geodesic distance R -> R_d
    pos_world = sample.p - s.p
    target_Rt = _transpose(sample.R)
    fields = TrackingObservation(
        _rotate(Rt, pos_world),
        s.R,
        s.v_r,
        s.omega_r,
        _rotate(Rt, sample.dp),
        _rotate(Rt, sample.ddp),
        _rotate(Rt, att_world),
        _rotate(target_Rt, sample.omega),
        _rotate(target_Rt, sample.domega),
    )
    obs = pack_observation(fields)
    position_error, attitude_error = _norm(pos_world), _norm(att_world)
    if error_scale is not None:
        norms = (position_error, attitude_error)
        scaled = scaled_errors(fields.pos_error_body, fields.att_error_body, norms, error_scale)
        obs = np.concatenate([obs, *scaled], axis=-1)
    return obs, position_error, attitude_error


def reward(
    position_error: Any,
    attitude_error: Any,
    omega_r: np.ndarray,
    action: np.ndarray,
    weights: dict[str, Any],
    trim: np.ndarray | None = None,
    limits: tuple[Any, Any] = (0.1, 0.1),
) -> tuple[Any, dict[str, Any]]:
    """The reward and its terms (`REWARD_TERMS`), for one world or n worlds (as `observe`).

    With e_p = ‖p_d − p‖, e_a = ‖Log(R_d Rᵀ)‖, σ = precision_scale and σ_b = broad_scale:

        alive − position·e_p − attitude·e_a + position_precision·precision(e_p, σ, σ_b)
        + attitude_precision·precision(e_a, σ, σ_b)
        + success·[e_p < limits[0] and e_a < limits[1]] − rate·‖ω_r‖² − action·‖a − trim‖²

    `weights`: floats or (n,) arrays; `trim`: the action the effort is counted from (None:
    a = 0); `limits`: the success thresholds (m, rad) of the success bonus. The sum runs in
    the order of `REWARD_TERMS`, so that the reward is the sum of its terms bit for bit.
    """
    effort = action if trim is None else action - trim
    scale, broad = weights["precision_scale"], weights["broad_scale"]
    terms = {
        "alive": weights["alive"] + 0.0 * position_error,
        "position": -(weights["position"] * position_error),
        "attitude": -(weights["attitude"] * attitude_error),
        "position_precision": weights["position_precision"]
        * precision(position_error, scale, broad),
        "attitude_precision": weights["attitude_precision"]
        * precision(attitude_error, scale, broad),
        "success": weights["success"] * is_success(position_error, attitude_error, *limits),
        "rate": -(weights["rate"] * _squared_norm(omega_r)),
        "action": -(weights["action"] * _squared_norm(effort)),
    }
    total = terms["alive"]
    for name in REWARD_TERMS[1:]:
        total = total + terms[name]
    return total, terms


def tracking(
    s: RigidState,
    sample: TargetSample,
    action: np.ndarray,
    weights: dict[str, Any],
    trim: np.ndarray | None = None,
    limits: tuple[Any, Any] = (0.1, 0.1),
    error_scale: float | None = None,
) -> Tracking:
    """The observation, reward, errors and reward terms of one world (arrays without a world
    axis: the single env) or of n worlds (a leading axis n: the batched env); one definition
    for both: `observe`, then `reward` (see them for the arguments and the formula)."""
    obs, position_error, attitude_error = observe(s, sample, error_scale)
    total, terms = reward(position_error, attitude_error, s.omega_r, action, weights, trim, limits)
    return Tracking(obs, total, position_error, attitude_error, terms)


def step_info(
    time: Any,
    position_error: Any,
    attitude_error: Any,
    limits: tuple[Any, Any],
    crashed: Any,
    out_of_arena: Any,
    diverged: Any,
) -> dict[str, Any]:
    """The `INFO_KEYS` of a step or a reset, for one world (floats and bools in, Python floats
    and bools out) or n worlds ((n,) arrays); `limits`: the success thresholds (m, rad)."""
    return {
        "time": time,
        "position_error": position_error,
        "attitude_error": attitude_error,
        "is_success": is_success(position_error, attitude_error, *limits),
        "crashed": crashed,
        "out_of_arena": out_of_arena,
        "diverged": diverged,
    }


def hold_diverged(
    diverged: Any,
    step: Tracking,
    crashed: Any,
    far: Any,
    last_obs: np.ndarray,
    last_errors: tuple[Any, Any],
) -> tuple[Tracking, Any, Any]:
    """A step's results where the physics diverged (one world: a bool; n worlds: (n,) bools):
    the last sane observation and errors are kept, the reward and its terms are zero, and
    neither crash nor leaving the arena is claimed (the `diverged` flag tells the story).
    Returns (step, crashed, far) with those worlds' values replaced."""
    if not isinstance(diverged, np.ndarray):  # one world
        if not diverged:
            return step, crashed, far
        terms = dict.fromkeys(step.terms, 0.0)
        return Tracking(last_obs.copy(), 0.0, *last_errors, terms), False, False
    if not diverged.any():
        return step, crashed, far
    keep = ~diverged
    terms = {key: np.where(keep, value, 0.0) for key, value in step.terms.items()}
    held = Tracking(
        np.where(keep[:, None], step.obs, last_obs),
        np.where(keep, step.reward, 0.0),
        np.where(keep, step.position_error, last_errors[0]),
        np.where(keep, step.attitude_error, last_errors[1]),
        terms,
    )
    return held, crashed & keep, far & keep


def on_target(sample: TargetSample) -> RigidState:
    """The state that sits on the target and moves with it (body velocities R_dᵀ p_d', R_dᵀ ω_d):
    where the trim action is read (`InertialEnv.hover_actions`)."""
    target_Rt = _transpose(sample.R)
    return RigidState(
        sample.p, sample.R, _rotate(target_Rt, sample.dp), _rotate(target_Rt, sample.omega)
    )


def sane_state(qpos: np.ndarray, qvel: np.ndarray, max_speed: float) -> Any:
    """Finite positions and every velocity component below `max_speed`, for one world
    ((nq,), (nv,): a bool) or a batch ((n, nq), (n, nv): (n,) bools)."""
    if qpos.ndim == 1:  # one world: on Python floats (a NaN or inf speed makes the sum one)
        v = qvel.tolist()
        return math.isfinite(qpos.sum()) and math.isfinite(sum(v)) and max(map(abs, v)) < max_speed
    return np.isfinite(qpos).all(axis=-1) & (np.abs(qvel) < max_speed).all(axis=-1)


def is_success(
    position_error: Any, attitude_error: Any, position_limit_m: Any, attitude_limit_rad: Any
) -> Any:
    """Both errors below the success thresholds (floats, or per-world arrays)."""
    return (position_error < position_limit_m) & (attitude_error < attitude_limit_rad)
