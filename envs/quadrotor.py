"""`inertial_gym/Quadrotor-v0`: the quadrotor of §4.3 reaching and holding a target pose."""

from __future__ import annotations

from typing import Any

import numpy as np

from inertial_gym.envs.base import InertialEnv, check_number, check_params
from inertial_gym.envs.targets import StaticTarget, TrajectoryTarget, docking_platform, level
from inertial_gym.envs.vector import InertialVectorEnv
from inertial_gym.models import so3
from inertial_gym.models.frames import RigidState
from inertial_gym.models.quadrotor import XML_PATH, QuadrotorParams, build_model


class QuadrotorEnv(InertialEnv):
    r"""
    ## Description
    The quadrotor of L. Jaulin, *Mobile robotics: Inertial* (2024), §4.3, with the course's
    parameters (m = 10 kg, I = diag(10, 10, 20) kg m², β = 2, δ = 1, ℓ = 1 m): four rotors whose
    thrusts β·ωᵢ|ωᵢ| push along the body's up axis and whose drags δ·ωᵢ|ωᵢ| turn it about that
    axis. The task is to bring the vehicle to a target position and heading and hold it there.
    MuJoCo integrates the model with RK4 at 0.01 s (the book's dt); the env acts every
    `frame_skip` = 2 steps (50 Hz).

    All observations are in the book's frames: world x north, y east, z **down**; body x forward,
    y right, z down (MuJoCo's world is z up; `inertial_gym.models.frames` is the map).

    ## Action Space
    `Box(-1, 1, (4,), float32)`; aᵢ maps linearly to the rotor speed ωᵢ = ω_max·(aᵢ + 1)/2 with
    ω_max = 7 rad/s (thrust-to-weight ratio 4), so a ≈ 0 is hover (aᵢ = 0.0005). Values outside
    [-1, 1] are clipped; NaN/inf or a wrong shape raise `ValueError` and leave the state as it was.

    | Num | Action                   | Min | Max | Position (book body frame) | XML actuator |
    |-----|--------------------------|-----|-----|----------------------------|--------------|
    | 0   | speed of rotor 1 (right) | -1  | 1   | (0, ℓ, 0)                  | rotor1       |
    | 1   | speed of rotor 2 (rear)  | -1  | 1   | (−ℓ, 0, 0)                 | rotor2       |
    | 2   | speed of rotor 3 (left)  | -1  | 1   | (0, −ℓ, 0)                 | rotor3       |
    | 3   | speed of rotor 4 (front) | -1  | 1   | (ℓ, 0, 0)                  | rotor4       |

    ## Observation Space
    `Box(-inf, inf, (33,), float64)`, the pose-tracking layout shared by every inertial_gym env
    (`inertial_gym.controllers.base.TrackingObservation`); R is the world ← body rotation.

    | Num   | Observation                                        | Unit   |
    |-------|----------------------------------------------------|--------|
    | 0-2   | position error in the body frame Rᵀ(p_d − p)       | m      |
    | 3-11  | attitude R, row-major                              | -      |
    | 12-14 | velocity in the body frame v_r                     | m/s    |
    | 15-17 | angular velocity in the body frame ω_r             | rad/s  |
    | 18-20 | target velocity in the body frame Rᵀṗ_d            | m/s    |
    | 21-23 | target acceleration in the body frame Rᵀp̈_d        | m/s²   |
    | 24-26 | attitude error Rᵀ·Log(R_d Rᵀ) (§5.3, step 3)       | rad    |
    | 27-29 | target angular velocity R_dᵀω_d                    | rad/s  |
    | 30-32 | target angular acceleration R_dᵀω̇_d               | rad/s² |

    The target attitude R_d is level with the target heading (a quadrotor cannot hold a tilt).

    ## Rewards
    Per step, with the `reward_weights` (defaults in brackets):
    `alive [1.0] − position [0.2]·‖p_d − p‖ − attitude [0.1]·‖Log(R_d Rᵀ)‖ − rate [0.01]·‖ω_r‖²
    − action [0.01]·‖a‖²`. The alive bonus makes crashing early a bad bargain.

    ## Starting State
    `scenario="default"`: target position uniform in x, y ∈ [−2, 2] m at 1.5-3.5 m altitude and
    heading uniform in [−π, π]; the vehicle starts `start_offset_m` (2 m) away per axis (never
    below 1 m altitude), tilted up to 0.3 rad in roll and pitch with any heading, and moving up to
    0.5 m/s and 0.3 rad/s per axis. `scenario="book"`: the moving docking platform of §5 /
    ex. 26.3, p_d(t) = (sin 0.3t, cos 0.4t, −10 + 0.1 sin 0.3t) (book frame, 10 m up) with
    heading 0, from the course's initial state p = (10, 0, −20), R = R_euler(0.2, 0.3, 0.4),
    at rest.

    ## Episode End
    Terminates when the vehicle touches the floor (`info["crashed"]`), gets farther than
    `max_distance_m` (30 m) from the target (`info["out_of_arena"]`) or the physics diverges
    (`info["diverged"]`; the next reset is clean). Truncated after 1000 steps (20 s) by the
    registration's time limit. `info` also reports `position_error` (m), `attitude_error` (rad,
    geodesic) and `is_success` (errors below 0.1 m and 0.1 rad).

    ## Arguments
    `gym.make("inertial_gym/Quadrotor-v0", scenario="default", params=None, frame_skip=2,
    render_mode=None, width=640, height=480, camera_name="track", reward_weights=None,
    start_offset_m=2.0, success_position_m=0.1, success_attitude_rad=0.1, max_distance_m=30.0,
    mismatch=None)`. `params` (`QuadrotorParams`) changes the simulated plant only; the baseline
    keeps the nominal parameters. `camera_name="track"` follows the vehicle; None gives MuJoCo's
    free camera.

    ## Model mismatch
    `mismatch` perturbs the simulated plant while `params` and the baseline stay nominal: a dict of
    factors on the nominal values, each fixed (`{"mass": 1.2}`) or drawn uniformly at every reset
    (`{"mass": (0.8, 1.2)}`). Keys: `mass` (the vehicle's mass), `inertia` (its three principal
    moments), `actuator_gain` (the rotors' thrust and drag factors β and δ (and so the largest
    thrust)). The factors of the episode are in the reset info's `plant` and in
    `env.unwrapped.plant`.

    ## Version History
    * v0: initial release.
    """

    vehicle = "quadrotor"

    def __init__(
        self,
        params: QuadrotorParams | None = None,
        start_offset_m: float = 2.0,
        **kwargs: Any,
    ) -> None:
        self.params = check_params(params, QuadrotorParams)
        self.start_offset_m = check_number("start_offset_m", start_offset_m, inclusive=True)
        super().__init__(
            build_model(self.params),
            XML_PATH,
            {"params": params, "start_offset_m": start_offset_m},
            **kwargs,
        )

    def _action_to_ctrl(self, action: np.ndarray) -> np.ndarray:
        omega = self.params.omega_max * (action + 1.0) / 2.0
        return omega * omega  # the actuators take omega|omega| (see quadrotor.xml)

    def _sample_task(self, scenario: str) -> tuple[RigidState, Any]:
        if scenario == "book":
            start = RigidState(
                np.array([10.0, 0.0, -20.0]),
                so3.euler_to_matrix(np.array([0.2, 0.3, 0.4])),
                np.zeros(3),
                np.zeros(3),
            )
            return start, TrajectoryTarget(docking_platform, level, vectorized=True)
        rng = self.np_random
        target_p = np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), -rng.uniform(1.5, 3.5)])
        target_R = so3.euler_to_matrix(np.array([0.0, 0.0, rng.uniform(-np.pi, np.pi)]))
        p = target_p + rng.uniform(-self.start_offset_m, self.start_offset_m, 3)
        p[2] = min(p[2], -1.0)  # z down: at least 1 m above the floor
        angles = np.array(
            [rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-np.pi, np.pi)]
        )
        start = RigidState(
            p, so3.euler_to_matrix(angles), rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.3, 0.3, 3)
        )
        return start, StaticTarget(target_p, target_R)


class QuadrotorVectorEnv(InertialVectorEnv):
    """N `QuadrotorEnv` worlds stepped as arrays (see `inertial_gym.envs.vector`), the
    ``vector_entry_point`` of ``inertial_gym/Quadrotor-v0``."""

    env_class = QuadrotorEnv
