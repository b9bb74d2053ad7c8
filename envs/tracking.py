"""The per-step formulas of every env, written once for one world (arrays without a world axis:
the single env) or n worlds (a leading axis n: the batched env): the observation, the reward,
the errors, the sanity of a state, success.

The observation, the reward's terms and the errors are one function of one world, `_world`,
compiled by numba (with `precision`, `so3.log_components` and `frames.quat_matrix_components`,
the same Python functions the rest of the package runs). A step starts from MuJoCo's qpos and
qvel: `tracking_mujoco` converts them to the book's frames (`_free_body`), runs `_world` and
tests the state's sanity (`_sane`) in one call, which the single env makes on its world and
the batched env over its worlds (`_mujoco_batch`); `tracking` takes a book-frame state instead
(the reset's trim, the sensed observations). A step then pays one call (a few µs) instead of
some forty numpy calls on 3-vectors; a process compiles it once (numba caches it beside this
file). The kernels use numpy's error model (a division by zero gives inf or NaN, as in numpy,
not a ZeroDivisionError; no divisor here can be zero: the scales are checked > 0): the same
bits, without a test before each division (the batch of 4096 worlds 1.51 -> 1.34 ms).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numba
import numpy as np

from inertial_gym.controllers.base import OBSERVATION_DIMS
from inertial_gym.envs.targets import TargetSample
from inertial_gym.models import so3
from inertial_gym.models.frames import RigidState, unit_quat_matrix_components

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
target, a unit vector far from it (`tracking`)."""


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


def precision(error: Any, scale: Any, broad_scale: Any = None) -> Any:
    """1 / (1 + (error/scale)²): 1 on the target, 1/2 at `scale`, with a slope that stays large
    close to the target (its steepest, 3√3/(8·scale), at error = scale/√3), unlike a linear
    penalty's constant one. With `broad_scale`: the mean of that kernel and the same kernel at
    `broad_scale`, whose slope carries on where the first has flattened (the first's falls as
    1/error³). Plain arithmetic: floats, arrays, and the kernel below (numba compiles it)."""
    x = error / scale
    near = 1.0 / (1.0 + x * x)
    if broad_scale is None:
        return near
    y = error / broad_scale
    return 0.5 * near + 0.5 / (1.0 + y * y)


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
"""The reward's terms, in the order `tracking` sums them: each signed, as it enters the sum
(``info["reward_terms"]``; a penalty's term is negative)."""

WEIGHT_KEYS = (*REWARD_TERMS, "precision_scale", "broad_scale")
"""The reward weights in the order the kernel reads them (the terms', then the kernels' scales)."""


class Tracking(NamedTuple):
    """What `tracking` returns for one world (floats) or n worlds ((n,) arrays)."""

    obs: np.ndarray
    reward: Any
    position_error: Any
    attitude_error: Any
    terms: dict[str, Any]
    """The reward's terms (`REWARD_TERMS`), whose sum is the reward."""


# inlined into the kernels (``inline="always"``): a call of the compiled log from the batch
# loop cost ~200 ns a world (the loop's state spilled around it), inlined ~10 ns (the same
# arithmetic, so the same bits)
_log = numba.njit(cache=True, error_model="numpy", inline="always")(so3.log_components)
_precision = numba.njit(cache=True, error_model="numpy", inline="always")(precision)


@numba.njit(cache=True)
def _scratch() -> tuple[np.ndarray, np.ndarray]:
    """What `_row_world_into` works in (a batch allocates it once): (10, 3) vectors (p, v_r, w
    of the state, `_world_into`'s diff and att, the target's p, dp, ddp, ω, dω) and (3, 3, 3)
    matrices (R, m, the target's R). Its pieces are taken by an index, views numba builds
    inline (a reshape calls its runtime, ~60 ns a world)."""
    return np.empty((10, 3)), np.empty((3, 3, 3))


@numba.njit(cache=True, error_model="numpy", inline="always")
def _rt(R: np.ndarray, x: np.ndarray, out: np.ndarray, at: int) -> None:
    """out[at:at + 3] = Rᵀ x."""
    for k in range(3):
        out[at + k] = R[0, k] * x[0] + R[1, k] * x[1] + R[2, k] * x[2]


