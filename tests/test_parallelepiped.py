"""The free parallelepiped of ex. 16-17: inertia, MuJoCo vs Euler's equation, Dzhanibekov flips,
conservation laws, actuators and the baseline."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import inertial_gym.envs  # noqa: F401
from inertial_gym.controllers import make_baseline
from inertial_gym.models import parallelepiped as pp
from inertial_gym.models import verification as ag
from inertial_gym.models.frames import RigidState, flip_vector

PARAMS = pp.ParallelepipedParams()
HOLD = 0.02  # s: the env's control period


def _zero_torque_run(omega_r: np.ndarray, seconds: float, integrator: str = "RK4"):
    start = RigidState(np.array([0.0, 0.0, -3.0]), np.eye(3), np.zeros(3), omega_r)
    ctrls = np.zeros((round(seconds / HOLD), 3))
    return ag.simulate_mujoco(pp.build_model(PARAMS), start, ctrls, HOLD, integrator=integrator)


def _flip_times(states: RigidState) -> np.ndarray:
    """Times (s) where ω_y changes sign, linearly interpolated between samples."""
    wy = states.omega_r[:, 1]
    i = np.where(np.diff(np.sign(wy)) != 0)[0]
    return (i + wy[i] / (wy[i] - wy[i + 1])) * HOLD


def test_box_inertia_matches_quadrature_and_mujoco():
    """Ex. 16.1's integral, by 3-point Gauss-Legendre per axis (exact for the quadratic
    integrand), equals the closed form, and MuJoCo's inertia computed from the box geom too."""
    a, b, c, m = PARAMS.a, PARAMS.b, PARAMS.c, PARAMS.mass
    nodes, weights = np.polynomial.legendre.leggauss(3)
    x, y, z = np.meshgrid(nodes * a / 2, nodes * b / 2, nodes * c / 2, indexing="ij")
    w = np.einsum("i,j,k->ijk", weights, weights, weights) * (a * b * c / 8) * m / (a * b * c)
    integrand = np.array([[y**2 + z**2, -x * y, -x * z],
                          [-x * y, x**2 + z**2, -y * z],
                          [-x * z, -y * z, x**2 + y**2]])  # fmt: skip
    quadrature = np.einsum("ijxyz,xyz->ij", integrand, w)
    np.testing.assert_allclose(quadrature, pp.box_inertia(m, a, b, c), atol=1e-15)
    for model in (pp.build_model(PARAMS), mujoco.MjModel.from_xml_path(str(pp.XML_PATH))):
        body = model.body("vehicle")
        np.testing.assert_allclose(body.inertia, np.diag(PARAMS.rigid.inertia), rtol=1e-12)
        np.testing.assert_allclose(body.iquat, [1, 0, 0, 0], atol=1e-12)  # principal = body axes
        assert body.mass == PARAMS.mass
    # largest inertia about x, intermediate about y, smallest about z (the flip axis is y)
    Ixx, Iyy, Izz = np.diag(PARAMS.rigid.inertia)
    assert Ixx > Iyy > Izz


def test_mjcf_file_agrees_with_parameters():
    from_file = mujoco.MjModel.from_xml_path(str(pp.XML_PATH))
    from_params = pp.build_model(PARAMS)
    for name in ("actuator_gear", "actuator_ctrlrange", "geom_size", "body_mass"):
        np.testing.assert_array_equal(getattr(from_file, name), getattr(from_params, name), name)
    np.testing.assert_array_equal(from_params.opt.gravity, 0.0)
    assert from_params.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4


def test_actuators_apply_book_frame_torques():
    """Action i is the book's torque torque_max·a_i about body axis i (MuJoCo's x, -y, -z)."""
    model = pp.build_model(PARAMS)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    for _ in range(20):
        action = rng.uniform(-1, 1, 3)
        data.ctrl[:] = action
        mujoco.mj_forward(model, data)
        # free joint: qfrc's rotational part is the body-frame torque (identity attitude here)
        tau_book = flip_vector(data.qfrc_actuator[3:6])
        np.testing.assert_allclose(tau_book, pp.body_wrench(action, PARAMS)[1], atol=1e-14)
        np.testing.assert_allclose(data.qfrc_actuator[:3], 0.0, atol=0)


@pytest.mark.slow
def test_mujoco_follows_euler_equation_and_flip_times_agree():
    """Ex. 16.5's flip: MuJoCo RK4 (0.01 s) vs the book's (4.1)/(4.2) solved by DOP853, 30 s.

    Measured: attitude 2.0e-8 rad, ω_r 3.2e-8 rad/s; flips at 3.858, 13.999, 24.140 s in both,
    equal to ~1e-8 s. Bounds: 10x the measured errors and 1e-6 s on the flip times.
    """
    start = pp.flip_state()
    ctrls = np.zeros((1500, 3))
    mj = ag.simulate_mujoco(pp.build_model(PARAMS), start, ctrls, HOLD)
    book = ag.simulate_book(start, lambda u: pp.body_wrench(u, PARAMS), ctrls, HOLD, PARAMS.rigid)
    errors = ag.trajectory_errors(mj, book)
    assert errors.attitude < 2e-7 and errors.angular_velocity < 3e-7, errors
    flips_mj, flips_book = _flip_times(mj), _flip_times(book)
    assert len(flips_mj) == 3  # the spin about y reverses every ~10 s
    np.testing.assert_allclose(flips_mj, flips_book, atol=1e-6)


