"""The quadrotor of §4.3: mixing matrix, parameters, and the MJCF that carries them."""

import mujoco
import numpy as np
import pytest

from inertial_gym.models.frames import flip_vector
from inertial_gym.models.quadrotor import (
    XML_PATH,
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


def _compiled_values(model: mujoco.MjModel) -> dict:
    body = model.body("vehicle")
    return {
        "mass": body.mass.copy(),
        "inertia": body.inertia.copy(),
        "ipos": body.ipos.copy(),
        "iquat": body.iquat.copy(),
        "gravity": model.opt.gravity.copy(),
        "gear": model.actuator_gear.copy(),
        "ctrlrange": model.actuator_ctrlrange.copy(),
        "sites": np.stack([model.site(f"rotor{i}").pos for i in range(1, 5)]),
        "hover": model.key("hover").ctrl.copy(),
    }


def test_mjcf_file_agrees_with_parameters():
    """quadrotor.xml on its own is the same vehicle as QuadrotorParams (the source)."""
    from_file = _compiled_values(mujoco.MjModel.from_xml_path(str(XML_PATH)))
    from_params = _compiled_values(build_model(PARAMS))
    for key, value in from_file.items():
        assert np.allclose(value, from_params[key], rtol=1e-12, atol=0), key
    assert from_params["mass"] == PARAMS.mass
    assert np.allclose(from_params["inertia"], PARAMS.inertia_diag)
    assert np.allclose(from_params["sites"], flip_vector(PARAMS.rotor_positions))


def test_parameters_change_the_plant():
    heavy = build_model(QuadrotorParams(mass=12.0, beta=2.5))
    assert heavy.body("vehicle").mass == 12.0
    assert np.allclose(heavy.actuator_gear[:, 2], 2.5)
    assert np.allclose(heavy.key("hover").ctrl, 12.0 * 9.81 / (4 * 2.5))


def test_model_options():
    model = build_model(PARAMS)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert model.opt.timestep == 0.01
    assert {model.sensor(i).name for i in range(model.nsensor)} >= {"gyro", "accelerometer"}