@numba.njit(cache=True, error_model="numpy")
def _world(p, R, v_r, w, tp, tdp, tddp, tR, tw, tdw, action, trim, wt, limits, scale, o, terms):
    """One world's observation (into `o`), reward terms (into `terms`), reward and errors (see
    `tracking`); book frames throughout, R world <- body, the arguments in `RigidState`'s then
    `TargetSample`'s order. Numba compiles it; `_batch` runs it over a batch, the single env
    calls it on its one world."""
    diff, m, att = np.empty(3), np.empty((3, 3)), np.empty(3)
    return _world_into(p, R, v_r, w, tp, tdp, tddp, tR, tw, tdw, action, trim, wt, limits,
                       scale, o, terms, diff, m, att)  # fmt: skip


@numba.njit(cache=True, error_model="numpy", inline="always")
def _world_into(
    p, R, v_r, w, tp, tdp, tddp, tR, tw, tdw, action, trim, wt, limits, scale, o, terms, diff,
    m, att,
):  # fmt: skip
    """`_world` with its scratch arrays given (diff (3,), m (3, 3), att (3,)): a batch
    allocates them once, not per world. The helpers of a world's step are inlined into the
    batch loop (``inline="always"``): 2.2 -> 1.1 ms for 4096 worlds, bit for bit the same,
    for ~3 s more of numba's first compile (then cached)."""
    for k in range(3):
        diff[k] = tp[k] - p[k]
    # Log(R_d Rᵀ): the geodesic from R to R_d (§1.6), as `so3.log` (`so3.log_components`)
    for j in range(3):
        for k in range(3):
            m[j, k] = tR[j, 0] * R[k, 0] + tR[j, 1] * R[k, 1] + tR[j, 2] * R[k, 2]
    att[0], att[1], att[2] = _log(
        m[0, 0], m[0, 1], m[0, 2], m[1, 0], m[1, 1], m[1, 2], m[2, 0], m[2, 1], m[2, 2]
    )
    # the observation, in `TrackingObservation`'s order (controllers.base)
    _rt(R, diff, o, 0)
    for j in range(3):
        for k in range(3):
            o[3 + 3 * j + k] = R[j, k]
    for k in range(3):
        o[12 + k] = v_r[k]
        o[15 + k] = w[k]
    _rt(R, tdp, o, 18)
    _rt(R, tddp, o, 21)
    _rt(R, att, o, 24)
    _rt(tR, tw, o, 27)
    _rt(tR, tdw, o, 30)
    e_p = math.sqrt(diff[0] * diff[0] + diff[1] * diff[1] + diff[2] * diff[2])
    e_a = math.sqrt(att[0] * att[0] + att[1] * att[1] + att[2] * att[2])
    if scale > 0.0:  # from v2 on: e/(‖e‖ + s) of both errors (body frame), `ERROR_SCALE`
        for k in range(3):
            o[33 + k] = o[k] / (e_p + scale)
            o[36 + k] = o[24 + k] / (e_a + scale)
    # the reward's terms, in the order of `REWARD_TERMS`, and their sum in that order
    rate = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    effort = 0.0
    for k in range(action.shape[0]):
        d = action[k] - trim[k]
        effort += d * d
    success = 1.0 if (e_p < limits[0]) & (e_a < limits[1]) else 0.0
    terms[0] = wt[0]
    terms[1] = -(wt[1] * e_p)
    terms[2] = -(wt[2] * e_a)
    terms[3] = wt[3] * _precision(e_p, wt[8], wt[9])
    terms[4] = wt[4] * _precision(e_a, wt[8], wt[9])
    terms[5] = wt[5] * success
    terms[6] = -(wt[6] * rate)
    terms[7] = -(wt[7] * effort)
    total = terms[0]
    for k in range(1, 8):
        total = total + terms[k]
    return total, e_p, e_a


