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
from inertial_gym.controllers.inertial import acceleration_control, orientator_body, positioner_for
from inertial_gym.models.hexarotor import HexarotorParams, forces_for


class HexarotorBaseline(BaselinePolicy):
    """Pose tracking for `inertial_gym/Hexarotor-v0`, the book's answer to ex. 26.2.

    Gains: the positioner's error polynomial (s + 1)^2 (alpha0 = 1, alpha1 = 2, as the quadrotor
    and the book's example) and the orientator's (s + 3)^2 (alpha0 = 9, alpha1 = 6). The platform
    of ex. 26.3 turns at up to 2.3 rad/s; its rates are fed forward, so the feedback only has to
    remove the start error and the error of holding the control over a step (0.02 s), which
    the attitude loop, three times faster than the position loop, does within ~2 s while leaving
    the rotors margin (peak feedback torque ~9 N m per 0.1 rad of error). The orientator's error
    equation holds to first order in the error only (see `inertial.orientator`); a faster loop
    makes that regime arrive sooner. In the book scenario the largest force asked for is 143 N,
    inside f_max = 200 N; on the default task's random starts (any attitude) the rotors may
    saturate for a few steps at the start, and the clipped wrench still converges
    (test_baseline_solves_default_task in tests/test_envs.py flies it from those starts).
    Uses only the nominal parameters m, I, the rotor table and f_max.
    """

    params_class = HexarotorParams
    default_gains = MappingProxyType({"position_gains": (1.0, 2.0), "attitude_gains": (9.0, 6.0)})

    def rotor_forces(self, obs: np.ndarray) -> np.ndarray:
        """Rotor forces f_1..f_6 (N, unclipped) for observations (..., obs_dim), book frames."""
        o = unpack_observation(obs)
        p, w = self.params, o.omega_body
        dv_d = positioner_for(o, *self.position_gains)  # (5.2)
        dw_d = orientator_body(
            o.att_error_body, w, o.target_omega, o.target_domega, *self.attitude_gains
        )  # (5.3)
        f_r, tau_r = acceleration_control(
            p.mass, p.rigid.inertia, p.rigid.g_world, o.R, o.v_body, w, dv_d, dw_d
        )  # (5.1)
        return forces_for(f_r, tau_r, p)  # (4.3) inverted

    def act(self, obs: np.ndarray) -> np.ndarray:
        f_max = self.params.f_max
        return np.clip(self.rotor_forces(obs), -f_max, f_max) / f_max
