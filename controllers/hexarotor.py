"""Baseline for the hexarotor (ex. 26.2): chapter 5's inertial controller, fully actuated.

The positioner (5.2) and the orientator (5.3) choose the wanted accelerations v_r'^d and
omega_r'^d, acceleration control (5.1) turns them into the body wrench (f_r, tau_r), and the
inverse of the wrench matrix (4.3) gives the six rotor forces, clipped to [-f_max, f_max]. Unlike
the quadrotor, nothing is neglected: every wrench is reachable, so position and attitude are
tracked independently, with the target's rates fed forward.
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
from inertial_gym.models.hexarotor import HexarotorParams, forces_for


class HexarotorBaseline(IntegralPositioner, BaselinePolicy):
    """Pose tracking for `inertial_gym/Hexarotor-v0`, the book's answer to ex. 26.2.

    Gains: the positioner's (s + 1)^2 (alpha0 = 1, alpha1 = 2) and the orientator's (s + 3)^2
    (alpha0 = 9, alpha1 = 6); the platform's rates are fed forward. Uses only the nominal
    parameters m, I, the rotor table and f_max.

    `integral=True` (`make_baseline(env, integral=True)`) adds integral action on the positioner
    (`IntegralPositioner`): integral_gains (6.75, 4.5, 3.375), (s + 1.5)^3, clamped at
    integral_limit (m/s²), integrating errors up to integral_error_max (m).
    `hold_compensation=True` (needs `dt`, which `make_baseline` passes) sends
    Exp(-omega_r dt/2) f_r instead of f_r, so that the force held over the env step while the
    body turns, R(t + τ) = R Exp(τ omega_r) by (1.8), averages to R f_r. Why these gains and
    that correction: docs/baselines.md, "Hexarotor"; results/integral_baseline.md measures them.
    """

    params_class = HexarotorParams
    default_gains = MappingProxyType(
        {
            "position_gains": (1.0, 2.0),
            "attitude_gains": (9.0, 6.0),
            "integral": False,
            "integral_gains": (6.75, 4.5, 3.375),
            "integral_limit": 4.0,
            "integral_error_max": 0.5,
            "hold_compensation": False,
        }
    )

    def needs_dt(self) -> bool:
        return self.integral or bool(self.hold_compensation)

    def rotor_forces(self, obs: np.ndarray, integral: np.ndarray | None = None) -> np.ndarray:
        """Rotor forces f_1..f_6 (N, unclipped) for observations (..., obs_dim), book frames,
        and integral states (see `act`)."""
        o = unpack_observation(obs)
        p, w = self.params, o.omega_body
        dv_d = self.wanted_acceleration(o, integral)  # (5.2), with integral action if asked
        dw_d = orientator_body(
            o.att_error_body, w, o.target_omega, o.target_domega, *self.attitude_gains
        )  # (5.3)
        f_r, tau_r = acceleration_control(
            p.mass, p.rigid.inertia, p.rigid.g_world, o.R, o.v_body, w, dv_d, dw_d
        )  # (5.1)
        if self.hold_compensation:  # f_r's mean over the held step, by (1.8): see the class
            f_r = np.einsum("...ji,...j->...i", so3.exp(0.5 * self.dt * w), f_r)
        return forces_for(f_r, tau_r, p)  # (4.3) inverted

    def act(self, obs: np.ndarray, integral: np.ndarray | None = None) -> np.ndarray:
        f_max = self.params.f_max
        return np.clip(self.rotor_forces(obs, integral), -f_max, f_max) / f_max
