"""`inertial_gym/RollingDisk-v0`: the rolling disk of ex. 20 riding a wanted circle."""

from __future__ import annotations

import functools
from typing import Any, ClassVar

import numba
import numpy as np

from inertial_gym.controllers.rolling_disk import RollingDiskBaseline
from inertial_gym.envs.base import InertialEnv, draw_uniform
from inertial_gym.envs.checks import check_number
from inertial_gym.envs.spec import VehicleSpec
from inertial_gym.envs.targets import TargetSample, TrajectoryTarget, compiled_target
from inertial_gym.envs.vector import InertialVectorEnv
from inertial_gym.models import rolling_disk as rolling_disk_model
from inertial_gym.models import so3
from inertial_gym.models.frames import (
    RigidState,
    unit_quat_matrix_components,
)
from inertial_gym.models.rolling_disk import (
    LEAN_ITERATIONS,
    RollingDiskParams,
    SteadyCircle,
    circle_centre,
    from_mujoco,
    rigid_state,
    steady_heading_rate,
)


@numba.njit(cache=True)
def _disk_euler(qpos):
    """`disk_angles` of one world: (2.2) of the free joint's rotation, MuJoCo's (ex. 20's)
    frames, the quaternion normalised first (as `frames.quat_to_matrix`)."""
    m = unit_quat_matrix_components(qpos[3], qpos[4], qpos[5], qpos[6])
    return so3.euler_components(m[0], m[3], m[6], m[7], m[8])


@numba.njit(cache=True)
def _fallen(qpos, radius, max_lean):
    """`RollingDiskEnv.crashed_state` of one world."""
    theta = _disk_euler(qpos)[1]
    lowest_rim_m = qpos[2] - radius * np.cos(theta)
    return (abs(theta) > max_lean) or (lowest_rim_m > 0.01)


@numba.njit(cache=True)
def _fallen_batch(qpos, radius, max_lean, out):
    for i in range(qpos.shape[0]):
        out[i] = _fallen(qpos[i], radius, max_lean)


@numba.njit(cache=True)
def _spun_target(qpos, row, out):
    """`RollingDiskEnv.target_rows_for_state` of one world (qpos (nq,), the target's row and
    out (TARGET_SIZE,), book frames): the row, its R (columns 9-17, row-major) replaced by the
    target's lean and heading (2.2) in ex. 20's frames (T R T, T = diag(1, -1, -1)) with the
    disk's own spin, R(φ, θ, ψ) (2.1) back to the book's frames."""
    flip = (1.0, -1.0, -1.0)
    out[:] = row
    spin = _disk_euler(qpos)[0]
    _, theta, psi = so3.euler_components(row[9], -row[12], -row[15], row[16], row[17])
    m = so3.euler_matrix_components(spin, theta, psi)
    for j in range(3):
        for k in range(3):
            out[9 + 3 * j + k] = m[3 * j + k] * (flip[j] * flip[k])


@numba.njit(cache=True)
def _spun_targets(qpos, rows, out):
    for i in range(qpos.shape[0]):
        _spun_target(qpos[i], rows[i], out[i])


@numba.njit(cache=True)
def _circle_poses(t, bounds, centre, psi0, psi_dot, phi_dot, theta, rho, radius, ps, Rs):
    """Targets riding steady circles (`compiled_target`'s K targets: argument [k] is target
    k's, its times t[bounds[k]:bounds[k + 1]]) into ps (n, 3) and Rs (n, 3, 3), the book's
    frames: the centre (`circle_centre`) at height r cos theta and R(phi' t, theta, psi0 +
    psi' t) (2.1) (`SteadyCircle.state`'s), flipped from ex. 20's frames (T = diag(1, -1,
    -1)), compiled: tables' 5n stencil points in one call."""
    flip = (1.0, -1.0, -1.0)
    for n in range(bounds.shape[0] - 1):
        height = radius[n] * np.cos(theta[n])
        for i in range(bounds[n], bounds[n + 1]):
            psi = psi0[n] + psi_dot[n] * t[i]
            c1, c2 = circle_centre(centre[n, 0], centre[n, 1], rho[n], psi)
            ps[i, 0], ps[i, 1], ps[i, 2] = c1, -c2, -height
            m = so3.euler_matrix_components(phi_dot[n] * t[i], theta[n], psi)
            for j in range(3):
                for k in range(3):
                    Rs[i, j, k] = m[3 * j + k] * (flip[j] * flip[k])


