"""The vehicle's clearance above the floor in closed form: the crash test of the vehicles that
fly with MuJoCo's contacts off.

Why: a flying vehicle's episode ends when it first touches the floor, so MuJoCo's contact
dynamics never act in one; yet with contacts on, every RK4 stage runs the collision pipeline
and the constraint stage: 20-30 % of a flying vehicle's mj_step (the quadrotor hovering: 28.3
us against 21.9 with contacts off, the helicopter 26.9 against 22.5; interleaved, one run).
The MJCF of those vehicles turns contacts off (``<flag contact="disable"/>``; flight is bit
for bit the same, nothing touches in flight) and the env asks this module instead whether a
collision geom of the vehicle reaches the floor.

The distance of a convex geom from the plane n·x = d is its centre's height n·c − d less its
support extent along n (u: n in the geom's frame, s: MuJoCo's geom_size):

    box        s₀|u₀| + s₁|u₁| + s₂|u₂|
    cylinder   s₁|u₂| + s₀·√(u₀² + u₁²)       (radius s₀, half-height s₁, axis z)
    capsule    s₁|u₂| + s₀                     (radius s₀, half-length s₁)
    sphere     s₀
    ellipsoid  √((s₀u₀)² + (s₁u₁)² + (s₂u₂)²)

MuJoCo's own narrowphase (`mujoco.mj_geomDistance`) gives the same distances to 1e-9 m on
random poses of every vehicle (tests/test_floor.py).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numba
import numpy as np

from inertial_gym.models.frames import unit_quat_matrix_components

FLOOR = "floor"
"""The plane the crash tests read (named so in each vehicle's MJCF or the shared scene)."""

_BOX, _CYLINDER, _CAPSULE, _SPHERE, _ELLIPSOID = (
    int(mujoco.mjtGeom.mjGEOM_BOX),
    int(mujoco.mjtGeom.mjGEOM_CYLINDER),
    int(mujoco.mjtGeom.mjGEOM_CAPSULE),
    int(mujoco.mjtGeom.mjGEOM_SPHERE),
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID),
)
SUPPORTED = frozenset({_BOX, _CYLINDER, _CAPSULE, _SPHERE, _ELLIPSOID})


def contacts_disabled(model: mujoco.MjModel) -> bool:
    """MuJoCo's contacts are off in `model` (``<flag contact="disable"/>``)."""
    return bool(model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONTACT))


@numba.njit(cache=True)
def _clearance(qpos, normal, offset, types, sizes, positions, rotations):  # fmt: skip
    """The least distance from the plane of the geoms (body frame: positions (k, 3), rotations
    (k, 3, 3) body-from-geom) of the free body at qpos[:7] (MuJoCo's position, quaternion)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = unit_quat_matrix_components(
        qpos[3], qpos[4], qpos[5], qpos[6]
    )
    n0, n1, n2 = normal[0], normal[1], normal[2]
    b0 = r00 * n0 + r10 * n1 + r20 * n2  # the normal in the body frame, Rᵀn
    b1 = r01 * n0 + r11 * n1 + r21 * n2
    b2 = r02 * n0 + r12 * n1 + r22 * n2
    height = n0 * qpos[0] + n1 * qpos[1] + n2 * qpos[2] - offset
    best = np.inf
    for k in range(types.shape[0]):
        centre = height + b0 * positions[k, 0] + b1 * positions[k, 1] + b2 * positions[k, 2]
        g = rotations[k]
        u0 = g[0, 0] * b0 + g[1, 0] * b1 + g[2, 0] * b2  # the normal in the geom's frame
        u1 = g[0, 1] * b0 + g[1, 1] * b1 + g[2, 1] * b2
        u2 = g[0, 2] * b0 + g[1, 2] * b1 + g[2, 2] * b2
        s = sizes[k]
        kind = types[k]
        if kind == _BOX:
            extent = s[0] * abs(u0) + s[1] * abs(u1) + s[2] * abs(u2)
        elif kind == _CYLINDER:
            extent = s[1] * abs(u2) + s[0] * np.sqrt(max(u0 * u0 + u1 * u1, 0.0))
        elif kind == _CAPSULE:
            extent = s[1] * abs(u2) + s[0]
        elif kind == _SPHERE:
            extent = s[0]
        else:  # ellipsoid
            extent = np.sqrt((s[0] * u0) ** 2 + (s[1] * u1) ** 2 + (s[2] * u2) ** 2)
        best = min(best, centre - extent)
    return best


@numba.njit(cache=True)
def _clearance_batch(qpos, normal, offset, types, sizes, positions, rotations, out):  # fmt: skip
    for i in range(qpos.shape[0]):
        out[i] = _clearance(qpos[i], normal, offset, types, sizes, positions, rotations)


@numba.njit(cache=True)
def _touches_batch(qpos, normal, offset, reach, types, sizes, positions, rotations, out):
    """`_clearance` <= 0 of each world, skipped where the body's origin is more than `reach`
    above the plane (no geom can then touch it: a geom's points lie within `reach` of it)."""
    for i in range(qpos.shape[0]):
        q = qpos[i]
        height = normal[0] * q[0] + normal[1] * q[1] + normal[2] * q[2] - offset
        if height > reach:
            out[i] = False
        else:
            out[i] = _clearance(q, normal, offset, types, sizes, positions, rotations) <= 0.0


def _bounding_radius(kind: int, s: np.ndarray) -> float:
    """The radius of a sphere about the geom's centre that holds it (MuJoCo's geom_size `s`)."""
    if kind == _BOX:
        return float(np.sqrt(s[0] ** 2 + s[1] ** 2 + s[2] ** 2))
    if kind == _CYLINDER:
        return float(np.sqrt(s[0] ** 2 + s[1] ** 2))
    if kind == _CAPSULE:
        return float(s[0] + s[1])
    return float(max(s[0], s[1], s[2]) if kind == _ELLIPSOID else s[0])


def floor_clearance(model: mujoco.MjModel, body: int) -> FloorClearance | None:
    """The crash test of a model whose contacts are off and that has a floor: the clearance of
    free body `body` (`FloorClearance`); None otherwise (the contact sensor's, if any, or none)."""
    has_floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR) >= 0
    return FloorClearance(model, body) if has_floor and contacts_disabled(model) else None


