"""MuJoCo against the book's equations for the quadrotor (models/verification/).

Scenario of every test below (unless stated): `quadrotor_case()`, random rotor speeds
ω_i ∈ [0.6, 1.4]·ω_hover drawn with seed 0 and held for 0.02 s (the env's control period) over
10 s, start level at rest 500 m up, contacts off. Over that run the vehicle moves 326 m, turns by
up to 3.14 rad and spins at up to 1.26 rad/s. The results are deterministic (fixed seed, no
threads), so the margins on the measured figures only need to absorb floating-point differences
between platforms; each tolerance says what it was measured at.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import load_script

from inertial_gym.models import frames, quadrotor, rigid_body, so3
from inertial_gym.models import verification as ag

HOLD = 0.02  # s, control hold = the env's 2 steps of 0.01 s
SECONDS = 10.0
N_HOLDS = round(SECONDS / HOLD)
CONVERGENCE_DT = (0.02, 0.01, 0.005, 0.0025)


@pytest.fixture(scope="module")
def case() -> ag.AgreementCase:
    return ag.quadrotor_case()


@pytest.fixture(scope="module")
def ctrls(case) -> np.ndarray:
    return case.sample_controls(np.random.default_rng(0), N_HOLDS)


@pytest.fixture(scope="module")
def reference(case, ctrls) -> rigid_body.RigidState:
    return ag.simulate_book(case.start, case.wrench_fn, ctrls, HOLD, case.params)


# ----------------------------------------------------------------------------------------------
# the MuJoCo conventions the module relies on


def test_free_joint_qfrc_frames(case):
    """qfrc[0:3] of a free joint is a world-frame force, qfrc[3:6] a body-frame torque.

    Independent of `mujoco_body_wrench`: the expected wrench is summed from the actuators' site
    frames and gears (force gear[:3]·ctrl and torque gear[3:]·ctrl in the site frame, applied at
    the site), at a random attitude where world and body frames differ.
    """
    m = case.model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(1)
    q = rng.normal(size=4)
    d.qpos[:7] = np.concatenate([[1.0, 2.0, 30.0], q / np.linalg.norm(q)])
    d.ctrl[:] = rng.uniform(5.0, 40.0, m.nu)
    mujoco.mj_forward(m, d)
    bid = m.body("vehicle").id
    force, torque = np.zeros(3), np.zeros(3)
    for i in range(m.nu):
        sid = m.actuator_trnid[i, 0]
        Rs = d.site_xmat[sid].reshape(3, 3)
        f = Rs @ (m.actuator_gear[i, :3] * d.ctrl[i])
        force += f
        torque += Rs @ (m.actuator_gear[i, 3:] * d.ctrl[i])
        torque += np.cross(d.site_xpos[sid] - d.xpos[bid], f)
    R_body = d.xmat[bid].reshape(3, 3)
    # a sum of 4 terms of ~100 N (N m): rounding ~1e-13; a frame mix-up would be O(100)
    np.testing.assert_allclose(d.qfrc_actuator[0:3], force, rtol=0, atol=1e-11)
    np.testing.assert_allclose(d.qfrc_actuator[3:6], R_body.T @ torque, rtol=0, atol=1e-11)


def test_sensors_are_evaluated_at_step_start(case):
    """After mj_step, sensordata is the one of mj_forward at the state *before* the step."""
    m = ag.prepare_model(case.model, 0.01, "RK4")
    d = mujoco.MjData(m)
    state = case.start._replace(
        R=so3.exp(np.array([0.3, -0.2, 0.5])), v_r=np.array([1.0, -2.0, 0.5]),
        omega_r=np.array([0.4, 0.3, -0.6]),
    )  # fmt: skip
    qpos, qvel = frames.state_to_mujoco(state)
    d.qpos[:7], d.qvel[:6] = qpos, qvel
    d.ctrl[:] = [10.0, 14.0, 12.0, 16.0]
    mujoco.mj_forward(m, d)
    before = d.sensordata.copy()
    mujoco.mj_step(m, d)
    # bitwise: mj_step's first mj_forward repeats the same computation on the same inputs
    np.testing.assert_array_equal(d.sensordata, before)
    mujoco.mj_forward(m, d)
    assert np.max(np.abs(d.sensordata - before)) > 1e-4  # the post-step state reads differently


def test_imu_reads_book_quantities(case):
    """gyro = ω_r and accelerometer = a_r − Rᵀg (the a_r^mes of (3.3)), book frames, at rest."""
    m = ag.prepare_model(case.model, 0.01, "RK4")
    d = mujoco.MjData(m)
    R = so3.exp(np.array([0.4, 0.1, -0.3]))
    w = np.array([0.2, -0.5, 0.7])
    qpos, qvel = frames.state_to_mujoco(rigid_body.RigidState(np.zeros(3), R, np.zeros(3), w))
    d.qpos[:7], d.qvel[:6] = qpos, qvel
    mujoco.mj_forward(m, d)  # ctrl = 0: free fall, a = g, so a_r^mes = 0 at any attitude
    gyro = frames.flip_vector(d.sensor("gyro").data)
    acc = frames.flip_vector(d.sensor("accelerometer").data)
    np.testing.assert_allclose(gyro, w, rtol=0, atol=1e-14)  # a copy of qvel, mapped by T
    # a_r = Rᵀg in free fall (ω ∧ v = 0 at v = 0): MuJoCo's spatial-to-classical acceleration
    # conversion cancels to rounding (~g·eps)
    np.testing.assert_allclose(acc, 0.0, rtol=0, atol=1e-12)
    mujoco.mj_resetDataKeyframe(m, d, m.key("hover").id)
    mujoco.mj_forward(m, d)  # hover: a = 0, a_r^mes = −Rᵀg = (0, 0, −g) for R = I
    acc = frames.flip_vector(d.sensor("accelerometer").data)
    np.testing.assert_allclose(acc, [0.0, 0.0, -case.params.gravity], rtol=0, atol=1e-12)


def test_record_imu_truth_is_the_free_body_state(case, ctrls):
    """The IMU site sits at the body origin, axes aligned: its logged true state (site pose and
    mj_objectVelocity in the site frame, mapped by T) equals the free joint's state."""
    log = ag.record_imu(case.model, case.start, ctrls[:50], HOLD, 0.01)
    traj = ag.simulate_mujoco(case.model, case.start, ctrls[:50], HOLD, "RK4", 0.01)
    at_holds = rigid_body.RigidState(*(x[:: round(HOLD / 0.01)] for x in log.truth))
    e = ag.trajectory_errors(at_holds, traj)
    # the same numbers reached through two code paths (xpos/xmat vs qpos, cvel vs qvel): rounding
    assert e.position <= 1e-11 and e.attitude <= 1e-12 and e.velocity <= 1e-11, e
    assert e.angular_velocity <= 1e-12, e
    np.testing.assert_allclose(log.gyro, log.truth.omega_r, rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------------------------
# the scenario and the reference


def test_scenario_is_sane(reference):
    """Moderate tumbling; the vehicle stays above the floor (contacts off changes nothing)."""
    assert np.max(np.linalg.norm(reference.omega_r, axis=-1)) < 3.0  # measured 1.26 rad/s
    assert -np.max(reference.p[:, 2]) > 100.0  # lowest altitude measured 367.6 m (book z down)


def test_reference_against_rigid_body_rk4(case, ctrls, reference):
    """`simulate_book` (DOP853) vs the project's RK4 stepper at hold/16 over the first 2 s."""
    n = 100
    state, out = case.start, [case.start]
    for c in ctrls[:n]:
        f_r, tau_r = case.wrench_fn(c)
        state = rigid_body.simulate(
            state, lambda s, f=f_r, t=tau_r: (f, t), case.params, HOLD / 16, 16, "rk4"
        )
        out.append(state)
    rk4 = rigid_body.RigidState(*(np.stack(x) for x in zip(*out, strict=True)))
    ref = rigid_body.RigidState(*(x[: n + 1] for x in reference))
    e = ag.trajectory_errors(rk4, ref)
    # measured 9e-13 m, 9e-15 rad: RK4's own truncation at h = 1.25 ms is ~1e-13 over 2 s and
    # its positions carry ~1e-13 m of rounding at |p| = 500 m; the bounds are 100x the
    # measurement and 1000x below MuJoCo's error at dt = 0.01 s (1.7e-7 m, 6.7e-10 rad)
    assert e.position <= 1e-10 and e.attitude <= 1e-12, e
    assert e.velocity <= 1e-10 and e.angular_velocity <= 1e-12, e


def test_trajectory_errors_definitions(reference):
    zero = ag.trajectory_errors(reference, reference)
    assert zero.position == zero.attitude == zero.velocity == zero.angular_velocity == 0.0
    shifted = reference._replace(p=reference.p + np.array([0.0, 3.0, 4.0]))
    e = ag.trajectory_errors(shifted, reference)
    assert e.position == pytest.approx(5.0)
    assert e.rel_position == pytest.approx(5.0 / e.position_scale)
    excursion = np.linalg.norm(reference.p - reference.p[0], axis=1)
    assert e.position_scale == pytest.approx(np.max(excursion))


# ----------------------------------------------------------------------------------------------
# MuJoCo vs (4.2)


def test_actuator_wrench_equals_mixing_matrix(case):
    """MuJoCo's actuator wrench = §4.3 mixing matrix for random rotor speeds and attitudes."""
    params = quadrotor.QuadrotorParams()
    rng = np.random.default_rng(2)
    omega = rng.uniform(0.0, params.omega_max, size=(100, 4))
    attitudes = so3.exp(rng.uniform(-np.pi, np.pi, size=(100, 3)))
    check = ag.actuator_wrench_check(case.model, omega * np.abs(omega), case.wrench_fn, attitudes)
    # measured 9e-16 relative: MuJoCo sums 4 site wrenches (a few roundings of ~100 N)
    assert check.max_rel_error <= 1e-12
    # and straight against the 4x4 matrix: (τ0, τ1, τ2, τ3) = B·(ω|ω|), f_r = (0, 0, −τ0)
    tau = (params.mixing_matrix @ (omega * np.abs(omega)).T).T
    scale = np.max(np.abs(tau))
    np.testing.assert_allclose(check.mujoco_force[:, :2], 0.0, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(check.mujoco_force[:, 2], -tau[:, 0], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(check.mujoco_torque, tau[:, 1:], rtol=0, atol=1e-12 * scale)


# ----------------------------------------------------------------------------------------------
# the inertial unit of chapter 3


@pytest.fixture(scope="module")
def dead_reckoning(case, ctrls) -> dict[tuple[str, str], list[ag.DeadReckoningRow]]:
    rows = ag.dead_reckoning(
        case.model, case.start, ctrls, HOLD, case.params.g_world, (0.01, 0.005, 0.0025)
    )
    out: dict[tuple[str, str], list[ag.DeadReckoningRow]] = {}
    for r in rows:
        out.setdefault((r.scheme, r.input_timing), []).append(r)
    return out


# (scheme, input timing): (final position error bound at dt = 0.01 s in m, attitude bound in
# rad, expected order). Measured after 10 s at dt = 0.01 s: Euler 0.907 m, RK-midpoint 0.386 m,
# both 6.28e-3 rad (the same R update R·Exp(dt ω(t)) in both schemes of §3.3); RK-midpoint with
# the input at t + dt/2 4.73e-3 m, 4.94e-6 rad. Bounds: 1.3x the measurement. Orders measured
# 0.99-1.00 (inputs held over the step: an O(dt) input error whatever the scheme) and 2.00
# (midpoint inputs: the scheme's own order). Any modelling error (wrong g sign, frame, sensor
# time) shows as an O(1) error that does not shrink with dt, e.g. a flipped g gives ~1 km.
DR_EXPECTED = {
    ("euler", "start"): (1.2, 8.2e-3, 1.0),
    ("rk_midpoint", "start"): (0.5, 8.2e-3, 1.0),
    ("rk_midpoint", "midpoint"): (6.2e-3, 6.5e-6, 2.0),
}


@pytest.mark.slow
@pytest.mark.parametrize("variant", list(DR_EXPECTED))
def test_dead_reckoning_reproduces_mujoco(dead_reckoning, variant):
    """(3.3) integrated from MuJoCo's gyro and accelerometer follows MuJoCo's trajectory up to
    the integration error, which shrinks with dt at the expected order."""
    pos_bound, att_bound, expected = DR_EXPECTED[variant]
    rows = dead_reckoning[variant]
    assert rows[0].timestep == 0.01
    assert rows[0].final_position <= pos_bound, rows[0]
    assert rows[0].final_attitude <= att_bound, rows[0]
    for r in rows[1:]:
        # band ±0.25: 10x the measured spread, far from the other order
        assert abs(r.order_position - expected) <= 0.25, r
        assert abs(r.order_attitude - expected) <= 0.25, r


def test_mechanization_is_exact_for_constant_inputs():
    """§3.3 schemes vs the closed form with ω_r = 0 and constant a^mes (p quadratic in t):
    the RK-midpoint scheme is exact for it, Euler is off by dt·t·a/2."""
    dt, n = 0.01, 100
    a = np.array([1.0, -2.0, 0.5])
    R0 = so3.exp(np.array([0.3, 0.2, -0.1]))
    truth = rigid_body.RigidState(
        np.zeros((n + 1, 3)), np.broadcast_to(R0, (n + 1, 3, 3)), np.zeros((n + 1, 3)),
        np.zeros((n + 1, 3)),
    )  # fmt: skip
    g = np.array([0.0, 0.0, 9.81])
    acc_r = a + R0.T @ g  # the true body acceleration a_r = R^T g + a^mes
    log = ag.ImuLog(dt, np.zeros((n + 1, 3)), np.broadcast_to(a, (n + 1, 3)), truth)
    t = dt * n
    p_exact = R0 @ acc_r * t**2 / 2
    mid = ag.mechanize(log, g, "rk_midpoint")
    np.testing.assert_allclose(mid.p[-1], p_exact, rtol=1e-12, atol=1e-12)
    eul = ag.mechanize(log, g, "euler")
    np.testing.assert_allclose(eul.p[-1], p_exact - R0 @ acc_r * dt * t / 2, rtol=1e-12, atol=1e-12)


# ----------------------------------------------------------------------------------------------
# the script


def _script():
    return load_script("agreement")


def test_script_runs(capsys):
    """scripts/agreement.py prints the five tables (short run to keep the suite fast)."""
    assert _script().main(["--seconds", "0.4"]) == 0
    out = capsys.readouterr().out
    for title in ("## (a)", "## (b)", "## (c)", "## (d)", "## (e)"):
        assert title in out


@pytest.mark.parametrize(
    ("vehicle", "titles"),
    [
        ("torpedo", ("(4.2) with the same force laws", "(23.2)", "Side slip", "Neutral buoyancy")),
        ("rolling_disk", ("Ex. 20.6", "Contact point", "20.7", "Actuators")),
    ],
)
def test_script_runs_for_torpedo_and_rolling_disk(capsys, vehicle, titles):
    """The torpedo's and the disk's tables, 1 s runs (the torpedo's turn keeps its 30 s)."""
    assert _script().main(["--vehicle", vehicle, "--seconds", "1"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n## (") == len(titles)
    for title in titles:
        assert title in out
    assert " nan " not in out


@pytest.mark.slow
def test_script_all_prints_every_vehicle(capsys):
    """--vehicle all prints each vehicle in turn (0.5 s runs)."""
    module = _script()
    assert module.main(["--vehicle", "all", "--seconds", "0.5"]) == 0
    out = capsys.readouterr().out
    headers = [line for line in out.splitlines() if line.startswith("# MuJoCo vs the book: ")]
    assert len(headers) == len(module.NAMES) == 6
    for name, header in zip(module.NAMES, headers, strict=True):
        assert header.split(": ")[1].startswith(name.replace("_", " "))