@numba.njit(cache=True, error_model="numpy")
def _batch(
    p, R, v_r, w, tp, tdp, tddp, tR, tw, tdw, actions, trims, wt, limits, scale, obs, terms,
    rewards, errors,
):  # fmt: skip
    """`_world` on each of n worlds (the same arguments with a leading world axis)."""
    diff, m, att = np.empty(3), np.empty((3, 3)), np.empty(3)
    for i in range(p.shape[0]):
        rewards[i], errors[i, 0], errors[i, 1] = _world_into(
            p[i], R[i], v_r[i], w[i], tp[i], tdp[i], tddp[i], tR[i], tw[i], tdw[i], actions[i],
            trims[i], wt[i], limits[i], scale, obs[i], terms[i], diff, m, att,
        )  # fmt: skip


@numba.njit(cache=True, error_model="numpy", inline="always")
def _free_body(qpos, qvel, p, R, v_r, w):
    """`frames.state_from_mujoco` of one world's free joint (qpos[:7], qvel[:6]) into p, R,
    v_r, w: the book's frames, p = T p_mj, R = T R_mj T, v_r = Rᵀ T v_mj (4.2 i), w = T ω_mj
    (T = diag(1, -1, -1)); the quaternion normalised first, as `frames.quat_to_matrix`."""
    m = unit_quat_matrix_components(qpos[3], qpos[4], qpos[5], qpos[6])
    flip = (1.0, -1.0, -1.0)
    for j in range(3):
        p[j] = qpos[j] * flip[j]
        w[j] = qvel[3 + j] * flip[j]
        for k in range(3):
            R[j, k] = m[3 * j + k] * (flip[j] * flip[k])
    for k in range(3):
        v_r[k] = R[0, k] * qvel[0] - R[1, k] * qvel[1] - R[2, k] * qvel[2]


@numba.njit(cache=True, error_model="numpy", inline="always")
def _sane(qpos, qvel, max_speed):
    """Finite positions and every velocity component below `max_speed` (`sane_state`)."""
    for x in qpos:
        if not math.isfinite(x):
            return False
    for x in qvel:
        if not abs(x) < max_speed:  # a NaN speed fails too
            return False
    return True


@numba.njit(cache=True, error_model="numpy", inline="always")
def _mujoco_world_into(
    qpos, qvel, max_speed, tp, tdp, tddp, tR, tw, tdw, action, trim, wt, limits, scale, o, terms,
    vectors, mats,
):  # fmt: skip
    """`_world` of the free body in (qpos, qvel) (`_free_body`), and `_sane` of the state,
    in the scratch of `_scratch` (its first five vectors, its first two matrices)."""
    p, v_r, w, diff, att = vectors[0], vectors[1], vectors[2], vectors[3], vectors[4]
    R, m = mats[0], mats[1]
    _free_body(qpos, qvel, p, R, v_r, w)
    total, e_p, e_a = _world_into(p, R, v_r, w, tp, tdp, tddp, tR, tw, tdw, action, trim, wt,
                                  limits, scale, o, terms, diff, m, att)  # fmt: skip
    return total, e_p, e_a, _sane(qpos, qvel, max_speed)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _row_world_into(
    qpos, qvel, max_speed, row, action, trim, wt, limits, scale, o, terms, vectors, mats
):  # fmt: skip
    """`_mujoco_world_into` of a target given as its row (TARGET_SIZE,) (`pack_samples`),
    copied into the scratch (`_scratch`'s last five vectors and last matrix) first: the
    kernel then reads it ~40 % faster than through views of the row (190 -> 118 ns a world
    at 4096 quadrotor worlds, hot; the same bits)."""
    tp, tdp, tddp, tw, tdw = vectors[5], vectors[6], vectors[7], vectors[8], vectors[9]
    tR = mats[2]
    for k in range(3):
        tp[k], tdp[k], tddp[k] = row[k], row[3 + k], row[6 + k]
        tw[k], tdw[k] = row[18 + k], row[21 + k]
        for j in range(3):
            tR[k, j] = row[9 + 3 * k + j]
    return _mujoco_world_into(qpos, qvel, max_speed, tp, tdp, tddp, tR, tw, tdw, action, trim,
                              wt, limits, scale, o, terms, vectors, mats)  # fmt: skip


