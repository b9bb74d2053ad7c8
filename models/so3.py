"""SO(3) toolkit after L. Jaulin, *Mobile robotics: Inertial*, §1.4-1.7 and §2.1-2.4.

All functions are batched: vectors have shape (..., 3), matrices (..., 3, 3), leading axes
broadcast with numpy rules, and results are float64. Angles are in radians.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba.extending import register_jitable
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "cross",
    "euler_components",
    "euler_matrix_components",
    "euler_rate_matrix",
    "euler_to_matrix",
    "exp",
    "geodesic_distance",
    "hat",
    "interpolate",
    "log",
    "matrix_to_euler",
    "project",
    "rotate",
    "vee",
]

Array = NDArray[np.float64]

_EYE = np.eye(3)
# Below these angles the closed forms are replaced by Taylor series. The first neglected terms
# are a^6/5040 (sin a / a), a^6/40320 ((1 - cos a)/a^2) and 31 a^6/15120 (a / sin a): all far
# below machine epsilon at a = 1e-3, so the switch is seamless.
_SMALL = 1e-3
# Above π - _NEAR_PI, Log recovers the axis from the symmetric part of R (see `log`). The axis
# from the skew part has error ~eps/sin α, the one from the symmetric part ~eps/(1 - cos α):
# switching at α = 2π/3 keeps both within a few eps.
_NEAR_PI = np.pi / 3

# ∧(ω) = (ω @ _HAT).reshape(3, 3); rows are the coefficients of ωx, ωy, ωz in ∧(ω) (row-major)
_HAT = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ]
)


def _t(R: Array) -> Array:
    """Batched transpose of (..., 3, 3)."""
    return np.swapaxes(R, -1, -2)


def hat(w: ArrayLike) -> Array:
    """∧(ω) of §1.4, the cross-product matrix: hat(w) @ x == ω ∧ x. (...,3) -> (...,3,3)."""
    w = np.asarray(w, dtype=np.float64)
    # §1.4, ∧(ω) = [[0, -ωz, ωy], [ωz, 0, -ωx], [-ωy, ωx, 0]] (as in (1.1)), written as ω times
    # a constant 0/±1 tensor: exact, and one matmul instead of a 9-way stack.
    return (w @ _HAT).reshape((*w.shape[:-1], 3, 3))


_NEXT, _PREV = np.array([1, 2, 0]), np.array([2, 0, 1])


def cross(a: ArrayLike, b: ArrayLike) -> Array:
    """ω ∧ x of §1.4, batched (...,3) x (...,3) -> (...,3); same as np.cross on the last axis,
    written with two index permutations, which is cheaper than np.cross on single vectors."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.shape == b.shape == (3,):  # two single vectors: the same products on Python floats
        (a0, a1, a2), (b0, b1, b2) = a.tolist(), b.tolist()
        return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    return a[..., _NEXT] * b[..., _PREV] - a[..., _PREV] * b[..., _NEXT]


def rotate(R: ArrayLike, v: ArrayLike) -> Array:
    """R v for batches of matrices and vectors, (...,3,3) x (...,3) -> (...,3)."""
    return np.einsum("...ij,...j->...i", R, v)


def vee(A: ArrayLike) -> Array:
    """∧⁻¹ of the skew-symmetric part (A - Aᵀ)/2 of A. (...,3,3) -> (...,3).

    vee(hat(w)) == w, and for any A, vee(A) == vee((A - Aᵀ)/2): the symmetric part is discarded.
    Callers (e.g. the orientator, which feeds non-skew matrices such as Rᵀ·Ṙ from finite
    differences or R - I) rely on this projection onto so(3).
    """
    A = np.asarray(A, dtype=np.float64)
    # ∧⁻¹ of (1.1) applied to (A - Aᵀ)/2: ((a32 - a23)/2, (a13 - a31)/2, (a21 - a12)/2), the
    # differences taken by one matmul with the constant ±1 matrix _HAT.T, then halved (halving
    # the difference, not the terms, keeps vee(hat(w)) == w exact even for subnormal w)
    return 0.5 * (A.reshape((*A.shape[:-2], 9)) @ _HAT.T)