@numba.njit(cache=True)
def _random_start(side, speed, u, radius, gravity, x):
    """`_random_task`'s numbers from its draws `u` (`_TASK_BOUNDS`' order, the start's offsets
    after the first four), compiled: the steady circle (20.7) turning at side * speed / u[0]
    rad/s with the centre rolling at `speed` m/s, its (theta, phi', psi') returned
    (`rolling_disk_model.lean_for` and `heading_rate`), and the start state x (8,) on it at
    t = 0 (`steady_components`) moved by the draws' offsets."""
    turn = side * speed / u[0]
    phi_dot = speed / radius
    theta = rolling_disk_model.lean_for(turn, phi_dot, radius, gravity, LEAN_ITERATIONS)
    phi_dot = speed / radius + np.sin(theta) * turn  # (20.3): the centre's speed is speed
    theta = rolling_disk_model.lean_for(turn, phi_dot, radius, gravity, LEAN_ITERATIONS)
    psi_dot = rolling_disk_model.heading_rate(theta, phi_dot, 0.0, radius, gravity)
    on_circle = rolling_disk_model.steady_components(
        0.0, u[1], u[2], theta, phi_dot, psi_dot, u[3], radius
    )
    for k in range(8):
        x[k] = on_circle[k]
    x[0] += u[4]
    x[1] += u[5]
    x[2] = u[6]
    x[3] += u[7]
    x[4] += u[8]
    x[5] *= u[9]
    x[6] += u[10]
    x[7] += u[11]
    return theta, phi_dot, psi_dot


BOOK_START = np.array([2.0, 0.0, 0.0, 0.1, 0.0, 2.5, 0.0, 0.0])
"""Ex. 20.6's initial state (c1, c2, phi, theta, psi, phi', theta', psi')."""


