"""The per-step formulas of every env, written once for one world (arrays without a world axis:
the single env) or n worlds (a leading axis n: the batched env): the observation, the reward,
the errors, the sanity of a state, success."""

from __future__ import annotations

import math
from typing import Any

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


def tracking(
    s: RigidState,
    sample: TargetSample,
    action: np.ndarray,
    weights: dict[str, Any],
    trim: np.ndarray | None = None,
    limits: tuple[Any, Any] = (0.1, 0.1),
    error_scale: float | None = None,
) -> tuple[np.ndarray, Any, Any, Any]:
    """The observation, reward and errors of one world (arrays without a world axis: the single
    env) or of n worlds (a leading axis n: the batched env); one definition for both.

    Returns the observation ((OBSERVATION_DIM,) or (n, OBSERVATION_DIM); with `error_scale`, the
    v2 observation: `scaled_errors` appended), the reward, and the position (m) and attitude
    (rad, geodesic) errors (floats, or (n,) arrays). `weights`: the reward weights, floats or
    (n,) arrays; `trim`: the action the effort is counted from (None: a = 0); `limits`: the
    success thresholds (m, rad) of the success bonus.

    The reward, with e_p = ‖p_d − p‖, e_a = ‖Log(R_d Rᵀ)‖, σ = precision_scale and
    σ_b = broad_scale:

        alive − position·e_p − attitude·e_a + position_precision·precision(e_p, σ, σ_b)
        + attitude_precision·precision(e_a, σ, σ_b)
        + success·[e_p < limits[0] and e_a < limits[1]] − rate·‖ω_r‖² − action·‖a − trim‖²
    """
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
    effort = action if trim is None else action - trim
    scale, broad = weights["precision_scale"], weights["broad_scale"]
    reward = (
        weights["alive"]
        - weights["position"] * position_error
        - weights["attitude"] * attitude_error
        + weights["position_precision"] * precision(position_error, scale, broad)
        + weights["attitude_precision"] * precision(attitude_error, scale, broad)
        + weights["success"] * is_success(position_error, attitude_error, *limits)
        - weights["rate"] * _squared_norm(s.omega_r)
        - weights["action"] * _squared_norm(effort)
    )
    return obs, reward, position_error, attitude_error


def on_target(sample: TargetSample) -> RigidState:
    """The state that sits on the target and moves with it (body velocities R_dᵀ p_d', R_dᵀ ω_d):
    where the trim action is read (`InertialEnv._trim_actions`)."""
    target_Rt = _transpose(sample.R)
    return RigidState(
        sample.p, sample.R, _rotate(target_Rt, sample.dp), _rotate(target_Rt, sample.omega)
    )


def sane_state(qpos: np.ndarray, qvel: np.ndarray, max_speed: float) -> Any:
    """Finite positions and every velocity component below `max_speed`, for one world
    ((nq,), (nv,): a bool) or a batch ((n, nq), (n, nv): (n,) bools)."""
    if qpos.ndim == 1:  # one world: two reductions instead of four
        return math.isfinite(qpos.sum()) and float(np.abs(qvel).max()) < max_speed
    return np.isfinite(qpos).all(axis=-1) & (np.abs(qvel) < max_speed).all(axis=-1)


def is_success(
    position_error: Any, attitude_error: Any, position_limit_m: Any, attitude_limit_rad: Any
) -> Any:
    """Both errors below the success thresholds (floats, or per-world arrays)."""
    return (position_error < position_limit_m) & (attitude_error < attitude_limit_rad)
