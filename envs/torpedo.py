"""`inertial_gym/Torpedo-v0`: the torpedo AUV of ex. 23 following a leader along a path."""

from __future__ import annotations

import functools
from typing import Any, ClassVar

import mujoco
import numba
import numpy as np

from inertial_gym.controllers.torpedo import TorpedoBaseline
from inertial_gym.envs.base import MISMATCH_KEYS, InertialEnv, draw_uniform
from inertial_gym.envs.physics import CTRL, XFRC_APPLIED
from inertial_gym.envs.spec import VehicleSpec
from inertial_gym.envs.targets import TrajectoryTarget, compiled_target
from inertial_gym.envs.vector import InertialVectorEnv
from inertial_gym.models import so3
from inertial_gym.models import torpedo as torpedo_model
from inertial_gym.models.frames import RigidState
from inertial_gym.models.torpedo import TorpedoParams, hull_gains, step_mujoco, substep_rows


@numba.njit(cache=True)
def _arc_poses(t, bounds, start, heading, speed, yaw_rate, ps, Rs):
    """`arc_leader`'s poses (`compiled_target`'s K leaders: argument [k] is leader k's, its
    times t[bounds[k]:bounds[k + 1]]) into ps (n, 3) and Rs (n, 3, 3): ψ = heading + yaw_rate
    t; p = start + v t (cos ψ0, sin ψ0, 0) on a line (yaw_rate 0), else start + r (sin ψ - sin
    ψ0, cos ψ0 - cos ψ, 0) with r = v / yaw_rate; R = R_euler(0, 0, ψ) (2.1). Compiled: tables'
    stencil points in one call."""
    for n in range(bounds.shape[0] - 1):
        p0, psi0, v, rate = start[n], heading[n], speed[n], yaw_rate[n]
        for i in range(bounds[n], bounds[n + 1]):
            psi = psi0 + rate * t[i]
            if rate == 0.0:
                d = v * t[i]
                ps[i, 0] = p0[0] + d * np.cos(psi0)
                ps[i, 1] = p0[1] + d * np.sin(psi0)
                ps[i, 2] = p0[2] + d * 0.0
            else:
                r = v / rate
                ps[i, 0] = p0[0] + r * (np.sin(psi) - np.sin(psi0))
                ps[i, 1] = p0[1] + r * (np.cos(psi0) - np.cos(psi))
                ps[i, 2] = p0[2] + r * 0.0
            m = so3.euler_matrix_components(0.0, 0.0, psi)
            for j in range(3):
                for k in range(3):
                    Rs[i, j, k] = m[3 * j + k]


def arc_leader(
    start_m: np.ndarray, heading_rad: float, speed_mps: float, yaw_rate_rps: float
) -> TrajectoryTarget:
    """A level leader from start_m (book frame) at heading_rad, speed_mps and a constant yaw
    rate (rad/s; < 0 turns left, the book's z points down); its attitude is the path's tangent
    frame R_euler(0, 0, ψ(t)). A zero yaw rate is a straight line. Compiled (`_arc_poses`)."""
    return compiled_target(_arc_poses, start_m, heading_rad, speed_mps, yaw_rate_rps)


