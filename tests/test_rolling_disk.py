"""The rolling disk of ex. 20: derivation, the book's printed formulas, MJCF, MuJoCo vs (20.5)."""

from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from conftest import load_script

import inertial_gym.envs  # noqa: F401
from inertial_gym.controllers import make_baseline
from inertial_gym.models import rolling_disk_equations, so3
from inertial_gym.models.frames import flip_rotation, flip_vector
from inertial_gym.models.rolling_disk import (
    XML_PATH,
    RollingDiskParams,
    build_model,
    disk_angles,
    energy,
    from_mujoco,
    lean_acceleration_terms,
    rigid_state,
    simulate,
    state_derivative,
    steady_lean,
    to_mujoco,
)
from inertial_gym.models.verification import rolling_disk as disk_check

PARAMS = RollingDiskParams()
BOOK_START = disk_check.START_20_6
SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "derive_rolling_disk.py"


@pytest.fixture(scope="module")
def derivation():
    return load_script(SCRIPT.stem)


@pytest.mark.slow
def test_generated_equations_are_in_sync(derivation):
    """models/rolling_disk_equations.py is what the derivation writes today, to the byte."""
    generated = derivation.formatted(derivation.generate_source())
    assert Path(rolling_disk_equations.__file__).read_text() == generated


@pytest.mark.slow
def test_printed_rolling_constraints_20_3(derivation):
    """(20.3) as printed equals w ^ (c - p); its vertical row is d/dt (r cos theta) (z up)."""
    import sympy as sp

    d = derivation
    r, theta, psi = d.r, d.theta, d.psi
    dphi, dth, dpsi = d.RATES
    printed = [
        r * sp.sin(psi) * dphi
        + r * sp.cos(psi) * sp.cos(theta) * dth
        - r * sp.sin(psi) * sp.sin(theta) * dpsi,
        -r * sp.cos(psi) * dphi
        + r * sp.sin(psi) * sp.cos(theta) * dth
        + r * sp.cos(psi) * sp.sin(theta) * dpsi,
    ]
    c_dot = d.rolling_velocity()
    for k in range(2):
        assert sp.simplify(c_dot[k] - printed[k]) == 0
    assert sp.simplify(c_dot[2] - sp.diff(r * sp.cos(theta), d.t)) == 0


def test_printed_multipliers_20_4(derivation):
    """(20.4): tau = A^T lambda with A the printed vectors; it does no work on rolling motions."""
    import sympy as sp

    d = derivation
    r, theta, psi = d.r, d.theta, d.psi
    s, c = sp.sin, sp.cos
    printed = sp.Matrix(
        [
            [1, 0, -r * s(psi), -r * c(psi) * c(theta), r * s(psi) * s(theta)],
            [0, 1, r * c(psi), -r * s(psi) * c(theta), -r * c(psi) * s(theta)],
        ]
    )
    A = d.constraint_matrix()
    assert sp.simplify(A - printed) == sp.zeros(2, 5)
    allowed = sp.Matrix.vstack(-A[:, 2:], sp.eye(3))  # q' = S nu satisfies (20.3)
    assert sp.simplify(printed * allowed) == sp.zeros(2, 3)  # d'Alembert: no work


def test_generated_equations_match_controller_terms():
    """theta'' of (20.5) is a psi'^2 + b psi' + c (`lean_acceleration_terms`), torque-free."""
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, (50, 8))
    u = rng.uniform(-5, 5, (50, 2))
    a, b, c = lean_acceleration_terms(x[:, 3], x[:, 5], PARAMS)
    theta_ddot = state_derivative(x, u, PARAMS)[:, 6]
    assert np.allclose(theta_ddot, a * x[:, 7] ** 2 + b * x[:, 7] + c, rtol=1e-12, atol=1e-12)


def _compiled_values(model: mujoco.MjModel) -> dict:
    rim = model.geom("rim")
    return {
        "mass": model.body("vehicle").mass.copy(),
        "inertia": model.body("vehicle").inertia.copy(),
        "size": rim.size.copy(),
        "friction": rim.friction.copy(),
        "solref": rim.solref.copy(),
        "solimp": rim.solimp.copy(),
        "floor_solref": model.geom("floor").solref.copy(),
        "timestep": model.opt.timestep,
        "gravity": model.opt.gravity.copy(),
        "ctrlrange": model.actuator_ctrlrange.copy(),
    }


def test_mjcf_file_agrees_with_parameters():
    from_file = _compiled_values(mujoco.MjModel.from_xml_path(str(XML_PATH)))
    from_params = _compiled_values(build_model(PARAMS))
    for key, value in from_file.items():
        assert np.allclose(value, from_params[key], rtol=1e-12, atol=0), key
    assert np.allclose(from_params["inertia"], [2.5, 1.25, 1.25])  # m r^2 (1/2, 1/4, 1/4)
    assert build_model(RollingDiskParams(mass=6.0)).body("vehicle").mass == 6.0


