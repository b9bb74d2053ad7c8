"""The one map between the book's frames (z down) and MuJoCo's (z up).

The book (ch. 2-4) uses a world frame with z pointing down (gravity g = (0, 0, +9.81)) and a body
frame x forward, y right, z down. MuJoCo's world has z up. Both frames are joined by the rotation
T = diag(1, -1, -1) (a half turn about x), applied to the world frame *and* to the body frame:

    p_mj = T p_book,   R_mj = T R_book T,   v_body_mj = T v_body_book,   omega_mj = T omega_book.

T is its own inverse and transpose, so the same functions map both ways. The MJCF models are written
in MuJoCo's frames (rotors on top, thrust along +z); every book formula stays as written, in the
book's frames. Everything here accepts a leading batch axis.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import mujoco
import numba
import numpy as np
from numba.extending import register_jitable

T_FLIP = np.diag([1.0, -1.0, -1.0])
_FLIP = np.array([1.0, -1.0, -1.0])
_FLIP_ROTATION = _FLIP[:, None] * _FLIP[None, :]  # T·R·T = R * this, elementwise


class RigidState(NamedTuple):
    """State of (4.2) in the book's frames: p (m, world), R (world <- body), v_r (m/s, body),
    omega_r (rad/s, body). Each field may carry a leading batch axis."""

    p: np.ndarray
    R: np.ndarray
    v_r: np.ndarray
    omega_r: np.ndarray


def stack_states(states: list[RigidState]) -> RigidState:
    """One RigidState with a leading axis over `states` (each field stacked; one state's
    fields as views with that axis added, without np.stack's cost)."""
    if len(states) == 1:
        return RigidState(*(np.asarray(field, dtype=np.float64)[None] for field in states[0]))
    return RigidState(*(np.stack(field) for field in zip(*states, strict=True)))


def flip_vector(v: np.ndarray) -> np.ndarray:
    """T·v: a world or body vector from one convention to the other (its own inverse)."""
    return np.asarray(v, dtype=float) * _FLIP


def flip_rotation(R: np.ndarray) -> np.ndarray:
    """T·R·T: a world <- body rotation from one convention to the other (its own inverse)."""
    return np.asarray(R, dtype=float) * _FLIP_ROTATION


@register_jitable(inline="always")  # numba compiles it where a compiled function calls it
def quat_matrix_components(w: Any, x: Any, y: Any, z: Any) -> tuple[Any, ...]:
    """The nine entries (row-major) of the rotation of a unit quaternion (w, x, y, z), MuJoCo's
    convention. Plain arithmetic: floats, arrays (`quat_to_matrix`) and the compiled kernels
    (`unit_quat_matrix_components`) run this same Python."""
    return (
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )


@register_jitable(inline="always")
def unit_quat_matrix_components(w: Any, x: Any, y: Any, z: Any) -> tuple[Any, ...]:
    """`quat_matrix_components` of the quaternion (w, x, y, z) normalised first, as
    `quat_to_matrix` normalises: the rotation of a free joint's qpos[3:7] in the compiled step
    kernels (`inertial_gym.envs.tracking`, the rolling disk's hooks, the torpedo's substeps)."""
    norm = np.sqrt(w * w + x * x + y * y + z * z)
    return quat_matrix_components(w / norm, x / norm, y / norm, z / norm)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z), MuJoCo's convention; shape (..., 4)."""
    q = np.asarray(q, dtype=float)
    if q.ndim == 1:  # one env step: MuJoCo's C routine is ~50x cheaper than the numpy path
        out = np.empty(9)
        mujoco.mju_quat2Mat(out, q / math.sqrt(q @ q))
        return out.reshape(3, 3)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    entries = quat_matrix_components(*np.moveaxis(q, -1, 0))
    return np.stack(entries, axis=-1).reshape(q.shape[:-1] + (3, 3))


@numba.njit(cache=True)
def shepperd_quat(R: np.ndarray, q: np.ndarray) -> None:
    """q (4,) = the unit quaternion (w, x, y, z), w >= 0, of one rotation R (3, 3): Shepperd's
    method, from the largest of 4w², 4x², 4y², 4z² (trace and diagonal) for accuracy. Compiled:
    `matrix_to_quat`'s batches and the compiled kernels that need a quaternion call it."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    k, best = 0, tr
    for i in range(3):
        if R[i, i] > best:  # the first largest, as np.argmax
            k, best = i + 1, R[i, i]
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q[0] = s / 4
        q[1] = (R[2, 1] - R[1, 2]) / s
        q[2] = (R[0, 2] - R[2, 0]) / s
        q[3] = (R[1, 0] - R[0, 1]) / s
    else:
        i = k - 1
        j, m = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[m, m])
        q[0] = (R[m, j] - R[j, m]) / s
        q[1 + i] = s / 4
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + m] = (R[m, i] + R[i, m]) / s
    if q[0] < 0:
        for c in range(4):
            q[c] = -q[c]


@numba.njit(cache=True)
def _shepperd_batch(R: np.ndarray, q: np.ndarray) -> None:
    for n in range(R.shape[0]):
        shepperd_quat(R[n], q[n])


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) with w >= 0 of a rotation matrix: one (MuJoCo's
    mju_mat2Quat) or a batch (..., 3, 3) (Shepperd's method, compiled: `shepperd_quat`)."""
    R = np.asarray(R, dtype=float)
    if R.ndim == 2:
        q = np.empty(4)
        mujoco.mju_mat2Quat(q, R.ravel())
        return q if q[0] >= 0 else -q
    batch = R.shape[:-2]
    flat = np.ascontiguousarray(R.reshape(-1, 3, 3))
    q = np.empty((flat.shape[0], 4))
    _shepperd_batch(flat, q)
    return q.reshape(*batch, 4)


def state_from_mujoco(qpos: np.ndarray, qvel: np.ndarray) -> RigidState:
    """Book-frame state of a free body from MuJoCo's qpos (pos, quat) and qvel.

    MuJoCo's free joint stores the world-frame linear velocity and the body-frame angular velocity.
    """
    qpos = np.asarray(qpos, dtype=float)
    qvel = np.asarray(qvel, dtype=float)
    if qpos.ndim == 1:  # one body, as in an env step: the same maps with fewer array calls
        R = flip_rotation(quat_to_matrix(qpos[3:7]))
        v_r = R.T @ flip_vector(qvel[0:3])  # (4.2 i), as the einsum below
        return RigidState(flip_vector(qpos[0:3]), R, v_r, flip_vector(qvel[3:6]))
    R = flip_rotation(quat_to_matrix(qpos[..., 3:7]))
    p = flip_vector(qpos[..., 0:3])
    v_world = flip_vector(qvel[..., 0:3])
    v_r = np.einsum("...ji,...j->...i", R, v_world)  # v_r = R^T p_dot, (4.2 i)
    return RigidState(p, R, v_r, flip_vector(qvel[..., 3:6]))


def state_to_mujoco(state: RigidState) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo free-joint (qpos, qvel) of a book-frame state; inverse of `state_from_mujoco`."""
    p, R, v_r, omega_r = (np.asarray(x, dtype=float) for x in state)
    quat = matrix_to_quat(flip_rotation(R))
    v_world = np.einsum("...ij,...j->...i", R, v_r)
    qpos = np.concatenate([flip_vector(p), quat], axis=-1)
    qvel = np.concatenate([flip_vector(v_world), flip_vector(omega_r)], axis=-1)
    return qpos, qvel
