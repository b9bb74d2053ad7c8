"""`inertial_gym/Hexarotor-v0`: the hexarotor of ex. 26 docking on a moving platform."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numba
import numpy as np

from inertial_gym.controllers.hexarotor import HexarotorBaseline
from inertial_gym.envs.base import (
    ROTORCRAFT_MAGNITUDES,
    WIND_DRAG_AREA_M2,
    InertialEnv,
    draw_uniforms,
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
from inertial_gym.models.frames import RigidState, stack_states, unit_quat_matrix_components
from inertial_gym.models.hexarotor import HexarotorParams
from inertial_gym.models.verification import hexarotor_case


@numba.njit(cache=True)
def _platform_poses(t, bounds, centre, amplitude, nu, phase, b, mu, chi, heading, ps, Rs):
    """The random platforms' poses (`platform_target`; `compiled_target`'s K platforms:
    argument [k] is platform k's, its times t[bounds[k]:bounds[k + 1]]) into ps (n, 3) and Rs
    (n, 3, 3): p = centre + amplitude sin(nu t + phase), R = Exp(b sin(mu t + chi)) heading
    (each per axis), compiled: tables' 5n stencil points in one call."""
    for n in range(bounds.shape[0] - 1):
        c, a, f, ph, bb, m_, ch, h = (centre[n], amplitude[n], nu[n], phase[n], b[n], mu[n],
                                      chi[n], heading[n])  # fmt: skip
        for i in range(bounds[n], bounds[n + 1]):
            for j in range(3):
                ps[i, j] = c[j] + a[j] * np.sin(f[j] * t[i] + ph[j])
            m = so3.exp_components(bb[0] * np.sin(m_[0] * t[i] + ch[0]),
                                   bb[1] * np.sin(m_[1] * t[i] + ch[1]),
                                   bb[2] * np.sin(m_[2] * t[i] + ch[2]))  # fmt: skip
            for r in range(3):
                for k in range(3):
                    Rs[i, r, k] = (m[3 * r] * h[0, k] + m[3 * r + 1] * h[1, k]
                                   + m[3 * r + 2] * h[2, k])  # fmt: skip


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

    def _sample_tasks(
        self, scenario: str, rngs: Sequence[np.random.Generator]
    ) -> tuple[RigidState, Sequence[Any]]:
        n = len(rngs)
        if scenario == "book":
            target = TrajectoryTarget(docking_platform, docking_attitude, vectorized=True)
            return stack_states([course_start()] * n), [target] * n
        offset = (-self.start_offset_m, self.start_offset_m)
        # each world's generator in turn: the platform and the start's offset, a Gaussian
        # quaternion, the start's rates (the arrays' arithmetic is per world, elementwise)
        u = draw_uniforms(rngs, PLATFORM_BOUNDS + (offset,) * 3)
        quaternions = np.empty((n, 4))
        for row, rng in zip(quaternions, rngs, strict=True):
            rng.standard_normal(out=row)  # rng.normal(size=4)'s doubles
        rates = draw_uniforms(rngs, ((-0.5, 0.5),) * 3 + ((-0.3, 0.3),) * 3)
        args = _platform_arguments(u)
        p, _ = _platform_poses_of(np.zeros(n), args)
        p += u[:, 22:]
        p[:, 2] = np.minimum(p[:, 2], -2.5)  # z down: 2.5 m above the floor (rotor tips 1.33 m)
        R = np.empty((n, 3, 3))  # normalised Gaussian quaternions: uniform on SO(3)
        _quaternion_rotations(quaternions, R)
        targets = [platform_target(*(x[k] for x in args)) for k in range(n)]
        return RigidState(p, R, rates[:, :3], rates[:, 3:]), targets


PLATFORM_BOUNDS = (
    (-2.0, 2.0), (-2.0, 2.0), (4.0, 6.0),  # centre x, y; altitude
    *((0.0, 1.0),) * 3, *((0.1, 0.5),) * 3, *((0.0, 2 * np.pi),) * 3,  # amplitude, nu, phase
    *((0.0, 1.0),) * 3, *((0.2, 1.0),) * 3, *((0.0, 2 * np.pi),) * 3,  # b, mu, chi
    (-np.pi, np.pi),  # heading
)  # fmt: skip
"""The random platform's 22 uniform draws, in order (see Starting State)."""


def _platform_arguments(u: np.ndarray) -> tuple[np.ndarray, ...]:
    """The arguments of `_platform_poses` (centre, amplitude, nu, phase, b, mu, chi, heading,
    each with a leading axis of n platforms) of draws u (n, >= 22) (`PLATFORM_BOUNDS`, then
    anything), compiled (`_platform_arguments_into`)."""
    n = len(u)
    args = tuple(np.empty((n, 3)) for _ in range(7)) + (np.empty((n, 3, 3)),)
    _platform_arguments_into(u, *args)
    return args


@numba.njit(cache=True)
def _platform_arguments_into(u, centre, amplitude, nu, phase, b, mu, chi, heading):
    """`_platform_arguments` into its arrays: the altitude made negative (z down), the
    amplitudes times (1, 1, 0.5), the heading R_euler(0, 0, u[21]) (2.1)."""
    for n in range(u.shape[0]):
        for j in range(3):
            amplitude[n, j] = u[n, 3 + j] * (0.5 if j == 2 else 1.0)
            nu[n, j], phase[n, j] = u[n, 6 + j], u[n, 9 + j]
            b[n, j], mu[n, j], chi[n, j] = u[n, 12 + j], u[n, 15 + j], u[n, 18 + j]
        centre[n, 0], centre[n, 1], centre[n, 2] = u[n, 0], u[n, 1], -u[n, 2]
        m = so3.euler_matrix_components(0.0, 0.0, u[n, 21])
        for k in range(9):
            heading[n, k // 3, k % 3] = m[k]


@numba.njit(cache=True)
def _quaternion_rotations(q, R):
    """R (n, 3, 3): the rotations of the quaternions q (n, 4) (w, x, y, z), normalised."""
    for n in range(q.shape[0]):
        m = unit_quat_matrix_components(q[n, 0], q[n, 1], q[n, 2], q[n, 3])
        for k in range(9):
            R[n, k // 3, k % 3] = m[k]


def _platform_poses_of(t: np.ndarray, args: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
    """The poses (n, 3), (n, 3, 3) of n platforms (`_platform_arguments`) at one time each."""
    ps, Rs = np.empty((len(t), 3)), np.empty((len(t), 3, 3))
    _platform_poses(t, np.arange(len(t) + 1), *args, ps, Rs)
    return ps, Rs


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
    heading (per axis; (3,) arrays, heading (3, 3)), compiled (`_platform_poses`): one of
    `_sample_tasks`' platforms."""
    return compiled_target(_platform_poses, centre, amplitude, nu, phase, b, mu, chi, heading)


class HexarotorVectorEnv(InertialVectorEnv):
    """N `HexarotorEnv` worlds stepped as arrays (see `inertial_gym.envs.vector`), the
    ``vector_entry_point`` of ``inertial_gym/Hexarotor-v0``."""

    env_class = HexarotorEnv


VEHICLE = VehicleSpec(HexarotorEnv, HexarotorVectorEnv, agreement=hexarotor_case)