def test_state_maps_round_trip_and_frames():
    rng = np.random.default_rng(1)
    x = np.column_stack([rng.uniform(-3, 3, (20, 2)), rng.uniform(-1.5, 1.5, (20, 6))])
    x[:, 3] = rng.uniform(-1, 1, 20)  # away from gimbal lock (theta = +-pi/2: disk lying flat)
    qpos, qvel = to_mujoco(x, PARAMS)
    assert np.allclose(from_mujoco(qpos, qvel), x, atol=1e-12)
    s = rigid_state(x, PARAMS)  # the book's chapter frames: z down
    assert np.allclose(s.p[:, 2], -PARAMS.radius * np.cos(x[:, 3]))
    axle_world_up = so3.euler_to_matrix(x[:, 2:5])[:, :, 0]
    assert np.allclose(s.R[:, :, 0], axle_world_up * [1, -1, -1])


@pytest.fixture(scope="module")
def book_20_6():
    """Ex. 20.6 for 10 s: MuJoCo (sampled every 10 ms) and (20.5) by RK4 at 1 ms (final state)."""
    return disk_check.simulate_mujoco(BOOK_START, 10.0), disk_check.simulate_book(BOOK_START, 10.0)[
        -1
    ]


@pytest.mark.slow
def test_contact_point_does_not_slide(book_20_6):
    """The material point at data.contact.pos moves at < 1e-3 m/s (measured: 2.0e-4 m/s, the
    creep of MuJoCo's soft contact), against a rolling speed of ~2.5 m/s."""
    run, _ = book_20_6
    assert np.all(run.contacts >= 1)  # always rolling on the floor
    assert np.max(run.contact_speed) < 1e-3


def test_mujoco_agrees_with_book_20_6(book_20_6):
    """Measured after 10 s (~25 m rolled): 5 mm in position, < 1e-3 rad in the angles.

    Tolerances 2 cm (0.08 % of the path) and 0.01 rad: the creep above (2e-4 m/s x 10 s = 2 mm),
    the contact 10 um off the ideal rim (half-thickness x sin(theta)) and the ~4 um penetration
    of the soft contact; RK4 at 1 ms in both models adds < 1e-8.
    """
    run, x_book = book_20_6
    x_mj = run.states[-1]
    assert np.linalg.norm(x_mj[:2] - x_book[:2]) < 0.02
    assert np.all(disk_check.angle_differences(x_mj, x_book) < 0.01)
    assert np.allclose(x_mj[5:], x_book[5:], atol=0.01)  # rates, rad/s, same sources


def test_book_20_6_precesses_without_falling():
    xs = simulate(BOOK_START, 10.0, 0.01)
    assert np.all(np.abs(xs[:, 3]) < 0.5) and np.ptp(xs[:, 4]) > 1.0  # heading turns


@pytest.mark.slow
def test_energy_is_conserved_by_book_model():
    xs = simulate(BOOK_START, 10.0, 1e-3)
    e = energy(xs)
    assert np.ptp(e) / e[0] < 1e-10  # RK4 error at 1 ms: ~dt^4 ~ 1e-12 relative


@pytest.mark.slow
def test_steady_circle_20_7_kept_by_both_models():
    circle = disk_check.circle_20_7(PARAMS)
    x0, x10 = circle.state(0.0, PARAMS), circle.state(10.0, PARAMS)
    book = disk_check.simulate_book(x0, 10.0)[-1]
    # (20.5) from the closed form: RK4 error only (~1e-10)
    assert np.allclose(book[[0, 1, 3, 5, 6, 7]], x10[[0, 1, 3, 5, 6, 7]], atol=1e-8)
    run = disk_check.simulate_mujoco(x0, 10.0, every=100)
    assert np.all(run.contacts >= 1)
    mj = disk_check.circle_errors(run.states[-1], 10.0, circle, PARAMS)
    # MuJoCo: the centre stays on the circle within 1 cm (soft-contact sources as for 20.6),
    # the lean within 0.01 rad; the position along the circle within 2 cm.
    assert mj.radius[0] < 0.01
    assert mj.lean[0] < 0.01
    assert mj.position[0] < 0.02
    assert steady_lean(circle.psi_dot, circle.phi_dot, PARAMS) == pytest.approx(circle.theta)


def test_actuators_match_generalised_forces():
    """Constant torques for 1 s from upright rolling: MuJoCo's actuators (axle motor, world-z
    motor through refsite) drive the disk as (20.5)'s J^T tau: same signs, same responses."""
    check = disk_check.actuator_check(1.0)
    mj, book, free = check.mujoco.states[-1], check.book, check.free
    assert np.all(check.mujoco.contacts >= 1)
    assert np.linalg.norm(book[5:] - free[5:]) > 0.5  # the torques matter
    assert np.allclose(mj[5:], book[5:], atol=5e-3)  # soft-contact sources, as above
    assert np.linalg.norm(mj[:2] - book[:2]) < 5e-3


def test_baseline_holds_steady_circle_with_no_torque():
    """On the exact 20.7 motion the baseline's torques vanish: the circle is free rolling."""
    env = gym.make("inertial_gym/RollingDisk-v0", scenario="book")
    env.reset(seed=0)
    inner = env.unwrapped
    circle = inner._target_circle
    inner.set_state(*to_mujoco(circle.state(0.0, PARAMS), PARAMS))
    obs = inner.observation()
    action = make_baseline(env).act(obs)
    assert np.all(np.abs(action) < 1e-3)  # target derivatives by finite differences: ~1e-9