def exp(w: ArrayLike) -> Array:
    """Exp(ω) = e^{ω∧}, the rotation of angle ‖ω‖ (rad) about ω/‖ω‖. (...,3) -> (...,3,3)."""
    w = np.asarray(w, dtype=np.float64)
    if w.shape == (3,):  # one vector: the same formulas on Python floats
        return _exp_one(w)
    a2 = np.einsum("...i,...i->...", w, w)
    a = np.sqrt(a2)
    small = a < _SMALL
    a_safe = np.where(small, 1.0, a)
    # (1.5)(i) and Prop. 6: Exp ω = I + sin(a)/a·ω∧ + (1 - cos a)/a²·(ω∧)², a = ‖ω‖.
    # 1 - cos a cancels catastrophically for small a; 1 - cos a = 2 sin²(a/2) does not.
    # Taylor series below _SMALL (exact at a = 0).
    s = np.sin(0.5 * a_safe) / a_safe
    c1 = np.where(small, 1.0 - a2 / 6.0 * (1.0 - a2 / 20.0), np.sin(a_safe) / a_safe)
    c2 = np.where(small, 0.5 - a2 / 24.0 * (1.0 - a2 / 30.0), 2.0 * s * s)
    K = hat(w)
    return _EYE + c1[..., None, None] * K + c2[..., None, None] * (K @ K)


def _exp_one(w: Array) -> Array:
    """`exp` of one vector (`exp_components` of its three floats)."""
    return np.array(exp_components(*w.tolist())).reshape(3, 3)


@register_jitable  # numba compiles it where a compiled function calls it
def exp_components(x: float, y: float, z: float) -> tuple[float, ...]:
    """The nine entries (row-major) of Exp(x, y, z): (1.5)(i) with the same coefficients as
    `exp`'s array path, and (ω∧)² = ω ωᵀ − ‖ω‖² I written out; floats, or the compiled
    kernels (the hexarotor's platform) running this Python."""
    a2 = x * x + y * y + z * z
    a = math.sqrt(a2)
    if a < _SMALL:
        c1 = 1.0 - a2 / 6.0 * (1.0 - a2 / 20.0)
        c2 = 0.5 - a2 / 24.0 * (1.0 - a2 / 30.0)
    else:
        s = math.sin(0.5 * a) / a
        c1, c2 = math.sin(a) / a, 2.0 * s * s
    xy, xz, yz = c2 * x * y, c2 * x * z, c2 * y * z
    return (
        1.0 - c2 * (y * y + z * z), xy - c1 * z, xz + c1 * y,
        xy + c1 * z, 1.0 - c2 * (x * x + z * z), yz - c1 * x,
        xz - c1 * y, yz + c1 * x, 1.0 - c2 * (x * x + y * y),
    )  # fmt: skip


def _angle(R: Array) -> tuple[Array, Array, Array, Array]:
    """Rotation angle α in [0, π] of R, with v = vee(R) = sin α·n, sin α = ‖v‖ and cos α."""
    v = vee(R)
    s = np.sqrt(np.einsum("...i,...i->...", v, v))
    c = np.clip(0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0), -1.0, 1.0)
    # (1.6) gives α = arccos((tr R - 1)/2). arccos is ill-conditioned at both ends (an error eps
    # in cos α gives sqrt(eps) ~ 1.5e-8 rad at α = 0); since ‖vee(R)‖ = sin α, use
    # α = atan2(sin α, cos α) instead, accurate to a few eps over all of [0, π].
    return np.arctan2(s, c), v, s, c


