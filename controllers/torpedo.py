"""Baseline for the torpedo of ex. 23: the closed loop of (23.3) under a leader-tracking layer.

Inner loop (23.3): the dynamic model (23.2) is inverted, so that the closed loop has the wanted
rotation vector ω̄_r and longitudinal acceleration ā_rx,

    p1·u0|u0| = ā_rx + p2·v|v|,      sin(u1:3) = B⁻¹·ω̄_r / (v|v|),

with the fins' demand scaled down as a whole (keeping the direction of ω̄_r) when one fin would
pass its ±fin_max stop, and v|v| kept above v_min² (fins have no authority at rest).

Outer loop: the positioner (5.2) asks for the body-frame acceleration A = Rᵀ·p̈* of the point p,
with the error polynomial (s + a)². Without side slip p̈ = R·(a_rx, v·ω_z, −v·ω_y) (from (23.1):
ṗ = R·(v, 0, 0)), so ā_rx = A_x, ω̄_z = A_y / v and ω̄_y = −A_z / v (the dynamic extension of
the unicycle); ω̄_x levels the roll. Reads observations only; batched.

With `integral=True` the positioner adds integral action on the error in the leader's frame
(`TorpedoBaseline`).
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from inertial_gym.controllers.base import BaselinePolicy, TrackingObservation, unpack_observation
from inertial_gym.controllers.inertial import positioner_for
from inertial_gym.models import so3
from inertial_gym.models.torpedo import TorpedoParams


def closed_loop_inputs(
    v: np.ndarray,
    omega_wanted: np.ndarray,
    a_wanted: np.ndarray,
    params: TorpedoParams,
    v_min: float,
) -> np.ndarray:
    """(23.3): u = (u0, u1, u2, u3) (..., 4) giving ω_r = ω̄_r (rad/s, body) and v̇ = ā_rx (m/s²)
    in (23.2) at forward speed v (m/s), within the propeller's and the fins' limits."""
    vv = v * np.abs(v)
    thrust = a_wanted + params.p2 * vv  # p1·u0|u0|
    u0 = np.sign(thrust) * np.sqrt(np.abs(thrust) / params.p1)
    u0 = np.clip(u0, -params.propeller_max, params.propeller_max)
    vv_eff = np.maximum(vv, v_min * v_min)
    sin_u = np.einsum("ij,...j->...i", np.linalg.inv(params.B), omega_wanted) / vv_eff[..., None]
    limit = np.sin(params.fin_max_rad)
    excess = np.max(np.abs(sin_u), axis=-1, keepdims=True) / limit
    sin_u = sin_u / np.maximum(excess, 1.0)
    return np.concatenate([u0[..., None], np.arcsin(sin_u)], axis=-1)


class TorpedoBaseline(BaselinePolicy):
    """Leader tracking for `inertial_gym/Torpedo-v0` through the (23.3) closed loop.

    position_gains (α0, α1) = (a², 2a), a = 0.4 rad/s: slower than the turns the fins can
    make at 1 m/s (about 0.3 rad/s), far slower than the plant's lag (0.25 s). roll_gain
    (1/s): ω̄_x = −roll_gain·φ. v_min (m/s): the speed the loop never lets the vehicle drop
    below (speed_gain (1/s) pushes it back), since a torpedo steers only while moving.
    max_rate (rad/s) and max_accel (m/s²) bound the wanted ω̄_r and ā_rx far from the target.
    Uses only the nominal parameters p1..p4, B and the input limits.

    `integral=True` (`make_baseline(env, integral=True)`) adds integral action on the
    positioner, A = Rᵀp̈_d + α1 ė_r + α0 e_r + α_i Rᵀ R_d ξ, ξ = ∫ R_dᵀ e dt (e = p_d − p): the
    error's integral in the leader's frame R_d (rebuilt from the attitude error as
    Exp(R e_att) R). That is where what a model error leaves is constant: a weaker propeller
    (gain κ) cruises at the leader's speed v only with ā_rx = (1 − κ) p2 v|v| / κ more, along
    the path's tangent, which turns with the leader on its arc, and a buoyancy error pushes
    along the vertical, the level path frame's z; the book's law keeps the along-track lag
    (1 − κ) p2 v² / (κ α0) (1.6 m at κ = 0.8, v = 1 m/s). A mass error leaves none: the
    propeller and the hull's drag are forces, so the cruise balance does not involve m.
    integral_gains (α0, α1, α_i) = (0.48, 1.2, 0.064), the error polynomial (s + 0.4)^3 with
    the book loop's a; integral_limit (m/s²) bounds |α_i ξ| per axis and integral_error_max
    (m) the error integrated (anti-windup: the episodes start 2-6 m behind the leader, see
    `inertial.IntegralPositioner`).
    """

    params_class = TorpedoParams
    default_gains = MappingProxyType(
        {
            "position_gains": (0.16, 0.8),
            "roll_gain": 2.0,
            "v_min": 0.4,
            "speed_gain": 1.0,
            "max_rate": 0.3,
            "max_accel": 1.0,
            "integral": False,
            "integral_gains": (0.48, 1.2, 0.064),
            "integral_limit": 0.5,
            "integral_error_max": 1.0,
        }
    )
    integral_size = 3

    @staticmethod
    def _leader_attitude(o: TrackingObservation) -> np.ndarray:
        """R_d = Exp(R e_att) R, inverting §5.3 step 3's e_att = Rᵀ Log(R_d Rᵀ)."""
        return so3.exp(np.einsum("...ij,...j->...i", o.R, o.att_error_body)) @ o.R

    def integral_error(self, obs: np.ndarray) -> np.ndarray:
        """R_dᵀ e = R_dᵀ R e_r (m), the position error in the leader's frame."""
        o = unpack_observation(obs)
        error_world = np.einsum("...ij,...j->...i", o.R, o.pos_error_body)
        return np.einsum("...ji,...j->...i", self._leader_attitude(o), error_world)

    def wanted_rates(
        self, obs: np.ndarray, integral: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Outer loop: ω̄_r (..., 3) rad/s and ā_rx (...) m/s² from observations and, with
        `integral=True`, the integral states ξ (..., 3) (m s, leader's frame; None: zero)."""
        o = unpack_observation(obs)
        w, v_r = o.omega_body, o.v_body
        if self.integral:
            alpha0, alpha1, alpha_i = self.integral_gains
            dv_d = positioner_for(o, alpha0, alpha1)  # (5.2)
            if integral is not None:  # α_i Rᵀ R_d ξ
                pull = np.einsum("...ij,...j->...i", self._leader_attitude(o), alpha_i * integral)
                dv_d = dv_d + np.einsum("...ji,...j->...i", o.R, pull)
        else:
            dv_d = positioner_for(o, *self.position_gains)  # (5.2)
        accel = dv_d + so3.cross(w, v_r)  # A = Rᵀ p̈*, since v̇_r + ω ∧ v_r = Rᵀ p̈
        v = v_r[..., 0]
        v_eff = np.maximum(v, self.v_min)
        roll = np.arctan2(o.R[..., 2, 1], o.R[..., 2, 2])
        omega = np.stack(
            [-self.roll_gain * roll, -accel[..., 2] / v_eff, accel[..., 1] / v_eff], axis=-1
        )
        a_rx = np.maximum(accel[..., 0], self.speed_gain * (self.v_min - v))
        return (
            np.clip(omega, -self.max_rate, self.max_rate),
            np.clip(a_rx, -self.max_accel, self.max_accel),
        )

    def act(self, obs: np.ndarray, integral: np.ndarray | None = None) -> np.ndarray:
        omega, a_rx = self.wanted_rates(obs, integral)
        v = unpack_observation(obs).v_body[..., 0]
        u = closed_loop_inputs(v, omega, a_rx, self.params, self.v_min)  # (23.3)
        p = self.params
        scale = np.array([p.propeller_max, p.fin_max_rad, p.fin_max_rad, p.fin_max_rad])
        return u / scale
