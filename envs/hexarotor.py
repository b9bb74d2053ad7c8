"""`inertial_gym/Hexarotor-v0`: the hexarotor of ex. 26 docking on a moving platform."""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from inertial_gym.controllers.hexarotor import HexarotorBaseline
from inertial_gym.envs.base import (
    ROTORCRAFT_MAGNITUDES,
    WIND_DRAG_AREA_M2,
    InertialEnv,
    draw_uniform,
)
from inertial_gym.envs.spec import VehicleSpec
from inertial_gym.envs.targets import (
    TrajectoryTarget,
    compiled_target,
    course_start,
    docking_attitude,
    docking_platform,
)
from inertial_gym.envs.vector import InertialVectorEnv
from inertial_gym.models import hexarotor as hexarotor_model
from inertial_gym.models import so3
from inertial_gym.models.frames import RigidState, quat_to_matrix
from inertial_gym.models.hexarotor import HexarotorParams
from inertial_gym.models.verification import hexarotor_case

_exp = numba.njit(cache=True)(so3.exp_components)


@numba.njit(cache=True)
def _platform_poses(t, centre, amplitude, nu, phase, b, mu, chi, heading, ps, Rs):
    """The random platform's pose (`platform_target`) at times t (n,) into ps (n, 3) and Rs
    (n, 3, 3): p = centre + amplitude sin(nu t + phase), R = Exp(b sin(mu t + chi)) heading
    (each per axis), compiled: a table's 5n stencil points in one call."""
    for i in range(t.shape[0]):
        for j in range(3):
            ps[i, j] = centre[j] + amplitude[j] * np.sin(nu[j] * t[i] + phase[j])
        m = _exp(b[0] * np.sin(mu[0] * t[i] + chi[0]), b[1] * np.sin(mu[1] * t[i] + chi[1]),
                 b[2] * np.sin(mu[2] * t[i] + chi[2]))  # fmt: skip
        for r in range(3):
            for c in range(3):
                Rs[i, r, c] = (m[3 * r] * heading[0, c] + m[3 * r + 1] * heading[1, c]
                               + m[3 * r + 2] * heading[2, c])  # fmt: skip


class HexarotorEnv(InertialEnv):
    r"""
    ## Description
    The hexarotor of L. Jaulin, *Mobile robotics: Inertial* (2024), ex. 26, with the course's
    parameters (m = 10 kg, I = diag(10, 10, 20) kg m², arm ℓ = 1 m): six reversible rotors, rotor
    i at q(i) pushing with a force fᵢ (either sign) along d(i), both from the exercise's table.
    By (4.3) the rotors give the body wrench (f_r, τ_r) = W·f with an invertible 6×6 matrix W:
    the vehicle is fully actuated and can hold any attitude anywhere. The task is to dock on a
    moving, turning platform: to track a target pose p_d(t), R_d(t). MuJoCo integrates the model
    with RK4 at 0.01 s (the book's dt); the env acts every `frame_skip` = 2 steps (50 Hz).

    {{frames}}

    ## Action Space
    `Box(-1, 1, (6,), float32)`; aᵢ maps linearly to the rotor force fᵢ = f_max·aᵢ (N) with
    f_max = 200 N (about 2 m g). Hover (level) is a = (0, −0.24525, 0, −0.24525, 0, 0): rotors 2
    and 4, whose d(i) points down, push up with m g / 2 each.
    {{bad_actions}}

    | Num | Action     | Min | Max | q(i), book body frame  | d(i)      | colour  | XML actuator |
    |-----|------------|-----|-----|------------------------|-----------|---------|--------------|
    | 0   | force f₁   | -1  | 1   | (0, ℓ, 0), right end   | (1, 0, 0) | red     | rotor1       |
    | 1   | force f₂   | -1  | 1   | (−ℓ, 0, 0), rear end   | (0, 0, 1) | black   | rotor2       |
    | 2   | force f₃   | -1  | 1   | (0, −ℓ, 0), left end   | (0, 0, 1) | green   | rotor3       |
    | 3   | force f₄   | -1  | 1   | (ℓ, 0, 0), front end   | (0, 0, 1) | blue    | rotor4       |
    | 4   | force f₅   | -1  | 1   | (ℓ/2, 0, 0), front arm | (1, 0, 0) | magenta | rotor5       |
    | 5   | force f₆   | -1  | 1   | (0, ℓ/2, 0), right arm | (0, 1, 0) | yellow  | rotor6       |

    In renders each rotor has the colour above and a pointer along +d(i), the direction of a
    positive fᵢ; the orange plate is the platform (its long arm is its x axis).

    ## Observation Space
    {{observation_space}}

    ## Rewards
    {{reward}}
    The platform turns, so the rate term cannot reach 0 while tracking.

    ## Starting State
    `scenario="default"`: a platform centred uniformly in x, y ∈ [−2, 2] m at 4-6 m altitude
    moves on a sinusoid per axis, amplitude up to 1 m (0.5 m vertically), angular frequency
    0.1-0.5 rad/s, random phase; its attitude is R_d(t) = Exp(b ⊙ sin(μt + χ))·R_ψ with
    amplitudes bᵢ up to 1 rad, frequencies μᵢ in 0.2-1 rad/s, random phases χ and a random
    heading ψ. The vehicle starts `start_offset_m` (2 m) away per axis (never below 2.5 m
    altitude), in a uniformly random attitude, moving up to 0.5 m/s and 0.3 rad/s per axis.
    `scenario="book"`: ex. 26.3, the platform p_d(t) = (sin 0.3t, cos 0.4t, −10 + 0.1 sin 0.3t)
    (book frame, 10 m up: the course's offset) with R_d(t) = Exp(sin t, cos 2t, t), from the
    course's initial state p = (10, 0, −20), R = R_euler(0.2, 0.3, 0.4), at rest.
    """

    params_class = HexarotorParams
    model_module = hexarotor_model
    baseline_class = HexarotorBaseline
    perturbation_magnitudes = ROTORCRAFT_MAGNITUDES
    medium = "wind"
    drag_area_m2 = WIND_DRAG_AREA_M2
    actuator_gain_doc = "the six rotor forces fᵢ and their limit"

    def action_to_ctrl(self, action: np.ndarray) -> np.ndarray:
        return self.params.f_max * action  # the actuators take f_i in N (see hexarotor.xml)

    def _sample_task(self, scenario: str) -> tuple[RigidState, Any]:
        if scenario == "book":
            return course_start(), TrajectoryTarget(
                docking_platform, docking_attitude, vectorized=True
            )
        rng = self.np_random
        offset = (-self.start_offset_m, self.start_offset_m)
        u = draw_uniform(rng, PLATFORM_BOUNDS + (offset,) * 3)  # the platform, the start's offset
        target = _platform(u)
        p = target.position(0.0) + u[22:]
        p[2] = min(p[2], -2.5)  # z down: at least 2.5 m above the floor (rotor tips reach 1.33 m)
        R = quat_to_matrix(rng.normal(size=4))  # a normalised Gaussian quaternion: uniform on SO(3)
        rates = draw_uniform(rng, ((-0.5, 0.5),) * 3 + ((-0.3, 0.3),) * 3)
        start = RigidState(p, R, rates[:3], rates[3:])
        return start, target


