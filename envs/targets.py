"""Target poses p_d(t), R_d(t) and the derivatives the chapter-5 controllers feed forward.

Book frames (z down). A target is any object with `at(t) -> TargetSample`. Derivatives of
trajectories given in closed form are taken by 5-point central differences (h = 1e-3 s: error
O(h^4) ~ 1e-12 for the smooth, slow trajectories used here), which keeps each trajectory a
one-line formula.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from inertial_gym.controllers.inertial import target_rates
from inertial_gym.models import so3


class TargetSample(NamedTuple):
    """p_d (m), p_d' (m/s), p_d'' (m/s^2) in the world frame; R_d; omega_d, omega_d' (world)."""

    p: np.ndarray
    dp: np.ndarray
    ddp: np.ndarray
    R: np.ndarray
    omega: np.ndarray
    domega: np.ndarray


_STENCIL_H = 1e-3
_D1 = np.array([1.0, -8.0, 0.0, 8.0, -1.0]) / (12.0 * _STENCIL_H)
_D2 = np.array([-1.0, 16.0, -30.0, 16.0, -1.0]) / (12.0 * _STENCIL_H**2)
_OFFSETS = np.arange(-2, 3) * _STENCIL_H


class StaticTarget:
    """A fixed pose."""

    def __init__(self, position: np.ndarray, rotation: np.ndarray) -> None:
        zero = np.zeros(3)
        self._sample = TargetSample(
            np.asarray(position, float), zero, zero, np.asarray(rotation, float), zero, zero
        )

    def at(self, t: float) -> TargetSample:
        return self._sample


@dataclass(frozen=True)
class TrajectoryTarget:
    """A pose given by closed-form functions of time: position(t) -> (3,), rotation(t) -> (3, 3).

    `vectorized`: the functions also take an array of times (n,) and return (n, 3) and
    (n, 3, 3); the five stencil points are then one call each instead of five.
    """

    position: Callable[[float], np.ndarray]
    rotation: Callable[[float], np.ndarray]
    vectorized: bool = False

    def at(self, t: float) -> TargetSample:
        ts = t + _OFFSETS
        if self.vectorized:
            ps, Rs = self.position(ts), self.rotation(ts)
        else:
            ps = np.stack([self.position(s) for s in ts])
            Rs = np.stack([self.rotation(s) for s in ts])
        flat = Rs.reshape(5, 9)  # the stencils as one (5,) @ (5, 9) product each, as tensordot
        R_dot, R_ddot = (_D1 @ flat).reshape(3, 3), (_D2 @ flat).reshape(3, 3)
        omega, domega = target_rates(Rs[2], R_dot, R_ddot)
        return TargetSample(ps[2], _D1 @ ps, _D2 @ ps, Rs[2], omega, domega)


def docking_platform(t: float | np.ndarray, depth_offset: float = -10.0) -> np.ndarray:
    """Ex. 26.3's platform p_d(t) = (sin 0.3t, cos 0.4t, 0.1 sin 0.3t), shifted by the course's
    z offset (-10 m, i.e. 10 m above the floor in the book's z-down frame). t: s, scalar or (n,)."""
    t = np.asarray(t, dtype=float)
    return np.stack([np.sin(0.3 * t), np.cos(0.4 * t), depth_offset + 0.1 * np.sin(0.3 * t)], -1)


def docking_attitude(t: float | np.ndarray) -> np.ndarray:
    """Ex. 26.3's platform attitude R_d(t) = Exp(sin t, cos 2t, t). t: s, scalar or (n,)."""
    t = np.asarray(t, dtype=float)
    return so3.exp(np.stack([np.sin(t), np.cos(2 * t), t], -1))


def level(t: float | np.ndarray) -> np.ndarray:
    """R_d(t) = I, a level target heading north, for scalar or (n,) times."""
    return np.broadcast_to(np.eye(3), np.shape(t) + (3, 3))
