"""`inertial_gym/Helicopter-v0`: the helicopter of ex. 25 following a looping reference path."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from inertial_gym.controllers.helicopter import HelicopterBaseline, LoopPath
from inertial_gym.envs.base import ROTORCRAFT_MAGNITUDES, InertialEnv
from inertial_gym.envs.checks import check_integer
from inertial_gym.envs.spec import VehicleSpec
from inertial_gym.envs.targets import TargetSample, TrajectoryTarget
from inertial_gym.envs.vector import InertialVectorEnv
from inertial_gym.models import helicopter as helicopter_model
from inertial_gym.models import so3
from inertial_gym.models.frames import RigidState
from inertial_gym.models.helicopter import HelicopterParams
from inertial_gym.models.verification import helicopter_case

BOOK_START = RigidState(
    np.array([0.0, 0.0, -10.0]),
    so3.euler_to_matrix(np.array([0.4, 0.2, 0.4])),
    np.array([13.0, 0.0, 0.0]),
    np.zeros(3),
)
"""The course's initial state of ex. 25: 10 m up, R_euler(0.4, 0.2, 0.4), v_r = (13, 0, 0)."""
BOOK_LEAD_M = 4.0
"""In the book scenario the reference starts this far ahead of the vehicle on its heading."""
HELICOPTER_DRAG_AREA_M2 = 0.05
"""C_D·A (m²) of the helicopter in the wind's drag law: an assumption (the book models no
drag), a streamlined fuselage of about 0.1 m² frontal area with C_D ≈ 0.5. The drag law sees
the air's velocity relative to the vehicle, so on the helicopter's 13 m/s loop its own airspeed
dominates: ½·1.225·0.05·13² ≈ 5.2 N, 5 % of the weight, as a 4 m/s wind on the multirotors
(`WIND_DRAG_AREA_M2`). The multirotors' 0.5 m² would put 52 N, half the weight, on it at cruise:
with it no policy, the integral baseline included, held the loop in a 2 m/s wind."""