@numba.njit(cache=True, error_model="numpy")
def _mujoco_row(qpos, qvel, max_speed, row, action, trim, wt, limits, scale, o, terms):
    """`_row_world_into` of one world: the single env's step."""
    vectors, mats = _scratch()
    return _row_world_into(qpos, qvel, max_speed, row, action, trim, wt, limits, scale, o,
                           terms, vectors, mats)  # fmt: skip


@numba.njit(cache=True, error_model="numpy")
def _mujoco_batch(
    states, qpos_at, nq, qvel_at, nv, max_speed, rows, actions, trims, wt, limits, scale, obs,
    terms, rewards, errors, sane,
):  # fmt: skip
    """`_row_world_into` of each of n worlds, read in place from their state vectors (n,
    nstate: qpos at columns qpos_at to qpos_at + nq, qvel at qvel_at to qvel_at + nv) and
    their targets' rows (n, TARGET_SIZE); the other arguments with a leading world axis."""
    vectors, mats = _scratch()
    for i in range(states.shape[0]):
        rewards[i], errors[i, 0], errors[i, 1], sane[i] = _row_world_into(
            states[i, qpos_at : qpos_at + nq], states[i, qvel_at : qvel_at + nv], max_speed,
            rows[i], actions[i], trims[i], wt[i], limits[i], scale, obs[i], terms[i], vectors,
            mats,
        )  # fmt: skip


@numba.njit(cache=True, error_model="numpy")
def _sane_batch(qpos, qvel, max_speed, sane):
    for i in range(qpos.shape[0]):
        sane[i] = _sane(qpos[i], qvel[i], max_speed)


def _kernel_array(x: Any) -> np.ndarray:
    """`x` as the compiled kernels take a batch's arrays: float64, C-contiguous and writable
    (a copy only where it is not), so that numba compiles each kernel for one signature (its
    first call in a process, without a cache, costs seconds)."""
    if (
        type(x) is np.ndarray
        and x.dtype == np.float64
        and x.flags.c_contiguous
        and x.flags.writeable
    ):
        return x  # the common case, without np.require's cost (~3 us a call)
    return np.require(x, np.float64, ("C", "W"))


