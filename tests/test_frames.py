"""The book (z down) <-> MuJoCo (z up) frame map."""

import mujoco
import numpy as np
import pytest

from inertial_gym.models import so3
from inertial_gym.models.frames import (
    T_FLIP,
    RigidState,
    flip_rotation,
    flip_vector,
    matrix_to_quat,
    quat_to_matrix,
    state_from_mujoco,
    state_to_mujoco,
)


def _random_state(rng: np.random.Generator) -> RigidState:
    return RigidState(
        rng.normal(size=3), so3.exp(rng.normal(size=3)), rng.normal(size=3), rng.normal(size=3)
    )


def test_flip_is_a_proper_rotation_and_its_own_inverse():
    assert np.allclose(T_FLIP @ T_FLIP, np.eye(3))
    assert np.linalg.det(T_FLIP) == pytest.approx(1.0)
    v = np.array([1.0, 2.0, 3.0])
    assert np.allclose(flip_vector(v), T_FLIP @ v)
    R = so3.exp(np.array([0.3, -0.2, 1.0]))
    assert np.allclose(flip_rotation(R), T_FLIP @ R @ T_FLIP)
    assert np.allclose(flip_rotation(flip_rotation(R)), R)


def test_gravity_and_up_map():
    # Book: g = (0, 0, +9.81) (down). MuJoCo: (0, 0, -9.81). A point 2 m up: z_book = -2.
    assert np.allclose(flip_vector([0, 0, 9.81]), [0, 0, -9.81])
    assert np.allclose(flip_vector([0, 0, -2.0]), [0, 0, 2.0])


def test_quaternion_matches_mujoco():
    rng = np.random.default_rng(1)
    q = rng.normal(size=(50, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    R = quat_to_matrix(q)
    for qi, Ri in zip(q, R, strict=True):
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, qi)
        assert np.allclose(mat.reshape(3, 3), Ri, atol=1e-15)
    # Round trip up to the quaternion's sign (w >= 0 chosen); includes near-half-turns.
    q_back = matrix_to_quat(R)
    assert np.allclose(q_back, q * np.sign(q[:, :1]), atol=1e-12)
    half_turns = so3.exp(np.pi * np.eye(3))
    assert np.allclose(quat_to_matrix(matrix_to_quat(half_turns)), half_turns, atol=1e-12)


def test_state_round_trip_batched():
    rng = np.random.default_rng(2)
    states = [_random_state(rng) for _ in range(6)]
    batch = RigidState(*(np.stack(f) for f in zip(*states, strict=True)))
    qpos, qvel = state_to_mujoco(batch)
    assert qpos.shape == (6, 7) and qvel.shape == (6, 6)
    back = state_from_mujoco(qpos, qvel)
    for a, b in zip(batch, back, strict=True):
        assert np.allclose(a, b, atol=1e-12)


def test_mujoco_velocity_conventions():
    """MuJoCo's free joint: qvel[:3] world linear velocity, qvel[3:] body angular velocity.

    A body pitched nose-up and moving forward along its own x axis: check the book-frame v_r and
    the world displacement MuJoCo integrates agree with p' = R v_r (4.2 i) and R' = R (w^) (ii).
    """
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><option gravity="0 0 0" integrator="RK4" timestep="1e-4"/><worldbody>'
        '<body><freejoint/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>'
        "</worldbody></mujoco>"
    )
    data = mujoco.MjData(model)
    start = RigidState(
        np.zeros(3),
        so3.euler_to_matrix(np.array([0.0, 0.4, 0.3])),
        np.array([1.0, 0.0, 0.0]),
        np.array([0.0, 0.0, 0.5]),
    )
    data.qpos[:], data.qvel[:] = state_to_mujoco(start)
    mujoco.mj_step(model, data, nstep=100)  # 0.01 s, omega constant (spherical inertia)
    end = state_from_mujoco(data.qpos, data.qvel)
    h = 0.01
    assert np.allclose(end.R, start.R @ so3.exp(h * start.omega_r), atol=1e-10)  # (1.8)
    # v_r rotates against the body: the world velocity R v_r stays constant without forces.
    assert np.allclose(end.R @ end.v_r, start.R @ start.v_r, atol=1e-10)
    assert np.allclose(end.p, start.R @ start.v_r * h, atol=1e-10)


def test_single_and_batched_quaternion_paths_agree():
    """One quaternion goes through MuJoCo's C routines, a batch through numpy: same results."""
    rng = np.random.default_rng(4)
    q = rng.normal(size=(20, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    batched_R = quat_to_matrix(q)
    batched_q = matrix_to_quat(batched_R)
    for i in range(20):
        assert np.allclose(quat_to_matrix(q[i]), batched_R[i], atol=1e-15)
        assert np.allclose(matrix_to_quat(batched_R[i]), batched_q[i], atol=1e-12)
