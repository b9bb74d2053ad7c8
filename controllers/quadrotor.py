"""Baseline for the quadrotor: chapter 5's inertial controller on an under-actuated vehicle.

The positioner (5.2) gives the wanted acceleration and acceleration control (5.1) the wanted body
force f_r^d. The rotors can only push along the body's -z axis (§4.3), so the thrust is the part of
f_r^d along that axis (tau0 = -f_r^d_z) and the wanted orientation R_d turns the body's -z axis
onto R f_r^d, with the heading of the target. The orientator (5.3) and (5.1) give the torques, and
the inverse of the mixing matrix gives the rotor speeds, clipped to [0, omega_max]. The book's law
neglects R_d's rates in the orientator; `feed_forward=True` feeds forward those that the target's
motion causes.
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from inertial_gym.controllers.base import (
    BaselinePolicy,
    TrackingObservation,
    unpack_observation,
)
from inertial_gym.controllers.inertial import (
    IntegralPositioner,
    acceleration_control,
    orientator_body,
    target_rates,
)
from inertial_gym.models import so3
from inertial_gym.models.quadrotor import QuadrotorParams

FEED_FORWARD_MEMORY = 7
"""Components of `feed_forward=True`'s memory per world: the target's world acceleration p_d''
(m/s², book frame) at the last two steps and how many of them are known (0-2)."""
_RATE_STEP = 1e-3
"""h (s) of the central differences that give R_d's rates along the target's motion: their
truncation error is O(h²) and their roundoff ~eps/h² ~ 1e-10 (as the targets' stencil,
`inertial_gym.envs.targets`)."""


def _rt(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R^T v, batched."""
    return np.einsum("...ji,...j->...i", R, v)


