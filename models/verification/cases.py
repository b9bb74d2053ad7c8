"""The agreement cases: per vehicle, its compiled model, the book-frame body wrench of a
control, its rigid-body parameters, a random control sampler and a start state.

Part of `inertial_gym.models.verification` (see its docstring).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from inertial_gym.models import (
    helicopter,
    hexarotor,
    parallelepiped,
    quadrotor,
    rigid_body,
)
from inertial_gym.models.frames import (
    RigidState,
    flip_rotation,
    flip_vector,
    quat_to_matrix,
)
from inertial_gym.models.rigid_body import RigidBodyParams
from inertial_gym.models.verification.reference import ControlWrench


@dataclass(frozen=True)
class AgreementCase:
    """Everything the checks need about one vehicle.

    model: the compiled MJCF (never modified: the functions work on copies); wrench_fn: see
    `ControlWrench`; params: mass, inertia and gravity of (4.2); sample_controls(rng, n): n random
    control vectors (n, nu) to hold one after the other; start: book-frame start state of the
    random runs; body: the free body; imu_site: the site carrying the gyro and accelerometer;
    gyro / accelerometer: sensor names; hover_key: a keyframe that is an equilibrium (or None).
    """

    name: str
    model: mujoco.MjModel
    wrench_fn: ControlWrench
    params: RigidBodyParams
    sample_controls: Callable[[np.random.Generator, int], np.ndarray]
    start: RigidState
    body: str = "vehicle"
    imu_site: str = "imu"
    gyro: str = "gyro"
    accelerometer: str = "accelerometer"
    hover_key: str | None = "hover"


def quadrotor_case(
    params: quadrotor.QuadrotorParams | None = None,
    altitude_m: float = 500.0,
    speed_band: tuple[float, float] = (0.6, 1.4),
) -> AgreementCase:
    """The quadrotor of §4.3 with held random rotor speeds ω_i ∈ speed_band·ω_hover (rad/s).

    ctrl = ω|ω| (rad²/s², see `quadrotor.build_model`). With the default band the vehicle tumbles
    moderately (|ω_r| ≤ 1.3 rad/s over 10 s for seeds 0-5, turning by up to ~π) and, its thrust
    pointing anywhere, sinks by up to ~350 m in 10 s (seeds 0-5), so it starts 500 m up, above the
    floor plane for the whole run; the runs also disable contacts (`prepare_model`).
    """
    params = params or quadrotor.QuadrotorParams()
    w_hover = params.hover_speed
    lo, hi = speed_band[0] * w_hover, speed_band[1] * w_hover

    def wrench_fn(ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ctrl = np.asarray(ctrl, dtype=float)
        omega = np.sign(ctrl) * np.sqrt(np.abs(ctrl))  # invert ctrl = ω|ω|
        return quadrotor.body_wrench(omega, params)  # §4.3 mixing matrix, f_r = (0, 0, -τ0)

    def sample_controls(rng: np.random.Generator, n: int) -> np.ndarray:
        return random_controls(rng, n, np.full(4, lo), np.full(4, hi), lambda w: w * np.abs(w))

    return AgreementCase(
        name="quadrotor",
        model=quadrotor.build_model(params),
        wrench_fn=wrench_fn,
        params=params.rigid,
        sample_controls=sample_controls,
        start=rigid_body.level_state(altitude_m),
    )


def hexarotor_case(
    params: hexarotor.HexarotorParams | None = None,
    altitude_m: float = 500.0,
    force_spread_N: float = 15.0,
) -> AgreementCase:
    """The hexarotor of ex. 26 with held random rotor forces f_i ∈ f_hover,i ± force_spread_N (N).

    ctrl = f_i (N, see `hexarotor.build_model`), wrench by (4.3). With the default spread the
    torques reach ±15 N m (I = 10-20 kg m²), so the body tumbles moderately (|ω_r| ≤ 0.92 rad/s
    over 10 s, seeds 0-5) while the thrust keeps roughly the weight but points anywhere; it falls
    by up to ~300 m in 10 s (seeds 0-5), so it starts 500 m up; the runs disable contacts.
    """
    params = params or hexarotor.HexarotorParams()
    hover = params.hover_forces

    def wrench_fn(ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return hexarotor.body_wrench(ctrl, params)  # (4.3): (f_r, τ_r) = W·f

    def sample_controls(rng: np.random.Generator, n: int) -> np.ndarray:
        return random_controls(rng, n, hover - force_spread_N, hover + force_spread_N)

    return AgreementCase(
        name="hexarotor",
        model=hexarotor.build_model(params),
        wrench_fn=wrench_fn,
        params=params.rigid,
        sample_controls=sample_controls,
        start=rigid_body.level_state(altitude_m),
    )


def parallelepiped_case(torque_band: float = 0.3) -> AgreementCase:
    """Ex. 16's box with held random reaction torques in ±torque_band·torque_max per axis.

    No gravity and no force: the box stays where it starts while tumbling (|ω_r| up to a few
    rad/s in 10 s); there is no hover keyframe.
    """
    params = parallelepiped.ParallelepipedParams()

    def sample_controls(rng: np.random.Generator, n: int) -> np.ndarray:
        return random_controls(rng, n, np.full(3, -torque_band), np.full(3, torque_band))

    return AgreementCase(
        name="parallelepiped",
        model=parallelepiped.build_model(params),
        wrench_fn=lambda u: parallelepiped.body_wrench(u, params),
        params=params.rigid,
        sample_controls=sample_controls,
        start=parallelepiped.flip_state(),
        hover_key=None,
    )


def helicopter_case(
    params: helicopter.HelicopterParams | None = None,
    altitude_m: float = 500.0,
    cyclic_band: float = 2.0,
) -> AgreementCase:
    """The helicopter of ex. 25 with held random inputs u (ctrl = u, see `helicopter.build_model`).

    u1 ∈ [0.6, 1.4]·u1_hover (thrust 59-137 N), u2, u3 ∈ ±cyclic_band (±40 N m by default) and
    u4 ∈ u4_hover ± 0.5 (the yaw torque −40·(u1 + u4) N m then spans about ±28 N m). The body
    tumbles moderately (|ω_r| ≤ 1.74 rad/s over 10 s for seeds 0-5, turning by up to ~π) while
    its thrust points anywhere, so it falls by up to ~390 m in 10 s (seeds 0-5): it starts 500 m
    up; the runs disable contacts.
    """
    params = params or helicopter.HelicopterParams()
    u1, _, _, u4 = params.hover_inputs
    low = np.array([0.6 * u1, -cyclic_band, -cyclic_band, u4 - 0.5])
    high = np.array([1.4 * u1, cyclic_band, cyclic_band, u4 + 0.5])

    def sample_controls(rng: np.random.Generator, n: int) -> np.ndarray:
        return random_controls(rng, n, low, high)

    return AgreementCase(
        name="helicopter",
        model=helicopter.build_model(params),
        wrench_fn=lambda u: helicopter.body_wrench(u, params),  # ex. 25's input matrix
        params=params.rigid,
        sample_controls=sample_controls,
        start=rigid_body.level_state(altitude_m),
    )


def random_controls(
    rng: np.random.Generator,
    n_steps: int,
    ctrl_low: np.ndarray,
    ctrl_high: np.ndarray,
    transform: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """n_steps control vectors (n_steps, nu), uniform in [ctrl_low, ctrl_high] per component.

    With `transform`, the uniform draws are a physical input (e.g. rotor speeds, rad/s) mapped to
    MuJoCo's ctrl by it (e.g. ω ↦ ω|ω|).
    """
    low = np.asarray(ctrl_low, dtype=float)
    high = np.asarray(ctrl_high, dtype=float)
    u = rng.uniform(low, high, size=(n_steps, *low.shape))
    return transform(u) if transform is not None else u


def model_consistency(
    model: mujoco.MjModel, params: RigidBodyParams, body: str = "vehicle"
) -> dict:
    """Largest differences between the MJCF body and `params` (0 when they agree).

    mass (kg); inertia (kg m²: the body's inertia in its own frame, rebuilt from MuJoCo's principal
    moments and principal frame, then mapped to the book's body frame); com (m: the centre of mass
    must be the body origin, as (4.2) assumes); gravity (m/s²: MuJoCo's gravity vs the book's g).
    """
    bid = model.body(body).id
    Q = quat_to_matrix(model.body_iquat[bid])
    inertia_mj = Q @ np.diag(model.body_inertia[bid]) @ Q.T
    return {
        "mass": abs(float(model.body_mass[bid]) - params.mass),
        "inertia": float(np.max(np.abs(flip_rotation(inertia_mj) - params.inertia))),
        "com": float(np.max(np.abs(model.body_ipos[bid]))),
        "gravity": float(np.max(np.abs(flip_vector(model.opt.gravity) - params.g_world))),
    }