def test_falls_without_spin():
    env = gym.make("inertial_gym/RollingDisk-v0")
    env.reset(seed=0)
    inner = env.unwrapped
    inner.set_state(*to_mujoco(np.array([0, 0, 0, 0.1, 0, 0, 0, 0.0]), PARAMS))
    for _ in range(200):
        _, _, terminated, _, info = env.step(np.zeros(2))
        if terminated:
            break
    assert terminated and info["crashed"] and info["time"] < 3.0  # ~1.5 s to topple


def test_disk_angles_are_the_states_angles():
    """`disk_angles` (what the crash test and the target's spin read) is `from_mujoco`'s
    angles, bit for bit, on random states (one and a batch)."""
    rng = np.random.default_rng(3)
    q = rng.normal(size=(50, 7))
    q[:, 3:7] /= np.linalg.norm(q[:, 3:7], axis=1, keepdims=True)
    v = rng.normal(size=(50, 6))
    np.testing.assert_array_equal(disk_angles(q), from_mujoco(q, v)[:, 2:5])
    np.testing.assert_array_equal(disk_angles(q[0]), from_mujoco(q[0], v[0])[2:5])


def test_compiled_hooks_are_the_euler_formulas():
    """The compiled crash test and target spin (`RollingDiskEnv.crashed_state`,
    `target_rows_for_state`) against (2.1)-(2.2) with numpy (`disk_angles`, `so3.matrix_to_euler`,
    `so3.euler_to_matrix`), one world and a batch: 1e-12 on rotation entries; the crash test
    on leans and heights each side of its limits; the spin writes R's columns of a copy of
    the rows, the others as they were."""
    from inertial_gym.envs.targets import TargetSample, pack_samples, unpack_samples
    from inertial_gym.models.frames import flip_rotation

    env = gym.make("inertial_gym/RollingDisk-v2").unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(5)
    n = 64
    quats = rng.normal(size=(n, 4)) * rng.uniform(0.5, 2.0, (n, 1))  # not normalised
    qpos = np.c_[rng.normal(size=(n, 2)), rng.uniform(0.0, 1.2, n), quats]
    R = so3.exp(rng.normal(size=(n, 3)) * 2)
    sample = TargetSample(*rng.normal(size=(3, n, 3)), R, *rng.normal(size=(2, n, 3)))
    angles = disk_angles(qpos)
    target_mj = so3.matrix_to_euler(flip_rotation(R))
    spun = np.stack([angles[:, 0], target_mj[:, 1], target_mj[:, 2]], axis=-1)
    expected = flip_rotation(so3.euler_to_matrix(spun))
    rows = pack_samples(sample)
    before = rows.copy()
    spun_rows = env.target_rows_for_state(rows, qpos, None)
    np.testing.assert_array_equal(rows, before)  # the tracks' rows are not written
    got = unpack_samples(spun_rows).R
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(np.delete(spun_rows, np.s_[9:18], axis=1),
                                  np.delete(rows, np.s_[9:18], axis=1))  # fmt: skip
    rim = qpos[:, 2] - PARAMS.radius * np.cos(angles[:, 1])
    fallen = (np.abs(angles[:, 1]) > env.max_lean_rad) | (rim > 0.01)
    assert 0 < fallen.sum() < n
    np.testing.assert_array_equal(env.crashed_state(qpos, None, None), fallen)
    for i in range(n):
        np.testing.assert_array_equal(env.target_rows_for_state(rows[i], qpos[i], None),
                                      spun_rows[i])  # fmt: skip
        assert env.crashed_state(qpos[i], None, None) == fallen[i]


@pytest.mark.parametrize("scenario", ["default", "book"])
def test_the_compiled_target_is_the_steady_circle(scenario):
    """The target's pose (compiled, `_circle_poses`) is its circle's state (`SteadyCircle.state`,
    numpy) in the book's frames bit for bit: p = T (c1, c2, r cos theta), R = T R(phi, theta,
    psi) T, at scalar times and arrays of times."""
    env = gym.make("inertial_gym/RollingDisk-v2", scenario=scenario).unwrapped
    for seed in range(5):
        env.reset(seed=seed)
        circle, target = env._target_circle, env.episode().track.target
        t = np.random.default_rng(seed).uniform(0.0, 60.0, 300)
        x = circle.state(t, PARAMS)
        p = flip_vector(np.stack([x[:, 0], x[:, 1], PARAMS.radius * np.cos(x[:, 3])], -1))
        R = flip_rotation(so3.euler_to_matrix(x[:, 2:5]))
        ps, Rs = target.pose(t)
        np.testing.assert_array_equal(ps, p)
        np.testing.assert_array_equal(Rs, R)
        np.testing.assert_array_equal(target.position(t[7]), p[7])
        np.testing.assert_array_equal(target.rotation(t[7]), R[7])
