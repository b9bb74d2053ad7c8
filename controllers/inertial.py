"""The book's inertial controllers of chapter 5, generic over vehicles, in the book's frames.

Every function accepts a leading batch axis (vectors (..., 3), matrices (..., 3, 3)).
`acceleration_control` (5.1) turns wanted accelerations into a wrench using m and I only; the
`positioner` (5.2) and the `orientator` (5.3) choose those accelerations so that the tracking
errors obey e'' + alpha1 e' + alpha0 e = 0 on the resulting kinematic model.
"""

from __future__ import annotations

from typing import Any

import numpy as np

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


def target_rates(
    R_d: np.ndarray, dR_d: np.ndarray, ddR_d: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """§5.3 steps 1-2: world-frame omega_d and omega_d' of a target R_d(t).

    Step 1: omega_d = vee(R_d' R_d^T).
    Step 2 as printed, vee(R_d' R_d^T + R_d'' R_d^T), is a misprint: differentiating step 1 gives
    d/dt (R_d' R_d^T) = R_d'' R_d^T + R_d' R_d'^T. The last term is symmetric, so with `so3.vee`
    taking the skew part, omega_d' = vee(R_d'' R_d^T) (checked against a numerical derivative).
    """
    omega_d = so3.vee(dR_d @ np.swapaxes(R_d, -1, -2))
    domega_d = so3.vee(ddR_d @ np.swapaxes(R_d, -1, -2) + dR_d @ np.swapaxes(dR_d, -1, -2))
    return omega_d, domega_d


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