def weight_table(weights: dict[str, Any]) -> np.ndarray:
    """The reward weights (floats, or (n,) arrays) as `tracking`'s kernel reads them: (10,) in
    `WEIGHT_KEYS` order, or (n, 10)."""
    values = [weights[key] for key in WEIGHT_KEYS]
    try:
        table = np.array(values, dtype=np.float64)
    except ValueError:  # floats and arrays mixed
        n = max(np.size(v) for v in values)
        return np.stack([np.broadcast_to(v, (n,)) for v in values], axis=-1).astype(np.float64)
    return table.T if table.ndim == 2 else table  # (10, n) -> (n, 10)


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
    for both, compiled (`_world`).

    The observation ((OBSERVATION_DIM,) or (n, OBSERVATION_DIM); with `error_scale`, the v2
    observation, the errors scaled to e/(‖e‖ + error_scale) appended: what a learner's input
    normalisation cannot give it from the raw errors, whose spread over training hides the
    centimetres of the success criteria); the reward; the position (m) and attitude (rad,
    geodesic) errors (floats, or (n,) arrays); the terms. `weights`: the reward weights,
    floats or (n,) arrays; `trim`: the action the effort is counted from (None: a = 0);
    `limits`: the success thresholds (m, rad) of the success bonus.

    The reward, with e_p = ‖p_d − p‖, e_a = ‖Log(R_d Rᵀ)‖, σ = precision_scale and
    σ_b = broad_scale, summed in the order of `REWARD_TERMS` (so the reward is the sum of its
    terms bit for bit):

        alive − position·e_p − attitude·e_a + position_precision·precision(e_p, σ, σ_b)
        + attitude_precision·precision(e_a, σ, σ_b)
        + success·[e_p < limits[0] and e_a < limits[1]] − rate·‖ω_r‖² − action·‖a − trim‖²
    """
    table = weight_table(weights)
    scale = -1.0 if error_scale is None else float(error_scale)
    dim = OBSERVATION_DIMS[error_scale is not None]
    action = np.asarray(action, dtype=np.float64)
    trim = np.zeros_like(action) if trim is None else np.asarray(trim, dtype=np.float64)
    if s.p.ndim == 1:  # one world
        obs, terms = np.empty(dim), np.empty(len(REWARD_TERMS))
        bounds = np.array(limits, dtype=np.float64)
        total, e_p, e_a = _world(*s, *sample, action, trim, table, bounds, scale, obs, terms)
        return Tracking(obs, total, e_p, e_a, dict(zip(REWARD_TERMS, terms.tolist(), strict=True)))
    n = len(s.p)
    fields = [_kernel_array(x) for x in (*s, *sample)]
    limit_columns = [np.broadcast_to(np.asarray(x, dtype=np.float64), (n,)) for x in limits]
    bounds = np.stack(limit_columns, axis=-1)
    table = _kernel_array(np.broadcast_to(table, (n, len(WEIGHT_KEYS))))
    actions = _kernel_array(np.broadcast_to(action, (n, action.shape[-1])))
    trims = _kernel_array(np.broadcast_to(trim, (n, trim.shape[-1])))
    obs, terms = np.empty((n, dim)), np.empty((n, len(REWARD_TERMS)))
    rewards, errors = np.empty(n), np.empty((n, 2))
    _batch(*fields, actions, trims, table, bounds, scale, obs, terms, rewards, errors)
    named = {key: terms[:, k] for k, key in enumerate(REWARD_TERMS)}
    return Tracking(obs, rewards, errors[:, 0], errors[:, 1], named)


def tracking_mujoco(
    qpos: np.ndarray,
    qvel: np.ndarray,
    rows: np.ndarray,
    action: np.ndarray,
    table: np.ndarray,
    trim: np.ndarray,
    limits: np.ndarray,
    error_scale: float | None,
    max_speed: float,
) -> tuple[Tracking, Any]:
    """`tracking` of the vehicle's free body in MuJoCo's (qpos, qvel) ((nq,), (nv,): one
    world; (n, nq), (n, nv): n worlds) against its targets' rows ((TARGET_SIZE,) or (n,
    TARGET_SIZE): `targets.pack_samples`, as the tracks hold them), the conversion to the
    book's frames (`frames.state_from_mujoco`) compiled with it, and `sane_state` of the same
    state: what a step of either env computes, in one call. `table`: `weight_table`'s (10,)
    or (n, 10); `trim` (nu,) or (n, nu); `limits`: the success thresholds (m, rad), (2,) or
    (n, 2), all float64. Returns (the `Tracking`, the sanity: a bool or (n,) bools)."""
    if qpos.ndim == 1:  # one world
        scale = -1.0 if error_scale is None else float(error_scale)
        dim = OBSERVATION_DIMS[error_scale is not None]
        obs, terms = np.empty(dim), np.empty(len(REWARD_TERMS))
        total, e_p, e_a, sane = _mujoco_row(
            qpos, qvel, max_speed, rows, action, trim, table, limits, scale, obs, terms
        )
        named = dict(zip(REWARD_TERMS, terms.tolist(), strict=True))
        return Tracking(obs, total, e_p, e_a, named), sane
    nq = qpos.shape[-1]
    states = np.concatenate([qpos, qvel], axis=-1)
    return tracking_states(states, (0, nq, nq, qvel.shape[-1]), rows, action, table, trim,
                           limits, error_scale, max_speed)  # fmt: skip


def tracking_states(
    states: np.ndarray,
    columns: tuple[int, int, int, int],
    rows: np.ndarray,
    action: np.ndarray,
    table: np.ndarray,
    trim: np.ndarray,
    limits: np.ndarray,
    error_scale: float | None,
    max_speed: float,
) -> tuple[Tracking, np.ndarray]:
    """`tracking_mujoco` of n worlds given as their state vectors (n, nstate), qpos and qvel
    at `columns` (qpos's first column, nq, qvel's first column, nv), and their targets as
    rows (n, TARGET_SIZE; `targets.pack_samples`): the batched env's step, which has both as
    arrays already, so the kernel reads them in place."""
    scale = -1.0 if error_scale is None else float(error_scale)
    n = len(states)
    dim = OBSERVATION_DIMS[error_scale is not None]
    arrays = [_kernel_array(x) for x in (states, rows, action, trim, table, limits)]
    obs, terms = np.empty((n, dim)), np.empty((n, len(REWARD_TERMS)))
    rewards, errors, sane = np.empty(n), np.empty((n, 2)), np.empty(n, dtype=np.bool_)
    states, rows, action, trim, table, limits = arrays
    _mujoco_batch(
        states, *columns, max_speed, rows, action, trim, table, limits, scale, obs, terms,
        rewards, errors, sane,
    )  # fmt: skip
    named = {key: terms[:, k] for k, key in enumerate(REWARD_TERMS)}
    return Tracking(obs, rewards, errors[:, 0], errors[:, 1], named), sane


_NO_REWARD = dict.fromkeys(WEIGHT_KEYS, 1.0)


def observe(
    s: RigidState, sample: TargetSample, error_scale: float | None = None
) -> tuple[np.ndarray, Any, Any]:
    """The observation of state `s` tracking `sample` and its position (m) and attitude (rad)
    errors, for one world or n worlds: `tracking`'s, the reward aside."""
    no_action = np.zeros(np.shape(s.p)[:-1] + (1,))  # the reward is not read
    step = tracking(s, sample, no_action, _NO_REWARD, None, (0.1, 0.1), error_scale)
    return step.obs, step.position_error, step.attitude_error


