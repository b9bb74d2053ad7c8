"""Ex. 25, "Helicopter looping": attitude-and-thrust control (25.1), a looping controller (25.2)
and the baseline of `inertial_gym/Helicopter-v0`, in the book's frames (z down).

(25.1) The orientator (5.3) gives the wanted angular acceleration for a wanted orientation R_d,
acceleration control (5.1) the torque tau_r = I omega_r'^d + omega_r ^ (I omega_r), and the
inverse of ex. 25's input matrix the inputs for that torque and a wanted thrust tau0^d.

(25.2) A loop is a path p_d(t) (`LoopPath`). The positioner (5.2) and (5.1) give the wanted body
force f_r^d; the main rotor only pushes along the body's -z axis, so, as for the quadrotor, the
wanted orientation turns -z onto the wanted force R f_r^d and the thrust is the part of f_r^d along
-z. The remaining freedom, the rotation about the force, keeps the body's y axis on the loop's
lateral axis (`lateral_attitude`): the body pitches through 360 degrees about it, nose along the
path. The helicopter is differentially flat in (p, lateral axis): on the reference path itself
this orientation is the reference's R_d(t), so its rates feed the orientator forward.

Every function accepts a leading batch axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType

import numba
import numpy as np
from numba.extending import register_jitable

from inertial_gym.controllers.base import BaselinePolicy, unpack_observation
from inertial_gym.controllers.inertial import (
    IntegralPositioner,
    acceleration_control,
    orientator_body,
)
from inertial_gym.models import so3
from inertial_gym.models.helicopter import HelicopterParams


def _normalize(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def _rt(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R^T v, batched."""
    return np.einsum("...ji,...j->...i", R, v)


def lateral_attitude(f_world: np.ndarray, lateral_world: np.ndarray) -> np.ndarray:
    """R_d (world <- body) whose body z axis (down) points along -f_world and whose body y axis
    (right) is as close to `lateral_world` as that allows (equal when f_world is normal to it).

    z_d = -f/|f|, x_d = lateral ^ z_d normalised (forward), y_d = z_d ^ x_d. Undefined only if the
    force is along the lateral axis, which a loop in the plane normal to that axis never asks.
    """
    z_d = _normalize(-f_world)
    x_d = _normalize(np.cross(lateral_world, z_d))
    y_d = np.cross(z_d, x_d)
    return np.stack([x_d, y_d, z_d], axis=-1)


def attitude_thrust_control(
    params: HelicopterParams,
    R: np.ndarray,
    omega_r: np.ndarray,
    R_d: np.ndarray,
    omega_d_rd: np.ndarray,
    domega_d_rd: np.ndarray,
    thrust_N: np.ndarray,
    attitude_gains: tuple[float, float],
) -> np.ndarray:
    """(25.1) Inputs u (..., 4) for a wanted orientation R_d and a wanted thrust tau0^d (N).

    omega_d_rd = R_d^T omega_d and domega_d_rd = R_d^T omega_d' are R_d's angular velocity
    (rad/s) and acceleration (rad/s^2) in the R_d frame (`inertial.target_rates` gives them from
    R_d', R_d''). The orientator (5.3, steps 3-5) with attitude_gains = (alpha0, alpha1) gives
    omega_r'^d, (5.1) the torque, and ex. 25's matrix, inverted, the inputs. The thrust is first
    clipped to the collective's range, so that u4 cancels the drag of the u1 actually applied;
    u2..u4 are then clipped to their limits.
    """
    e_r = _rt(R, so3.log(R_d @ np.swapaxes(R, -1, -2)))  # (5.3) step 3
    domega = orientator_body(e_r, omega_r, omega_d_rd, domega_d_rd, *attitude_gains)  # (5.3)
    Iw = np.einsum("ij,...j->...i", params.rigid.inertia, omega_r)
    tau_r = np.einsum("ij,...j->...i", params.rigid.inertia, domega) + np.cross(omega_r, Iw)  # 5.1
    M = params.input_matrix
    thrust = np.clip(thrust_N, params.u_low[0] * M[0, 0], params.u_high[0] * M[0, 0])
    tau = np.concatenate([np.asarray(thrust)[..., None], tau_r], axis=-1)
    u = np.linalg.solve(M, tau[..., None])[..., 0]  # ex. 25's matrix inverted
    return np.clip(u, params.u_low, params.u_high)


