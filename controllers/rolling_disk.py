"""Baseline for the rolling disk: ride a wanted circle by steering into the lean, as a cyclist.

Designed on the state equations (20.5) of ex. 20 (see `inertial_gym.models.rolling_disk`):

    theta'' = a psi'^2 + b(phi') psi' + 4g/(5r) sin(theta)     (no torque enters it)
    psi''   = 2 phi' theta' / cos(theta) + 4 tau_steer / (m r^2)
    phi''   = (...) + 2 tau_drive / (3 m r^2) + 10 tau_steer sin(theta) / (3 m r^2)

so the lean is governed by the heading rate (gyroscopic and centrifugal terms), the heading rate
by the steer torque, and the spin by the drive torque. Four loops, slowest first:

1. guidance (unicycle tracking of the target point, Kanayama et al. 1990): wanted forward speed
   v_c and heading rate w_c from the target's speed, heading rate and the errors in the disk's
   frame (along-track e_x, cross-track e_y, heading e_psi);
2. lean: theta_c, the steady lean of (20.7) that turns at w_c with the current spin, and
   theta''_d = -k_p (theta - theta_c) - k_d theta' ((s + 3)^2);
3. balance: psi'_c, the heading rate that gives theta''_d (`heading_rate_for`, (20.5));
4. torques: psi''_d = k_s (psi'_c - psi'), phi''_d = k_v (phi'_c - phi'), phi'_c = v_c / r +
   sin(theta) psi' (20.3), and (tau_drive, tau_steer) solving (20.5) for (phi''_d, psi''_d).

With `integral=True` the lean loop turns at the rate guidance asks for (`RollingDiskBaseline`).
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from inertial_gym.controllers.base import BaselinePolicy, unpack_observation
from inertial_gym.models import so3
from inertial_gym.models.frames import flip_rotation, flip_vector
from inertial_gym.models.rolling_disk import (
    RollingDiskParams,
    attitude_state,
    heading_rate_for,
    state_derivative,
    steady_lean,
)


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * a))


def forward_direction(psi: np.ndarray) -> np.ndarray:
    """Horizontal unit vector the disk rolls along for phi' > 0: (sin psi, -cos psi), (20.3)."""
    return np.stack([np.sin(psi), -np.cos(psi)], axis=-1)