PLATFORM_BOUNDS = (
    (-2.0, 2.0), (-2.0, 2.0), (4.0, 6.0),  # centre x, y; altitude
    *((0.0, 1.0),) * 3, *((0.1, 0.5),) * 3, *((0.0, 2 * np.pi),) * 3,  # amplitude, nu, phase
    *((0.0, 1.0),) * 3, *((0.2, 1.0),) * 3, *((0.0, 2 * np.pi),) * 3,  # b, mu, chi
    (-np.pi, np.pi),  # heading
)  # fmt: skip
"""The random platform's 22 uniform draws, in order (see Starting State)."""


def _platform(u: np.ndarray) -> TrajectoryTarget:
    """The platform of draws `u` (`PLATFORM_BOUNDS`, then anything): centre (the altitude made
    negative: z down), amplitude (times (1, 1, 0.5)), nu, phase, b, mu, chi, heading."""
    centre = np.array([u[0], u[1], -u[2]])
    heading = so3.euler_to_matrix(np.array([0.0, 0.0, u[21]]))
    amplitude = u[3:6] * np.array([1.0, 1.0, 0.5])
    nu, phase, b, mu, chi = u[6:9], u[9:12], u[12:15], u[15:18], u[18:21]
    return platform_target(centre, amplitude, nu, phase, b, mu, chi, heading)


def platform_target(
    centre: np.ndarray,
    amplitude: np.ndarray,
    nu: np.ndarray,
    phase: np.ndarray,
    b: np.ndarray,
    mu: np.ndarray,
    chi: np.ndarray,
    heading: np.ndarray,
) -> TrajectoryTarget:
    """The platform p(t) = centre + amplitude sin(nu t + phase), R(t) = Exp(b sin(mu t + chi))
    heading (per axis; (3,) arrays, heading (3, 3)), compiled (`_platform_poses`)."""
    args = [np.ascontiguousarray(x, dtype=np.float64)
            for x in (centre, amplitude, nu, phase, b, mu, chi, heading)]  # fmt: skip
    return compiled_target(_platform_poses, *args)


class HexarotorVectorEnv(InertialVectorEnv):
    """N `HexarotorEnv` worlds stepped as arrays (see `inertial_gym.envs.vector`), the
    ``vector_entry_point`` of ``inertial_gym/Hexarotor-v0``."""

    env_class = HexarotorEnv


VEHICLE = VehicleSpec(HexarotorEnv, HexarotorVectorEnv, agreement=hexarotor_case)
