"""The torpedo of ex. 23: fin geometry and B, MJCF vs parameters, MuJoCo vs the book's models,
side slip, neutral buoyancy, and the baseline on the book's left turn and the default task.

Agreement scenario (unless stated): start level 8 m deep at 1 m/s, inputs u0 ∈ [0.5, 1.5] and
fins ∈ [−0.35, 0.35] rad drawn with seed 0, each held 0.5 s, 24 holds (12 s), contacts off.
Deterministic: the margins on measured figures only absorb platform rounding.
"""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import inertial_gym.envs  # noqa: F401
from inertial_gym.controllers import make_baseline
from inertial_gym.models import so3
from inertial_gym.models import torpedo as tp
from inertial_gym.models import verification as ag
from inertial_gym.models.frames import state_from_mujoco, state_to_mujoco
from inertial_gym.models.verification import torpedo as torpedo_check

PARAMS = tp.TorpedoParams()
HOLD_S = torpedo_check.AGREEMENT_HOLD_S
N_HOLDS = round(torpedo_check.AGREEMENT_SECONDS / HOLD_S)
START = torpedo_check.AGREEMENT_START


@pytest.fixture(scope="module")
def controls() -> np.ndarray:
    return torpedo_check.random_inputs(np.random.default_rng(0), N_HOLDS, PARAMS)


@pytest.fixture(scope="module")
def mujoco_run(controls) -> torpedo_check.MujocoRun:
    """MuJoCo's states after every timestep (0.01 s) of the agreement scenario."""
    return torpedo_check.simulate_mujoco(controls, HOLD_S, PARAMS, START)


def test_B_from_fin_geometry():
    """B = D⁻¹K with K's columns q_i ∧ (−k n_i) (4.3) has the closed form of the docstring."""
    s = np.sqrt(3.0) / 2.0
    expected = np.array([[-1.0, -1.0, -1.0], [0.0, -s, s], [1.0, -0.5, -0.5]])
    assert np.allclose(PARAMS.B, expected, atol=1e-12)  # exact up to rounding
    assert np.allclose(np.linalg.norm(PARAMS.fin_normals, axis=1), 1.0)
    assert np.allclose(np.einsum("ij,ij->i", PARAMS.fin_normals, PARAMS.fin_radial), 0.0)


def test_positive_top_fin_turns_right_and_rolls_left():
    """u1 > 0 at 1 m/s in MuJoCo: the nose turns right (ψ grows, z down) and the vehicle rolls
    left (φ < 0), as the derivation says; the course's model agrees in sign and size."""
    model = ag.prepare_model(tp.build_model(PARAMS))
    data = mujoco.MjData(model)
    data.qpos[:7], data.qvel[:6] = state_to_mujoco(START)
    u = np.array([1.0, 0.1, 0.0, 0.0])  # u0 = 1 holds v = 1 m/s
    tp.step_mujoco(model, data, u, PARAMS, 200)
    s = state_from_mujoco(data.qpos[:7], data.qvel[:6])
    omega_course, _ = tp.course_rates(1.0, u, PARAMS)
    assert s.omega_r[2] > 0 and s.omega_r[0] < 0
    assert so3.matrix_to_euler(s.R)[2] > 0
    # steady after 2 s = 8 turn time constants: yaw and roll within 0.3 % of (23.2); the pitch
    # rate -2.3e-3 is the gyroscopic term ω_x·ω_z·(I_xx − I_zz)/D_y that (23.2) leaves out
    assert np.allclose(s.omega_r, omega_course, rtol=0.01, atol=3e-3)


