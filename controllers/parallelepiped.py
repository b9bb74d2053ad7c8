"""Baseline for the free parallelepiped: the orientator (5.3) with acceleration control (5.1).

The box is fully actuated in rotation (three reaction torques) and has no force to control, so
the book's attitude loop applies as written: the orientator gives ω_r'^d from the attitude error
and the target's rates, (5.1) turns it into τ_r = I ω_r'^d + ω_r ∧ (I ω_r), and the action is
τ_r / torque_max, clipped (saturation only slows the first second of a fast tumble).
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from inertial_gym.controllers.base import BaselinePolicy, unpack_observation
from inertial_gym.controllers.inertial import acceleration_control, orientator_body
from inertial_gym.models.parallelepiped import ParallelepipedParams


class ParallelepipedBaseline(BaselinePolicy):
    """Stop a tumble and hold the target attitude of `inertial_gym/Parallelepiped-v0`.

    Gains: the book's error polynomial (s + 1)^2 (alpha0 = 1, alpha1 = 2, §5.3). Uses only the
    nominal inertia and torque limit given at construction.

    `integral=True` (`make_baseline(env, integral=True)`) adds integral action on the
    orientator, the box's only loop: omega_r'^d = (5.3) step 5 + alpha_i xi, xi = ∫e_r dt
    with e_r = R^T Log(R_d R^T) (step 3). Holding a still target needs no torque, so a mass,
    inertia or gain error leaves no steady error here; a constant disturbance torque τ
    does (the book's law holds e_r = -I^-1 τ / alpha0), and the integral removes it: to
    first order in e_r (see `inertial.orientator`) the error equation becomes
    xi''' + alpha1 xi'' + alpha0 xi' + alpha_i xi = -I^-1 τ. Its frame is the body's: at a
    still target the body frame is fixed, so a torque fixed in the body (a wheel's bias) or
    in the world is constant there. integral_gains (alpha0, alpha1, alpha_i) = (3, 3, 1), the
    error polynomial (s + 1)^3 (the box is fully actuated: no loop in series); integral_limit
    (N m) is the largest torque |I_ii alpha_i xi_i| per axis the integral may cancel and
    integral_error_max (rad) the largest error integrated (anti-windup: the episodes start up
    to π rad away).
    """

    params_class = ParallelepipedParams
    default_gains = MappingProxyType(
        {
            "attitude_gains": (1.0, 2.0),
            "integral": False,
            "integral_gains": (3.0, 3.0, 1.0),
            "integral_limit": 0.5,
            "integral_error_max": 0.3,
        }
    )
    integral_size = 3

    def integral_error(self, obs: np.ndarray) -> np.ndarray:
        """e_r = R^T Log(R_d R^T) (rad, body frame), §5.3 step 3."""
        return unpack_observation(obs).att_error_body

    def integral_bound(self) -> np.ndarray:
        """|xi_i| at most integral_limit / (I_ii alpha_i) (anti-windup clamp)."""
        inertia = np.asarray(self.params.inertia_diag)
        return self.integral_limit / (inertia * self.integral_gains[2])

    def act(self, obs: np.ndarray, integral: np.ndarray | None = None) -> np.ndarray:
        o = unpack_observation(obs)
        rigid = self.params.rigid
        gains = self.integral_gains[:2] if self.integral else self.attitude_gains
        dw_d = orientator_body(
            o.att_error_body, o.omega_body, o.target_omega, o.target_domega, *gains
        )  # (5.3)
        if self.integral and integral is not None:
            dw_d = dw_d + self.integral_gains[2] * integral
        _, tau_r = acceleration_control(
            rigid.mass,
            rigid.inertia,
            rigid.g_world,
            o.R,
            o.v_body,
            o.omega_body,
            np.zeros_like(dw_d),
            dw_d,
        )  # (5.1)
        return tau_r / self.params.torque_max