def target_jerk_snap(
    acc_world: np.ndarray, memory: np.ndarray | None, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """The target's jerk p_d''' (m/s³) and snap p_d'''' (m/s⁴), world frame, by backward
    differences over the control period dt (s) of its acceleration p_d'' now (`acc_world`,
    (..., 3)) and at the last two steps (`memory`, (..., FEED_FORWARD_MEMORY): p_d''(t - dt),
    p_d''(t - 2 dt), how many of the two are known; None: none). With both known,
    (3 a_k - 4 a_k-1 + a_k-2) / (2 dt), exact on a quadratic, and (a_k - 2 a_k-1 + a_k-2) / dt²,
    which lags by dt; with one, (a_k - a_k-1) / dt and 0; with none (an episode's first
    step), 0 and 0. The observation holds p_d'' but neither of its derivatives."""
    if memory is None:
        return np.zeros_like(acc_world), np.zeros_like(acc_world)
    a1, a2, known = memory[..., 0:3], memory[..., 3:6], memory[..., 6:7]
    jerk = np.where(
        known >= 2,
        (3.0 * acc_world - 4.0 * a1 + a2) / (2.0 * dt),
        np.where(known >= 1, (acc_world - a1) / dt, 0.0),
    )
    snap = np.where(known >= 2, (acc_world - 2.0 * a1 + a2) / dt**2, 0.0)
    return jerk, snap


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

    Gains: the positioner's (s + 1)^2 (alpha0 = 1, alpha1 = 2, the book's §5.3 example) and a
    four times faster attitude loop, (s + 4)^2. The wanted force stays in a cone of `max_tilt`
    about the vertical (`limit_tilt`) and the heading command at most `max_heading_step` ahead
    of the heading. Uses only the nominal parameters m, I, beta, delta, l, omega_max.

    `integral=True` (`make_baseline(env, integral=True)`) adds integral action on the
    positioner (`IntegralPositioner`): integral_gains (4/3, 2, 8/27) per horizontal axis,
    vertical_integral_gains (3, 3, 1), clamped at integral_limit (m/s²) and integrating errors
    up to integral_error_max (m). `feed_forward=True` (needs `dt`; combines with
    `integral=True`) feeds the orientator (5.3) the rates of R_d that the target's motion
    causes (§5.3 steps 1-2, step 2 as corrected in `inertial.target_rates`), with p_d''' and
    p_d'''' as backward differences of p_d'' (`target_jerk_snap`) kept in `predict`'s recurrent
    state. Why these gains and these rates, with the loop analysis: docs/baselines.md,
    "Quadrotor"; results/feed_forward.md measures both laws.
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
            "feed_forward": False,
        }
    )

    def needs_dt(self) -> bool:
        """`integral=True` and `feed_forward=True` need the control period."""
        return self.integral or bool(self.feed_forward)

    def memory_size(self) -> int:
        """`feed_forward=True` remembers the target's last two accelerations."""
        return FEED_FORWARD_MEMORY if self.feed_forward else 0

    def next_memory(self, obs: np.ndarray, memory: np.ndarray) -> np.ndarray:
        """This step's p_d'' (world) first, the last step's second, one more step known."""
        o = unpack_observation(obs)
        acc_world = np.einsum("...ij,...j->...i", o.R, o.target_acc_body)
        known = np.minimum(memory[..., 6:7] + 1.0, 2.0)
        return np.concatenate([acc_world, memory[..., 0:3], known], axis=-1)

    def _heading_command(self, R: np.ndarray, R_target: np.ndarray) -> np.ndarray:
        """The target's heading, approached at most `max_heading_step` rad ahead of the current
        one, so that R_d never asks for a large turn that the geodesic error would take partly
        through roll and pitch (a half-turn in heading would flip the vehicle)."""
        heading = np.arctan2(R[..., 1, 0], R[..., 0, 0])
        wanted = np.arctan2(R_target[..., 1, 0], R_target[..., 0, 0])
        step = np.angle(np.exp(1j * (wanted - heading)))  # wrapped to (-pi, pi]
        return heading + np.clip(step, -self.max_heading_step, self.max_heading_step)

    def _wanted_attitude(
        self, f_world_wanted: np.ndarray, R: np.ndarray, R_target: np.ndarray
    ) -> np.ndarray:
        """R_d for a wanted world force (N, book frame, before `limit_tilt`), the vehicle's
        attitude R and the target's R_target, as `attitude_reference` builds it."""
        p = self.params
        f_world = limit_tilt(f_world_wanted, p.mass * p.gravity, self.max_tilt, self.min_lift)
        return thrust_attitude(f_world, self._heading_command(R, R_target))

    def _attitude_rates(
        self,
        o: TrackingObservation,
        f_world_wanted: np.ndarray,
        R_target: np.ndarray,
        memory: np.ndarray | None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """`feed_forward`'s R_d^T omega_d (rad/s) and R_d^T omega_d' (rad/s²), R_d's frame:
        R_d's rates along the target's motion, with the tracking errors and the vehicle's
        attitude held (see the class). R_d' and R_d'' are central differences of
        `_wanted_attitude` at t and t ± h (h = `_RATE_STEP`), where the wanted force has moved
        by m (h p_d''' + h²/2 p_d'''') and the target's attitude is
        R_target Exp(h Omega + h²/2 Omega') (Omega = R_target^T omega_d, the observation's),
        its Taylor expansion (R_target' = R_target (Omega ^), (1.8))."""
        acc_world = np.einsum("...ij,...j->...i", o.R, o.target_acc_body)
        jerk, snap = target_jerk_snap(acc_world, memory, self.dt)
        mass, h = self.params.mass, _RATE_STEP
        before, now, after = (
            self._wanted_attitude(
                f_world_wanted + mass * (s * jerk + 0.5 * s * s * snap),
                o.R,
                R_target @ so3.exp(s * o.target_omega + 0.5 * s * s * o.target_domega),
            )
            for s in (-h, 0.0, h)
        )
        dR_d = (after - before) / (2.0 * h)
        ddR_d = (after - 2.0 * now + before) / h**2
        omega_d, domega_d = target_rates(now, dR_d, ddR_d)  # §5.3 steps 1-2, step 2 corrected
        return _rt(now, omega_d), _rt(now, domega_d)

    def attitude_reference(
        self,
        obs: np.ndarray,
        integral: np.ndarray | None = None,
        memory: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """What the outer loop asks of the orientator, for observations (..., obs_dim): the
        thrust tau0 (N, along -z_b), R_d, and R_d^T omega_d (rad/s) and R_d^T omega_d'
        (rad/s²), which the book's law neglects (zero) and `feed_forward=True` feeds forward.
        `integral`: the integral states (`integral=True`; None: zero); `memory`:
        `feed_forward`'s (None: no past step known, as at an episode's start)."""
        o = unpack_observation(obs)
        p, R, w = self.params, o.R, o.omega_body
        zero = np.zeros_like(w)
        dv_d = self.wanted_acceleration(o, integral)  # (5.2), with integral action if asked
        f_d, _ = acceleration_control(
            p.mass, p.rigid.inertia, p.rigid.g_world, R, o.v_body, w, dv_d, zero
        )  # (5.1)
        f_world_wanted = np.einsum("...ij,...j->...i", R, f_d)
        f_world = limit_tilt(f_world_wanted, p.mass * p.gravity, self.max_tilt, self.min_lift)
        thrust = np.maximum(-np.einsum("...ji,...j->...i", R, f_world)[..., 2], 0.0)  # along -z_b
        R_target = so3.exp(np.einsum("...ij,...j->...i", R, o.att_error_body)) @ R  # inverts step 3
        R_d = thrust_attitude(f_world, self._heading_command(R, R_target))
        if not self.feed_forward:  # the book's law: R_d' and R_d'' neglected
            return thrust, R_d, zero, zero
        return thrust, R_d, *self._attitude_rates(o, f_world_wanted, R_target, memory)

    def act(
        self,
        obs: np.ndarray,
        integral: np.ndarray | None = None,
        memory: np.ndarray | None = None,
    ) -> np.ndarray:
        """Actions (unclipped) for observations (..., obs_dim); `integral` and `memory` as in
        `attitude_reference`."""
        thrust, R_d, w_d, dw_d_ff = self.attitude_reference(obs, integral, memory)
        o = unpack_observation(obs)
        p, R, w = self.params, o.R, o.omega_body
        zero = np.zeros_like(w)
        e_r = np.einsum("...ji,...j->...i", R, so3.log(R_d @ np.swapaxes(R, -1, -2)))  # 5.3 step 3
        dw_d = orientator_body(e_r, w, w_d, dw_d_ff, *self.attitude_gains)  # (5.3)
        _, tau_r = acceleration_control(
            p.mass, p.rigid.inertia, p.rigid.g_world, R, o.v_body, w, zero, dw_d
        )  # (5.1)
        tau = np.concatenate([thrust[..., None], tau_r], axis=-1)
        squares = np.einsum(
            "ij,...j->...i", np.linalg.inv(self.params.mixing_matrix), tau
        )  # §4.3 inverted
        omega = np.sqrt(np.clip(squares, 0.0, p.omega_max**2))
        return 2.0 * omega / p.omega_max - 1.0
