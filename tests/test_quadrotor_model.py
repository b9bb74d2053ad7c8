"""The quadrotor of §4.3: mixing matrix, parameters, and the MJCF that carries them."""

import numpy as np
import pytest

from inertial_gym.models.frames import flip_vector
from inertial_gym.models.quadrotor import (
    QuadrotorParams,
    body_wrench,
    build_model,
    rotor_speeds_for,
    rotor_wrench,
)

PARAMS = QuadrotorParams()


def test_mixing_matrix_follows_thruster_law():
    """Rows 1-2 of §4.3 equal (4.3): tau = q_i ^ d_i f_i with d_i = (0, 0, -1) (thrust up)."""
    d = np.array([0.0, 0.0, -1.0])
    B = PARAMS.mixing_matrix
    for i, q in enumerate(PARAMS.rotor_positions):
        torque_per_unit = np.cross(q, d) * PARAMS.beta
        assert np.allclose(B[1:3, i], torque_per_unit[:2])
        assert B[0, i] == PARAMS.beta
    assert np.linalg.matrix_rank(B) == 4


def test_wrench_and_inverse():
    rng = np.random.default_rng(0)
    omega = rng.uniform(0, PARAMS.omega_max, size=(20, 4))
    tau = rotor_wrench(omega, PARAMS)
    assert np.allclose(rotor_speeds_for(tau, PARAMS), omega)
    f_r, tau_r = body_wrench(omega, PARAMS)
    assert np.allclose(f_r[:, :2], 0) and np.allclose(f_r[:, 2], -tau[:, 0])
    assert np.allclose(tau_r, tau[:, 1:])


def test_hover_speed_carries_weight():
    w = PARAMS.hover_speed
    tau = rotor_wrench(np.full(4, w), PARAMS)
    assert tau[0] == pytest.approx(PARAMS.mass * PARAMS.gravity, rel=1e-15)
    assert np.allclose(tau[1:], 0.0)
    # Thrust-to-weight ratio at full speed, as documented.
    assert 4 * PARAMS.beta * PARAMS.omega_max**2 / (PARAMS.mass * PARAMS.gravity) == (
        pytest.approx(4.0, rel=2e-3)
    )


def test_rotor_sites_are_the_course_quadrotors():
    """The compiled model carries QuadrotorParams (the file agrees with it: tests/
    test_agreement_cases.py): mass, inertia and the rotor positions of §4.3."""
    model = build_model(PARAMS)
    assert model.body("vehicle").mass == PARAMS.mass
    np.testing.assert_array_equal(model.body("vehicle").inertia, PARAMS.inertia_diag)
    sites = np.stack([model.site(f"rotor{i}").pos for i in range(1, 5)])
    np.testing.assert_array_equal(sites, flip_vector(PARAMS.rotor_positions))


def test_parameters_change_the_plant():
    heavy = build_model(QuadrotorParams(mass=12.0, beta=2.5))
    assert heavy.body("vehicle").mass == 12.0
    assert np.allclose(heavy.actuator_gear[:, 2], 2.5)
    assert np.allclose(heavy.key("hover").ctrl, 12.0 * 9.81 / (4 * 2.5))