def path_tracking_control(
    params: HelicopterParams,
    R: np.ndarray,
    v_r: np.ndarray,
    omega_r: np.ndarray,
    dv_d: np.ndarray,
    lateral_world: np.ndarray,
    omega_d_rd: np.ndarray,
    domega_d_rd: np.ndarray,
    attitude_gains: tuple[float, float],
) -> np.ndarray:
    """(25.2) Inputs u (..., 4) that make the helicopter follow a path p_d(t) (e.g. a loop).

    dv_d = v_r'^d (m/s², body): the positioner's (5.2) wanted acceleration for the path;
    (5.1) gives the wanted force, its part along -z the thrust, and `lateral_attitude` and
    `attitude_thrust_control` (25.1) the inputs. lateral_world: the path's lateral axis
    (world); omega_d_rd, domega_d_rd: the reference orientation's rates in its own frame, fed
    forward (exact on the path, where the commanded orientation is the reference's; elsewhere
    the orientator's feedback takes up the difference).
    """
    zero = np.zeros_like(omega_r)
    f_d, _ = acceleration_control(
        params.mass, params.rigid.inertia, params.rigid.g_world, R, v_r, omega_r, dv_d, zero
    )  # (5.1)
    R_d = lateral_attitude(np.einsum("...ij,...j->...i", R, f_d), lateral_world)
    thrust = np.maximum(-f_d[..., 2], 0.0)  # the part of f_r^d along the body's -z axis
    return attitude_thrust_control(
        params, R, omega_r, R_d, omega_d_rd, domega_d_rd, thrust, attitude_gains
    )


@register_jitable  # numba compiles it where `_loop_motion` calls it
def _ramp(tau: float, ramp_s: float) -> tuple[float, float, float]:
    """Integral, value and derivative of the smooth step s(x) = 35x^4 - 84x^5 + 70x^6 - 20x^7,
    x = tau/ramp_s clipped to [0, 1]: 0 before tau = 0, 1 after tau = ramp_s, its first three
    derivatives 0 at both ends (so a path built on its integral is C^4, and omega_d' continuous).
    tau: s, one time (floats; `_loop_motion` runs it compiled over a table's times)."""
    x = min(max(tau / ramp_s, 0.0), 1.0)
    x3 = x * x * x  # powers as products (Horner)
    x4 = x3 * x
    if tau >= ramp_s:
        integral = tau - ramp_s / 2
    else:
        integral = ramp_s * x4 * x * (7.0 + x * (-14.0 + x * (10.0 - 2.5 * x)))
    value = x4 * (35.0 + x * (-84.0 + x * (70.0 - 20.0 * x)))
    one_minus = 1.0 - x
    slope = 140.0 * x3 * (one_minus * one_minus * one_minus) / ramp_s
    return integral, value, slope


