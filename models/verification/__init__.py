"""Does MuJoCo integrate the book's equations? The verification part of inertial_gym.

Generic over vehicles that are one free rigid body pushed by actuators whose body-frame wrench
depends on the control only. A vehicle plugs in through an `AgreementCase`: its compiled model, a
`ControlWrench` mapping a control vector to the book-frame body wrench (f_r, τ_r), its
`RigidBodyParams`, a random control sampler and a start state. The quadrotor of §4.3 is the first
user (`quadrotor_case`); ``scripts/agreement.py`` prints the tables and ``tests/test_agreement.py``
asserts them.

Frames and units follow `frames`: book world frame z down (g = (0, 0, +g)), body frame x forward,
z down; p in m, R world <- body, v_r in m/s (body), ω_r in rad/s (body), forces in N, torques
in N m, times in s. MuJoCo quantities are mapped with `frames.flip_vector` / `flip_rotation`.

What is checked:

* `simulate_mujoco` vs `simulate_book`: MuJoCo's integrators against an accurate solution of
  (4.2) with the same held controls (`trajectory_errors`, `convergence_table`).
* `actuator_wrench_check`: the generalised force MuJoCo's actuators apply vs the book's wrench.
* `hover_drift`: a keyframe that should be an equilibrium stays one.
* `dead_reckoning`: the inertial unit of ch. 3, i.e. the mechanization equations (3.3) integrated
  with the §3.3 Euler and RK-midpoint schemes from MuJoCo's own gyro and accelerometer.

MuJoCo facts this module relies on (verified by tests/test_agreement.py, not assumed):

* free joint: qpos = (world position, quaternion), qvel = (world linear velocity, body angular
  velocity), and likewise ``qfrc_*[0:3]`` is a world-frame force and ``qfrc_*[3:6]`` a torque in
  the body frame (about the body origin);
* ``mj_step`` evaluates the sensors in its initial ``mj_forward``, i.e. for the state and ctrl at
  the *start* of the step; RK4's later stages skip them;
* the accelerometer gives the specific force a − g of the site in the site frame, the gyro the
  angular velocity in the site frame;
* since MuJoCo 4.0.0 RK4 combines its stages with the Runge-Kutta-Munthe-Kaas correction, so it is
  fourth order for free-joint orientations too (changelog 4.0.0, item "RK4 ... is now
  fourth-order accurate for the orientations of ball and free joints"; before, the stage angular
  velocities were averaged without the correction and orientations converged at second order).

Modules: `cases` (the vehicles' agreement cases), `reference` (MuJoCo and DOP853 runs of (4.2)),
`metrics` (errors, orders, wrench and hover checks), `imu` (dead reckoning), `torpedo` and
`rolling_disk` (the checks of the two vehicles whose forces depend on the state). Everything
public is importable from the package itself.
"""

from __future__ import annotations

from inertial_gym.models.verification.cases import (
    AgreementCase,
    helicopter_case,
    hexarotor_case,
    model_consistency,
    parallelepiped_case,
    quadrotor_case,
    random_controls,
)
from inertial_gym.models.verification.imu import (
    DeadReckoningRow,
    ImuLog,
    dead_reckoning,
    mechanization_rates,
    mechanize,
    record_imu,
)
from inertial_gym.models.verification.metrics import (
    ConvergenceRow,
    HoverDrift,
    TrajectoryErrors,
    WrenchCheck,
    actuator_wrench_check,
    convergence_table,
    hover_drift,
    mujoco_body_wrench,
    observed_order,
    trajectory_errors,
)
from inertial_gym.models.verification.reference import (
    INTEGRATORS,
    ControlWrench,
    prepare_model,
    simulate_book,
    simulate_mujoco,
    world_velocity,
)

__all__ = [
    "INTEGRATORS",
    "AgreementCase",
    "ControlWrench",
    "ConvergenceRow",
    "DeadReckoningRow",
    "HoverDrift",
    "ImuLog",
    "TrajectoryErrors",
    "WrenchCheck",
    "actuator_wrench_check",
    "convergence_table",
    "dead_reckoning",
    "helicopter_case",
    "hexarotor_case",
    "hover_drift",
    "mechanization_rates",
    "mechanize",
    "model_consistency",
    "mujoco_body_wrench",
    "observed_order",
    "parallelepiped_case",
    "prepare_model",
    "quadrotor_case",
    "random_controls",
    "record_imu",
    "simulate_book",
    "simulate_mujoco",
    "trajectory_errors",
    "world_velocity",
]