class HelicopterEnv(InertialEnv):
    r"""
    ## Description
    The helicopter of L. Jaulin, *Mobile robotics: Inertial* (2024), ex. 25 "Helicopter looping",
    with the course's parameters (m = 10 kg, I = diag(10, 20, 20) kg m², tail arm ℓ = 2 m,
    ω1 = ω2 = 100 rad/s, β1 = 0.02, β2 = β3 = β1/10, β4 = 0.002, δ1 = β1/5): a main rotor whose
    collective u1 gives the thrust τ0 = β1ω1²·u1 along the body's up axis (and a drag torque
    −δ1ω1²·u1 about the body's down axis), whose cyclic u2, u3 give the roll and pitch torques
    β2ω1²·u2, β3ω1²·u3, and a tail rotor whose collective u4 gives the yaw torque −β4ℓω2²·u4.
    The task is to follow a reference path p_d(t), R_d(t) that flies level, loops vertically
    `n_loops` times at constant speed and flies level again; R_d(t) is the orientation the
    helicopter needs on that path (thrust along the path's p̈_d − g, body y on the loop's lateral
    axis), so the body pitches through 360° per loop. MuJoCo integrates the model with RK4 at
    0.01 s (the book's dt); the env acts every `frame_skip` = 2 steps (50 Hz).

    {{frames}}

    ## Action Space
    `Box(-1, 1, (4,), float32)`; aᵢ maps linearly onto uᵢ's range, uᵢ = lowᵢ + (aᵢ + 1)/2·(highᵢ −
    lowᵢ) (`HelicopterParams.u_low`, `u_high`). Hover is u = (0.4905, 0, 0, −0.4905), i.e.
    a = (−0.5095, 0, 0, 0.2548).
    {{bad_actions}}

    | Num | Action             | Min | Max | u range | Effect (book body frame)   | XML actuator |
    |-----|--------------------|-----|-----|---------|----------------------------|--------------|
    | 0   | collective u1      | -1  | 1   | [0, 2]  | thrust 200·u1 N, τ3 −40·u1 | collective   |
    | 1   | roll cyclic u2     | -1  | 1   | [−5, 5] | τ1 = 20·u2 N m             | roll_cyclic  |
    | 2   | pitch cyclic u3    | -1  | 1   | [−5, 5] | τ2 = 20·u3 N m             | pitch_cyclic |
    | 3   | tail collective u4 | -1  | 1   | [−3, 1] | τ3 = −40·u4 N m            | tail_rotor   |

    ## Observation Space
    {{observation_space}}

    ## Rewards
    {{reward}}
    A loop pitches at 0.8-3.3 rad/s, so the rate term costs up to ~0.1 a step even on the path.

    ## Starting State
    `scenario="default"`: a random loop: heading uniform in [−π, π], speed v uniform in
    [12, 14] m/s, radius r = v²/(k g) with k uniform in [1.8, 2.2] (6.7-11.1 m: the thrust
    points down at the top with (k − 1) g, the bottom needs (k + 1) g ≤ 3.2 g of the 4.1 g
    available, and the reference needs at most 4.1 of the pitch cyclic's ±5), level legs 8-15 m
    above the floor, loop starting 2-3 s in. The vehicle starts at the reference's
    start shifted by up to `start_offset_m` (2 m) per axis, with the reference's velocity plus up
    to 1 m/s per axis, rolled and pitched up to 0.3 rad, its heading off by up to 0.3 rad, and
    turning at up to 0.3 rad/s per axis. `scenario="book"`: the course's initial state of
    ex. 25, p = (0, 0, −10) (10 m up), R = R_euler(0.4, 0.2, 0.4), v_r = (13, 0, 0) m/s; the
    reference flies at 13 m/s on the vehicle's heading (0.4 rad), starts 4 m ahead of the
    vehicle (so that the episode starts with a position error to take out, not on the path),
    10 m up, and loops with radius 10 m from t = 3 s (loop top 30 m up).
    """

    params_class = HelicopterParams
    model_module = helicopter_model
    baseline_class = HelicopterBaseline
    perturbation_magnitudes = ROTORCRAFT_MAGNITUDES
    medium = "wind"
    drag_area_m2 = HELICOPTER_DRAG_AREA_M2
    episode_end_doc = "With the default single loop, the last 11-13.5 s are level flight."
    arguments_doc = (
        "`n_loops` loops follow each other (pass a larger `max_episode_steps` to `gym.make` for "
        "more than 2). The tracking camera looks from the right of the book's loop."
    )
    actuator_gain_doc = "the collective thrust and the cyclic and tail-rotor torques"
    defaults: ClassVar[dict[str, Any]] = {"success_position_m": 0.3}
    max_speed = 100.0

    def __init__(
        self,
        params: HelicopterParams | None = None,
        n_loops: int = 1,
        **kwargs: Any,
    ) -> None:
        self.n_loops = check_integer("n_loops", n_loops)
        self.path: LoopPath | None = None
        super().__init__(params, {"n_loops": n_loops}, **kwargs)
        self._u_low = np.asarray(self.params.u_low)
        self._u_span = np.asarray(self.params.u_high) - self._u_low

    def action_to_ctrl(self, action: np.ndarray) -> np.ndarray:
        return self._u_low + (action + 1.0) / 2.0 * self._u_span  # the actuators take u

    rest_trim_atol = 1e-7
    """The baseline's command is hover there only as well as its target's rates, taken by the
    tracks' 5-point stencils (|p''|, |omega|, |omega'| up to 7e-9 at step 0), allow: within
    1.4e-9 over 200 episodes."""

    def rest_trim(self, samples: TargetSample) -> tuple[np.ndarray, np.ndarray] | None:
        """On a level target that neither accelerates nor turns (every episode's first, the
        straight run before the loops: its rates within 1e-6 of 0), the baseline commands
        hover, u = `HelicopterParams.hover_inputs` (thrust m g, no torque), as an action
        (`action_to_ctrl` inverted)."""
        rates = np.concatenate([samples.ddp, samples.omega, samples.domega], axis=-1)
        rows = (np.abs(rates).max(axis=-1) < 1e-6) & (samples.R[..., 2, 2] > 1.0 - 1e-12)
        action = 2.0 * (self.params.hover_inputs - self._u_low) / self._u_span - 1.0
        return rows, action

    def _sample_task(self, scenario: str) -> tuple[RigidState, TrajectoryTarget]:
        start, self.path = self._book_task() if scenario == "book" else self._random_task()
        path = self.path
        target = TrajectoryTarget(path.position, path.rotation, vectorized=True, pose=path.pose)
        return start, target

    def _book_task(self) -> tuple[RigidState, LoopPath]:
        heading = float(so3.matrix_to_euler(BOOK_START.R)[2])
        ahead = BOOK_LEAD_M * np.array([np.cos(heading), np.sin(heading), 0.0])
        path = LoopPath(
            tuple(BOOK_START.p + ahead),
            heading,
            speed_mps=13.0,
            radius_m=10.0,
            n_loops=self.n_loops,
            loop_start_s=3.0,
            gravity=self.params.gravity,
        )
        return BOOK_START, path

    def _random_task(self) -> tuple[RigidState, LoopPath]:
        rng = self.np_random
        g = self.params.gravity
        speed = rng.uniform(12.0, 14.0)
        path = LoopPath(
            (rng.uniform(-5, 5), rng.uniform(-5, 5), -rng.uniform(8.0, 15.0)),
            rng.uniform(-np.pi, np.pi),
            speed_mps=speed,
            radius_m=speed**2 / (rng.uniform(1.8, 2.2) * g),
            n_loops=self.n_loops,
            loop_start_s=rng.uniform(2.0, 3.0),
            gravity=g,
        )
        p_d, R_d = path.pose(0.0)  # the path's start, one evaluation
        p = p_d + rng.uniform(-self.start_offset_m, self.start_offset_m, 3)
        p[2] = min(p[2], -5.0)  # z down: at least 5 m above the floor
        noise = np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)])
        R = R_d @ so3.euler_to_matrix(noise)
        v_r = R.T @ (speed * R_d[:, 0]) + rng.uniform(-1.0, 1.0, 3)
        return RigidState(p, R, v_r, rng.uniform(-0.3, 0.3, 3)), path


class HelicopterVectorEnv(InertialVectorEnv):
    """N `HelicopterEnv` worlds stepped as arrays (see `inertial_gym.envs.vector`), the
    ``vector_entry_point`` of ``inertial_gym/Helicopter-v0``."""

    env_class = HelicopterEnv


VEHICLE = VehicleSpec(HelicopterEnv, HelicopterVectorEnv, agreement=helicopter_case)
