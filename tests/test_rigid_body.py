"""The rigid body (4.2) and the integration schemes of §3.3."""

import numpy as np
import pytest

from inertial_gym.models import rigid_body, so3
from inertial_gym.models.frames import RigidState

PARAMS = rigid_body.RigidBodyParams(mass=2.0, inertia=np.diag([1.0, 2.0, 3.0]), gravity=9.81)
START = RigidState(
    np.zeros(3),
    so3.exp(np.array([0.2, -0.1, 0.3])),
    np.array([1.0, 0.5, 0.0]),
    np.array([0.3, 1.0, 0.2]),
)


def _torque_free(state):
    return np.zeros(3), np.zeros(3)


def _wrench(state):
    """A state-dependent wrench (drag-like) so the schemes are tested on a non-trivial field."""
    return -0.5 * state.v_r + np.array([0.0, 0.0, -15.0]), np.array([0.1, -0.2, 0.05])


def test_derivative_matches_finite_difference_of_reference():
    """(4.2): compare the state derivative with a central difference of the RK4 flow."""
    h = 1e-4
    fwd = rigid_body.step_rk4(START, _wrench, PARAMS, h)
    bwd = rigid_body.step_rk4(START, _wrench, PARAMS, -h)
    d = rigid_body.derivative(START, *_wrench(START), PARAMS)
    # Central difference error O(h^2 * third derivative) ~ 1e-8 here.
    for fd, exact in zip(
        ((f - b) / (2 * h) for f, b in zip(fwd, bwd, strict=True)), d, strict=True
    ):
        assert np.allclose(fd, exact, atol=1e-6)


def test_free_fall_closed_form():
    """No rotation, only gravity: p(t) = p0 + R v0 t + g t^2 / 2 (world, z down)."""
    start = START._replace(omega_r=np.zeros(3))
    end = rigid_body.simulate(start, _torque_free, PARAMS, 0.01, 100)
    expected = start.R @ start.v_r * 1.0 + 0.5 * PARAMS.g_world
    assert np.allclose(end.p, expected, atol=1e-12)


@pytest.mark.slow
def test_torque_free_invariants():
    """Euler's equation (4.1) without torque conserves kinetic energy and world momentum."""
    params = rigid_body.RigidBodyParams(2.0, np.diag([1.0, 2.0, 3.0]), gravity=0.0)
    end = rigid_body.simulate(START, _torque_free, params, 1e-3, 5000)
    e0, e1 = rigid_body.kinetic_energy(START, params), rigid_body.kinetic_energy(end, params)
    L0 = rigid_body.angular_momentum_world(START, params)
    L1 = rigid_body.angular_momentum_world(end, params)
    # RK4, h = 1e-3, 5 s: local error ~h^5 |w|^5 -> drift well under 1e-10.
    assert abs(e1 - e0) / e0 < 1e-10
    assert np.linalg.norm(L1 - L0) / np.linalg.norm(L0) < 1e-10
    assert np.allclose(end.R.T @ end.R, np.eye(3), atol=1e-13)


@pytest.mark.parametrize(("scheme", "order"), [("euler", 1), ("rk_midpoint", 2), ("rk4", 4)])
def test_convergence_order(scheme, order):
    reference = rigid_body.simulate(START, _wrench, PARAMS, 1e-3, 2000, "rk4")
    errors = []
    for n in (50, 100, 200):
        end = rigid_body.simulate(START, _wrench, PARAMS, 2.0 / n, n, scheme)
        errors.append(
            np.linalg.norm(end.p - reference.p) + so3.geodesic_distance(end.R, reference.R)
        )
    observed = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # Asymptotic range: the observed order sits within 0.3 of the theoretical one.
    assert np.all(np.abs(observed - order) < 0.3), observed


def test_batched_state():
    batch = RigidState(*(np.stack([x, x]) for x in START))
    one = rigid_body.step_rk_midpoint(START, _wrench, PARAMS, 0.01)
    two = rigid_body.step_rk_midpoint(batch, _wrench, PARAMS, 0.01)
    for a, b in zip(one, two, strict=True):
        assert np.allclose(b[0], a) and np.allclose(b[1], a)


def test_unknown_scheme():
    with pytest.raises(ValueError, match="unknown scheme"):
        rigid_body.simulate(START, _wrench, PARAMS, 0.01, 1, "leapfrog")
