"""The helicopter of ex. 25 ("Helicopter looping"): parameters, input matrix, MJCF loading.

Book frames (z down). The main rotor turns at omega1 and the tail rotor, at l behind the centre of
mass, at omega2; the inputs u = (u1, u2, u3, u4) are blade-pitch commands (collective, roll
cyclic, pitch cyclic, tail collective). Ex. 25 gives the wrench as a linear map of u,

    (tau0, tau1, tau2, tau3) = M u,   f_r = (0, 0, -tau0),   tau_r = (tau1, tau2, tau3),

with the main rotor's drag -delta1 omega1^2 u1 in the yaw row, which the tail rotor cancels.
`HelicopterParams` is the one source of every number; `helicopter.xml` holds the same values so
that it can be opened on its own, and `build_model` writes the parameters into it (a test proves
that the file and the parameters agree).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from inertial_gym.models.mjcf import vehicle_spec
from inertial_gym.models.rigid_body import RotorcraftParams, thrust_wrench

XML_PATH = Path(__file__).with_name("helicopter.xml")
ACTUATORS = ("collective", "roll_cyclic", "pitch_cyclic", "tail_rotor")
"""MJCF actuator names of u1..u4."""


@dataclass(frozen=True)
class HelicopterParams(RotorcraftParams):
    """Parameters of ex. 25 (SI units, book frames).

    mass (kg), inertia_diag (kg m^2, body principal axes), gravity (m/s^2), tail_arm: l, distance
    from the centre of mass to the tail rotor (m); omega1, omega2: main and tail rotor speeds
    (rad/s); beta1: main-rotor thrust factor (N s^2/rad^2 per unit u1); beta2, beta3: roll and
    pitch cyclic factors (N m s^2/rad^2 per unit u2, u3); beta4: tail-rotor thrust factor
    (N s^2/rad^2 per unit u4); delta1: main-rotor drag factor (N m s^2/rad^2 per unit u1).

    u_low, u_high: input limits (ours; the book gives none). u1 in [0, 2]: thrust up to
    2 beta1 omega1^2 = 400 N, 4.1 times the weight, with hover at u1 = 0.49; a 10 m loop at
    13 m/s needs 2.7 g at its bottom (u1 = 1.41) plus the feedback's margin. u2, u3 in [-5, 5]:
    100 N m, i.e. 10 rad/s^2 in roll and 5 rad/s^2 in pitch; that loop needs up to 3.7 rad/s^2
    in pitch near its top, where the thrust direction turns fastest (3.1 rad/s, against
    0.8 rad/s at the bottom), the env's random loops up to 4.1. u4 in [-3, 1]: cancels the main
    rotor's drag up to u1 = 2 (u4 = -u1) with +-40 N m (2 rad/s^2 in yaw) to spare.
    """

    inertia_diag: tuple[float, float, float] = (10.0, 20.0, 20.0)
    tail_arm: float = 2.0
    omega1: float = 100.0
    omega2: float = 100.0
    beta1: float = 0.02
    beta2: float = 0.002
    beta3: float = 0.002
    beta4: float = 0.002
    delta1: float = 0.004
    u_low: tuple[float, float, float, float] = (0.0, -5.0, -5.0, -3.0)
    u_high: tuple[float, float, float, float] = (2.0, 5.0, 5.0, 1.0)

    @property
    def input_matrix(self) -> np.ndarray:
        """The 4x4 matrix M of ex. 25: (tau0, tau1, tau2, tau3) = M (u1, u2, u3, u4)."""
        w1, w2 = self.omega1**2, self.omega2**2
        return np.array(
            [
                [self.beta1 * w1, 0.0, 0.0, 0.0],
                [0.0, self.beta2 * w1, 0.0, 0.0],
                [0.0, 0.0, self.beta3 * w1, 0.0],
                [-self.delta1 * w1, 0.0, 0.0, -self.beta4 * self.tail_arm * w2],
            ]
        )

    @property
    def hover_inputs(self) -> np.ndarray:
        """u with thrust tau0 = m g and no torque (u4 cancels the main rotor's drag)."""
        return inputs_for(np.array([self.mass * self.gravity, 0.0, 0.0, 0.0]), self)


def wrench(u: np.ndarray, params: HelicopterParams) -> np.ndarray:
    """(tau0, tau1, tau2, tau3) = M u of ex. 25 for inputs u (..., 4): thrust N, torques N m."""
    return np.einsum("ij,...j->...i", params.input_matrix, np.asarray(u, dtype=float))


def body_wrench(u: np.ndarray, params: HelicopterParams) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame resultant f_r = (0, 0, -tau0) (N) and torque tau_r = (tau1, tau2, tau3) (N m)."""
    return thrust_wrench(wrench(u, params))


def inputs_for(tau: np.ndarray, params: HelicopterParams) -> np.ndarray:
    """Inputs u (..., 4) giving (tau0, tau1, tau2, tau3): M^-1 tau, not clipped to the limits."""
    tau = np.asarray(tau, dtype=float)
    return np.linalg.solve(params.input_matrix, tau[..., None])[..., 0]


def actuator_gears(params: HelicopterParams) -> np.ndarray:
    """MJCF gears (4, 6) of u1..u4 on sites aligned with the body (MuJoCo body frame, z up).

    The book's body frame is MuJoCo's mapped by T = diag(1, -1, -1) (`frames`): the thrust
    beta1 omega1^2 u1 along the book's -z is along MuJoCo's +z; a book torque tau about (x, y, z)
    is T tau = (tau_x, -tau_y, -tau_z) in MuJoCo. So u1's drag -delta1 omega1^2 u1 about the
    book's z is +delta1 omega1^2 u1 about MuJoCo's z, u3's pitch torque flips sign, and the tail
    rotor's -beta4 l omega2^2 u4 about the book's z is +beta4 l omega2^2 u4 about MuJoCo's z.
    """
    M = params.input_matrix
    gears = np.zeros((4, 6))
    gears[0, 2] = M[0, 0]  # thrust along +z (up)
    gears[0, 5] = -M[3, 0]  # main-rotor drag about +z
    gears[1, 3] = M[1, 1]  # roll about x (T keeps x)
    gears[2, 4] = -M[2, 2]  # pitch about the book's y = MuJoCo's -y
    gears[3, 5] = -M[3, 3]  # tail rotor: a pure yaw torque (the book's model has no side force)
    return gears


def build_model(
    params: HelicopterParams | None = None, xml_path: Path = XML_PATH
) -> mujoco.MjModel:
    """Compile helicopter.xml with the given parameters written into it (MjSpec).

    The MJCF is in MuJoCo's frames (body z up, main rotor on top). Each input u_i is the ctrl of
    a `motor` on a site aligned with the body, whose gear is column i of the input matrix mapped
    by T (see `actuator_gears`); the main rotor's site lies on the body's z axis, so its thrust
    passes through the centre of mass as in ex. 25, and torque gears do not depend on the site.
    """
    params = params or HelicopterParams()
    spec = vehicle_spec(xml_path, params.mass, params.inertia_diag, params.gravity)
    for name, gear, low, high in zip(
        ACTUATORS, actuator_gears(params), params.u_low, params.u_high, strict=True
    ):
        actuator = spec.actuator(name)
        actuator.gear = gear.tolist()
        actuator.ctrlrange = [low, high]
    spec.site("tail_rotor").pos = [-params.tail_arm, 0.0, 0.0]  # book (-l, 0, 0), mapped by T
    spec.key("hover").ctrl = params.hover_inputs.tolist()
    return spec.compile()
