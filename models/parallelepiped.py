"""The free parallelepiped of ex. 16-17: a uniform box tumbling without gravity.

Book frames (z down; with no gravity only the body axes matter). The box has sides a, b, c along
the body x, y, z axes. With the book's values (a, b, c) = (0.4, 1, 3) m the largest inertia is
about x, the intermediate about y (the Dzhanibekov axis) and the smallest about z. Three reaction
torques (a spacecraft's wheels or thrusters) act about the body axes. `ParallelepipedParams` is the
one source of every number; parallelepiped.xml holds the same values and lets MuJoCo compute the
inertia from the box geom, which a test compares with `box_inertia` (ex. 16.1).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from inertial_gym.models.frames import RigidState
from inertial_gym.models.rigid_body import RigidBodyMixin

XML_PATH = Path(__file__).with_name("parallelepiped.xml")


def box_inertia(mass: float, a: float, b: float, c: float) -> np.ndarray:
    """Ex. 16.1: I = ∫_V ρ [[y²+z², -xy, -xz], [-xy, x²+z², -yz], [-xz, -yz, x²+y²]] dV for a
    uniform box of sides a, b, c centred at the origin (ρ = m / abc).

    The products of inertia vanish by symmetry and ∫ x² dV = ρ·bc·a³/12 = m a²/12, so
    I = m/12 · diag(b² + c², a² + c², a² + b²) (checked by quadrature in the tests).
    """
    return mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


@dataclass(frozen=True)
class ParallelepipedParams(RigidBodyMixin):
    """Ex. 16.5's box: sides a, b, c (m) along body x, y, z, mass (kg); no gravity (m/s²);
    torque_max: the largest reaction torque about each body axis (N m), ours: it stops the
    book's 2 rad/s flip scenario (angular momentum |I2 ω| = 1.5 N m s) in about 2 s."""

    a: float = 0.4
    b: float = 1.0
    c: float = 3.0
    mass: float = 1.0
    gravity: float = 0.0
    torque_max: float = 1.0

    def __post_init__(self) -> None:
        sizes = {"a": self.a, "b": self.b, "c": self.c, "mass": self.mass}
        bad = {name: value for name, value in sizes.items() if not value > 0.0}
        if bad:
            raise ValueError(f"the box's sides and mass must be positive, got {bad}")

    @property
    def inertia_diag(self) -> tuple[float, float, float]:
        """Principal moments of inertia (kg m²) of the uniform box, ex. 16.1 (`box_inertia`)."""
        return tuple(np.diag(box_inertia(self.mass, self.a, self.b, self.c)).tolist())


def body_wrench(action: np.ndarray, params: ParallelepipedParams) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame force (none) and reaction torque tau_r = torque_max·action (N m), book frame."""
    tau = params.torque_max * np.asarray(action, dtype=float)
    return np.zeros_like(tau), tau


def euler_rotation_rate(omega_r: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """Ex. 16.2 / 17: torque-free Euler equation, ω_r' = -I⁻¹ (ω_r ∧ (I ω_r)) (4.1 with τ = 0)."""
    Iw = np.einsum("ij,...j->...i", inertia, omega_r)
    return -np.linalg.solve(inertia, np.cross(omega_r, Iw)[..., None])[..., 0]


def kinetic_energy(omega_r: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """Ex. 17.1: E_K = ω_rᵀ I ω_r / 2 (J), constant for the torque-free body."""
    return 0.5 * np.einsum("...i,ij,...j->...", omega_r, inertia, omega_r)


def flip_state(spin: float = 2.0, perturbation: float = 0.01) -> RigidState:
    """Ex. 16.5: spinning at `spin` rad/s about the intermediate axis (body y), slightly off it."""
    omega = np.array([perturbation, spin, perturbation])
    return RigidState(np.array([0.0, 0.0, -3.0]), np.eye(3), np.zeros(3), omega)


def build_model(
    params: ParallelepipedParams | None = None, xml_path: Path = XML_PATH
) -> mujoco.MjModel:
    """Compile parallelepiped.xml with the given parameters written into it (MjSpec).

    MuJoCo computes the inertia from the box geom (half-sizes a/2, b/2, c/2, the body's mass):
    the test compares it with ex. 16.1. The torque motors act about the MuJoCo body axes
    x, y, z, which are the book's x, -y, -z (frames.T): their gears carry those signs so that
    action i is the book's torque about body axis i.
    """
    params = params or ParallelepipedParams()
    spec = mujoco.MjSpec.from_file(str(xml_path))
    spec.option.gravity = [0.0, 0.0, -params.gravity]
    hull = spec.geom("hull")
    hull.size = [params.a / 2, params.b / 2, params.c / 2]
    hull.mass = params.mass
    for name, axis, sign in (("torque_x", 3, 1.0), ("torque_y", 4, -1.0), ("torque_z", 5, -1.0)):
        gear = [0.0] * 6
        gear[axis] = sign * params.torque_max
        spec.actuator(name).gear = gear
    return spec.compile()