def log(R: ArrayLike) -> Array:
    """Log(R) = α·n, the rotation vector of R with ‖Log R‖ = α in [0, π]. (...,3,3) -> (...,3).

    At α = π exactly both ±π·n are valid; one of them is returned.
    """
    R = np.asarray(R, dtype=np.float64)
    if R.shape == (3, 3):  # one matrix, as in an env step: the same formulas on Python floats
        return _log_one(R)
    alpha, v, s, c = _angle(R)
    # (1.6) Log, Prop. 6: Log R = α/(2 sin α)·∧⁻¹(R - Rᵀ) = (α / sin α)·vee(R). Numerically
    # unsound as written: 0/0 at α = 0, and near α = π both sin α and R - Rᵀ vanish so the axis
    # is lost. Near 0: Taylor α/sin α = 1 + α²/6 + 7α⁴/360. (s = 0 with α > 0 means α = π,
    # handled by the near-π branch below.)
    small = alpha < _SMALL
    a2 = alpha * alpha
    f = np.where(
        small, 1.0 + a2 / 6.0 + 7.0 * a2 * a2 / 360.0, alpha / np.where(small | (s == 0.0), 1.0, s)
    )
    out = f[..., None] * v
    near_pi = alpha > np.pi - _NEAR_PI
    if np.any(near_pi):  # fast path: skipped for the common small-angle call
        # Near π: (R + Rᵀ)/2 = cos α·I + (1 - cos α)·n nᵀ (Rodrigues), so
        # B = ((R + Rᵀ)/2 - cos α·I)/(1 - cos α) = n nᵀ (= (R + I)/2 at α = π). The column k of
        # largest diagonal B_kk = n_k² >= 1/3 gives n = B[:, k]/sqrt(B_kk) up to sign; the sign
        # is the one making n·vee(R) = sin α >= 0 (either sign is right at α = π exactly).
        den = np.where(near_pi, 1.0 - c, 1.0)
        B = (0.5 * (R + _t(R)) - c[..., None, None] * _EYE) / den[..., None, None]
        d = np.diagonal(B, axis1=-2, axis2=-1)
        k = np.argmax(d, axis=-1)[..., None]
        col = np.take_along_axis(B, k[..., None, :], axis=-1)[..., 0]  # B[..., :, k]
        n = col / np.sqrt(np.take_along_axis(d, k, axis=-1).clip(min=1e-300))
        sign = np.where(np.einsum("...i,...i->...", n, v) < 0.0, -1.0, 1.0)
        out = np.where(near_pi[..., None], (sign * alpha)[..., None] * n, out)
    return out


def _log_one(R: Array) -> Array:
    """`log` of one 3x3 matrix: `log_components` of its entries (about 10x cheaper than the
    array path for a single matrix)."""
    return np.array(log_components(*R.ravel().tolist()))


def log_components(
    r00: float,
    r01: float,
    r02: float,
    r10: float,
    r11: float,
    r12: float,
    r20: float,
    r21: float,
    r22: float,
) -> tuple[float, float, float]:
    """Log R of one matrix given by its entries (row-major): `_angle`, (1.6) and the near-π
    branch as in `log`, term for term, on floats. Plain arithmetic and `math`, so that numba
    compiles this very function for the envs' kernel (`inertial_gym.envs.tracking`)."""
    v0, v1, v2 = 0.5 * (r21 - r12), 0.5 * (r02 - r20), 0.5 * (r10 - r01)  # vee(R)
    s = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    c = min(max(0.5 * (r00 + r11 + r22 - 1.0), -1.0), 1.0)
    alpha = math.atan2(s, c)
    if alpha > math.pi - _NEAR_PI:  # the near-π branch of `log`: the axis from (R + Rᵀ)/2
        den = 1.0 - c
        b00, b11, b22 = (r00 - c) / den, (r11 - c) / den, (r22 - c) / den
        b01, b02, b12 = 0.5 * (r01 + r10) / den, 0.5 * (r02 + r20) / den, 0.5 * (r12 + r21) / den
        # the column k of the first largest diagonal entry, as np.argmax
        if b00 >= b11 and b00 >= b22:
            d, n0, n1, n2 = b00, b00, b01, b02
        elif b11 >= b22:
            d, n0, n1, n2 = b11, b01, b11, b12
        else:
            d, n0, n1, n2 = b22, b02, b12, b22
        norm = math.sqrt(max(d, 1e-300))
        n0, n1, n2 = n0 / norm, n1 / norm, n2 / norm
        sign = -alpha if n0 * v0 + n1 * v1 + n2 * v2 < 0.0 else alpha
        return sign * n0, sign * n1, sign * n2
    if alpha < _SMALL:
        a2 = alpha * alpha
        f = 1.0 + a2 / 6.0 + 7.0 * a2 * a2 / 360.0
    else:
        f = alpha / s
    return f * v0, f * v1, f * v2


