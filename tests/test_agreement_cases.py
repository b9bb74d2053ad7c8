"""MuJoCo against the book's equations, the same checks for every vehicle that declares an
agreement case (`VehicleSpec.agreement`: random controls held against (4.2), models/verification/),
and the MJCF checks for every vehicle.

Scenario per case (seed 0): the case's random controls, held for 0.02 s (the env's control
period) over 10 s, start level at rest high above the floor, contacts off. The results are
deterministic (fixed seeds, no threads): the margins on measured figures only absorb
floating-point differences between platforms. Each row of `TOLERANCES` says what it was measured
at; the vehicles' own files keep what only they have (their wrench matrices' signs, controllers,
tasks).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pytest

from inertial_gym.envs import VEHICLES
from inertial_gym.models import verification as ag

HOLD = 0.02  # s, control hold = the env's 2 steps of 0.01 s
N_HOLDS = 500  # 10 s


@dataclass(frozen=True)
class Tolerances:
    """What a case's run must meet.

    `rel`: MuJoCo RK4 at dt = 0.01 s against (4.2), relative to the run's excursion (position,
    attitude, velocity); `position_m`: the same, absolute. `orders`: the observed order each
    integrator must show, ±0.25, over `timesteps`. `hover_m`: the drift from keyframe "hover"
    over 10 s (None: no hover keyframe).
    """

    rel: float
    position_m: float
    orders: dict[str, float]
    timesteps: tuple[float, ...]
    hover_m: float | None = 1e-9


TOLERANCES = {
    # measured 1.68e-7 m of 326 m (5.1e-10), 6.7e-10 rad, 3.1e-8 m/s of 71 m/s; seeds 0-5 give
    # 1.9e-10 to 1.0e-9 relative: 1e-8 is a 10-20x margin, and far below the ~1e-5 of MuJoCo <
    # 4.0's second-order orientations. Orders: RK4 4.00, 4.00, 4.00; Euler 1.00; implicitfast
    # 0.99-1.01 (all in the asymptotic range). Hover: 4.9e-14 m.
    "quadrotor": Tolerances(
        1e-8, 1e-6, {"RK4": 4.0, "Euler": 1.0, "implicitfast": 1.0}, (0.02, 0.01, 0.005, 0.0025)
    ),
    # measured 6.1e-8 m of 255 m (2.4e-10), 9.9e-11 rad; orders 4.00, 1.00; hover 6.0e-14 m
    "hexarotor": Tolerances(1e-8, 1e-6, {"RK4": 4.0, "Euler": 1.0}, (0.02, 0.01, 0.005, 0.0025)),
    # measured 1.45e-7 m of 431 m (3.4e-10), 1.9e-9 rad; orders 4.00, 1.00; hover 5.6e-13 m
    "helicopter": Tolerances(1e-8, 1e-6, {"RK4": 4.0, "Euler": 1.0}, (0.02, 0.01, 0.005)),
    # no force, so no translation: attitude 1.2e-8 rad (relative 4e-9) and order 4.07; no hover
    "parallelepiped": Tolerances(1e-7, 1e-6, {"RK4": 4.0}, (0.02, 0.01, 0.005), hover_m=None),
}
CASES = {spec.name: spec.agreement for spec in VEHICLES.values() if spec.agreement is not None}


def test_every_case_has_its_tolerances():
    assert set(CASES) == set(TOLERANCES)


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request) -> tuple[str, ag.AgreementCase]:
    return request.param, CASES[request.param]()


@pytest.fixture(scope="module")
def convergence(case) -> tuple[str, dict[str, list[ag.ConvergenceRow]]]:
    name, c = case
    tol = TOLERANCES[name]
    ctrls = c.sample_controls(np.random.default_rng(0), N_HOLDS)
    reference = ag.simulate_book(c.start, c.wrench_fn, ctrls, HOLD, c.params)
    rows = ag.convergence_table(c.model, c.start, ctrls, HOLD, reference, tol.timesteps, tol.orders)
    out: dict[str, list[ag.ConvergenceRow]] = {}
    for r in rows:
        out.setdefault(r.integrator, []).append(r)
    return name, out


def test_model_matches_params(case):
    _, c = case
    diff = ag.model_consistency(c.model, c.params)
    assert max(diff.values()) <= 1e-12, diff  # copied values: equal up to one rounding


def test_mujoco_rk4_agrees_with_book(convergence):
    name, rows = convergence
    tol = TOLERANCES[name]
    (row,) = [r for r in rows["RK4"] if r.timestep == 0.01]
    e = row.errors
    assert e.rel_attitude <= tol.rel, e
    if e.position_scale > 1e-6:  # a vehicle that moves (the free box does not)
        assert e.rel_position <= tol.rel and e.rel_velocity <= tol.rel, e
    assert e.position <= tol.position_m, e


def test_convergence_orders(convergence):
    """Observed orders log2(err(2dt)/err(dt)), position and attitude; band ±0.25: 10x the
    measured spread and far from the neighbouring orders."""
    name, rows = convergence
    tol = TOLERANCES[name]
    for integrator, expected in tol.orders.items():
        assert [r.timestep for r in rows[integrator]] == list(tol.timesteps)
        for r in rows[integrator][1:]:
            assert abs(r.order_attitude - expected) <= 0.25, (integrator, r.timestep, r)
            if r.errors.position_scale > 1e-6:
                assert abs(r.order_position - expected) <= 0.25, (integrator, r.timestep, r)


@pytest.mark.parametrize("name", sorted(n for n, t in TOLERANCES.items() if t.hover_m))
def test_hover_keyframe_does_not_drift(name):
    """From keyframe "hover", the model as shipped (RK4, 0.01 s, contacts on) stays put: the
    hover controls balance the weight and the torques up to one rounding."""
    drift = ag.hover_drift(CASES[name]().model, 10.0)
    assert drift.position <= TOLERANCES[name].hover_m
    assert drift.attitude <= 1e-12  # measured 0 to 6.7e-15 rad


# -- the MJCF of every vehicle ------------------------------------------------------------------
MJCF_FIELDS = (
    "body_mass",
    "body_inertia",
    "body_ipos",
    "body_iquat",
    "body_gravcomp",
    "geom_size",
    "site_pos",
    "site_quat",
    "actuator_gear",
    "actuator_gainprm",
    "actuator_ctrlrange",
    "key_ctrl",
)
BOOK_TIMESTEP = {"rolling_disk": 0.001}  # the disk's stiff rolling contact; the others: 0.01 s


@pytest.mark.parametrize("spec", list(VEHICLES.values()), ids=lambda spec: spec.name)
def test_mjcf_file_agrees_with_parameters(spec):
    """NAME.xml on its own is the vehicle its parameters build (the parameters are the source;
    the file writes them rounded to 12 significant digits at most)."""
    module = spec.env.model_module
    from_file = mujoco.MjModel.from_xml_path(str(module.XML_PATH))
    from_params = module.build_model(spec.env.params_class())
    for name in MJCF_FIELDS:
        a, b = getattr(from_file, name), getattr(from_params, name)
        assert a.shape == b.shape, name
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15, err_msg=name)
    np.testing.assert_allclose(from_file.opt.gravity, from_params.opt.gravity, rtol=1e-12)


@pytest.mark.parametrize("spec", list(VEHICLES.values()), ids=lambda spec: spec.name)
def test_model_options(spec):
    """RK4 at the book's dt, and the inertial unit's sensors on the ``imu`` site."""
    model = spec.env.model_module.build_model(spec.env.params_class())
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert model.opt.timestep == BOOK_TIMESTEP.get(spec.name, 0.01)
    sensors = {model.sensor(i).name for i in range(model.nsensor)}
    assert sensors >= {"gyro", "accelerometer", "attitude"}