@numba.njit(cache=True)
def _loop_motion(t, start, heading, speed, radius, rate, t0, t1, ramp_s, gravity, ps, Rs, accs):
    """`LoopPath`'s p_d, R_d and p_d'' at times t (n,) into ps (n, 3), Rs (n, 3, 3) and accs
    (n, 3): phi = Omega (ramp(t - t0) - ramp(t - t1)) and its two derivatives (`_ramp`), the
    in-plane X = v t - r phi + r sin(phi), Z = r (1 - cos(phi)) and their second derivatives
    (by hand), then p = start + X h + Z up, R = R_psi R_theta with theta the pitch of the force
    per kg X'' h + (Z'' + g) up (see `LoopPath`). Compiled: a table's stencil points in one
    call."""
    cp, sp = math.cos(heading), math.sin(heading)
    for i in range(t.shape[0]):
        a0, a1, a2 = _ramp(t[i] - t0, ramp_s)
        b0, b1, b2 = _ramp(t[i] - t1, ramp_s)
        phi, dphi, ddphi = rate * (a0 - b0), rate * (a1 - b1), rate * (a2 - b2)
        s, c = math.sin(phi), math.cos(phi)
        x = speed * t[i] - radius * phi + radius * s
        z = radius * (1.0 - c)
        ddx = radius * ddphi * (c - 1.0) - radius * dphi * dphi * s
        ddz = radius * ddphi * s + radius * dphi * dphi * c
        ps[i, 0], ps[i, 1], ps[i, 2] = start[0] + x * cp, start[1] + x * sp, start[2] - z
        accs[i, 0], accs[i, 1], accs[i, 2] = ddx * cp, ddx * sp, -ddz
        theta = math.atan2(-ddx, ddz + gravity)
        ct, st = math.cos(theta), math.sin(theta)
        Rs[i, 0, 0], Rs[i, 0, 1], Rs[i, 0, 2] = cp * ct, -sp, cp * st
        Rs[i, 1, 0], Rs[i, 1, 1], Rs[i, 1, 2] = sp * ct, cp, sp * st
        Rs[i, 2, 0], Rs[i, 2, 1], Rs[i, 2, 2] = -st, 0.0, ct


