"""`inertial_gym/Quadrotor-v0`: the quadrotor of §4.3 reaching and holding a target pose."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from inertial_gym.controllers.quadrotor import QuadrotorBaseline
from inertial_gym.envs.base import (
    ROTORCRAFT_MAGNITUDES,
    WIND_DRAG_AREA_M2,
    InertialEnv,
    draw_uniforms,
)
from inertial_gym.envs.spec import VehicleSpec
from inertial_gym.envs.targets import (
    StaticTargets,
    TargetSample,
    TrajectoryTarget,
    course_start,
    docking_platform,
    level,
)
from inertial_gym.envs.vector import InertialVectorEnv
from inertial_gym.models import quadrotor as quadrotor_model
from inertial_gym.models import so3
from inertial_gym.models.frames import RigidState, stack_states
from inertial_gym.models.quadrotor import QuadrotorParams
from inertial_gym.models.verification import quadrotor_case


class QuadrotorEnv(InertialEnv):
    r"""
    ## Description
    The quadrotor of L. Jaulin, *Mobile robotics: Inertial* (2024), §4.3, with the course's
    parameters (m = 10 kg, I = diag(10, 10, 20) kg m², β = 2, δ = 1, ℓ = 1 m): four rotors whose
    thrusts β·ωᵢ|ωᵢ| push along the body's up axis and whose drags δ·ωᵢ|ωᵢ| turn it about that
    axis. The task is to bring the vehicle to a target position and heading and hold it there.
    MuJoCo integrates the model with RK4 at 0.01 s (the book's dt); the env acts every
    `frame_skip` = 2 steps (50 Hz).

    {{frames}}

    ## Action Space
    `Box(-1, 1, (4,), float32)`; aᵢ maps linearly to the rotor speed ωᵢ = ω_max·(aᵢ + 1)/2 with
    ω_max = 7 rad/s (thrust-to-weight ratio 4), so a ≈ 0 is hover (aᵢ = 0.0005).
    {{bad_actions}}

    | Num | Action                   | Min | Max | Position (book body frame) | XML actuator |
    |-----|--------------------------|-----|-----|----------------------------|--------------|
    | 0   | speed of rotor 1 (right) | -1  | 1   | (0, ℓ, 0)                  | rotor1       |
    | 1   | speed of rotor 2 (rear)  | -1  | 1   | (−ℓ, 0, 0)                 | rotor2       |
    | 2   | speed of rotor 3 (left)  | -1  | 1   | (0, −ℓ, 0)                 | rotor3       |
    | 3   | speed of rotor 4 (front) | -1  | 1   | (ℓ, 0, 0)                  | rotor4       |

    ## Observation Space
    {{observation_space}}

    The target attitude R_d is level with the target heading (a quadrotor cannot hold a tilt).

    ## Rewards
    {{reward}}

    ## Starting State
    `scenario="default"`: target position uniform in x, y ∈ [−2, 2] m at 1.5-3.5 m altitude and
    heading uniform in [−π, π]; the vehicle starts `start_offset_m` (2 m) away per axis (never
    below 1 m altitude), tilted up to 0.3 rad in roll and pitch with any heading, and moving up to
    0.5 m/s and 0.3 rad/s per axis. `scenario="book"`: the moving docking platform of §5 /
    ex. 26.3, p_d(t) = (sin 0.3t, cos 0.4t, −10 + 0.1 sin 0.3t) (book frame, 10 m up) with
    heading 0, from the course's initial state p = (10, 0, −20), R = R_euler(0.2, 0.3, 0.4),
    at rest.
    """

    params_class = QuadrotorParams
    model_module = quadrotor_model
    baseline_class = QuadrotorBaseline
    hyperparams: ClassVar[dict[str, dict[str, Any]]] = {
        # normalize_until: the fraction of the run after which the VecNormalize statistics stay
        # fixed. Two of the quadrotor's seeds declined from 100 % to 80 % (evaluations during
        # training) between 2M and 3M steps: the best model's network kept its level under the
        # statistics of later checkpoints but not the other way round; the statistics drift
        # while the learning rate decays to 0 (results/README.md, "Late decline",
        # results/learning/drift/).
        # sbx (`train --lib sbx`): the one-minute run. lr 3e-3 held and 5 epochs: 90 % success
        # at 0.6-0.8M steps, 35-53 s, on 5 seeds, where lr 3e-4 decayed and 10 epochs need
        # 0.9-1.25M (results/README.md, "PPO in one minute: sbx").
        "ppo": {
            "plain": {"normalize_until": 0.5},
            "sbx": {"learning_rate": 0.003, "n_epochs": 5, "n_timesteps": 1_000_000},
        },
    }
    perturbation_magnitudes = ROTORCRAFT_MAGNITUDES
    medium = "wind"
    drag_area_m2 = WIND_DRAG_AREA_M2
    actuator_gain_doc = "the rotors' thrust and drag factors β and δ, and so the largest thrust"

    def action_to_ctrl(self, action: np.ndarray) -> np.ndarray:
        omega = self.params.omega_max * (action + 1.0) / 2.0
        return omega * omega  # the actuators take omega|omega| (see quadrotor.xml)

    def _sample_tasks(
        self, scenario: str, rngs: Sequence[np.random.Generator]
    ) -> tuple[RigidState, Sequence[Any]]:
        n = len(rngs)
        if scenario == "book":
            starts = stack_states([course_start()] * n)
            return starts, [TrajectoryTarget(docking_platform, level, vectorized=True)] * n
        offset = (-self.start_offset_m, self.start_offset_m)
        bounds = [(-2, 2), (-2, 2), (1.5, 3.5), (-np.pi, np.pi), *[offset] * 3,  # target, offset
                  (-0.3, 0.3), (-0.3, 0.3), (-np.pi, np.pi), *[(-0.5, 0.5)] * 3,
                  *[(-0.3, 0.3)] * 3]  # fmt: skip
        u = draw_uniforms(rngs, bounds)  # each world's 16 draws
        target_p = np.stack([u[:, 0], u[:, 1], -u[:, 2]], axis=-1)
        zero = np.zeros(n)
        target_R = so3.euler_to_matrix(np.stack([zero, zero, u[:, 3]], axis=-1))
        p = target_p + u[:, 4:7]
        p[:, 2] = np.minimum(p[:, 2], -1.0)  # z down: at least 1 m above the floor
        start = RigidState(p, so3.euler_to_matrix(u[:, 7:10]), u[:, 10:13], u[:, 13:16])
        return start, StaticTargets(target_p, target_R)

    def rest_trim(self, samples: TargetSample) -> tuple[np.ndarray, np.ndarray] | None:
        """On a level target at rest the baseline commands hover: four equal rotor speeds
        whose thrust 4 beta omega^2 carries the weight m g and whose torques cancel (§4.3),
        a = 2 omega/omega_max - 1 (`action_to_ctrl` inverted). Equal to the baseline's to
        4.4e-16 on 2,000 random targets (its rounding)."""
        moving = np.concatenate([samples.dp, samples.ddp, samples.omega, samples.domega], -1)
        rows = ~np.any(moving != 0.0, axis=-1) & (samples.R[..., 2, 2] == 1.0)
        action = 2.0 * self.params.hover_speed / self.params.omega_max - 1.0
        return rows, np.full(4, action)


class QuadrotorVectorEnv(InertialVectorEnv):
    """N `QuadrotorEnv` worlds stepped as arrays (see `inertial_gym.envs.vector`), the
    ``vector_entry_point`` of ``inertial_gym/Quadrotor-v0``."""

    env_class = QuadrotorEnv


VEHICLE = VehicleSpec(QuadrotorEnv, QuadrotorVectorEnv, agreement=quadrotor_case)