class RollingDiskEnv(InertialEnv):
    r"""
    ## Description
    The rolling disk of L. Jaulin, *Mobile robotics: Inertial* (2024), ex. 20: a thin uniform
    disk (m = 5 kg, r = 1 m) rolling without sliding on a plane, with two torques a rolling
    robot could have: a drive torque about its axle and a steer torque about the vertical (a
    reaction wheel, say). It falls over unless it is steered into its lean, as a bicycle. The
    task is to roll along a wanted circle: the target is a point moving on it with the wanted
    heading and lean, a steady rolling motion of ex. 20.7. MuJoCo integrates the disk with RK4
    at 1 ms on a stiff, non-sliding contact; the env acts every `frame_skip` = 20 steps (50 Hz).

    Observations are in the book's chapter frames: world x north, y east, z **down**; body x
    along the axle (`inertial_gym.models.frames` maps MuJoCo's z-up frames, which are ex. 20's
    own frames, see `inertial_gym.models.rolling_disk`).

    ## Action Space
    `Box(-1, 1, (2,), float32)`, linear in the torques.
    {{bad_actions}}

    | Num | Action                                  | Min | Max | Full scale | XML actuator |
    |-----|-----------------------------------------|-----|-----|------------|--------------|
    | 0   | drive torque about the axle (body x)    | -1  | 1   | 10 N m     | drive        |
    | 1   | steer torque about the world's vertical | -1  | 1   | 20 N m     | steer        |

    A positive drive torque rolls the disk forward, along (sin ψ, −cos ψ) in ex. 20's world; a
    positive steer torque turns the heading ψ counter-clockwise seen from above.

    ## Observation Space
    {{observation_space}}

    p is the disk's centre. The spin angle is a symmetry of the disk, so R_d takes the disk's own
    spin φ with the target's lean and heading: the attitude error is the lean and heading error.

    ## Rewards
    {{reward}}
    The spin makes the rate term a constant ~0.06 on the task's circles.

    ## Starting State
    `scenario="default"`: a circle of radius 5-12 m (centre uniform in [−3, 3]² m), either way
    round, at a forward speed of 1.5-3 m/s, ridden by the target from a uniform heading; the
    disk starts near the target's start (±`start_offset_m` = 1 m per axis, ±0.3 rad heading,
    ±0.05 rad lean about the steady lean, spin ×0.8-1.2, ±0.1 rad/s lean and heading rates).
    `scenario="book"`: the disk starts in ex. 20.6's state (2, 0, 0, 0.1, 0, 2.5, 0, 0) and must
    settle on the 20.7 circle of the same lean (0.1 rad) and spin (2.5 rad/s), heading rate
    0.264 rad/s (radius 9.35 m), placed `book_offset_m` = 2 m to the disk's left: the target
    starts 2 m from the disk with the disk's heading.
    """

    params_class = RollingDiskParams
    model_module = rolling_disk_model
    baseline_class = RollingDiskBaseline
    hyperparams: ClassVar[dict[str, dict[str, Any]]] = {
        "ppo": {
            # an env step is 20 MuJoCo steps: 2,200 steps/s with both cores to itself (15 min),
            # about 1,000 with one core of two. 1M steps gave 0 %; a 3M run passed 90 % at 1.8M
            # (results/README.md)
            "n_timesteps": 2e6,
            # the rolling disk's residual runs moved it off its baseline (70 % success, 0.21 m,
            # with log σ = -1.5 or -3) until the critic learnt first: 300k steps with the
            # actor frozen
            "residual": {
                "n_timesteps": 6e5,
                "policy_kwargs": {"net_arch": [64, 64], "log_std_init": -3.0},
                "critic_warmup": 3e5,
            },
        },
    }
    perturbation_magnitudes: ClassVar[dict[str, dict[str, Any]]] = {
        "flow": {"push": {"force": 2.0, "torque": 0.0, "rate": 0.2, "duration": 0.2}},
        "lag": {"actuator_lag": 0.05},
    }
    """Pushes of 2 N for 0.2 s, one every 5 s on average, and 50 ms motors."""
    actuator_gain_doc = "the drive and steering torques and their limits"
    default_start_offset_m = 1.0
    crash_doc = (
        'the disk falls (`info["crashed"]`: lean beyond `max_lean_rad` = 1 rad, or the rim '
        "leaves the floor by more than 1 cm)"
    )
    defaults: ClassVar[dict[str, Any]] = {"frame_skip": 20, "success_position_m": 0.25}

    def __init__(
        self,
        params: RollingDiskParams | None = None,
        book_offset_m: float = 2.0,
        max_lean_rad: float = 1.0,
        **kwargs: Any,
    ) -> None:
        self.book_offset_m = check_number("book_offset_m", book_offset_m, inclusive=True)
        self.max_lean_rad = check_number("max_lean_rad", max_lean_rad)
        own = {"book_offset_m": book_offset_m, "max_lean_rad": max_lean_rad}
        super().__init__(params, own, **kwargs)

    def disk_state(self) -> np.ndarray:
        """The state x of ex. 20 (c1, c2, phi, theta, psi, rates), ex. 20's frames (z up)."""
        return from_mujoco(self.data.qpos[:7], self.data.qvel[:6])

    def action_to_ctrl(self, action: np.ndarray) -> np.ndarray:
        return action * self._torque_scale

    @functools.cached_property
    def _torque_scale(self) -> np.ndarray:
        """The full-scale torques (N m), drive and steer (the nominal params: fixed)."""
        return np.array([self.params.drive_torque_max, self.params.steer_torque_max])

    rest_trim_atol = 1e-5
    """The baseline commands 0 on its circles only as well as its target's rates, taken by the
    tracks' 5-point stencils, allow: up to 1.8e-6 over 400 episodes."""

    def rest_trim(self, samples: TargetSample) -> tuple[np.ndarray, np.ndarray] | None:
        """Zero torques on every target: each is a steady circle of ex. 20.7 (both scenarios),
        a motion the free disk keeps (`SteadyCircle`: theta'' = 0 by (20.7), phi'' = psi'' = 0
        when theta' = 0), so the baseline's command on it is no torque (its numerical value
        is within `rest_trim_atol` of 0)."""
        return np.ones(len(samples.p), dtype=bool), np.zeros(2)

    def crashed_state(
        self, qpos: np.ndarray, qvel: np.ndarray, sensordata: np.ndarray
    ) -> np.ndarray:
        """Fallen: leaning beyond max_lean_rad, or the rim more than 1 cm above the floor (the
        disk hops or lies on its side). Rolling contact with the floor is the normal state.
        One world (a bool) or a batch ((n,) bools), compiled (`_fallen`)."""
        radius, lean = self.params.radius, self.max_lean_rad
        if qpos.ndim == 1:
            return _fallen(qpos, radius, lean)
        fallen = np.empty(len(qpos), dtype=np.bool_)
        _fallen_batch(np.ascontiguousarray(qpos), radius, lean, fallen)
        return fallen

    def target_rows_for_state(
        self, rows: np.ndarray, qpos: np.ndarray, qvel: np.ndarray
    ) -> np.ndarray:
        """R_d takes the disk's own spin (a symmetry of the disk); one world's row or a batch's
        rows, compiled (`_spun_target`)."""
        out = np.empty(rows.shape)
        if qpos.ndim == 1:
            _spun_target(qpos, rows, out)
        else:  # C-contiguous batches: one compiled signature
            _spun_targets(np.ascontiguousarray(qpos), np.ascontiguousarray(rows), out)
        return out

    def _target_for(self, circle: SteadyCircle) -> TrajectoryTarget:
        """The target riding `circle`, in the book's chapter frames; kept as `_target_circle`."""
        p = self.params
        self._target_circle = circle

        return compiled_target(
            _circle_poses, circle.centre, circle.psi0, circle.psi_dot, circle.phi_dot,
            circle.theta, circle.rho(p), p.radius,
        )  # fmt: skip

    def _sample_task(self, scenario: str) -> tuple[RigidState, Any]:
        p = self.params
        if scenario == "book":
            theta, phi_dot = BOOK_START[3], BOOK_START[5]
            psi_dot = steady_heading_rate(theta, phi_dot, p)
            # The 20.7 circle through the point book_offset_m to the left of the start
            # (left of the forward direction (sin psi, -cos psi) at psi = 0 is +x).
            circle = SteadyCircle((0.0, 0.0), theta, phi_dot, psi_dot)
            start_on_circle = circle.state(0.0, p)[:2]
            shift = BOOK_START[:2] + np.array([self.book_offset_m, 0.0]) - start_on_circle
            circle = SteadyCircle(tuple(shift), theta, phi_dot, psi_dot)
            return rigid_state(BOOK_START, p), self._target_for(circle)
        return self._random_task()

    def _random_task(self) -> tuple[RigidState, Any]:
        p, rng = self.params, self.np_random
        speed = rng.uniform(1.5, 3.0)
        # either way round: rng.choice([-1.0, 1.0])'s draw (its integers(0, 2)), at a quarter
        # of its cost; then the rest of the draws in one call (`draw_uniform`), in this order:
        # the turn's radius, the circle's centre and start heading, the start's offsets
        side = (-1.0, 1.0)[rng.integers(0, 2)]
        offset = (-self.start_offset_m, self.start_offset_m)
        u = draw_uniform(rng, _TASK_BOUNDS[:4] + (offset, offset) + _TASK_BOUNDS[4:])
        x = np.empty(8)
        theta, phi_dot, psi_dot = _random_start(side, speed, u, p.radius, p.gravity, x)
        circle = SteadyCircle((u[1], u[2]), theta, phi_dot, psi_dot, u[3])
        return rigid_state(x, p), self._target_for(circle)


_TASK_BOUNDS = (
    (5.0, 12.0), (-3.0, 3.0), (-3.0, 3.0), (-np.pi, np.pi),  # turn radius (m), centre, psi0
    (-np.pi, np.pi), (-0.05, 0.05), (-0.3, 0.3), (0.8, 1.2), (-0.1, 0.1), (-0.1, 0.1),
)  # fmt: skip
"""`_random_task`'s uniform draws after the speed and the side, the start's two offsets
(`start_offset_m`) left out after the first four: the turn's radius (speed / rate), the
circle's centre and heading at t = 0, then the start's spin angle, its lean's and heading's
offsets, its spin rate's factor and its lean and heading rates' offsets."""


class RollingDiskVectorEnv(InertialVectorEnv):
    """N `RollingDiskEnv` worlds stepped as arrays (see `inertial_gym.envs.vector`), the
    ``vector_entry_point`` of ``inertial_gym/RollingDisk-v0``."""

    env_class = RollingDiskEnv


VEHICLE = VehicleSpec(RollingDiskEnv, RollingDiskVectorEnv)
