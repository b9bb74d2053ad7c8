"""Tests of models/so3.py against scipy's Rotation and the book's identities (§1.4-1.7, §2.1-2.4).

Tolerances: unless stated otherwise, a closed-form quantity built from O(1) entries accumulates
a few rounding errors of eps ≈ 2.2e-16 per operation, so 1e-12 leaves a wide margin while still
catching any formula error (which would show up at O(angle) or O(angle²) ≥ 1e-8 in our ranges).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from inertial_gym.models import so3

TOL = 1e-12  # see module docstring
settings.register_profile("so3", max_examples=60, deadline=None)
settings.load_profile("so3")

# ----------------------------------------------------------------------------------------------
# strategies


def _floats(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


vec3 = st.tuples(_floats(-3, 3), _floats(-3, 3), _floats(-3, 3)).map(np.array)
unit3 = (
    st.tuples(_floats(-1, 1), _floats(-1, 1), _floats(-1, 1))
    .map(np.array)
    .filter(lambda v: np.linalg.norm(v) > 0.1)
    .map(lambda v: v / np.linalg.norm(v))
)
# rotation vectors of norm < π (where Log∘Exp = id); includes tiny angles
rotvec = st.builds(lambda n, a: a * n, unit3, _floats(0.0, np.pi - 1e-6))
rotation = rotvec.map(so3.exp)
# Euler angles away from gimbal lock: |θ| <= 1.4 so 1/cos θ <= 6
euler = st.tuples(_floats(-np.pi, np.pi), _floats(-1.4, 1.4), _floats(-np.pi, np.pi)).map(np.array)


def _rng_rotvecs(n: int, seed: int = 0, max_angle: float = np.pi - 1e-6) -> np.ndarray:
    rng = np.random.default_rng(seed)
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    # log-uniform small angles plus uniform ones, to cover the Taylor branches
    angles = np.concatenate([10.0 ** rng.uniform(-12, -1, n // 2), rng.uniform(0, max_angle, n)])
    return angles[: len(axes), None] * axes


def _is_rotation(R: np.ndarray, tol: float = TOL) -> None:
    eye = np.broadcast_to(np.eye(3), R.shape)
    np.testing.assert_allclose(np.swapaxes(R, -1, -2) @ R, eye, atol=tol)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=tol)


# ----------------------------------------------------------------------------------------------
# against scipy


def test_exp_matches_scipy() -> None:
    w = _rng_rotvecs(400)
    np.testing.assert_allclose(so3.exp(w), Rotation.from_rotvec(w).as_matrix(), atol=TOL)


def test_log_matches_scipy() -> None:
    # angles < π - 1e-6: away from the ±n ambiguity at π
    w = _rng_rotvecs(400, seed=1)
    R = Rotation.from_rotvec(w)
    # near π - 1e-6 the axis of a rounded matrix is conditioned by 1/sin α ~ 1e6 in scipy's
    # quaternion path too, so compare at 1e-9 (the accuracy asked of log) rather than TOL
    np.testing.assert_allclose(so3.log(R.as_matrix()), R.as_rotvec(), atol=1e-9)


def test_euler_to_matrix_matches_scipy() -> None:
    rng = np.random.default_rng(2)
    q = rng.uniform(-np.pi, np.pi, size=(300, 3))
    # (2.1) R = R_ψ·R_θ·R_φ: intrinsic z-y'-x'' rotations, i.e. scipy's "ZYX" with the angle
    # order (ψ, θ, φ). Checked independently via products of elementary rotations below.
    ref = Rotation.from_euler("ZYX", q[:, ::-1]).as_matrix()
    np.testing.assert_allclose(so3.euler_to_matrix(q), ref, atol=TOL)
    i, j, k = np.eye(3)
    prod = (
        so3.exp(q[:, 2:3] * k) @ so3.exp(q[:, 1:2] * j) @ so3.exp(q[:, 0:1] * i)
    )  # e^{ψk∧}·e^{θj∧}·e^{φi∧}
    np.testing.assert_allclose(so3.euler_to_matrix(q), prod, atol=TOL)


def test_matrix_to_euler_round_trip() -> None:
    rng = np.random.default_rng(3)
    n = 300
    # |θ| < π/2 - 1e-3: at the margin, dθ = dr31 / cos θ amplifies rounding by 1e3 at most
    q = np.stack(
        [
            rng.uniform(-np.pi, np.pi, n),
            rng.uniform(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, n),
            rng.uniform(-np.pi, np.pi, n),
        ],
        axis=-1,
    )
    q_back = so3.matrix_to_euler(so3.euler_to_matrix(q))
    # angles may come back shifted by 2π near ±π: compare on the circle
    np.testing.assert_allclose(np.angle(np.exp(1j * (q_back - q))), 0.0, atol=1e-10)
    # and scipy agrees on the decomposition
    ref = Rotation.from_matrix(so3.euler_to_matrix(q)).as_euler("ZYX")[:, ::-1]
    np.testing.assert_allclose(np.angle(np.exp(1j * (q_back - ref))), 0.0, atol=1e-10)


# ----------------------------------------------------------------------------------------------
# properties


@given(rotation)
def test_exp_of_log_is_identity(R: np.ndarray) -> None:
    np.testing.assert_allclose(so3.exp(so3.log(R)), R, atol=TOL)


@given(rotvec)
def test_log_of_exp_is_identity(w: np.ndarray) -> None:
    # up to π - 1e-6 the axis is recovered from the symmetric part (log's near-π branch),
    # whose error is O(eps) and scaled by α ≤ π
    np.testing.assert_allclose(so3.log(so3.exp(w)), w, atol=1e-11)


@given(vec3)
def test_exp_is_rotation(w: np.ndarray) -> None:
    _is_rotation(so3.exp(w))


@given(euler)
def test_euler_to_matrix_is_rotation(q: np.ndarray) -> None:
    _is_rotation(so3.euler_to_matrix(q))


@given(rotation, vec3)
def test_hat_of_rotated_vector(R: np.ndarray, a: np.ndarray) -> None:
    # (1.3) ∧(R·a) = R·∧(a)·Rᵀ; entries are O(|a|) ≤ 3√3, hence the tolerance 1e-11
    np.testing.assert_allclose(so3.hat(R @ a), R @ so3.hat(a) @ R.T, atol=1e-11)


@given(vec3, rotation, _floats(-1.0, 1.0))
def test_duality_with_finite_differences(w: np.ndarray, R0: np.ndarray, t: float) -> None:
    # R(t) = Exp(t·ω)·R0 gives Ṙ = ∧(ω)·R, so Ṙ·Rᵀ = ∧(ω): ω is the rotation vector of (1.2)
    # (world frame), and (1.4) states Rᵀ·Ṙ = ∧(Rᵀ·ω) (body frame ω_r).
    h = 1e-5
    R = so3.exp(t * w) @ R0
    Rdot = (so3.exp((t + h) * w) @ R0 - so3.exp((t - h) * w) @ R0) / (2 * h)
    # central differences: truncation h²/6·‖R'''‖ ≤ h²‖ω‖³/6 ≈ 1e-9 for ‖ω‖ ≤ 3√3, plus
    # rounding eps/h ≈ 2e-11: tolerance 1e-8
    np.testing.assert_allclose(so3.vee(Rdot @ R.T), w, atol=1e-8)  # (1.2)
    np.testing.assert_allclose(R.T @ Rdot, so3.hat(R.T @ w), atol=1e-8)  # (1.4)


@given(vec3)
@example(np.array([0.0, 0.0, 5e-324]))  # subnormal: vee must halve the difference, not the terms
def test_hat_vee_inverse(w: np.ndarray) -> None:
    np.testing.assert_array_equal(so3.vee(so3.hat(w)), w)  # exact: (w - (-w))/2 = w
    x = np.array([0.3, -1.2, 2.0])
    np.testing.assert_allclose(so3.hat(w) @ x, np.cross(w, x), atol=TOL)
    A = so3.hat(w)
    np.testing.assert_array_equal(so3.hat(so3.vee(A)), A)


@given(st.lists(_floats(-5, 5), min_size=9, max_size=9).map(lambda a: np.reshape(a, (3, 3))))
def test_vee_of_non_skew_matrix_is_vee_of_skew_part(A: np.ndarray) -> None:
    # entries ≤ 5, one subtraction and a halving: rounding ≤ 5·eps
    np.testing.assert_allclose(so3.vee(A), so3.vee(0.5 * (A - A.T)), atol=TOL)
    np.testing.assert_allclose(so3.vee(A + A.T), 0.0, atol=TOL)


# ----------------------------------------------------------------------------------------------
# log edge cases

AXES = [
    np.array([1.0, 0.0, 0.0]),
    np.array([0.0, -1.0, 0.0]),
    np.array([0.0, 0.0, 1.0]),
    np.array([1.0, -2.0, 3.0]) / np.sqrt(14.0),
    np.array([-0.6, -0.48, 0.64]),
]


@pytest.mark.parametrize("angle", [0.0, 1e-8, 1e-4, np.pi - 1e-6, np.pi - 1e-10])
@pytest.mark.parametrize("axis", AXES, ids=range(len(AXES)))
def test_log_edge_angles(angle: float, axis: np.ndarray) -> None:
    R = so3.exp(angle * axis)
    w = so3.log(R)
    # 1e-9 rad is the accuracy asked of log. Even at π - 1e-10 the result is well defined
    # (a rounding perturbation of R, ~eps, cannot cross the cut locus at distance 1e-10).
    np.testing.assert_allclose(w, angle * axis, atol=1e-9)
    np.testing.assert_allclose(so3.exp(w), R, atol=TOL)  # sign/axis recovery near π
    assert 0.0 <= np.linalg.norm(w) <= np.pi


@pytest.mark.parametrize("axis", AXES, ids=range(len(AXES)))
def test_log_exactly_pi(axis: np.ndarray) -> None:
    # exact half-turn R = 2·n nᵀ - I (Rodrigues at α = π): Log is ±π·n, both valid
    R = 2.0 * np.outer(axis, axis) - np.eye(3)
    w = so3.log(R)
    assert np.isclose(np.linalg.norm(w), np.pi, atol=1e-12)
    assert min(np.abs(w - np.pi * axis).max(), np.abs(w + np.pi * axis).max()) < 1e-9
    np.testing.assert_allclose(so3.exp(w), R, atol=TOL)
    # exp(π·n) is rounded to an angle within ~1e-16 of π: same answer
    w2 = so3.log(so3.exp(np.pi * axis))
    assert min(np.abs(w2 - np.pi * axis).max(), np.abs(w2 + np.pi * axis).max()) < 1e-9


@given(unit3, _floats(np.pi - 1e-3, np.pi))
def test_log_near_pi_recovers_sign(axis: np.ndarray, angle: float) -> None:
    R = so3.exp(angle * axis)
    w = so3.log(R)
    np.testing.assert_allclose(so3.exp(w), R, atol=TOL)
    np.testing.assert_allclose(np.linalg.norm(w), angle, atol=1e-12)


def test_exp_small_angles() -> None:
    np.testing.assert_array_equal(so3.exp(np.zeros(3)), np.eye(3))  # exact at 0
    for a in [1e-300, 1e-12, 1e-8, 1e-4, 0.999e-3, 1.001e-3]:  # both sides of the switch
        w = a * np.array([0.6, 0.0, -0.8])
        # scipy's rotvec path is accurate to eps here; the Taylor branch neglects a⁶/5040
        np.testing.assert_allclose(so3.exp(w), Rotation.from_rotvec(w).as_matrix(), atol=1e-15)
    assert so3.exp([0, 0, 0]).dtype == np.float64  # integer input


# ----------------------------------------------------------------------------------------------
# euler_rate_matrix (2.4)


@given(euler, st.tuples(_floats(-2, 2), _floats(-2, 2), _floats(-2, 2)).map(np.array))
def test_euler_rate_matrix_against_finite_differences(q0: np.ndarray, v: np.ndarray) -> None:
    # smooth trajectory q(t) = q0 + v·sin(t), evaluated at t = 0.3 (θ stays within 1.4 + 2)
    t, h = 0.3, 1e-5
    q = q0 + v * np.sin(t)
    qdot = v * np.cos(t)
    dR = so3.euler_to_matrix(q0 + v * np.sin(t + h)) - so3.euler_to_matrix(q0 + v * np.sin(t - h))
    wr = so3.vee(so3.euler_to_matrix(q).T @ dR / (2 * h))  # ω_r = ∧⁻¹(Rᵀ·Ṙ), §2.4
    if abs(np.cos(q[1])) < 0.1:
        return  # too close to gimbal lock for a meaningful finite-difference comparison
    # FD error h²·O(‖q̇‖³) ≈ 1e-9 amplified by the matrix entries ≤ 1/|cos θ| ≤ 10: 1e-7
    np.testing.assert_allclose(so3.euler_rate_matrix(q) @ wr, qdot, atol=1e-7)


def test_euler_rate_matrix_batched_and_singular() -> None:
    q = np.random.default_rng(4).uniform(-1.2, 1.2, size=(7, 3))
    M = so3.euler_rate_matrix(q)
    assert M.shape == (7, 3, 3)
    # sanity: pure heading rate at φ = θ = 0 is the body z rate
    np.testing.assert_allclose(so3.euler_rate_matrix([0.0, 0.0, 1.0]), np.eye(3), atol=TOL)
    # near gimbal lock (cos θ → 0) the matrix blows up
    assert np.abs(so3.euler_rate_matrix([0.2, np.pi / 2 - 1e-9, 0.0])).max() > 1e8


def test_body_rates_invert_the_euler_rate_matrix() -> None:
    """`body_rates_components` is M(q)⁻¹ of (2.4): M·ω_r gives back the rates, and it agrees
    with a linear solve, to rounding (entries of M up to 1/|cos θ| ≈ 4 here)."""
    rng = np.random.default_rng(5)
    q, rates = rng.uniform(-1.3, 1.3, (50, 3)), rng.uniform(-3.0, 3.0, (50, 3))
    w = np.stack(so3.body_rates_components(q[:, 0], q[:, 1], *rates.T), axis=-1)
    M = so3.euler_rate_matrix(q)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", M, w), rates, rtol=0, atol=1e-14)
    solved = np.linalg.solve(M, rates[..., None])[..., 0]
    np.testing.assert_allclose(w, solved, rtol=0, atol=1e-14)
    # at gimbal lock M is singular, its inverse is not: pure heading rate about body -x
    assert so3.body_rates_components(0.0, np.pi / 2, 0.0, 0.0, 1.0) == pytest.approx(
        (-1.0, 0.0, 0.0), abs=1e-15
    )


# ----------------------------------------------------------------------------------------------
# project


@pytest.mark.parametrize("method", ["svd", "qr"])
def test_project_returns_rotations(method: str) -> None:
    rng = np.random.default_rng(5)
    M = rng.normal(size=(50, 3, 3))  # arbitrary matrices, both signs of det
    _is_rotation(so3.project(M, method=method))


def test_project_near_rotation() -> None:
    rng = np.random.default_rng(6)
    R = so3.exp(_rng_rotvecs(50, seed=6))
    M = R + 1e-6 * rng.normal(size=R.shape)
    Ps, Pq = so3.project(M, "svd"), so3.project(M, "qr")
    _is_rotation(Ps)
    _is_rotation(Pq)
    # the projections move M by O(noise) = O(1e-6) (Gram-Schmidt by up to a few times that)
    np.testing.assert_allclose(Ps, R, atol=1e-5)
    np.testing.assert_allclose(Pq, R, atol=1e-5)
    # svd is the Frobenius-nearest rotation: never farther than qr (slack: rounding ~1e-15)
    ds = np.linalg.norm(Ps - M, axis=(-2, -1))
    dq = np.linalg.norm(Pq - M, axis=(-2, -1))
    assert np.all(ds <= dq + 1e-14)
    # default method is svd; a rotation is its own projection
    np.testing.assert_allclose(so3.project(R), R, atol=TOL)
    np.testing.assert_allclose(so3.project(R, "qr"), R, atol=TOL)


def test_project_unknown_method() -> None:
    with pytest.raises(ValueError, match="unknown"):
        so3.project(np.eye(3), method="polar")


# ----------------------------------------------------------------------------------------------
# interpolate and geodesic distance


@given(rotation, rotation)
def test_interpolate_endpoints_and_midpoint(Ra: np.ndarray, Rb: np.ndarray) -> None:
    np.testing.assert_allclose(so3.interpolate(Ra, Rb, 0.0), Ra, atol=TOL)
    np.testing.assert_allclose(so3.interpolate(Ra, Rb, 1.0), Rb, atol=1e-11)  # log near π
    Rm = so3.interpolate(Ra, Rb, 0.5)
    _is_rotation(Rm)
    np.testing.assert_allclose(
        so3.geodesic_distance(Ra, Rm), so3.geodesic_distance(Rm, Rb), atol=1e-11
    )


@given(rotation, rotvec)
def test_interpolate_distance_is_linear_in_t(Ra: np.ndarray, w: np.ndarray) -> None:
    Rb = so3.exp(w) @ Ra  # distance ‖w‖ < π from Ra
    t = np.linspace(0.0, 1.0, 11)
    Rt = so3.interpolate(Ra, Rb, t)
    assert Rt.shape == (11, 3, 3)
    # atan2-based angles are accurate to a few eps everywhere in [0, π]
    np.testing.assert_allclose(so3.geodesic_distance(Ra, Rt), t * np.linalg.norm(w), atol=1e-11)


@given(rotation, rotation)
def test_geodesic_distance(Ra: np.ndarray, Rb: np.ndarray) -> None:
    d = so3.geodesic_distance(Ra, Rb)
    assert 0.0 <= d <= np.pi
    np.testing.assert_allclose(d, so3.geodesic_distance(Rb, Ra), atol=1e-12)
    np.testing.assert_allclose(d, np.linalg.norm(so3.log(Ra.T @ Rb)), atol=1e-12)
    # α = atan2(sin α, cos α) stays accurate at 0, where arccos((tr - 1)/2) would give
    # up to sqrt(eps) ≈ 1.5e-8 from the rounding of RaᵀRa
    assert so3.geodesic_distance(Ra, Ra) < 1e-14


# ----------------------------------------------------------------------------------------------
# batching


def test_batched_shapes() -> None:
    w = _rng_rotvecs(20, seed=7, max_angle=3.0)[:20].reshape(4, 5, 3)
    R = so3.exp(w)
    assert R.shape == (4, 5, 3, 3)
    assert so3.log(R).shape == (4, 5, 3)
    np.testing.assert_allclose(so3.log(R), w, atol=1e-11)
    for i, j in [(0, 0), (3, 4), (2, 1)]:  # batched result == per-element result
        np.testing.assert_array_equal(R[i, j], so3.exp(w[i, j]))
    assert so3.hat(w).shape == (4, 5, 3, 3)
    assert so3.vee(R).shape == (4, 5, 3)
    assert so3.euler_to_matrix(w).shape == (4, 5, 3, 3)
    assert so3.matrix_to_euler(R).shape == (4, 5, 3)
    assert so3.euler_rate_matrix(w).shape == (4, 5, 3, 3)
    assert so3.project(R).shape == (4, 5, 3, 3)
    assert so3.project(R, "qr").shape == (4, 5, 3, 3)
    assert so3.geodesic_distance(R, np.eye(3)).shape == (4, 5)
    # broadcasting: one Ra against a batch of Rb, t of shape (4, 5)
    t = np.linspace(0, 1, 20).reshape(4, 5)
    assert so3.interpolate(np.eye(3), R, t).shape == (4, 5, 3, 3)
    # a batch mixing the Taylor, generic and near-π branches of log
    ws = np.array([[0, 0, 0], [1e-9, 0, 0], [0, 1.0, 0], [0, 0, np.pi - 1e-8]])
    np.testing.assert_allclose(so3.log(so3.exp(ws)), ws, atol=1e-9)


@given(vec3, vec3)
@settings(max_examples=60, deadline=None)
def test_cross_matches_numpy_and_hat(a, b):
    # §1.4: ω ∧ x = ∧(ω)·x; same operations as np.cross up to rounding of two products
    a, b = np.asarray(a), np.asarray(b)
    assert np.allclose(so3.cross(a, b), np.cross(a, b), rtol=1e-12, atol=1e-12)
    assert np.allclose(so3.cross(a, b), so3.hat(a) @ b, rtol=1e-12, atol=1e-12)
    batch = so3.cross(np.stack([a, b]), b)
    assert batch.shape == (2, 3) and np.allclose(batch[1], 0.0, atol=1e-12)