class TorpedoEnv(InertialEnv):
    r"""
    ## Description
    The torpedo AUV "Riptide" of L. Jaulin, *Mobile robotics: Inertial* (2024), ex. 23: a
    neutrally buoyant cylinder (radius 1 m, length 10 m, as the course draws it) with one
    propeller (u0) and three stern fins spaced 2π/3 around its axis (u1, u2, u3). With the
    course's coefficients p1 = p2 = p3 = p4 = 1 it follows the dynamic model (23.2),
    v̇ = u0|u0| − v|v| and ω_r = v|v|·B·sin(u1:3), up to a 0.25 s lag in ω_r and a small side
    slip (`inertial_gym.models.torpedo`). The task is to follow a leader (the target pose)
    moving along a level path: reach it and then stay on it, with its heading. MuJoCo integrates
    the rigid body with RK4 at 0.01 s (the book's dt) and the hydrodynamic forces are refreshed
    every step; the env acts every `frame_skip` = 5 steps (20 Hz).

    All observations are in the book's frames: world x north, y east, z **down** (depth = z;
    the surface is z = 0, the seabed z = 16 m); body x forward, y right, z down.

    ## Action Space
    `Box(-1, 1, (4,), float32)`, scaled linearly to the inputs of (23.2).
    {{bad_actions}}

    | Num | Action                      | Min | Max | Input (23.2)               | XML actuator |
    |-----|-----------------------------|-----|-----|----------------------------|--------------|
    | 0   | propeller                   | -1  | 1   | u0 = 2·a0 ∈ [−2, 2]        | propeller    |
    | 1   | fin 1 (top)                 | -1  | 1   | u1 = 0.35·a1 rad           | fin1         |
    | 2   | fin 2 (lower right)         | -1  | 1   | u2 = 0.35·a2 rad           | fin2         |
    | 3   | fin 3 (lower left)          | -1  | 1   | u3 = 0.35·a3 rad           | fin3         |

    u0 = 1 holds 1 m/s, u0 = 2 the top speed of 2 m/s.
    A positive deflection turns a fin about its outward radial axis; u1 > 0 turns the nose right
    and rolls the vehicle left (models/torpedo.py derives B).

    ## Observation Space
    {{observation_space}}

    The target attitude R_d is the path's level tangent frame.

    ## Rewards
    {{reward}}

    ## Starting State
    `scenario="default"`: the leader starts 8 m deep ± 3 m at a random heading, speed uniform in
    [0.8, 1.2] m/s and yaw rate uniform in [−0.05, 0.05] rad/s (straight lines to wide arcs); the
    vehicle starts 2-6 m behind it, up to `start_offset_m` (4 m) to the side and ±2 m in depth,
    its heading within ±0.5 rad of the leader's, roll and pitch within ±0.1 rad, at a forward
    speed of 0.3-1.2 m/s. `scenario="book"` (fig. 5.6): the leader turns left at 1 m/s on a
    circle of radius 10 m, 5 m deep, from (0, 0, 5) heading north; the vehicle starts at rest,
    level, heading north, at (−6, 4, 7), i.e. 7.5 m from it, and must join the turn.
    """

    params_class = TorpedoParams
    model_module = torpedo_model
    max_episode_steps = 1200
    baseline_class = TorpedoBaseline
    hyperparams: ClassVar[dict[str, dict[str, Any]]] = {
        "ppo": {
            # 3M steps left seed 1 at 44 % (its curve still rising) and the seeds' score at
            # 0.85; 5M: 100 % on all 3 seeds, score 0.97 (results/README.md); about 12 min
            # with both cores
            "n_timesteps": 5e6,
            # residual runs: the parallelepiped's quiet exploration (envs/parallelepiped.py).
            # With a deadband of 0.1 (with or without a 300k-step critic warm-up or a penalty
            # of 1 on the correction's mean square) the torpedo's residual policies put 0.16
            # on the fourth actuator and held 0.8-2.7 cm where the baseline holds 0.1-0.3 mm;
            # returns 5,491 against its 5,494, a difference no evaluation resolves. With 0.25
            # it adds nothing: the baseline exactly
            "residual": {
                "n_timesteps": 1e6,
                "policy_kwargs": {"net_arch": [64, 64], "log_std_init": -3.0},
                "residual_deadband": 0.25,
            },
        },
    }
    perturbation_magnitudes: ClassVar[dict[str, dict[str, Any]]] = {
        "flow": {"current": {"speed": 0.2, "gust": 0.05, "gust_time": 10.0}},
        "lag": {"actuator_lag": 0.2},
    }
    """A 0.2 m/s current (a fifth of the leader's speed) and 0.2 s actuators."""
    actuator_gain_doc = "the propeller thrust (p1) and the fins' lift (p4)"
    mismatch_doc: ClassVar[dict[str, str]] = {
        **InertialEnv.mismatch_doc,
        "drag": "the axial hull drag p2 and the lateral reaction",
        "damping": "the rotational damping D",
        "buoyancy": "the buoyancy as a fraction of the weight: 1.02 is 2 % positively "
        "buoyant, the vehicle rises",
    }
    crash_doc = 'the vehicle touches the seabed (`info["crashed"]`)'
    defaults: ClassVar[dict[str, Any]] = {
        "frame_skip": 5,
        "success_position_m": 0.3,
        "max_distance_m": 40.0,
    }
    mismatch_keys = (*MISMATCH_KEYS, "drag", "damping", "buoyancy")
    reward_overrides: ClassVar[dict[int, dict[str, float]]] = {
        2: {"precision_scale": 0.6, "broad_scale": 3.0}
    }
    """v2's precision kernels at 3× the multirotors' scales, as its success threshold (0.3 m):
    the multirotors' are nearly flat 2-3 m beside the leader's path, where PPO then settled
    (results/README.md, "Torpedo", has the runs with either)."""
    plant_fields = (*InertialEnv.plant_fields, "body_gravcomp")
    default_start_offset_m = 4.0
    medium = "current"

    def __init__(self, params: TorpedoParams | None = None, **kwargs: Any) -> None:
        super().__init__(params, **kwargs)
        if self.task_revision < 2:  # v0 and v1 slide along the seabed, as they always did
            self.model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        self._hull_factors = (1.0, 1.0)
        self._hull_gains = hull_gains(self.params)

    versions = (
        *InertialEnv.versions,
        "Torpedo-v2 also ends an episode when the vehicle touches the seabed (`crashed`); v0 "
        "and v1 let it slide along the seabed. Its precision kernels have 3× the scales "
        "(precision_scale 0.6, broad_scale 3), as its 0.3 m success threshold.",
    )

    def crashed_state(
        self, qpos: np.ndarray, qvel: np.ndarray, sensordata: np.ndarray
    ) -> np.ndarray:
        """Touching the seabed is a crash from v2 on; v0 and v1 never crash (kept as they were)."""
        if self.task_revision < 2:
            return np.zeros(qpos.shape[:-1], dtype=bool)
        return super().crashed_state(qpos, qvel, sensordata)

    def action_to_ctrl(self, action: np.ndarray) -> np.ndarray:
        """The physical inputs u = (u0, u1, u2, u3) of (23.2); `_step_mujoco_simulation` turns
        them into MuJoCo's controls, which depend on the state (fin lift ~ v|v|)."""
        return action * self._input_scale

    @functools.cached_property
    def _input_scale(self) -> np.ndarray:
        """The inputs' full scales (the nominal params: fixed)."""
        p = self.params
        return np.array([p.propeller_max, p.fin_max_rad, p.fin_max_rad, p.fin_max_rad])

    def _step_mujoco_simulation(self, ctrl: np.ndarray, n_frames: int) -> None:
        # The fin controls and the hull's xfrc_applied are refreshed before every mj_step; a
        # current and a push enter there (`_step_flow`, `_step_wrench`).
        rows = [ctrl] if ctrl.ndim == 1 else list(ctrl)
        nstep = n_frames if ctrl.ndim == 1 else 1
        for u in rows:
            step_mujoco(
                self.model,
                self.data,
                u,
                self.params,
                nstep,
                self._hull_factors,
                self._step_flow,
                self._step_wrench,
                gains=self._hull_gains,
                body=self._vehicle_body,
            )

    def substep_world(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        u: np.ndarray,
        plant: np.ndarray,
        nstep: int,
        flow: np.ndarray | None = None,
        wrench: np.ndarray | None = None,
    ) -> None:
        """`step_mujoco`, the single env's call, on one world of the batched env (`plant`'s
        columns follow `mismatch_keys`: the hull's drag and damping factors are 3 and 4, as
        `substep_controls` reads them)."""
        step_mujoco(model, data, u, self.params, nstep, (float(plant[3]), float(plant[4])), flow,
                    wrench, gains=self._hull_gains, body=self._vehicle_body)  # fmt: skip

    def substep_controls(
        self,
        qpos: np.ndarray,
        qvel: np.ndarray,
        u: np.ndarray,
        plants: np.ndarray,
        flow: np.ndarray | None = None,
        wrench: np.ndarray | None = None,
    ) -> tuple[np.ndarray, int]:
        """The batched env's inputs of the next mj_step: ctrl then xfrc_applied (the hull's, as
        `step_mujoco` writes them) for n worlds; `plants` columns follow `mismatch_keys`;
        `flow` (n, 3): the current (MuJoCo frame), `wrench` (n, 6): a push, as `step_mujoco`
        takes them."""
        n = len(qpos)
        water = np.zeros((n, 3)) if flow is None else np.ascontiguousarray(flow, dtype=float)
        push = np.full((n, 6), np.nan) if wrench is None else np.asarray(wrench, dtype=float)
        control = np.zeros((n, self.model.nu + 6 * self.model.nbody))
        substep_rows(
            qpos, qvel, water, np.ascontiguousarray(u[:, 0]), np.sin(u[:, 1:4]),
            self._hull_gains, plants[:, 3], plants[:, 4], push, control, self.xfrc_column,
        )  # fmt: skip
        return control, CTRL | XFRC_APPLIED

    def _apply_plant(self, factors: dict[str, float]) -> None:
        """Hull drag and rotational damping factors; buoyancy as a fraction of the weight."""
        self._hull_factors = (factors["drag"], factors["damping"])
        self.model.body_gravcomp[self.model.body("vehicle").id] = factors["buoyancy"]

    def _sample_task(self, scenario: str) -> tuple[RigidState, Any]:
        if scenario == "book":
            start = RigidState(np.array([-6.0, 4.0, 7.0]), np.eye(3), np.zeros(3), np.zeros(3))
            return start, arc_leader(np.array([0.0, 0.0, 5.0]), 0.0, 1.0, -0.1)
        heading, depth, speed, turn, behind, side, dz, roll, pitch, yaw, surge = draw_uniform(
            self.np_random,
            [(-np.pi, np.pi), (-3.0, 3.0), (0.8, 1.2), (-0.05, 0.05), (2.0, 6.0),
             (-self.start_offset_m, self.start_offset_m), (-2.0, 2.0), (-0.1, 0.1),
             (-0.1, 0.1), (-0.5, 0.5), (0.3, 1.2)],
        ).tolist()  # fmt: skip
        leader_start = np.array([0.0, 0.0, 8.0 + depth])
        target = arc_leader(leader_start, heading, speed, turn)
        offset = so3.euler_to_matrix(np.array([0.0, 0.0, heading])) @ np.array([-behind, side, 0.0])
        p = leader_start + offset + np.array([0.0, 0.0, dz])
        angles = np.array([roll, pitch, heading + yaw])
        v_r = np.array([surge, 0.0, 0.0])
        return RigidState(p, so3.euler_to_matrix(angles), v_r, np.zeros(3)), target


class TorpedoVectorEnv(InertialVectorEnv):
    """N `TorpedoEnv` worlds stepped as arrays (see `inertial_gym.envs.vector`), the
    ``vector_entry_point`` of ``inertial_gym/Torpedo-v0``."""

    env_class = TorpedoEnv


VEHICLE = VehicleSpec(TorpedoEnv, TorpedoVectorEnv)
