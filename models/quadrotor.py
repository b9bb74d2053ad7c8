"""The quadrotor of §4.3: parameters, rotor mixing matrix, state equations, MJCF loading.

Book frames (z down). Rotors i = 1..4 sit at (0, l, 0), (-l, 0, 0), (0, -l, 0), (l, 0, 0) in the
body frame (right, rear, left, front); rotor i spinning at omega_i (rad/s) pushes with
beta*omega_i*|omega_i| along the body's -z axis (up) and reacts with a yaw torque
+-delta*omega_i*|omega_i|. `QuadrotorParams` is the one source of every number; `quadrotor.xml`
holds the same values so that it can be opened on its own, and `build_model` writes the parameters
into it (a test proves that the file and the parameters agree).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from inertial_gym.models.frames import flip_vector
from inertial_gym.models.mjcf import vehicle_spec
from inertial_gym.models.rigid_body import RotorcraftParams, thrust_wrench

XML_PATH = Path(__file__).with_name("quadrotor.xml")
ROTOR_YAW_SIGNS = np.array([-1.0, 1.0, -1.0, 1.0])
"""Sign of each rotor's yaw reaction in the book's mixing matrix (§4.3, last row)."""


@dataclass(frozen=True)
class QuadrotorParams(RotorcraftParams):
    """Parameters of the book's quadrotor (§4.3; values of the course's Python skeletons).

    mass (kg), inertia_diag (kg m^2, body principal axes), gravity (m/s^2), beta: thrust factor
    (N s^2/rad^2), delta: drag factor (N m s^2/rad^2), arm: rotor-to-centre distance l (m),
    omega_max: largest rotor speed (rad/s), chosen so that the thrust-to-weight ratio is
    4*beta*omega_max^2/(m g) = 4.0 and the hover speed sits at the middle of [0, omega_max].
    """

    beta: float = 2.0
    delta: float = 1.0
    arm: float = 1.0
    omega_max: float = 7.0

    @property
    def rotor_positions(self) -> np.ndarray:
        """Rotor centres q_i in the book's body frame (4, 3), m."""
        ell = self.arm
        return np.array([[0, ell, 0], [-ell, 0, 0], [0, -ell, 0], [ell, 0, 0]], dtype=float)

    @property
    def mixing_matrix(self) -> np.ndarray:
        """The 4x4 matrix of §4.3: (tau0, tau1, tau2, tau3) = B (omega_i |omega_i|)_i."""
        b, bl, d = self.beta, self.beta * self.arm, self.delta
        return np.array(
            [
                [b, b, b, b],
                [-bl, 0.0, bl, 0.0],
                [0.0, -bl, 0.0, bl],
                [-d, d, -d, d],
            ]
        )

    @property
    def hover_speed(self) -> float:
        """Rotor speed (rad/s) at which the four rotors carry the weight: 4 beta w^2 = m g."""
        return float(np.sqrt(self.mass * self.gravity / (4.0 * self.beta)))


def rotor_wrench(omega: np.ndarray, params: QuadrotorParams) -> np.ndarray:
    """(tau0, tau1, tau2, tau3) of §4.3 for rotor speeds omega (..., 4): thrust N, torques N m."""
    omega = np.asarray(omega, dtype=float)
    return np.einsum("ij,...j->...i", params.mixing_matrix, omega * np.abs(omega))


def body_wrench(omega: np.ndarray, params: QuadrotorParams) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame resultant f_r = (0, 0, -tau0) and torque tau_r = (tau1, tau2, tau3), §4.3."""
    return thrust_wrench(rotor_wrench(omega, params))


def rotor_speeds_for(tau: np.ndarray, params: QuadrotorParams) -> np.ndarray:
    """Rotor speeds giving (tau0..tau3): invert the mixing matrix, then omega = sign*sqrt(|.|).

    The result is not clipped: callers apply their actuator limits.
    """
    sq = np.linalg.solve(params.mixing_matrix, np.asarray(tau, dtype=float)[..., None])[..., 0]
    return np.sign(sq) * np.sqrt(np.abs(sq))


def build_model(params: QuadrotorParams | None = None, xml_path: Path = XML_PATH) -> mujoco.MjModel:
    """Compile quadrotor.xml with the given parameters written into it (MjSpec).

    The MJCF is in MuJoCo's frames: body z up, rotors on top. The book's rotor i at q_i (body,
    z down) is the site at T q_i (see `frames`), its thrust pushes along the site's +z, and its
    yaw reaction -s_i*delta about the site's +z is the book's +s_i*delta about the body's z (down).
    Actuator controls are omega_i*|omega_i| (rad^2/s^2), so the gears carry beta and delta directly.
    """
    params = params or QuadrotorParams()
    spec = vehicle_spec(xml_path, params.mass, params.inertia_diag, params.gravity)
    for i, (q_book, sign) in enumerate(zip(params.rotor_positions, ROTOR_YAW_SIGNS, strict=True)):
        spec.site(f"rotor{i + 1}").pos = flip_vector(q_book).tolist()
        actuator = spec.actuator(f"rotor{i + 1}")
        actuator.gear = [0.0, 0.0, params.beta, 0.0, 0.0, -sign * params.delta]
        actuator.ctrlrange = [0.0, params.omega_max**2]
    hover = spec.key("hover")
    hover.ctrl = [params.hover_speed**2] * 4
    return spec.compile()