@register_jitable  # numba compiles it where a compiled function calls it
def euler_matrix_components(phi: Any, theta: Any, psi: Any) -> tuple[Any, ...]:
    """The nine entries (row-major) of R(φ, θ, ψ) = R_ψ·R_θ·R_φ, (2.1) developed: floats,
    arrays (`euler_to_matrix`) or the compiled kernels (the rolling disk's target spin and
    circle, the torpedo's leader) run this Python."""
    cf, ct, cp = np.cos(phi), np.cos(theta), np.cos(psi)
    sf, st, sp = np.sin(phi), np.sin(theta), np.sin(psi)
    # (2.1), developed form of e^{ψk∧}·e^{θj∧}·e^{φi∧}
    return (
        ct * cp,
        -cf * sp + st * cp * sf,
        sp * sf + st * cp * cf,
        ct * sp,
        cp * cf + st * sp * sf,
        -cp * sf + st * cf * sp,
        -st,
        ct * sf,
        ct * cf,
    )


def euler_to_matrix(angles: ArrayLike) -> Array:
    """R(φ, θ, ψ) = R_ψ·R_θ·R_φ (bank, elevation, heading in rad). (...,3) -> (...,3,3)."""
    q = np.asarray(angles, dtype=np.float64)
    if q.shape == (3,):  # one rotation (an episode's draw): the same functions on its 3 floats,
        return np.array(euler_matrix_components(*q.tolist())).reshape(3, 3)  # 4x cheaper
    entries = euler_matrix_components(q[..., 0], q[..., 1], q[..., 2])
    return np.stack(entries, axis=-1).reshape((*q.shape[:-1], 3, 3))


@register_jitable
def euler_components(r00: Any, r10: Any, r20: Any, r21: Any, r22: Any) -> tuple[Any, Any, Any]:
    """(φ, θ, ψ) of a rotation from the five entries (2.2) reads (floats, arrays or compiled
    kernels, as `euler_matrix_components`); r20 is clipped to [-1, 1] so that rounding cannot
    push arcsin out of its domain."""
    phi = np.arctan2(r21, r22)
    theta = -np.arcsin(np.minimum(np.maximum(r20, -1.0), 1.0))
    psi = np.arctan2(r10, r00)
    return phi, theta, psi


def matrix_to_euler(R: ArrayLike) -> Array:
    """Euler angles (φ, θ, ψ) of R, θ in [-π/2, π/2], φ, ψ in ]-π, π]. (...,3,3) -> (...,3).

    At gimbal lock (cos θ = 0, §2.2) only ψ - φ (or ψ + φ) is determined.
    """
    R = np.asarray(R, dtype=np.float64)
    # (2.2)
    angles = euler_components(R[..., 0, 0], R[..., 1, 0], R[..., 2, 0], R[..., 2, 1], R[..., 2, 2])
    return np.stack(angles, axis=-1)


def euler_rate_matrix(angles: ArrayLike) -> Array:
    """Matrix M(q) of (2.4) with q̇ = M(q)·ω_r, ω_r the body-frame rotation vector (rad/s).

    q = (φ, θ, ψ), shape (...,3) -> (...,3,3). Singular at cos θ = 0 (gimbal lock, §2.2): the
    entries involving tan θ and 1/cos θ blow up there.
    """
    q = np.asarray(angles, dtype=np.float64)
    cf, sf = np.cos(q[..., 0]), np.sin(q[..., 0])
    ct, tt = np.cos(q[..., 1]), np.tan(q[..., 1])
    o, one = np.zeros_like(cf), np.ones_like(cf)
    # (2.4)
    return np.stack([one, tt * sf, tt * cf, o, cf, -sf, o, sf / ct, cf / ct], axis=-1).reshape(
        (*q.shape[:-1], 3, 3)
    )


