"""`inertial_gym/Parallelepiped-v0`: the free box of ex. 16-17 stopping a tumble."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from inertial_gym.controllers.parallelepiped import ParallelepipedBaseline
from inertial_gym.envs.base import InertialEnv
from inertial_gym.envs.spec import VehicleSpec
from inertial_gym.envs.targets import StaticTarget
from inertial_gym.envs.vector import InertialVectorEnv
from inertial_gym.models import parallelepiped as parallelepiped_model
from inertial_gym.models import so3
from inertial_gym.models.frames import RigidState
from inertial_gym.models.parallelepiped import ParallelepipedParams, flip_state
from inertial_gym.models.verification import parallelepiped_case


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

    {{frames}}

    ## Action Space
    `Box(-1, 1, (3,), float32)`: the reaction torque about each body axis of the book's frame,
    τ_i = torque_max·a_i with torque_max = 1 N m.
    {{bad_actions}}

    | Num | Action                      | Min | Max | Unit (× torque_max) | XML actuator |
    |-----|-----------------------------|-----|-----|---------------------|--------------|
    | 0   | torque about body x (a)     | -1  | 1   | N m                 | torque_x     |
    | 1   | torque about body y (b)     | -1  | 1   | N m                 | torque_y     |
    | 2   | torque about body z (c)     | -1  | 1   | N m                 | torque_z     |

    ## Observation Space
    {{observation_space}}

    Nothing
    pushes the box, so its position error, velocity and the target's velocity stay zero; the
    attitude R, the angular velocity ω_r and the attitude error Rᵀ·Log(R_d Rᵀ) carry the task.

    ## Rewards
    {{reward}}
    ## Starting State `scenario="default"`: a random attitude (rotation vector uniform in a ball of
    radius π), a random tumble (ω_r uniform in [-1.5, 1.5] rad/s per axis) and a random target
    attitude. `scenario="book"`: ex. 16.5's flip, spinning at 2 rad/s about the intermediate axis y
    slightly off it (ω_r = (0.01, 2, 0.01) rad/s), target: the initial attitude. With zero actions
    it flips every ~4 s (the video shows it); the baseline stops the spin and returns to the target.
    """

    params_class = ParallelepipedParams
    model_module = parallelepiped_model
    baseline_class = ParallelepipedBaseline
    hyperparams: ClassVar[dict[str, dict[str, Any]]] = {
        "ppo": {
            # Residual runs: where the baseline needs no help on the mass and inertia it is trained
            # on (the parallelepiped's error dynamics do not depend on the inertia; the torpedo's
            # buoyancy follows its mass), an exploration noise below the deadband (log σ = -3:
            # σ = 0.05) keeps the rollouts at the baseline. With log σ = -1.5 the first 200k steps
            # took the parallelepiped's evaluations from the baseline's 100 % to 15 % and the
            # torpedo's to 10 % (results/README.md).
            "residual": {
                "n_timesteps": 1e6,
                "policy_kwargs": {"net_arch": [64, 64], "log_std_init": -3.0},
            },
        },
    }
    perturbation_magnitudes: ClassVar[dict[str, dict[str, Any]]] = {
        "flow": {"push": {"force": 0.0, "torque": 0.1, "rate": 0.5, "duration": 0.2}},
        "lag": {"actuator_lag": 0.05},
    }
    """Torque pushes of 0.1 N m for 0.2 s, one every 2 s on average, and 50 ms wheels."""
    crash_doc = None
    default_start_offset_m = None
    actuator_gain_doc = "the three body torques and their limit"
    defaults: ClassVar[dict[str, Any]] = {"success_attitude_rad": 0.05, "max_distance_m": 10.0}

    def action_to_ctrl(self, action: np.ndarray) -> np.ndarray:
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


VEHICLE = VehicleSpec(
    ParallelepipedEnv,
    ParallelepipedVectorEnv,
    agreement=parallelepiped_case,
)
