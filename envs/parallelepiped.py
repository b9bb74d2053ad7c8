"""`inertial_gym/Parallelepiped-v0`: the free box of ex. 16-17 stopping a tumble."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from inertial_gym.envs.base import InertialEnv, check_params
from inertial_gym.envs.targets import StaticTarget
from inertial_gym.envs.vector import InertialVectorEnv
from inertial_gym.models import so3
from inertial_gym.models.frames import RigidState
from inertial_gym.models.parallelepiped import (
    XML_PATH,
    ParallelepipedParams,
    build_model,
    flip_state,
)


class ParallelepipedEnv(InertialEnv):
    r"""
    ## Description
    The uniform parallelepiped of L. Jaulin, *Mobile robotics: Inertial* (2024), ex. 16-17:
    sides a × b × c = 0.4 × 1 × 3 m along the body x, y, z axes, m = 1 kg, no gravity, so
    I = m/12·diag(b² + c², a² + c², a² + b²) = diag(0.833, 0.763, 0.097) kg m² (ex. 16.1). A
    spacecraft-like body with three reaction torques must stop a tumble and hold a target
    attitude. Without torques it shows the Dzhanibekov effect: rotations about the largest (x) and
    smallest (z) inertia axes are stable, rotations about the intermediate one (y) flip.
    MuJoCo integrates it with RK4 at 0.01 s, which conserves energy and angular momentum; the env
    acts every `frame_skip` = 2 steps (50 Hz).

    All observations are in the book's frames (z down; see `inertial_gym.models.frames`).

    ## Action Space
    `Box(-1, 1, (3,), float32)`: the reaction torque about each body axis of the book's frame,
    τ_i = torque_max·a_i with torque_max = 1 N m. Values outside [-1, 1] are clipped; NaN/inf or a
    wrong shape raise `ValueError` and leave the state as it was.

    | Num | Action                      | Min | Max | Unit (× torque_max) | XML actuator |
    |-----|-----------------------------|-----|-----|---------------------|--------------|
    | 0   | torque about body x (a)     | -1  | 1   | N m                 | torque_x     |
    | 1   | torque about body y (b)     | -1  | 1   | N m                 | torque_y     |
    | 2   | torque about body z (c)     | -1  | 1   | N m                 | torque_z     |

    ## Observation Space
    `Box(-inf, inf, (33,), float64)`, the pose-tracking layout shared by every inertial_gym env
    (`inertial_gym.controllers.base.TrackingObservation`; see the quadrotor's table). Nothing
    pushes the box, so its position error, velocity and the target's velocity stay zero; the
    attitude R, the angular velocity ω_r and the attitude error Rᵀ·Log(R_d Rᵀ) carry the task.

    ## Rewards
    As every inertial_gym env: `alive [1.0] − position [0.2]·‖p_d − p‖ − attitude
    [0.1]·‖Log(R_d Rᵀ)‖ − rate [0.01]·‖ω_r‖² − action [0.01]·‖a‖²` (weights in brackets,
    `reward_weights` changes them).

    ## Starting State
    `scenario="default"`: a random attitude (rotation vector uniform in a ball of radius π), a
    random tumble (ω_r uniform in [-1.5, 1.5] rad/s per axis) and a random target attitude.
    `scenario="book"`: ex. 16.5's flip, spinning at 2 rad/s about the intermediate axis y slightly
    off it (ω_r = (0.01, 2, 0.01) rad/s), target: the initial attitude. With zero actions it
    flips every ~4 s (the video shows it); the baseline stops the spin and returns to the target.

    ## Episode End
    Nothing can crash and nothing moves the box away, so episodes end by the registration's
    time limit, 1000 steps (20 s), or on diverging physics (`info["diverged"]`; the next reset is
    clean). `info` reports `position_error` (m), `attitude_error` (rad, geodesic) and
    `is_success` (attitude error below `success_attitude_rad`, 0.05 rad).

    ## Arguments
    `gym.make("inertial_gym/Parallelepiped-v0", scenario="default", params=None, frame_skip=2,
    render_mode=None, width=640, height=480, camera_name="track", reward_weights=None,
    success_attitude_rad=0.05, mismatch=None)`. `params` (`ParallelepipedParams`) changes the
    simulated box only; the baseline keeps the nominal parameters.

    ## Model mismatch
    `mismatch` perturbs the simulated plant while `params` and the baseline stay nominal: a dict of
    factors on the nominal values, each fixed (`{"mass": 1.2}`) or drawn uniformly at every reset
    (`{"mass": (0.8, 1.2)}`). Keys: `mass` (the vehicle's mass), `inertia` (its three principal
    moments), `actuator_gain` (the three body torques and their limit). The factors of the episode
    are in the reset info's `plant` and in `env.unwrapped.plant`.

    ## Version History
    * v0: initial release.
    """

    vehicle = "parallelepiped"
    defaults: ClassVar[dict[str, Any]] = {"success_attitude_rad": 0.05, "max_distance_m": 10.0}

    def __init__(
        self,
        params: ParallelepipedParams | None = None,
        **kwargs: Any,
    ) -> None:
        self.params = check_params(params, ParallelepipedParams)
        super().__init__(build_model(self.params), XML_PATH, {"params": params}, **kwargs)

    def _action_to_ctrl(self, action: np.ndarray) -> np.ndarray:
        return action  # the gears carry torque_max and the book-frame signs

    def _sample_task(self, scenario: str) -> tuple[RigidState, Any]:
        if scenario == "book":
            start = flip_state()
            return start, StaticTarget(start.p, start.R)
        rng = self.np_random
        p = np.array([0.0, 0.0, -3.0])  # 3 m above the (visual-only) floor, z down

        def random_rotation() -> np.ndarray:
            axis = rng.normal(size=3)
            return so3.exp(axis / np.linalg.norm(axis) * np.pi * rng.uniform() ** (1 / 3))

        start = RigidState(p, random_rotation(), np.zeros(3), rng.uniform(-1.5, 1.5, 3))
        return start, StaticTarget(p, random_rotation())


class ParallelepipedVectorEnv(InertialVectorEnv):
    """N `ParallelepipedEnv` worlds stepped as arrays (see `inertial_gym.envs.vector`), the
    ``vector_entry_point`` of ``inertial_gym/Parallelepiped-v0``."""

    env_class = ParallelepipedEnv
