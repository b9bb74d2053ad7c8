"""The rigid body of the book: state equations (4.2) and the integration schemes of §3.3.

State (book frames, see `frames`): p (world, m), R (world <- body), v_r (body, m/s),
omega_r (body, rad/s). Forces and torques are given in the body frame by a `Wrench` callable, so a
vehicle plugs in its own actuator and drag laws. All arrays may carry a leading batch axis.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import numpy as np

from inertial_gym.models import so3
from inertial_gym.models.frames import RigidState

Wrench = Callable[[RigidState], tuple[np.ndarray, np.ndarray]]
"""Maps a state to the body-frame resultant f_r (N) and torque tau_r (N m)."""


@dataclass(frozen=True)
class RigidBodyParams:
    """Inertial parameters of (4.2): mass (kg), body-frame inertia (kg m^2), gravity (m/s^2)."""

    mass: float
    inertia: np.ndarray
    gravity: float = 9.81

    @property
    def g_world(self) -> np.ndarray:
        """Gravity in the book's world frame, z down: g = (0, 0, g) as in (4.2)."""
        return np.array([0.0, 0.0, self.gravity])


def _mat_t_vec(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("...ji,...j->...i", R, v)


class RigidBodyMixin:
    """Gives a vehicle's parameter dataclass its `rigid` parameters of (4.2), built once.

    They are read from the attributes named by `rigid_attributes`: the mass (kg), the principal
    moments of inertia about the body axes (kg m^2) and gravity (m/s^2).
    """

    rigid_attributes: ClassVar[tuple[str, str, str]] = ("mass", "inertia_diag", "gravity")

    @cached_property
    def rigid(self) -> RigidBodyParams:
        mass, inertia_diag, gravity = (getattr(self, name) for name in self.rigid_attributes)
        return RigidBodyParams(mass, np.diag(inertia_diag), gravity)


@dataclass(frozen=True)
class RotorcraftParams(RigidBodyMixin):
    """The rigid body shared by the book's rotorcraft (§4.3, ex. 25, ex. 26): mass (kg),
    inertia_diag (kg m^2, body principal axes), gravity (m/s^2). Defaults: the course's values,
    m = 10 kg, I = diag(10, 10, 20); a vehicle redeclares a field whose value differs."""

    mass: float = 10.0
    inertia_diag: tuple[float, float, float] = (10.0, 10.0, 20.0)
    gravity: float = 9.81


def thrust_wrench(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Body wrench of a rotorcraft from (tau0, tau1, tau2, tau3) (..., 4): one thrust tau0 (N)
    along the body's up axis, f_r = (0, 0, -tau0) (z down, §4.3 and ex. 25), and the torques
    tau_r = (tau1, tau2, tau3) (N m)."""
    tau = np.asarray(tau, dtype=float)
    f_r = np.zeros(tau.shape[:-1] + (3,))
    f_r[..., 2] = -tau[..., 0]
    return f_r, tau[..., 1:]


def level_state(altitude_m: float) -> RigidState:
    """Level, motionless state at the given altitude above the floor (book frame: z = -altitude)."""
    return RigidState(np.array([0.0, 0.0, -altitude_m]), np.eye(3), np.zeros(3), np.zeros(3))


def derivative(
    state: RigidState, f_r: np.ndarray, tau_r: np.ndarray, params: RigidBodyParams
) -> RigidState:
    """Time derivative of the state, eq. (4.2) (i)-(iv); the R component is R_dot."""
    p, R, v_r, w = state
    inertia = params.inertia
    p_dot = np.einsum("...ij,...j->...i", R, v_r)  # (4.2 i)
    R_dot = R @ so3.hat(w)  # (4.2 ii)
    v_dot = _mat_t_vec(R, params.g_world) + f_r / params.mass - so3.cross(w, v_r)  # (4.2 iii)
    Iw = np.einsum("ij,...j->...i", inertia, w)
    w_dot = np.linalg.solve(inertia, (tau_r - so3.cross(w, Iw))[..., None])[..., 0]  # (4.2 iv)
    return RigidState(p_dot, R_dot, v_dot, w_dot)


def _advance(state: RigidState, k: RigidState, h: float, rotate_with: np.ndarray) -> RigidState:
    """x + h*k for (p, v_r, omega_r) and R <- R Exp(h*omega) (1.8) with the given omega."""
    p, R, v_r, w = state
    return RigidState(p + h * k.p, R @ so3.exp(h * rotate_with), v_r + h * k.v_r, w + h * k.omega_r)


def step_euler(state: RigidState, wrench: Wrench, params: RigidBodyParams, dt: float) -> RigidState:
    """Euler scheme of §3.3: x <- x + dt f(x), R <- R Exp(dt omega_r(t))."""
    k = derivative(state, *wrench(state), params)
    return _advance(state, k, dt, state.omega_r)


def step_rk_midpoint(
    state: RigidState, wrench: Wrench, params: RigidBodyParams, dt: float
) -> RigidState:
    """Runge-Kutta midpoint scheme of §3.3.

    The book writes R(t+dt) = R(t) Exp(dt omega_r(t)) because omega_r is an input of the
    mechanization equations there; in the dynamic model (4.2) omega_r is a state, so the rotation
    uses the midpoint omega_r, which keeps the scheme second order (checked in the tests).
    """
    k1 = derivative(state, *wrench(state), params)
    mid = _advance(state, k1, dt / 2, state.omega_r)
    k2 = derivative(mid, *wrench(mid), params)
    return _advance(state, k2, dt, mid.omega_r)


def rk4(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, dt: float) -> np.ndarray:
    """One classical Runge-Kutta step of x' = f(x): the one RK4 of the project (the rigid
    body's reference, the rolling disk's (20.5), the torpedo's (23.2))."""
    k1 = f(x)
    k2 = f(x + dt / 2 * k1)
    k3 = f(x + dt / 2 * k2)
    k4 = f(x + dt * k3)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def pack_state(state: RigidState) -> np.ndarray:
    """The 18 numbers (p, R row-major, v_r, ω_r) of one state, as the integrators take them."""
    return np.concatenate([state.p, state.R.reshape(9), state.v_r, state.omega_r])


def unpack_state(x: np.ndarray) -> RigidState:
    """`pack_state`'s inverse (views into x)."""
    return RigidState(x[0:3], x[3:12].reshape(3, 3), x[12:15], x[15:18])


def step_rk4(state: RigidState, wrench: Wrench, params: RigidBodyParams, dt: float) -> RigidState:
    """Reference integrator: classical RK4 (`rk4`) on the embedding (p, R as 9 numbers, v_r,
    omega_r).

    RK4 on R^18 is exactly fourth order for (4.2); R leaves SO(3) by O(dt^5) per step, so it is
    projected back after each step (§1.6).
    """

    def f(x: np.ndarray) -> np.ndarray:
        s = unpack_state(x)
        return pack_state(derivative(s, *wrench(s), params))

    nxt = unpack_state(rk4(f, pack_state(state), dt))
    return nxt._replace(R=so3.project(nxt.R))


STEPPERS: dict[str, Callable[[RigidState, Wrench, RigidBodyParams, float], RigidState]] = {
    "euler": step_euler,
    "rk_midpoint": step_rk_midpoint,
    "rk4": step_rk4,
}


def simulate(
    state: RigidState,
    wrench: Wrench,
    params: RigidBodyParams,
    dt: float,
    n_steps: int,
    scheme: str = "rk4",
) -> RigidState:
    """Integrate n_steps of size dt with a scheme of `STEPPERS`; returns the final state."""
    try:
        step = STEPPERS[scheme]
    except KeyError:
        raise ValueError(f"unknown scheme {scheme!r}; choose one of {sorted(STEPPERS)}") from None
    for _ in range(n_steps):
        state = step(state, wrench, params, dt)
    return state


def kinetic_energy(state: RigidState, params: RigidBodyParams) -> np.ndarray:
    """Translational plus rotational kinetic energy (J)."""
    w = state.omega_r
    Iw = np.einsum("ij,...j->...i", params.inertia, w)
    return 0.5 * params.mass * np.sum(state.v_r**2, axis=-1) + 0.5 * np.sum(w * Iw, axis=-1)


def angular_momentum_world(state: RigidState, params: RigidBodyParams) -> np.ndarray:
    """Angular momentum about the centre of mass in the world frame, L = R I omega_r (§4.1)."""
    Iw = np.einsum("ij,...j->...i", params.inertia, state.omega_r)
    return np.einsum("...ij,...j->...i", state.R, Iw)