@dataclass(frozen=True)
class LoopPath:
    """A reference path of n_loops vertical loops between two level, straight legs (book frame).

    The path flies level at `speed_mps` along `heading_rad` from `start` (m, world), then its
    loop angle phi(t) rises smoothly (`_ramp` of `ramp_s` at both ends of phi') at the rate
    Omega = speed/radius through 2 pi n_loops from `loop_start_s` on, and it flies level again.
    With the loop centre c(t) = start + h (v t - r phi) + r up (h the heading direction, up =
    (0, 0, -1)), the path is

        p_d(t) = c(t) + r (sin(phi) h - cos(phi) up):

    a circle of radius r flown at v while phi' = Omega (c stands still), a straight line while
    phi' = 0, and a C^4 blend between. R_d(t) is the orientation the helicopter needs on that
    path: body -z along the force m (p_d'' - g), body y on the lateral axis (the heading's right),
    i.e. `lateral_attitude` of that force, which in the loop's plane is the Euler rotation (2.1)
    R(0, theta, psi) with theta the pitch of the force. `position` and `rotation` are the closed
    forms `envs.targets.TrajectoryTarget` takes.
    """

    start: tuple[float, float, float]
    heading_rad: float
    speed_mps: float = 13.0
    radius_m: float = 10.0
    n_loops: int = 1
    loop_start_s: float = 2.0
    ramp_s: float = 1.0
    gravity: float = 9.81

    @property
    def loop_rate(self) -> float:
        """Omega = v / r (rad/s), the pitch rate of a loop flown at constant speed."""
        return self.speed_mps / self.radius_m

    @property
    def loop_end_s(self) -> float:
        """Time (s) at which phi is back to level, 2 pi n_loops."""
        return self.loop_start_s + 2 * math.pi * self.n_loops / self.loop_rate + self.ramp_s

    @property
    def heading(self) -> np.ndarray:
        """h = (cos psi, sin psi, 0), the direction of the level legs (world)."""
        return np.array([math.cos(self.heading_rad), math.sin(self.heading_rad), 0.0])

    @property
    def lateral(self) -> np.ndarray:
        """The loop's lateral axis (world): the right of heading_rad, (-sin psi, cos psi, 0)."""
        return np.array([-math.sin(self.heading_rad), math.cos(self.heading_rad), 0.0])

    def motion(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """p_d(t) (m), R_d(t) and p_d''(t) (m/s^2), world frame, for t scalar or any shape:
        results (..., 3), (..., 3, 3), (..., 3), compiled (`_loop_motion`)."""
        t = np.asarray(t, dtype=np.float64)
        ts = np.ascontiguousarray(t.reshape(-1))
        n = len(ts)
        ps, Rs, accs = np.empty((n, 3)), np.empty((n, 3, 3)), np.empty((n, 3))
        t1 = self.loop_start_s + 2 * math.pi * self.n_loops / self.loop_rate
        _loop_motion(ts, np.asarray(self.start, dtype=np.float64), self.heading_rad,
                     self.speed_mps, self.radius_m, self.loop_rate, self.loop_start_s, t1,
                     self.ramp_s, self.gravity, ps, Rs, accs)  # fmt: skip
        return (
            ps.reshape(t.shape + (3,)),
            Rs.reshape(t.shape + (3, 3)),
            accs.reshape(t.shape + (3,)),
        )

    def position(self, t: float | np.ndarray) -> np.ndarray:
        """p_d(t) (m, world): start + X h + Z up; t scalar or (n,), result (..., 3)."""
        return self.motion(t)[0]

    def acceleration(self, t: float | np.ndarray) -> np.ndarray:
        """p_d''(t) (m/s^2, world): X'' h + Z'' up; result (..., 3)."""
        return self.motion(t)[2]

    def rotation(self, t: float | np.ndarray) -> np.ndarray:
        """R_d(t) = R_psi R_theta, (2.1) with no bank: the body's -z axis, (-sin theta) h +
        (cos theta) up, along the force per kg p_d'' - g = X'' h + (Z'' + g) up; (..., 3, 3)."""
        return self.motion(t)[1]

    def pose(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`position` and `rotation` at once, from one evaluation of the motion."""
        p, R, _ = self.motion(t)
        return p, R


class HelicopterBaseline(IntegralPositioner, BaselinePolicy):
    """Path tracking (25.2) for `inertial_gym/Helicopter-v0`, from observations only.

    The path's lateral axis is the y axis of the target orientation, rebuilt from the observed
    attitude error: R_d = Exp(R e_r) R with e_r = R^T Log(R_d R^T). Gains: the positioner's error
    polynomial (s + 1.5)^2 (alpha0 = 2.25, alpha1 = 3), and an attitude loop four times faster,
    (s + 6)^2, so that the orientation settles before the position needs it (time-scale
    separation); the reference's rates are fed forward, so on the path neither loop lags. Uses
    only the nominal parameters (m, I, the input matrix and its limits).

    `integral=True` (`make_baseline(env, integral=True)`) adds integral action on the
    positioner (`IntegralPositioner`: the world-frame position error's integral), so that a
    mass or thrust error or a steady wind leaves no steady error on the level legs:
    integral_gains (alpha0, alpha1, alpha_i) = (3, 3, 1), the error polynomial (s + 1)^3,
    λ two thirds of the book loop's 1.5 because the attitude loop is in series: with it as
    36/(s + 6)^2 (its feedforward aside), a channel normal to the thrust has the polynomial
    s^3 (s + 6)^2 + 36 (alpha1 s^2 + alpha0 s + alpha_i), whose least damped pair has ζ = 0.26
    (the book's PD: 0.29), where (s + 1.5)^3 would leave ζ = 0.05 (the quadrotor's horizontal
    gains are these scaled to its 1.5 times slower attitude loop). integral_limit (m/s²) is
    the largest |alpha_i ∫e| per world axis and integral_error_max (m) the largest error
    integrated (anti-windup, see `IntegralPositioner`).
    """

    params_class = HelicopterParams
    default_gains = MappingProxyType(
        {
            "position_gains": (2.25, 3.0),
            "attitude_gains": (36.0, 12.0),
            "integral": False,
            "integral_gains": (3.0, 3.0, 1.0),
            "integral_limit": 4.0,
            "integral_error_max": 0.5,
        }
    )

    def act(self, obs: np.ndarray, integral: np.ndarray | None = None) -> np.ndarray:
        o = unpack_observation(obs)
        R = o.R
        R_target = so3.exp(np.einsum("...ij,...j->...i", R, o.att_error_body)) @ R
        u = path_tracking_control(
            self.params,
            R,
            o.v_body,
            o.omega_body,
            self.wanted_acceleration(o, integral),  # (5.2), with integral action if asked
            R_target[..., :, 1],
            o.target_omega,
            o.target_domega,
            self.attitude_gains,
        )
        low, high = np.asarray(self.params.u_low), np.asarray(self.params.u_high)
        return 2.0 * (u - low) / (high - low) - 1.0
