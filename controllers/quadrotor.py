"""Baseline for the quadrotor: chapter 5's inertial controller on an under-actuated vehicle.

The positioner (5.2) gives the wanted acceleration and acceleration control (5.1) the wanted body
force f_r^d. The rotors can only push along the body's -z axis (§4.3), so the thrust is the part of
f_r^d along that axis (tau0 = -f_r^d_z) and the wanted orientation R_d turns the body's -z axis
onto R f_r^d, with the heading of the target. The orientator (5.3) and (5.1) give the torques, and
the inverse of the mixing matrix gives the rotor speeds, clipped to [0, omega_max].
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from inertial_gym.controllers.base import BaselinePolicy, unpack_observation
from inertial_gym.controllers.inertial import (
    IntegralPositioner,
    acceleration_control,
    orientator_body,
)
from inertial_gym.models import so3
from inertial_gym.models.quadrotor import QuadrotorParams


def _normalize(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def thrust_attitude(f_world: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """R_d whose body z axis (down) points along -f_world and whose heading is `heading` (rad).

    Built as in Euler's (2.1) order: x_d is the heading direction projected on the plane normal to
    z_d, y_d = z_d ^ x_c completes the right-handed frame (x forward, y right, z down).
    """
    z_d = _normalize(-f_world)
    x_c = np.stack([np.cos(heading), np.sin(heading), np.zeros_like(heading)], axis=-1)
    y_d = _normalize(so3.cross(z_d, x_c))
    x_d = so3.cross(y_d, z_d)
    return np.stack([x_d, y_d, z_d], axis=-1)


def limit_tilt(f_world: np.ndarray, weight: float, max_tilt: float, min_lift: float) -> np.ndarray:
    """Keep a wanted world force (book frame, z down) where rotors can produce it.

    The positioner (5.2) may ask for any acceleration, but a quadrotor's thrust points along its
    body's up axis: a force pointing down would turn the vehicle over. The upward part is kept
    at least `min_lift` times the weight and the horizontal part within `max_tilt` (rad) of the
    vertical, which only bites far from the target (the book's analysis holds inside the cone).
    """
    up = np.maximum(-f_world[..., 2], min_lift * weight)
    horizontal = f_world[..., :2]
    norm = np.linalg.norm(horizontal, axis=-1, keepdims=True)
    limit = np.tan(max_tilt) * up[..., None]
    horizontal = horizontal * np.minimum(1.0, limit / np.maximum(norm, 1e-12))
    return np.concatenate([horizontal, -up[..., None]], axis=-1)


class QuadrotorBaseline(IntegralPositioner, BaselinePolicy):
    """Position and heading tracking for `inertial_gym/Quadrotor-v0`.

    Gains: the positioner's error polynomial (s + 1)^2 (alpha0 = 1, alpha1 = 2, the book's §5.3
    example) and a four times faster attitude loop, (s + 4)^2, so that the orientation settles
    before the position needs it (time-scale separation; R_d' and R_d'' are then neglected).
    Two limits keep the under-actuated vehicle upright where the book's fully-actuated analysis
    does not hold: the wanted force stays in a cone of `max_tilt` about the vertical (see
    `limit_tilt`) and the heading command moves at most `max_heading_step` ahead of the current
    heading. Uses only the nominal parameters m, I, beta, delta, l, omega_max.

    `integral=True` (`make_baseline(env, integral=True)`) adds integral action on the
    positioner (`IntegralPositioner`: the world-frame position error's integral), so that a
    mass or thrust error or a steady wind leaves no steady error (the book's law sags by
    (1 - k) g / (k alpha0), about 2 m for ±20 %). Each world axis has its polynomial:
    horizontally the thrust acts through the attitude loop, 16/(s + 4)^2 in series (its
    feedforward neglected, as above), so a horizontal channel's polynomial is
    s^3 (s + 4)^2 + 16 (alpha1 s^2 + alpha0 s + alpha_i); integral_gains (alpha0, alpha1,
    alpha_i) = (4/3, 2, 8/27), (s + 2/3)^3 on its own, keep its least damped pair at ζ = 0.26
    (the book's PD: 0.29), where (s + 1)^3 would leave ζ = 0.05. Vertically the thrust acts
    at once, and vertical_integral_gains (3, 3, 1), (s + 1)^3, hold the sag's peak to a
    quarter of the book's steady sag, far from the floor. integral_limit (m/s²) is the
    largest |alpha_i ∫e| per world axis (4 m/s² covers the 2.45 m/s² that rotors 20 % too
    weak need) and integral_error_max (m) the largest error integrated (anti-windup, see
    `IntegralPositioner`).
    """

    params_class = QuadrotorParams
    default_gains = MappingProxyType(
        {
            "position_gains": (1.0, 2.0),
            "attitude_gains": (16.0, 8.0),
            "max_tilt": 0.8,
            "min_lift": 0.3,
            "max_heading_step": 0.5,
            "integral": False,
            "integral_gains": (4.0 / 3.0, 2.0, 8.0 / 27.0),
            "vertical_integral_gains": (3.0, 3.0, 1.0),
            "integral_limit": 4.0,
            "integral_error_max": 0.5,
        }
    )

    def _heading_command(self, R: np.ndarray, att_error_body: np.ndarray) -> np.ndarray:
        """The target's heading, approached at most `max_heading_step` rad ahead of the current
        one, so that R_d never asks for a large turn that the geodesic error would take partly
        through roll and pitch (a half-turn in heading would flip the vehicle)."""
        R_target = so3.exp(np.einsum("...ij,...j->...i", R, att_error_body)) @ R
        heading = np.arctan2(R[..., 1, 0], R[..., 0, 0])
        wanted = np.arctan2(R_target[..., 1, 0], R_target[..., 0, 0])
        step = np.angle(np.exp(1j * (wanted - heading)))  # wrapped to (-pi, pi]
        return heading + np.clip(step, -self.max_heading_step, self.max_heading_step)

    def act(self, obs: np.ndarray, integral: np.ndarray | None = None) -> np.ndarray:
        o = unpack_observation(obs)
        p, R, w = self.params, o.R, o.omega_body
        zero = np.zeros_like(w)
        dv_d = self.wanted_acceleration(o, integral)  # (5.2), with integral action if asked
        f_d, _ = acceleration_control(
            p.mass, p.rigid.inertia, p.rigid.g_world, R, o.v_body, w, dv_d, zero
        )  # (5.1)
        f_world = limit_tilt(
            np.einsum("...ij,...j->...i", R, f_d), p.mass * p.gravity, self.max_tilt, self.min_lift
        )
        thrust = np.maximum(-np.einsum("...ji,...j->...i", R, f_world)[..., 2], 0.0)  # along -z_b
        R_d = thrust_attitude(f_world, self._heading_command(R, o.att_error_body))
        e_r = np.einsum("...ji,...j->...i", R, so3.log(R_d @ np.swapaxes(R, -1, -2)))  # 5.3 step 3
        dw_d = orientator_body(e_r, w, zero, zero, *self.attitude_gains)  # (5.3), R_d' neglected
        _, tau_r = acceleration_control(
            p.mass, p.rigid.inertia, p.rigid.g_world, R, o.v_body, w, zero, dw_d
        )  # (5.1)
        tau = np.concatenate([thrust[..., None], tau_r], axis=-1)
        squares = np.einsum(
            "ij,...j->...i", np.linalg.inv(self.params.mixing_matrix), tau
        )  # §4.3 inverted
        omega = np.sqrt(np.clip(squares, 0.0, p.omega_max**2))
        return 2.0 * omega / p.omega_max - 1.0