class RollingDiskBaseline(BaselinePolicy):
    """Circle and heading tracking for `inertial_gym/RollingDisk-v0` (see the module docstring).

    Gains: guidance k_x (1/s), k_y (1/m^2), k_psi (1/m); lean (s + 3)^2; steer-rate k_s (1/s) and
    spin-rate k_v (1/s) loops, each a few times faster than the loop it serves. max_lean_rad
    bounds the lean command. Uses only the nominal parameters m, r, g and the torque limits.

    `integral=True` (`make_baseline(env, integral=True)`) adds integral action where a model
    error leaves its steady error: between guidance and the lean loop. The torques' loops need
    no steady torque (phi'' = psi'' = 0 on a steady circle, (20.5)), so a gain error leaves
    nothing; but a mass error with the inertia unchanged is no longer the uniform disk of
    (20.5)-(20.7), whose lean for a turn rate (`steady_lean`) the lean loop commands: the disk
    then turns at another rate than w_c, and guidance, proportional, holds the difference
    with a steady cross- and along-track error. The integral state is xi = ∫(w_c - psi') dt
    (rad) and the lean command turns at w_c + k_w xi instead of w_c, so that at steady state
    psi' = w_c: on the target's circle w_c = psi'_d, hence e_y = e_psi = 0 and, the speed
    being v_d, e_x = 0. Seen from xi, the lean loop is a static gain g (1 on the nominal
    disk) at this time scale: xi' = (1 - g) w_c - g k_w xi, one pole at -g k_w. integral_gain
    k_w = 0.5 1/s keeps it six times slower than the lean loop (s + 3)^2; guidance, about as
    slow (its cross-track loop is (s + 0.2 v)^2 in time), closes around it, and a twice
    faster integral made the two oscillate on the heavy disk (measured, not derived).
    integral_limit (rad/s) bounds |k_w xi| and integral_error_max (rad/s) the rate error
    integrated (anti-windup). An integral on guidance's own path errors (e_x, e_y) would act
    at the path's slower rates, and the start's offsets (up to 1 m) would wind it up.
    """

    params_class = RollingDiskParams
    default_gains = MappingProxyType(
        {
            "guidance_gains": (0.5, 0.04, 0.4),
            "lean_gains": (9.0, 6.0),
            "steer_rate_gain": 15.0,
            "spin_rate_gain": 2.0,
            "max_lean_rad": 0.5,
            "integral": False,
            "integral_gain": 0.5,
            "integral_limit": 0.3,
            "integral_error_max": 0.5,
        }
    )
    integral_size = 1

    def _disk_states(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Disk state x (c1 = c2 = 0: only p_d - p is needed), the target's (angles, rates)
        and p_d - p (m), in ex. 20's frames (z up).

        The observation is in the book's chapter frames; T = diag(1, -1, -1) maps it back
        (`frames`). R_d = Exp(R e_att) R inverts the attitude error of §5.3 step 3.
        """
        o = unpack_observation(obs)
        R = flip_rotation(o.R)
        omega_body = flip_vector(o.omega_body)
        R_target = flip_rotation(so3.exp(so3.rotate(o.R, o.att_error_body)) @ o.R)
        target_omega_body = flip_vector(o.target_omega)
        attitude = attitude_state(R, omega_body)
        x = np.concatenate([np.zeros(attitude.shape[:-1] + (2,)), attitude], axis=-1)
        error_world = flip_vector(so3.rotate(o.R, o.pos_error_body))
        return x, attitude_state(R_target, target_omega_body), error_world

    def _track_errors(self, obs: np.ndarray) -> tuple[np.ndarray, ...]:
        """The disk state x, the target's (`_disk_states`) and the errors in the disk's frame:
        along-track e_x (m), cross-track e_y (m, to the left), heading e_psi (rad), and the
        target's forward speed v_d (m/s)."""
        o = unpack_observation(obs)
        x, target, error_world = self._disk_states(obs)
        target_vel_world = flip_vector(so3.rotate(o.R, o.target_vel_body))
        psi, psi_d = x[..., 4], target[..., 2]
        fwd = forward_direction(psi)
        left = np.stack([-fwd[..., 1], fwd[..., 0]], axis=-1)
        e_x = np.sum(error_world[..., :2] * fwd, -1)
        e_y = np.sum(error_world[..., :2] * left, -1)
        e_psi = _wrap(psi_d - psi)
        v_d = np.sum(target_vel_world[..., :2] * forward_direction(psi_d), -1)
        return x, target, e_x, e_y, e_psi, v_d

    def integral_error(self, obs: np.ndarray) -> np.ndarray:
        """w_c - psi' (..., 1) (rad/s): the heading rate guidance asks for minus the disk's."""
        x, _, w_c = self._guidance(obs)
        return (w_c - x[..., 7])[..., None]

    def integral_bound(self) -> np.ndarray:
        """|xi| at most integral_limit / integral_gain (anti-windup clamp)."""
        return np.array([self.integral_limit / self.integral_gain])

    def _guidance(self, obs: np.ndarray):
        """Kanayama's tracking law: x, wanted forward speed (m/s) and heading rate (rad/s)."""
        x, target, e_x, e_y, e_psi, v_d = self._track_errors(obs)
        k_x, k_y, k_psi = self.guidance_gains
        v_c = v_d * np.cos(e_psi) + k_x * e_x
        return x, v_c, target[..., 5] + v_d * (k_y * e_y + k_psi * np.sin(e_psi))

    def act(self, obs: np.ndarray, integral: np.ndarray | None = None) -> np.ndarray:
        p = self.params
        x, v_c, w_c = self._guidance(obs)
        theta, phi_dot, theta_dot, psi_dot = x[..., 3], x[..., 5], x[..., 6], x[..., 7]
        if self.integral and integral is not None:
            w_c = w_c + self.integral_gain * integral[..., 0]  # the lean's turn rate
        theta_c = np.clip(steady_lean(w_c, phi_dot, p), -self.max_lean_rad, self.max_lean_rad)
        k_p, k_d = self.lean_gains
        theta_ddot_d = -k_p * (theta - theta_c) - k_d * theta_dot
        psi_dot_c = heading_rate_for(theta, phi_dot, theta_ddot_d, p)  # (20.5), theta'' row
        psi_ddot_d = self.steer_rate_gain * (psi_dot_c - psi_dot)
        phi_dot_c = v_c / p.radius + np.sin(theta) * psi_dot  # (20.3) along the track
        phi_ddot_d = self.spin_rate_gain * (phi_dot_c - phi_dot)
        tau = self._torques(x, phi_ddot_d, psi_ddot_d)
        limits = np.array([p.drive_torque_max, p.steer_torque_max])
        return tau / limits

    def _torques(self, x: np.ndarray, phi_ddot_d: np.ndarray, psi_ddot_d: np.ndarray):
        """(tau_drive, tau_steer) giving (phi'', psi'') by (20.5), affine in the torques."""
        zero = np.zeros(x.shape[:-1] + (2,))
        drift = state_derivative(x, zero, self.params)
        gain_drive = state_derivative(x, zero + [1.0, 0.0], self.params) - drift
        gain_steer = state_derivative(x, zero + [0.0, 1.0], self.params) - drift
        B = np.stack([gain_drive[..., [5, 7]], gain_steer[..., [5, 7]]], axis=-1)
        wanted = np.stack([phi_ddot_d, psi_ddot_d], -1) - drift[..., [5, 7]]
        return np.linalg.solve(B, wanted[..., None])[..., 0]
