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
    """

    params_class = ParallelepipedParams
    default_gains = MappingProxyType({"attitude_gains": (1.0, 2.0)})

    def act(self, obs: np.ndarray) -> np.ndarray:
        o = unpack_observation(obs)
        rigid = self.params.rigid
        dw_d = orientator_body(
            o.att_error_body, o.omega_body, o.target_omega, o.target_domega, *self.attitude_gains
        )  # (5.3)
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