def test_actuator_torques_are_the_fin_torque_matrix():
    """MuJoCo's fin motors (force at the fin sites) give τ_r = K·ctrl, f_r = −k Σ n_i ctrl_i."""
    model = tp.build_model(PARAMS)
    rng = np.random.default_rng(3)
    ctrl = np.column_stack([rng.uniform(-4, 4, 5), rng.uniform(-1, 1, (5, 3))])
    attitudes = so3.exp(rng.normal(size=(5, 3)))

    def wrench_fn(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f = -PARAMS.fin_lift_coefficient * c[:, 1:] @ PARAMS.fin_normals
        f[:, 0] += PARAMS.thrust_gain * c[:, 0]
        return f, c[:, 1:] @ PARAMS.fin_torque_matrix.T

    check = ag.actuator_wrench_check(model, ctrl, wrench_fn, attitudes)
    assert check.max_rel_error < 1e-12  # same numbers, rounding only


def test_mjcf_file_matches_params():
    """torpedo.xml on its own describes the vehicle that build_model writes from TorpedoParams."""
    built = tp.build_model(PARAMS)
    raw = mujoco.MjModel.from_xml_path(str(tp.XML_PATH))
    for name in ("body_mass", "body_inertia", "body_gravcomp", "site_pos", "actuator_ctrlrange"):
        assert np.allclose(getattr(raw, name), getattr(built, name), rtol=1e-12), name
    assert np.allclose(raw.actuator_gear, built.actuator_gear, rtol=1e-15, atol=1e-9)  # 17 digits
    assert max(ag.model_consistency(built, PARAMS.rigid).values()) <= 1e-9


def test_neutral_buoyancy():
    """At rest with zero inputs the vehicle neither sinks nor rises (gravcomp = buoyancy)."""
    drift = torpedo_check.neutral_buoyancy_drift(10.0, PARAMS)
    # gravity and gravcomp cancel to the last bit: nothing moves at all
    assert drift.position < 1e-9 and drift.speed < 1e-9 and drift.attitude < 1e-9


@pytest.mark.slow
def test_mujoco_integrates_the_rigid_body_model(controls, mujoco_run):
    """MuJoCo vs (4.2) with the same force laws (`rigid_wrench`), RK4 at 1 ms as reference.

    The hull and fin forces depend on the state and are held over each 0.01 s step: first order,
    measured 0.041 m over the 14 m run (0.3 %) and 0.008 rad, halving with the step.
    """
    errors = torpedo_check.rigid_body_errors(mujoco_run, controls, HOLD_S, PARAMS, START, dt=1e-3)
    assert errors.position < 0.06 and errors.attitude < 0.012  # measured x 1.5


def test_mujoco_follows_the_course_model(controls, mujoco_run):
    """MuJoCo vs the course's dynamic model (23.2), same inputs, 12 s.

    Where they differ: ω_r reaches v|v|·B·sin(u) after a first-order lag τ = 0.25 s, so the
    heading lags by at most τ·Δω (the integral of a first-order lag's error telescopes), and the
    lateral speed (side slip, next test) bends the path a little. Measured: attitude 0.22 rad
    against τ·max|Δω| = 0.28 rad; position 0.30 m over the 14.2 m path; speed 0.015 m/s.
    """
    errors = torpedo_check.course_errors(mujoco_run, controls, HOLD_S, PARAMS, START)
    assert errors.attitude < 1.2 * errors.lag_bound  # the lag bound plus slip and gyroscopic terms
    assert errors.position < 0.05 * errors.path  # 2 % measured: the heading lag times the distance
    assert errors.speed < 0.03  # the speed law is the same; slip and turning cost ~2 %


def test_side_slip_is_small(mujoco_run):
    """Lateral/forward speed ≈ τ_sway·(fin side force / m) ≈ τ_sway·7.6·|ω_yz| = 0.095·|ω_yz|
    (the fins push the stern sideways to turn): with full-range random fins (|ω_yz| up to
    0.6 rad/s) measured mean 4.3 %, max 8.2 %."""
    ratio = mujoco_run.side_slip
    assert np.mean(ratio) < 0.06 and np.max(ratio) < 0.12


def _book_run():
    env = gym.make("inertial_gym/Torpedo-v0", scenario="book")
    policy = make_baseline(env)
    obs, info = env.reset(seed=0)
    log, done = [], False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        log.append(np.r_[obs[12:18], env.unwrapped.rigid_state().p, info["time"]])
        done = terminated or truncated
    return np.array(log), info, terminated


def test_baseline_turns_left_at_one_metre_per_second():
    """Book scenario (fig. 5.6): after the join-up (t > 30 s), speed 1 m/s, yaw rate −0.1 rad/s
    (left, z down), circle radius 10 m about (0, −10), side slip about 1 %."""
    log, info, terminated = _book_run()
    late = log[log[:, -1] > 30.0]
    speed, yaw_rate = late[:, 0], late[:, 5]
    radius = np.linalg.norm(late[:, 6:8] - np.array([0.0, -10.0]), axis=1)
    assert not terminated and info["is_success"]
    assert np.allclose(speed, 1.0, atol=0.01)  # measured within 2e-3
    assert np.allclose(yaw_rate, -0.1, atol=0.005)  # measured within 1e-3
    assert np.allclose(radius, 10.0, atol=0.05)  # measured within 0.01 m
    assert np.max(torpedo_check.side_slip(late[:, 0:3])) < 0.015  # measured 1.08 %


@pytest.mark.slow
def test_baseline_default_task_more_seeds():
    env = gym.make("inertial_gym/Torpedo-v0")
    policy = make_baseline(env)
    for seed in range(3, 8):
        obs, info = env.reset(seed=seed)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
            done = terminated or truncated
        assert truncated and not terminated and info["is_success"], (seed, info)


@pytest.mark.parametrize("version", [1, 2])
def test_touching_the_seabed_is_a_crash_from_v2_on(version):
    """Torpedo-v2 ends an episode when the hull (radius 1 m) touches the seabed 16 m deep, in the
    single env and in the batched env alike; v1 lets it slide along (kept as it was)."""
    env_id = f"inertial_gym/Torpedo-v{version}"
    env = gym.make(env_id)
    env.reset(seed=0)
    raw = env.unwrapped
    raw.data.qpos[2] = -15.5  # MuJoCo's z up: the hull's axis 0.5 m above the seabed
    mujoco.mj_forward(raw.model, raw.data)
    *_, terminated, truncated, info = env.step(np.zeros(4, dtype=np.float32))
    assert terminated == info["crashed"] == (version >= 2) and not truncated
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    envs.reset(seed=[0, 1])
    batched = envs.unwrapped
    batched._state[0, batched._slices["qpos"].start + 2] = -15.5  # world 0 only
    *_, terminated, _, info = envs.step(np.zeros((2, 4), dtype=np.float32))
    assert list(info["crashed"]) == [version >= 2, False]
    assert list(terminated) == [version >= 2, False]


def test_compiled_substep_is_substep_components():
    """`step_mujoco`'s compiled substep writes `substep_components`' controls and hull wrench
    (on Python floats, as numpy runs it), bit for bit, with and without a current and a push."""
    p = tp.TorpedoParams()
    model = tp.build_model(p)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(2)
    body = model.body("vehicle").id
    for k in range(20):
        data.qpos[3:7] = rng.normal(size=4)
        data.qvel[:6] = rng.normal(size=6)
        u = rng.uniform(-1, 1, 4)
        water = rng.normal(size=3) if k % 2 else None
        push = rng.normal(size=6) if k % 3 else None
        factors = tuple(rng.uniform(0.8, 1.2, 2))
        v = data.qvel[0:3] if water is None else data.qvel[0:3] - water
        ctrl, xfrc = tp.substep_components(
            data.qpos[3:7].tolist(), v.tolist(), data.qvel[3:6].tolist(), float(u[0]),
            np.sin(u[1:4]).tolist(), tp.hull_gains(p), *factors,
        )  # fmt: skip
        expected = np.array(xfrc) if push is None else np.array(xfrc) + push
        qpos, qvel = data.qpos.copy(), data.qvel.copy()
        tp.step_mujoco(model, data, u, p, 1, factors, water, push)  # writes, then steps
        np.testing.assert_array_equal(data.ctrl[:4], ctrl)
        np.testing.assert_array_equal(data.xfrc_applied[body], expected)
        data.qpos[:], data.qvel[:] = qpos, qvel
