"""The book's inertial controllers of chapter 5, generic over vehicles, in the book's frames.

Every function accepts a leading batch axis (vectors (..., 3), matrices (..., 3, 3)).
`acceleration_control` (5.1) turns wanted accelerations into a wrench using m and I only; the
`positioner` (5.2) and the `orientator` (5.3) choose those accelerations so that the tracking
errors obey e'' + alpha1 e' + alpha0 e = 0 on the resulting kinematic model.
`IntegralPositioner` adds integral action to the positioner (the baselines' `integral=True`).
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from numba.extending import register_jitable

from inertial_gym.controllers.base import unpack_observation
from inertial_gym.models import so3


def _rt(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R^T v, batched."""
    return np.einsum("...ji,...j->...i", R, v)


def acceleration_control(
    mass: float,
    inertia: np.ndarray,
    g_world: np.ndarray,
    R: np.ndarray,
    v_r: np.ndarray,
    omega_r: np.ndarray,
    dv_r_wanted: np.ndarray,
    domega_r_wanted: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """§5.1: body-frame force f_r (N) and torque tau_r (N m) that make v_r' and omega_r' equal
    the wanted values in (4.2):

        f_r   = m v_r'^d - m R^T g + m omega_r ^ v_r
        tau_r = I omega_r'^d + omega_r ^ (I omega_r)
    """
    f_r = mass * (dv_r_wanted - _rt(R, g_world) + so3.cross(omega_r, v_r))
    Iw = np.einsum("ij,...j->...i", inertia, omega_r)
    tau_r = np.einsum("ij,...j->...i", inertia, domega_r_wanted) + so3.cross(omega_r, Iw)
    return f_r, tau_r


def positioner(
    e_r: np.ndarray,
    v_r: np.ndarray,
    omega_r: np.ndarray,
    dp_d_r: np.ndarray,
    ddp_d_r: np.ndarray,
    alpha0: float,
    alpha1: float,
) -> np.ndarray:
    """§5.2: wanted body acceleration v_r'^d, with every input in the body frame.

    e_r = R^T (p_d - p), dp_d_r = R^T p_d', ddp_d_r = R^T p_d'':

        v_r'^d = R^T p_d'' - omega_r ^ v_r + alpha1 (R^T p_d' - v_r) + alpha0 R^T (p_d - p)
    """
    return ddp_d_r - so3.cross(omega_r, v_r) + alpha1 * (dp_d_r - v_r) + alpha0 * e_r


def positioner_for(o: Any, alpha0: float, alpha1: float) -> np.ndarray:
    """The positioner (5.2) on a pose-tracking observation `o` (a
    `controllers.base.TrackingObservation`, any leading axes): the wanted body acceleration from
    its position error, velocity, angular velocity and the target's velocity and acceleration
    (book body frame)."""
    return positioner(
        o.pos_error_body,
        o.v_body,
        o.omega_body,
        o.target_vel_body,
        o.target_acc_body,
        alpha0,
        alpha1,
    )


class IntegralPositioner:
    """Integral action on the positioner of §5.2, for a `BaselinePolicy` whose outer loop it is
    (settings `position_gains`, `integral`, `integral_gains`, `integral_limit`,
    `integral_error_max`, optionally `vertical_integral_gains`). The book does not number the
    positioner's formula (its (5.2) is d/dt log R, in §5.3); "(5.2)" in this package's
    comments names the section's formula, `positioner`.

    With `integral=True` the wanted acceleration adds alpha_i times xi = ∫e dt, the integral of
    the world-frame position error e = p_d - p (`integral_error`), with gains per world axis
    (`integral_axis_gains`, `wanted_acceleration`):

        v_r'^d = R^T p_d'' - omega_r ^ v_r + R^T (alpha1 e' + alpha0 e + alpha_i xi).

    On (5.1)'s kinematic model each axis's integral then obeys
    xi''' + alpha1 xi'' + alpha0 xi' + alpha_i xi = 0; each vehicle's class says which gains
    and why. The stability condition, what a mass, gain or wind error leaves,
    why the world frame and how the anti-windup works (the integrand clipped to
    ±integral_error_max per axis, |alpha_i xi| clamped at integral_limit): docs/baselines.md,
    "Integral action on the positioner".
    """

    integral_size = 3

    def integral_error(self, obs: np.ndarray) -> np.ndarray:
        """e = p_d - p = R e_r (m, world frame, the book's z down)."""
        o = unpack_observation(obs)
        return np.einsum("...ij,...j->...i", o.R, o.pos_error_body)

    def integral_axis_gains(self) -> np.ndarray:
        """(3, 3): rows alpha0, alpha1, alpha_i, columns the world axes x, y, z:
        `integral_gains` on every axis, except z where the class has a
        `vertical_integral_gains` setting that is not None."""
        gains = np.repeat(np.asarray(self.integral_gains, dtype=float)[:, None], 3, axis=1)
        vertical = getattr(self, "vertical_integral_gains", None)
        if vertical is not None:
            gains[:, 2] = vertical
        return gains

    def integral_bound(self) -> np.ndarray:
        """|xi| per world axis at most `integral_limit` / alpha_i: the clamp of the integral's
        contribution alpha_i xi (m/s²), the anti-windup."""
        return np.asarray(self.integral_limit, dtype=float) / self.integral_axis_gains()[2]

    def wanted_acceleration(self, o: Any, integral: np.ndarray | None) -> np.ndarray:
        """The positioner's v_r'^d (m/s², body) on observation fields `o`: (5.2) with
        `position_gains`, or, with `integral=True`, (5.2) with its feedback written in the
        world frame, where each axis has its own `integral_axis_gains` (one set: the book's
        formula with alpha0, alpha1) and the integral term, on the integral states
        `integral` (m s, world frame; None: zero):

            v_r'^d = R^T p_d'' - omega_r ^ v_r + R^T (alpha1 e' + alpha0 e + alpha_i xi),

        e = R e_r, e' = R (R^T p_d' - v_r) (5.2's e_r' rotated)."""
        if not self.integral:
            return positioner_for(o, *self.position_gains)  # (5.2)
        alpha0, alpha1, alpha_i = self.integral_axis_gains()
        R = o.R
        e = np.einsum("...ij,...j->...i", R, o.pos_error_body)
        de = np.einsum("...ij,...j->...i", R, o.target_vel_body - o.v_body)
        feedback = alpha1 * de + alpha0 * e
        if integral is not None:
            feedback = feedback + alpha_i * integral
        return o.target_acc_body - so3.cross(o.omega_body, o.v_body) + _rt(R, feedback)  # (5.2)


def orientator_body(
    e_r: np.ndarray,
    omega_r: np.ndarray,
    omega_d_rd: np.ndarray,
    domega_d_rd: np.ndarray,
    alpha0: float,
    alpha1: float,
) -> np.ndarray:
    """§5.3 step 5 from body-frame quantities: the wanted angular acceleration omega_r'^d.

    e_r = R^T Log(R_d R^T) (step 3), omega_d_rd = R_d^T omega_d and domega_d_rd = R_d^T omega_d'
    (the target's angular velocity and acceleration in the target frame). Step 5 reads

        omega_r'^d = ((omega_r ^) R_d^T + R_d'^T) omega_d + R_d^T omega_d'
                     + alpha1 e_r' + alpha0 e_r

    and its term R_d'^T omega_d = -R_d^T (omega_d ^ omega_d) vanishes identically, since
    R_d' = (omega_d ^) R_d; it is dropped here (a test checks the full form gives the same).
    """
    de_r = omega_d_rd - omega_r  # step 4: e_r' = -omega_r + R_d^T omega_d
    return so3.cross(omega_r, omega_d_rd) + domega_d_rd + alpha1 * de_r + alpha0 * e_r


@register_jitable(inline="always")  # numba compiles it where a compiled function calls it
def rates_into(R_d: Any, dR_d: Any, ddR_d: Any, omega_d: Any, domega_d: Any) -> None:
    """`target_rates` of one target: R_d, R_d', R_d'' (3, 3) in, omega_d and omega_d' (3,)
    written (plain loops: `target_rates`' kernel and the targets' tables run it compiled).

    vee(A) = ((a32 - a23)/2, (a13 - a31)/2, (a21 - a12)/2) (see `so3.vee`) needs only the
    off-diagonal entries of A = R_d' R_d^T (step 1) and of R_d'' R_d^T (step 2, corrected: see
    `target_rates`), each a sum over k in order."""
    for axis in range(3):
        i, j = (axis + 2) % 3, (axis + 1) % 3  # omega_x from a32 - a23, then y, z in turn
        a_ij = a_ji = b_ij = b_ji = 0.0
        for k in range(3):
            a_ij += dR_d[i, k] * R_d[j, k]
            a_ji += dR_d[j, k] * R_d[i, k]
            b_ij += ddR_d[i, k] * R_d[j, k]
            b_ji += ddR_d[j, k] * R_d[i, k]
        omega_d[axis] = 0.5 * (a_ij - a_ji)
        domega_d[axis] = 0.5 * (b_ij - b_ji)


@numba.njit(cache=True)
def _target_rates(R_d, dR_d, ddR_d, omega_d, domega_d):
    for n in range(R_d.shape[0]):
        rates_into(R_d[n], dR_d[n], ddR_d[n], omega_d[n], domega_d[n])


def target_rates(
    R_d: np.ndarray, dR_d: np.ndarray, ddR_d: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """§5.3 steps 1-2: world-frame omega_d and omega_d' of a target R_d(t) ((..., 3, 3) each,
    broadcast; compiled, `rates_into`).

    Step 1: omega_d = vee(R_d' R_d^T).
    Step 2 as printed, vee(R_d' R_d^T + R_d'' R_d^T), is a misprint: differentiating step 1 gives
    d/dt (R_d' R_d^T) = R_d'' R_d^T + R_d' R_d'^T. The last term is symmetric, so with `so3.vee`
    taking the skew part, omega_d' = vee(R_d'' R_d^T) (checked against a numerical derivative).
    """
    arrays = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (R_d, dR_d, ddR_d)))
    shape = arrays[0].shape[:-2]
    flat = [np.ascontiguousarray(x.reshape(-1, 3, 3)) for x in arrays]
    omega_d, domega_d = np.empty((len(flat[0]), 3)), np.empty((len(flat[0]), 3))
    _target_rates(*flat, omega_d, domega_d)
    return omega_d.reshape(shape + (3,)), domega_d.reshape(shape + (3,))


def orientator(
    R: np.ndarray,
    omega_r: np.ndarray,
    R_d: np.ndarray,
    dR_d: np.ndarray,
    ddR_d: np.ndarray,
    alpha0: float,
    alpha1: float,
) -> np.ndarray:
    """§5.3, the book's listing (in: R_d, R_d', R_d'', R, omega_r; out: omega_r'^d), with step 2
    corrected (see `target_rates`).

    Step 3's error e = Log(R_d R^T) follows e' = -omega + R R_d^T omega_d only to first order in
    e (the book uses d/dt log M = M^-1 M', true when M and M' commute); the loop still converges
    from any error below pi, and tracks exactly once e is small (tested).
    """
    omega_d, domega_d = target_rates(R_d, dR_d, ddR_d)
    e_r = _rt(R, so3.log(R_d @ np.swapaxes(R, -1, -2)))  # step 3
    return orientator_body(e_r, omega_r, _rt(R_d, omega_d), _rt(R_d, domega_d), alpha0, alpha1)