@register_jitable  # numba compiles it where a compiled function calls it
def body_rates_components(
    phi: Any, theta: Any, phi_dot: Any, theta_dot: Any, psi_dot: Any
) -> tuple[Any, Any, Any]:
    """ω_r (rad/s, body frame) of the Euler rates (φ', θ', ψ') at (φ, θ): (2.4) inverted in
    closed form, M(q)⁻¹ = [[1, 0, −sin θ], [0, cos φ, cos θ sin φ], [0, −sin φ, cos θ cos φ]]
    (M·M⁻¹ = I by sin² + cos² = 1; defined at gimbal lock too). Floats, arrays or compiled
    kernels (the rolling disk's start states)."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    return (
        phi_dot - st * psi_dot,
        cf * theta_dot + ct * sf * psi_dot,
        -sf * theta_dot + ct * cf * psi_dot,
    )


def project(M: ArrayLike, method: str = "svd") -> Array:
    """Projection of a (near-)rotation M onto SO(3). (...,3,3) -> (...,3,3).

    method="svd": nearest rotation in Frobenius norm, U·diag(1, 1, det(UVᵀ))·Vᵀ.
    method="qr": the book's §1.6 recipe (Gram-Schmidt on the columns of M).
    """
    M = np.asarray(M, dtype=np.float64)
    if method == "svd":
        U, _, Vt = np.linalg.svd(M)
        d = np.linalg.det(U @ Vt)
        U[..., :, 2] *= d[..., None]
        return U @ Vt
    if method == "qr":
        # §1.6: Q, R = qr(M); M2 = Q·diag(sign(diag(R))). The book calls Q "a rotation", but Q
        # is only orthogonal, and sign(0) = 0 would make M2 singular for a rank-deficient M:
        # use ±1 (0 -> +1). det(M2) = sign(det M), so if det M < 0 (not a near-rotation) the
        # last column is flipped so that the result is always in SO(3).
        Q, Rq = np.linalg.qr(M)
        sgn = np.where(np.diagonal(Rq, axis1=-2, axis2=-1) < 0.0, -1.0, 1.0)
        Q = Q * sgn[..., None, :]
        Q[..., :, 2] *= np.where(np.linalg.det(Q) < 0.0, -1.0, 1.0)[..., None]
        return Q
    raise ValueError(f"unknown projection method {method!r}; use 'svd' or 'qr'")


def interpolate(Ra: ArrayLike, Rb: ArrayLike, t: ArrayLike) -> Array:
    """Geodesic interpolation f(Ra, Rb, t) = Exp(t·Log(Rb·Raᵀ))·Ra; t broadcasts. -> (...,3,3)."""
    Ra = np.asarray(Ra, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    # §1.7, f(a, b, t) = exp(t·log(b·a⁻¹))·a with a⁻¹ = aᵀ. The book's "equivalently
    # f = b^t·a^(1-t)" only holds when a and b commute; the exp/log form is the one used.
    return exp(t[..., None] * log(np.asarray(Rb, dtype=np.float64) @ _t(Ra))) @ Ra


def geodesic_distance(Ra: ArrayLike, Rb: ArrayLike) -> Array:
    """Angle ‖Log(Raᵀ·Rb)‖ in [0, π] (rad) between two rotations. -> (...)."""
    Ra = np.asarray(Ra, dtype=np.float64)
    # ‖Log R‖ = α of (1.6), computed as in `log` (atan2 form)
    return _angle(_t(Ra) @ np.asarray(Rb, dtype=np.float64))[0]