@pytest.mark.parametrize("axis", [0, 2])
def test_rotation_about_largest_and_smallest_axes_is_stable(axis):
    """Ex. 16.4: spinning at 2 rad/s about x or z, 0.01 rad/s off the axis, for 30 s: the
    off-axis rates stay at the perturbation's size (measured ≤ 0.0153 rad/s) and the spin keeps
    its sign and size (measured ≥ 1.99997 rad/s); about y the same start flips (test above)."""
    omega = np.full(3, 0.01)
    omega[axis] = 2.0
    states = _zero_torque_run(omega, 30.0)
    assert np.abs(np.delete(states.omega_r, axis, axis=1)).max() < 0.03
    assert states.omega_r[:, axis].min() > 1.99


def test_energy_and_momentum_conserved_with_rk4_only():
    """Torque-free for 60 s from ex. 16.5's flip: RK4 keeps E_K (ex. 17.1) to 1.6e-10 and the
    world angular momentum to 2.6e-9 (relative, measured); implicitfast loses 16 % of the energy
    in the same run (MuJoCo's docs: it damps tumbling), which is why the MJCF picks RK4."""
    inertia = PARAMS.rigid.inertia

    def drift(integrator):
        s = _zero_torque_run(pp.flip_state().omega_r, 60.0, integrator)
        energy = pp.kinetic_energy(s.omega_r, inertia)
        momentum = np.einsum("nij,jk,nk->ni", s.R, inertia, s.omega_r)
        return (
            abs(energy[-1] - energy[0]) / energy[0],
            np.linalg.norm(momentum[-1] - momentum[0]) / np.linalg.norm(momentum[0]),
        )

    energy_rk4, momentum_rk4 = drift("RK4")
    assert energy_rk4 < 2e-9 and momentum_rk4 < 3e-8
    energy_implicit, _ = drift("implicitfast")
    assert energy_implicit > 0.01


def test_euler_rotation_rate_is_euler_equation():
    """Ex. 16.2's right-hand side equals (4.2 iv) with no torque, and conserves E_K: dE/dt = 0."""
    from inertial_gym.models import rigid_body

    rng = np.random.default_rng(1)
    omega = rng.normal(size=(10, 3))
    inertia = PARAMS.rigid.inertia
    rate = pp.euler_rotation_rate(omega, inertia)
    state = RigidState(np.zeros((10, 3)), np.broadcast_to(np.eye(3), (10, 3, 3)),
                       np.zeros((10, 3)), omega)  # fmt: skip
    full = rigid_body.derivative(state, np.zeros(3), np.zeros(3), PARAMS.rigid)
    np.testing.assert_allclose(rate, full.omega_r, atol=1e-12)
    np.testing.assert_allclose(np.einsum("ni,ij,nj->n", omega, inertia, rate), 0.0, atol=1e-12)


def test_zero_action_flips_and_baseline_stops_the_tumble():
    """scenario="book": zero torques show the flips; the baseline (5.1 + 5.3) stops the 2 rad/s
    spin and holds the initial attitude (measured 3.9e-7 rad after 20 s)."""
    env = gym.make("inertial_gym/Parallelepiped-v0", scenario="book")
    obs, _ = env.reset(seed=0)
    omega_y = []
    for _ in range(600):
        obs, *_ = env.step(np.zeros(3))
        omega_y.append(obs[16])
    assert np.min(omega_y) < -1.9  # the spin about y has reversed by t = 12 s
    policy = make_baseline(env)
    obs, _ = env.reset(seed=0)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        done = terminated or truncated
    assert truncated and info["is_success"]
    assert info["attitude_error"] < 1e-5 and np.linalg.norm(obs[15:18]) < 1e-5


@pytest.mark.slow
def test_euler_field_plot_script(tmp_path):
    """scripts/plot_euler_field.py writes the ex. 17 figure (a real PNG, both panels drawn)."""
    import subprocess
    import sys
    from pathlib import Path

    from PIL import Image

    script = Path(__file__).resolve().parents[1] / "scripts" / "plot_euler_field.py"
    out = tmp_path / "ellipsoid.png"
    subprocess.run([sys.executable, str(script), "--out", str(out), "--seconds", "5"], check=True,
                   capture_output=True, timeout=120)  # fmt: skip
    with Image.open(out) as image:
        assert image.size[0] > 600 and image.size[1] > 300
        assert len(image.convert("RGB").getcolors(maxcolors=1 << 16)) > 8  # not blank