class FloorClearance:
    """The floor and the collision geoms of the free body `body` that can touch it (MuJoCo's
    contype/conaffinity filter), read from `model` once; calling it on qpos ((nq,) or (n, nq),
    the free joint first) gives the clearance in metres (a float or (n,) floats): < 0 where a
    geom is in the floor. A geom type without a closed form here (a mesh, a plane) is a
    ValueError at construction."""

    def __init__(self, model: mujoco.MjModel, body: int) -> None:
        floor = model.geom(FLOOR)
        if model.geom_type[floor.id] != mujoco.mjtGeom.mjGEOM_PLANE or floor.bodyid[0] != 0:
            raise ValueError("the floor must be a plane of the world body")
        rotation = np.empty(9)
        mujoco.mju_quat2Mat(rotation, model.geom_quat[floor.id])
        self.normal = rotation.reshape(3, 3)[:, 2].copy()
        self.offset = float(self.normal @ model.geom_pos[floor.id])
        contype, conaffinity = model.geom_contype[floor.id], model.geom_conaffinity[floor.id]
        geoms = [
            g
            for g in range(model.ngeom)
            if model.geom_bodyid[g] == body
            and (model.geom_contype[g] & conaffinity or model.geom_conaffinity[g] & contype)
        ]
        unsupported = {int(model.geom_type[g]) for g in geoms} - SUPPORTED
        if unsupported:
            names = [mujoco.mjtGeom(t).name for t in sorted(unsupported)]
            raise ValueError(f"no closed-form floor clearance for geom types {names}")
        self.geoms = np.array(geoms, dtype=np.int64)
        self.types = model.geom_type[self.geoms].astype(np.int64)
        self.sizes = model.geom_size[self.geoms].astype(np.float64)
        self.positions = model.geom_pos[self.geoms].astype(np.float64)
        self.rotations = np.empty((len(geoms), 3, 3))
        for row, g in enumerate(geoms):
            mujoco.mju_quat2Mat(self.rotations[row].reshape(9), model.geom_quat[g])
        # the farthest any point of the geoms lies from the body's origin (each geom's centre
        # distance plus its bounding sphere), with a margin for rounding: `touches` skips the
        # geoms of a body whose origin is higher than this above the floor
        radii = [_bounding_radius(int(t), s) for t, s in zip(self.types, self.sizes, strict=True)]
        centres = np.linalg.norm(self.positions, axis=1)
        self.reach = float(max(centres + radii, default=0.0)) + 1e-6

    def touches(self, qpos: np.ndarray) -> Any:
        """Clearance <= 0 (a geom in or on the floor), a bool or (n,) bools: `__call__`'s
        test, without the geoms' distances where the body is higher than `reach`."""
        if qpos.ndim == 1:  # one world: the clearance itself costs no more
            return self(qpos) <= 0.0
        parts = (self.types, self.sizes, self.positions, self.rotations)
        qpos = np.ascontiguousarray(qpos, dtype=np.float64)
        out = np.empty(qpos.shape[:-1], dtype=np.bool_)
        _touches_batch(qpos.reshape(-1, qpos.shape[-1]), self.normal, self.offset, self.reach,
                       *parts, out.reshape(-1))  # fmt: skip
        return out

    def __call__(self, qpos: np.ndarray) -> Any:
        parts = (self.normal, self.offset, self.types, self.sizes, self.positions, self.rotations)
        if qpos.ndim == 1:
            return float(_clearance(np.asarray(qpos, dtype=np.float64), *parts))
        out = np.empty(len(qpos))
        _clearance_batch(np.ascontiguousarray(qpos, dtype=np.float64), *parts, out)
        return out
