"""The hexarotor of ex. 26: parameters, wrench matrix (4.3), MJCF loading.

Book frames (z down). Rotor i = 1..6 sits at q(i) and pushes with a force f_i (N, either sign:
reversible propellers) along the unit vector d(i), both in the body frame and taken from the
exercise's table (positions scaled by `arm`). By (4.3) rotor i adds d(i)·f_i to the resultant f_r
and q(i) ∧ d(i)·f_i to the torque τ_r, so (f_r, τ_r) = W·f with the 6×6 `wrench_matrix` W.
W is invertible: the hexarotor is fully actuated, and the state equations of ex. 26.1 are (4.2)
with that f_r and τ_r. `HexarotorParams` is the one source of every number; `hexarotor.xml` holds
the same values so that it can be opened on its own, and `build_model` writes the parameters
into it (a test proves that the file and the parameters agree).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import mujoco
import numpy as np

from inertial_gym.models.frames import flip_vector
from inertial_gym.models.mjcf import vehicle_spec
from inertial_gym.models.rigid_body import RotorcraftParams

XML_PATH = Path(__file__).with_name("hexarotor.xml")
N_ROTORS = 6
# Ex. 26, table: q(i) for arm = 1 (m) and d(i), rows i = 1..6, book body frame (x fwd, y right,
# z down).
ROTOR_POSITIONS_UNIT = np.array(
    [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.0, 0.0],
     [0.0, 0.5, 0.0]]
)  # fmt: skip
ROTOR_DIRECTIONS = np.array(
    [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0],
     [0.0, 1.0, 0.0]]
)  # fmt: skip


@dataclass(frozen=True)
class HexarotorParams(RotorcraftParams):
    """Parameters of the book's hexarotor (ex. 26; course values m, I, arm).

    mass (kg), inertia_diag (kg m^2, body principal axes), gravity (m/s^2), arm: scale of the
    table's rotor positions q(i) (m), f_max: largest rotor force |f_i| (N), either sign.

    f_max = 200 N (about 2.04 m g) is ours. Three needs set it: (a) the weight must be carried in
    any attitude, and along the body's y axis only rotor 6 pushes (row f_y of W), so f_max >
    m g = 98.1 N; (b) tracking the platform of ex. 26.3 exactly (p_d, R_d = Exp(sin t, cos 2t, t),
    |ω_r| up to 2.3 rad/s, |ω̇_r| up to 3.7 rad/s²) asks for up to 134 N (rotor 5, which carries
    the x force and balances rotor 1's yaw torque); (c) the rest, 66 N (0.67 g), is left for the
    feedback that brings the vehicle onto the platform. In hover rotors 2 and 4 carry m g / 2
    each, 25 % of f_max.
    """

    arm: float = 1.0
    f_max: float = 200.0

    @property
    def rotor_positions(self) -> np.ndarray:
        """Rotor centres q(i) in the book's body frame (6, 3), m (ex. 26 table times arm)."""
        return self.arm * ROTOR_POSITIONS_UNIT

    @property
    def rotor_directions(self) -> np.ndarray:
        """Unit force directions d(i) in the book's body frame (6, 3) (ex. 26 table)."""
        return ROTOR_DIRECTIONS.copy()

    @cached_property
    def wrench_matrix(self) -> np.ndarray:
        """W (6, 6) with (f_r, τ_r) = W·f: column i is (d(i), q(i) ∧ d(i)), eq. (4.3); computed
        once (read-only)."""
        d = self.rotor_directions
        W = np.vstack([d.T, np.cross(self.rotor_positions, d).T])
        W.flags.writeable = False
        return W

    @cached_property
    def wrench_inverse(self) -> np.ndarray:
        """W⁻¹ (6, 6), computed once (read-only): `forces_for` multiplies by it, a fifth of a
        solve's cost on one wrench (cond(W) ~ 3: the same digits)."""
        inverse = np.linalg.inv(self.wrench_matrix)
        inverse.flags.writeable = False
        return inverse

    @property
    def hover_forces(self) -> np.ndarray:
        """Rotor forces (6,) in N that hold the level body still: f_r = (0, 0, -m g), τ_r = 0.

        Rotors 2 and 4 each carry -m g / 2 (upwards, d = (0, 0, 1) points down); rotor 3 would
        tilt the body (its torque about x has no counterpart) and stays at 0, as do 1, 5 and 6.
        """
        return forces_for(np.array([0.0, 0.0, -self.mass * self.gravity]), np.zeros(3), self)


def body_wrench(forces: np.ndarray, params: HexarotorParams) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame resultant f_r (N) and torque τ_r (N m) of rotor forces (..., 6) in N, (4.3)."""
    wrench = np.einsum("ij,...j->...i", params.wrench_matrix, np.asarray(forces, dtype=float))
    return wrench[..., :3], wrench[..., 3:]


def forces_for(f_r: np.ndarray, tau_r: np.ndarray, params: HexarotorParams) -> np.ndarray:
    """Rotor forces (..., 6) in N giving the body-frame f_r (N) and τ_r (N m): W⁻¹·(f_r, τ_r).

    The inverse of `body_wrench`. The result is not clipped: callers apply the actuator limits.
    """
    wrench = np.concatenate(np.broadcast_arrays(f_r, tau_r), axis=-1)
    return np.einsum("ij,...j->...i", params.wrench_inverse, wrench)


def build_model(params: HexarotorParams | None = None, xml_path: Path = XML_PATH) -> mujoco.MjModel:
    """Compile hexarotor.xml with the given parameters written into it (MjSpec).

    The MJCF is in MuJoCo's frames (z up). The book's rotor i at q(i) pushing along d(i) (body,
    z down) is the site at T·q(i) whose z axis is T·d(i) (see `frames`); its actuator is a motor
    with gear (0, 0, 1, 0, 0, 0), so ctrl = f_i (N) is a force along that axis applied at the
    site, and MuJoCo adds its moment q(i) ∧ d(i)·f_i itself.
    """
    params = params or HexarotorParams()
    spec = vehicle_spec(xml_path, params.mass, params.inertia_diag, params.gravity)
    positions, directions = params.rotor_positions, params.rotor_directions
    for i in range(N_ROTORS):
        site = spec.site(f"rotor{i + 1}")
        site.pos = flip_vector(positions[i]).tolist()
        site.alt.type = mujoco.mjtOrientation.mjORIENTATION_ZAXIS
        site.alt.zaxis = flip_vector(directions[i]).tolist()
        actuator = spec.actuator(f"rotor{i + 1}")
        actuator.gear = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
        actuator.ctrlrange = [-params.f_max, params.f_max]
    spec.key("hover").ctrl = params.hover_forces.tolist()
    return spec.compile()