_NO_REWARD_TABLE = weight_table(_NO_REWARD)


def observe_mujoco(
    qpos: np.ndarray, qvel: np.ndarray, rows: np.ndarray, error_scale: float | None = None
) -> tuple[np.ndarray, Any, Any]:
    """`observe` of the free body in MuJoCo's (qpos, qvel) against its targets' rows, one
    world or n worlds: `tracking_mujoco`'s observation and errors, the reward aside (a
    reset's first observation: the same kernel as the steps')."""
    n = qpos.shape[:-1]
    table = np.tile(_NO_REWARD_TABLE, n + (1,))
    no_action, limits = np.zeros(n + (1,)), np.full(n + (2,), 0.1)
    step, _ = tracking_mujoco(qpos, qvel, rows, no_action, table, no_action, limits,
                              error_scale, math.inf)  # fmt: skip
    return step.obs, step.position_error, step.attitude_error


def on_target(sample: TargetSample) -> RigidState:
    """The state that sits on the target and moves with it (body velocities R_dᵀ p_d', R_dᵀ ω_d):
    where the trim action is read (`InertialEnv.hover_actions`)."""
    target_Rt = np.swapaxes(sample.R, -1, -2)
    return RigidState(
        sample.p, sample.R, so3.rotate(target_Rt, sample.dp), so3.rotate(target_Rt, sample.omega)
    )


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


def sane_state(qpos: np.ndarray, qvel: np.ndarray, max_speed: float) -> Any:
    """Finite positions and every velocity component below `max_speed`, for one world
    ((nq,), (nv,): a bool) or a batch ((n, nq), (n, nv): (n,) bools)."""
    if qpos.ndim == 1:  # one world
        return bool(_sane(qpos, qvel, float(max_speed)))
    sane = np.empty(len(qpos), dtype=np.bool_)
    _sane_batch(qpos, qvel, float(max_speed), sane)
    return sane


def is_success(
    position_error: Any, attitude_error: Any, position_limit_m: Any, attitude_limit_rad: Any
) -> Any:
    """Both errors below the success thresholds (floats, or per-world arrays)."""
    return (position_error < position_limit_m) & (attitude_error < attitude_limit_rad)
