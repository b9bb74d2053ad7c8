"""What every inertial_gym env shares: a MuJoCo free body tracking a target pose.

`InertialEnv` builds on Gymnasium's `MujocoEnv` (model, `frame_skip`, rendering, seeding) and owns
everything that is not vehicle-specific: building the vehicle's model from its declaration,
stepping, termination on crash, leaving the arena or diverging physics, reset options, model
mismatch, copies in mid-episode, and the target shown as a mocap body. The per-step formulas
(observation, reward, errors, success) are in `inertial_gym.envs.tracking` and the checks of
arguments and actions in `inertial_gym.envs.checks`, both shared with the batched env. A vehicle
subclass gives its model, its action-to-control map and its tasks (`action_to_ctrl`,
`_sample_task`).

The batched env (`inertial_gym.envs.vector`) uses a single env through public names only: the
vehicle's task over arrays with a leading world axis (`action_to_ctrl`, `crashed_state`,
`target_rows_for_state`, `substep_controls`, `wind_drag`, `sensed_observation`), an
episode's start (`draw_episode` with the world's generator, `start_qpos_qvel`,
`hover_actions`, `trim_actions`, `reset_observations`, `set_plant_factors`) and, for
`call_world`, the episode as a whole (`episode`, `load_episode`, which copies use too).
"""

from __future__ import annotations

import copy
import difflib
import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType, ModuleType
from typing import Any, ClassVar, NamedTuple

import mujoco
import numpy as np
from gymnasium import spaces, utils
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv
from gymnasium.error import ResetNeeded

from inertial_gym.controllers.base import OBSERVATION_DIMS
from inertial_gym.envs.checks import (
    check_actions,
    check_display,
    check_integer,
    check_mismatch,
    check_number,
    check_params,
    check_reward_weights,
)
from inertial_gym.envs.docs import expand
from inertial_gym.envs.perturbations import (
    AIR_DENSITY,
    IMU_DIM,
    PERTURBATION_ARGUMENTS,
    Disturbances,
    check_perturbations,
)
from inertial_gym.envs.physics import DIVERGENCE_WARNINGS, FULLPHYSICS, get_state
from inertial_gym.envs.targets import TargetSample, TargetTrack, pack_samples, unpack_samples
from inertial_gym.envs.tracking import (
    ERROR_SCALE,
    LATEST_VERSION,
    REWARD_WEIGHTS,
    Tracking,
    hold_diverged,
    observe,
    observe_mujoco,
    on_target,
    step_info,
    tracking_mujoco,
    weight_table,
)
from inertial_gym.models.floor import floor_clearance
from inertial_gym.models.frames import (
    RigidState,
    flip_rotation,
    flip_vector,
    matrix_to_quat,
    stack_states,
    state_from_mujoco,
    state_to_mujoco,
)
from inertial_gym.models.mjcf import CONTACT_SENSOR

MISMATCH_KEYS = ("mass", "inertia", "actuator_gain")
"""Plant factors every env takes in `mismatch`: the vehicle's mass, its inertia (all three
principal moments), and the gain of every actuator (thrusts, torques, fin lifts)."""


COMMON_ARGUMENTS: dict[str, Any] = {
    "scenario": "default",
    "frame_skip": 2,
    "render_mode": None,
    "width": 640,
    "height": 480,
    "camera_name": "track",
    "reward_weights": None,
    "success_position_m": 0.1,
    "success_attitude_rad": 0.1,
    "max_distance_m": 30.0,
    "mismatch": None,
    "version": None,
    **PERTURBATION_ARGUMENTS,
}
"""Constructor keywords every env takes, with their defaults (a vehicle may change a default in
its `defaults`); each env's docstring lists them under Arguments. The perturbations'
(`inertial_gym.envs.perturbations`) are all off by default."""

WIND_DRAG_AREA_M2 = 0.5
"""C_D·A (m²) of the book's 10 kg rotorcraft (1 m arms) in the wind's drag law: an assumption
(the book models no aerodynamic drag), the order of a large multirotor's frontal area with
C_D ≈ 1. A 5 m/s wind then pushes with ½·1.225·0.5·5² ≈ 7.7 N, 8 % of the weight."""

ROTORCRAFT_MAGNITUDES: dict[str, dict[str, Any]] = {
    "flow": {"wind": {"speed": 4.0, "gust": 1.0, "gust_time": 2.0}},
    "lag": {"actuator_lag": 0.05},
}
"""The three rotorcraft's `perturbation_magnitudes`: the same 10 kg vehicles in the same wind
(4 m/s, 1 m/s gusts: a drag of about 5 N, 5 % of the weight) and 50 ms motors."""

ALL_WORLDS = slice(None)
"""The single env's one world, as `Disturbances` selects worlds."""


def draw_uniform(rng: np.random.Generator, bounds: Sequence[tuple[float, float]]) -> np.ndarray:
    """``rng.uniform(low, high)`` for each (low, high) of `bounds` in turn, from one call of the
    generator: the same doubles bit for bit (numpy's uniform is low + (high − low)·random(), its
    doubles drawn in order; tests/test_envs.py checks it) for a fraction of the cost, since a
    scalar `uniform` call costs about as much as `random(k)` for a small k. Episode draws use
    it for their runs of uniform draws."""
    low, width = _uniform_bounds(tuple(bounds))
    return low + width * rng.random(len(low))


def draw_uniforms(
    rngs: Sequence[np.random.Generator], bounds: Sequence[tuple[float, float]]
) -> np.ndarray:
    """`draw_uniform` of each generator of `rngs` (W, len(bounds)), row i from ``rngs[i]``
    alone: the same doubles bit for bit, the bounds read once for all the worlds."""
    low, width = _uniform_bounds(tuple(bounds))
    u = np.empty((len(rngs), len(low)))
    for row, rng in zip(u, rngs, strict=True):
        rng.random(out=row)
    return low + width * u


@functools.lru_cache(maxsize=64)
def _uniform_bounds(bounds: tuple[tuple[float, float], ...]) -> tuple[np.ndarray, np.ndarray]:
    """(low, high − low) of `draw_uniform`'s bounds, kept for the next episode's draw (its
    conversion cost more than the draw); read-only arrays."""
    low, high = np.array(bounds, dtype=np.float64).T
    width = high - low
    low.flags.writeable = width.flags.writeable = False
    return low, width


def _generator_at(state: dict[str, Any]) -> np.random.Generator:
    """A new generator in the saved `state` of a bit generator (its ``bit_generator`` names
    the kind)."""
    rng = np.random.Generator(getattr(np.random, state["bit_generator"])())
    rng.bit_generator.state = state
    return rng


class EpisodeDraw(NamedTuple):
    """An episode's draws (`InertialEnv.draw_episode`), in the order they are drawn."""

    start: RigidState
    target: Any
    plant: dict[str, float]
    perturbation: dict[str, Any]
    task_rng_state: dict[str, Any]
    """The generator's state before the task was drawn (a copy redraws the target from it)."""


class EpisodeDraws(NamedTuple):
    """W episodes' draws (`InertialEnv.draw_episodes`), each world's from its own generator
    and in `EpisodeDraw`'s order."""

    starts: RigidState
    """The start states, a leading world axis (W, ...)."""
    targets: Sequence[Any]
    """The W targets: a list, or a `StaticTargets` (W poses as arrays)."""
    plants: list[dict[str, float]]
    perturbations: list[dict[str, Any]]
    task_rng_states: list[dict[str, Any]]


@dataclass
class Episode:
    """A single env's episode in mid-flight: what `InertialEnv.episode` returns and
    `InertialEnv.load_episode` takes. The batched env keeps its worlds' pieces and gives one
    world's to its single env for `call_world`; a copy (pickle) carries one, the target
    redrawn from `task_rng_state` (a target holds functions)."""

    rng: np.random.Generator
    task_rng_state: dict[str, Any]
    scenario: str
    physics: np.ndarray
    """MuJoCo's full physics state (`mjSTATE_FULLPHYSICS`)."""
    plant: dict[str, float]
    track: TargetTrack
    steps: int
    trim: np.ndarray
    errors: tuple[float, float]
    last_obs: np.ndarray
    perturbation: dict[str, Any]
    disturbance: Disturbances | None


class InertialEnv(MujocoEnv, utils.EzPickle):
    """Base class: one free body named ``vehicle`` (freejoint first in qpos) and a mocap ``target``.

    A vehicle's subclass declares its class attributes (`model_module`, `params_class`,
    `baseline_class`, ...: see docs/new_vehicle.md; `vehicle` and `env_id` follow), checks its own
    keyword arguments and passes them on (``super().__init__(params, {...}, **kwargs)``, for
    pickling), and implements `action_to_ctrl(action) -> ctrl` and
    `_sample_task(scenario) -> (RigidState, target)`.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array", "depth_array"]}
    vehicle: ClassVar[str] = ""
    """The vehicle's name (``quadrotor``, ...): its model module's (set from `model_module`)."""
    env_id: ClassVar[str] = ""
    """The registered id, ``inertial_gym/NAME-vVERSION`` for class ``NAMEEnv`` (set from the
    class name and `version`); the declaration's key (`VehicleSpec`)."""
    version: ClassVar[int] = LATEST_VERSION
    """The env's latest version: a change of its task or reward makes a new one (`versions` says
    what each changed). Every version stays registered (``NAME-v0``, ``NAME-v1``, ...); an
    instance's `task_version` is the one it runs. Default: the versions from `first_revision`
    to the project's latest."""
    first_revision: ClassVar[int] = 0
    """The project-wide task revision (the key of `REWARD_WEIGHTS`: reward, trim, observation)
    of this env's v0; its version k runs revision `first_revision` + k (`task_revision`). The
    six vehicles were born at revision 0; a vehicle added later sets the latest
    (`LATEST_VERSION`), so that its v0 is today's task and no version of it is older than it."""
    model_module: ClassVar[ModuleType]
    """The vehicle's model module (`inertial_gym.models.NAME`): its `XML_PATH` and
    `build_model(params) -> MjModel`."""
    params_class: ClassVar[type] = object
    """The vehicle's parameters (`params`: the simulated plant; the baseline keeps the nominal)."""
    default_start_offset_m: ClassVar[float | None] = 2.0
    """The default of `start_offset_m`; None: the task has no start offset (the keyword is
    refused)."""
    baseline_class: ClassVar[type] = object
    """The book's controller for this env (`make_baseline` builds it)."""
    max_episode_steps: ClassVar[int] = 1000
    """The registration's time limit (env steps)."""
    crash_doc: ClassVar[str | None] = 'the vehicle touches the floor (`info["crashed"]`)'
    """What a crash is, for the docstring's Episode End (`inertial_gym.envs.docs`; None:
    nothing can crash)."""
    episode_end_doc: ClassVar[str] = ""
    """More of the docstring's Episode End, after the shared text."""
    arguments_doc: ClassVar[str] = ""
    """The vehicle's own arguments, for the docstring's Arguments after the shared text."""
    versions: ClassVar[tuple[str, ...]] = (
        "v0: initial release.",
        "v1: the reward adds precision terms close to the target, a bonus while the success "
        "criteria hold, and counts the effort from the trim action (`REWARD_WEIGHTS[1]`); the "
        "task, the observation and the success criteria are v0's.",
        "v2: half of each precision term is a broad kernel (`broad_scale`, 1 m or 1 rad), which "
        "keeps pulling 0.3-1 m from the target, where v1's policies settled, and the position's "
        "weighs twice the attitude's (`REWARD_WEIGHTS[2]`); the observation ends with the "
        "position and attitude errors scaled to e/(‖e‖ + 0.1) (39 values); the task and the "
        "success criteria are v1's.",
    )
    """The docstring's Version History."""
    actuator_gain_doc: ClassVar[str] = "every actuator's force or torque"
    """What `mismatch["actuator_gain"]` scales, for the docstring."""
    mismatch_doc: ClassVar[dict[str, str]] = {
        "mass": "the vehicle's mass",
        "inertia": "its three principal moments",
    }
    """What each other `mismatch` key scales, for the docstring."""
    scenarios: ClassVar[tuple[str, ...]] = ("default", "book")
    reset_options: ClassVar[frozenset[str]] = frozenset({"scenario"})
    defaults: ClassVar[dict[str, Any]] = {}
    """The vehicle's own defaults for some of `COMMON_ARGUMENTS`."""
    max_speed: ClassVar[float] = 1e3
    """Largest |qvel| component (m/s, rad/s) before the physics counts as diverged."""
    reward_overrides: ClassVar[dict[int, dict[str, float]]] = {}
    """A vehicle's own default reward weights, per task revision (`first_revision`), over
    `REWARD_WEIGHTS` (see `reward_defaults`)."""
    mismatch_keys: ClassVar[tuple[str, ...]] = MISMATCH_KEYS
    """The plant factors `mismatch` may set (a vehicle may add its own, e.g. hydrodynamics)."""
    plant_fields: ClassVar[tuple[str, ...]] = ("body_mass", "body_inertia", "actuator_gainprm")
    """The MjModel fields `set_plant_factors` writes (and a batched world takes per world;
    MuJoCo's mj_setConst derives the rest)."""
    medium: ClassVar[str | None] = None
    """The flow the vehicle moves in: ``"wind"`` (its keyword `wind`, acting through
    `drag_force` with `drag_area_m2`), ``"current"`` (the torpedo: the water's velocity in its
    hull model) or None (neither keyword applies)."""
    hyperparams: ClassVar[dict[str, dict[str, Any]]] = {}
    """The vehicle's own training settings for its latest version, per algorithm (``"ppo"``,
    ``"sac"``, ``"td3"``): RL Zoo keys over the hyperparameter file's default for its task
    revision (`inertial_gym.hyperparams.zoo_table`), plus ``"plain"`` and ``"residual"``: the
    project's keys of a plain and of a residual run (`inertial_gym.training.hyperparameters`).
    Empty: the file's default is the vehicle's."""
    perturbation_magnitudes: ClassVar[dict[str, dict[str, Any]]] = {}
    """The robustness table's sizes for this vehicle (`inertial_gym.robustness`): its "flow"
    condition (the perturbation keyword and values of the wind, current or pushes it meets)
    and its "lag" (the actuator lag); the perturbed training draws around them."""
    drag_area_m2: ClassVar[float] = 0.0
    """C_D·A (m²) of the wind's drag law (`inertial_gym.envs.perturbations.drag_force`)."""

    @classmethod
    def reward_defaults(cls, revision: int) -> dict[str, float]:
        """The default reward weights of task revision `revision` (`first_revision`):
        `REWARD_WEIGHTS[revision]` with the vehicle's `reward_overrides` of that revision."""
        return {**REWARD_WEIGHTS[revision], **cls.reward_overrides.get(revision, {})}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Name the vehicle after its model module and fill the shared parts of the subclass's
        docstring (`inertial_gym.envs.docs`)."""
        super().__init_subclass__(**kwargs)
        if "model_module" in cls.__dict__:  # a vehicle: its names follow its classes
            if "version" not in cls.__dict__:
                cls.version = LATEST_VERSION - cls.first_revision
            cls.vehicle = cls.model_module.__name__.rpartition(".")[2]
            cls.env_id = f"inertial_gym/{cls.__name__.removesuffix('Env')}-v{cls.version}"
            base = InertialEnv
            if cls._sample_task is base._sample_task and cls._sample_tasks is base._sample_tasks:
                raise TypeError(f"{cls.__name__} must define _sample_task or _sample_tasks")
        if cls.__doc__:
            cls.__doc__ = expand(cls.__doc__, cls, {**COMMON_ARGUMENTS, **cls.defaults})

    def __init__(
        self,
        params: Any = None,
        _vehicle_arguments: dict[str, Any] | None = None,
        *,
        start_offset_m: float | None = None,
        **kwargs: Any,
    ) -> None:
        """`params` (an instance of `params_class`, None: nominal), the vehicle's
        own checked arguments (`_vehicle_arguments`, kept for pickling), `start_offset_m` (how
        far the start may be from the target, m; default `default_start_offset_m`) and the
        `COMMON_ARGUMENTS`."""
        unknown = set(kwargs) - set(COMMON_ARGUMENTS)
        if start_offset_m is not None and self.default_start_offset_m is None:
            unknown.add("start_offset_m")
        if unknown:
            known = sorted(COMMON_ARGUMENTS) + (
                ["start_offset_m"] if self.default_start_offset_m is not None else []
            )
            near = [m for u in sorted(unknown) for m in difflib.get_close_matches(u, known, 1)]
            hint = f"; did you mean {', '.join(map(repr, near))}?" if near else ""
            raise TypeError(f"unknown arguments {sorted(unknown)} for {type(self).__name__}{hint}")
        own = dict(_vehicle_arguments or {})
        if self.default_start_offset_m is not None:
            offset = self.default_start_offset_m if start_offset_m is None else start_offset_m
            self.start_offset_m = check_number("start_offset_m", offset, inclusive=True)
            own["start_offset_m"] = start_offset_m
        module = self.model_module
        self.params = check_params(params, self.params_class)
        utils.EzPickle.__init__(self, params=params, **own, **kwargs)
        model = module.build_model(self.params)
        self._setup(model, module.XML_PATH, **{**COMMON_ARGUMENTS, **self.defaults, **kwargs})

    def _setup(
        self,
        model: mujoco.MjModel,
        xml_path: Path,
        scenario: str,
        frame_skip: int,
        render_mode: str | None,
        width: int,
        height: int,
        camera_name: str | None,
        reward_weights: dict[str, float] | None,
        success_position_m: float,
        success_attitude_rad: float,
        max_distance_m: float,
        mismatch: dict[str, float | tuple[float, float]] | None,
        version: int | None,
        **perturbation: Any,
    ) -> None:
        """Check every argument before anything is built, then build MujocoEnv (model, data,
        renderer) and the env's own state."""
        self._set_task(
            scenario,
            version,
            mismatch,
            reward_weights,
            (success_position_m, success_attitude_rad, max_distance_m),
        )
        frame_skip = check_integer("frame_skip", frame_skip)
        width, height = check_integer("width", width), check_integer("height", height)
        self._check_rendering(model, render_mode, camera_name)
        self._set_observation(model.opt.timestep, frame_skip, perturbation)
        self._prebuilt_model = model
        fps = int(np.round(1.0 / (model.opt.timestep * frame_skip)))
        self.metadata = {**type(self).metadata, "render_fps": fps}
        observation_space = spaces.Box(-np.inf, np.inf, (self.observation_dim,), np.float64)
        super().__init__(
            str(xml_path),
            frame_skip,
            observation_space,
            render_mode=render_mode,
            width=width,
            height=height,
            camera_name=camera_name,
        )
        self.action_space = spaces.Box(-1.0, 1.0, (self.model.nu,), np.float32)
        self._read_model()
        self._clear_episode(scenario)

    def _set_task(
        self,
        scenario: str,
        version: int | None,
        mismatch: dict[str, float | tuple[float, float]] | None,
        reward_weights: dict[str, float] | None,
        limits: tuple[float, float, float],
    ) -> None:
        """The task's arguments, checked: scenario, version (and its task revision), mismatch,
        reward weights, success thresholds and the arena."""
        self._check_scenario(scenario)
        self.task_version = (
            self.version if version is None else check_integer("version", version, low=0)
        )
        if self.task_version > self.version:
            raise ValueError(
                f"unknown version {version!r}; {type(self).__name__} has versions 0 to "
                f"{self.version}"
            )
        self.task_revision = self.first_revision + self.task_version
        """The project-wide task revision this instance runs (`first_revision`)."""
        self.mismatch = check_mismatch(mismatch, self.mismatch_keys)
        self.scenario = scenario
        self.default_reward_weights = self.reward_defaults(self.task_revision)
        """The reward weights of this version (`reward_defaults`) that `reward_weights` updates."""
        self.reward_weights = reward_weights
        names = ("success_position_m", "success_attitude_rad", "max_distance_m")
        for name, value in zip(names, limits, strict=True):
            setattr(self, name, check_number(name, value))

    @property
    def reward_weights(self) -> Mapping[str, float]:
        """The reward weights of this env (read-only; assign a new mapping to change them:
        it is checked and merged into `default_reward_weights`, as the constructor's)."""
        return self._reward_weights

    @reward_weights.setter
    def reward_weights(self, weights: Mapping[str, float] | None) -> None:
        checked = check_reward_weights(weights, self.default_reward_weights)
        self._reward_weights = MappingProxyType(checked)
        self._weight_table = weight_table(checked)  # as the step's kernel reads them

    def _check_rendering(
        self, model: mujoco.MjModel, render_mode: str | None, camera_name: str | None
    ) -> None:
        """A known render mode (a window needs a display) and a camera of the model."""
        if render_mode is not None and render_mode not in type(self).metadata["render_modes"]:
            raise ValueError(
                f"unknown render_mode {render_mode!r}; choose one of "
                f"{type(self).metadata['render_modes']} or None"
            )
        check_display(render_mode)
        if camera_name is not None:
            if not isinstance(camera_name, str):
                raise TypeError(
                    f"camera_name must be a camera's name or None, got {type(camera_name).__name__}"
                )
            try:
                model.camera(camera_name)
            except KeyError as error:  # MuJoCo's message lists the valid names
                raise ValueError(f"unknown camera: {error}") from None

    def _set_observation(
        self, timestep: float, frame_skip: int, perturbation: dict[str, Any]
    ) -> None:
        """The observation's size and scaled errors of this task revision, and the checked
        perturbation keywords (the IMU lengthens the observation)."""
        # from revision 2 on the observation ends with the scaled errors (`tracking`)
        self.error_scale = ERROR_SCALE if self.task_revision >= 2 else None
        self.observation_dim = OBSERVATION_DIMS[self.task_revision >= 2]
        self.perturbations = check_perturbations(
            perturbation, self.medium, timestep * frame_skip, timestep, frame_skip
        )
        """The checked perturbation keywords (`inertial_gym.envs.perturbations`); None: off."""
        if self.perturbations is not None and self.perturbations.imu:
            self.observation_dim += IMU_DIM

    def _read_model(self) -> None:
        """What the env reads in its MjModel: the target's mocap index, the contact and IMU
        sensors' columns, the vehicle's nominal plant, where its xfrc_applied sits."""
        model = self.model
        self._target_mocap = int(model.body("target").mocapid[0])
        try:
            self._contact_sensor: int | None = int(model.sensor(CONTACT_SENSOR).adr[0])
        except KeyError:  # nothing can touch the floor in this model, or contacts are off
            self._contact_sensor = None
        body = model.body("vehicle").id
        self._floor = floor_clearance(model, body)
        self._vehicle_body = body
        self._nominal_plant = {
            "mass": model.body_mass[body].copy(),
            "inertia": model.body_inertia[body].copy(),
            "actuator_gain": model.actuator_gainprm[:, 0].copy(),
        }
        self.plant = dict.fromkeys(self.mismatch_keys, 1.0)
        """The factors of the plant simulated now (1.0: nominal); see `mismatch`."""
        self._imu_columns = tuple(  # the gyro's and the accelerometer's in sensordata
            slice(int(model.sensor(name).adr[0]), int(model.sensor(name).adr[0]) + 3)
            for name in ("gyro", "accelerometer")
        )
        self._gravity = float(-model.opt.gravity[2])
        self._warning_counts = self.data.warning.number  # a view: MjData keeps its memory
        self.wind_drag = 0.5 * AIR_DENSITY * self.drag_area_m2 if self.medium == "wind" else None
        """k = ½ρC_D·A of the wind's drag on this vehicle (`drag_force`); None: no wind acts."""
        # where the vehicle's xfrc_applied starts in a CTRL | XFRC_APPLIED control vector (ctrl,
        # then every body's xfrc_applied): the batched env's disturbance and the torpedo's hull
        self.xfrc_column = model.nu + 6 * int(body)
        self._trim_policy = self.baseline_class(self.action_space, params=self.params)

    def _clear_episode(self, scenario: str) -> None:
        """The episode's state before the first reset."""
        self._trim = np.zeros(self.model.nu)  # the action the effort is counted from
        self._target: Any = None
        self._track: TargetTrack | None = None
        self._task_rng_state: dict[str, Any] | None = None  # the generator before the task draw
        self._shown: np.ndarray | None = None  # the row of the target the last observation read
        self._steps = 0  # env steps since the reset: the row of the target's track
        self._episode_scenario = scenario
        self._last_obs = np.zeros(self.observation_dim)
        self._errors = (0.0, 0.0)  # position (m) and attitude (rad) errors of the last observation
        self._disturbance = (
            None
            if self.perturbations is None
            else Disturbances(self.perturbations, 1, self.model.nu, self.observation_dim)
        )
        self._step_wrench: np.ndarray | None = None  # this env step's disturbance (MuJoCo frame)
        self._step_flow: np.ndarray | None = None  # this env step's wind or current (MuJoCo)
        self.perturbation: dict[str, Any] = {}
        """This episode's drawn perturbation values (see `Perturbations.draw`)."""

    # -- MujocoEnv hooks ------------------------------------------------------------------------
    def _initialize_simulation(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        model = self._prebuilt_model
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        return model, mujoco.MjData(model)

    def _step_mujoco_simulation(self, ctrl: np.ndarray, n_frames: int) -> None:
        """n_frames mj_steps with `ctrl` (nu,) held, or one row of `ctrl` (n_frames, nu) per
        step (a lagged actuator), and this env step's disturbance wrench held.
        Unlike MujocoEnv's, no mj_rnePostConstraint: nothing here reads cacc/cfrc."""
        if self._step_wrench is not None:
            self.data.xfrc_applied[self._vehicle_body] = self._step_wrench
        if ctrl.ndim == 1:
            self.data.ctrl[:] = ctrl
            mujoco.mj_step(self.model, self.data, nstep=n_frames)
            return
        for row in ctrl:
            self.data.ctrl[:] = row
            mujoco.mj_step(self.model, self.data)

    # -- subclass hooks -------------------------------------------------------------------------
    def action_to_ctrl(self, action: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _sample_task(self, scenario: str) -> tuple[RigidState, Any]:
        """One episode's start state (book frames) and target, drawn from `np_random` only. A
        vehicle defines this or `_sample_tasks`; by default, `_sample_tasks` of one world."""
        starts, targets = self._sample_tasks(scenario, [self.np_random])
        return RigidState(*(x[0] for x in starts)), targets[0]

    def _sample_tasks(
        self, scenario: str, rngs: Sequence[np.random.Generator]
    ) -> tuple[RigidState, Sequence[Any]]:
        """W episodes' start states (a leading world axis) and targets, world i's drawn from
        `rngs[i]` alone, as `_sample_task` draws one from `np_random`: a vehicle may define
        this instead, its draws made per world and the rest on arrays over the worlds (the
        batched env's resets draw many at once). By default, `_sample_task` world by world."""
        own, starts, targets = self._np_random, [], []
        try:
            for rng in rngs:
                self._np_random = rng
                start, target = self._sample_task(scenario)
                starts.append(start)
                targets.append(target)
        finally:
            self._np_random = own
        return stack_states(starts), targets

    substep_controls: Any = None
    """A vehicle whose forces depend on the state within an env step (the torpedo's hull and
    fins) defines `substep_controls(qpos, qvel, ctrl, plants) -> (control, control_spec)`:
    the batched env's inputs of the next mj_step of n worlds (`plants` (n, len(mismatch_keys))
    the worlds' factors); None: `ctrl` is held over the env step."""

    substep_world: Any = None
    """The same vehicle's whole env step on one world's MjData, as its single env takes it:
    `substep_world(model, data, u, plant, nstep, flow, wrench)` (`plant`: the world's factors,
    as a row of `substep_controls`' `plants`; `flow` (3,), `wrench` (6,) or None), nstep
    mj_steps with u held and the forces refreshed before each. A backend that steps its
    worlds in the calling thread (`DirectBackend.step_each`, a batch of one) runs it instead
    of one call per mj_step."""

    def _apply_plant(self, factors: dict[str, float]) -> None:
        """Write the vehicle-specific factors (beyond `MISMATCH_KEYS`) into the simulation."""

    def crashed_state(
        self, qpos: np.ndarray, qvel: np.ndarray, sensordata: np.ndarray
    ) -> np.ndarray:
        """Crashed, for one world (qpos (nq,)) or a batch ((n, nq), ...): anything touches the
        floor. With MuJoCo's contacts off (the flying vehicles), a collision geom of the
        vehicle reaches the floor (`FloorClearance` of qpos); with them on, the ``contacts``
        sensor (only the vehicle's collision geoms and the floor can touch). A vehicle whose
        normal state touches the floor overrides this."""
        if self._floor is not None:
            return self._floor.touches(qpos)
        if self._contact_sensor is None:
            return np.zeros(qpos.shape[:-1], dtype=bool)
        return sensordata[..., self._contact_sensor] > 0

    def _crashed(self) -> bool:
        return bool(self.crashed_state(self.data.qpos, self.data.qvel, self.data.sensordata))

    def target_rows_for_state(
        self, rows: np.ndarray, qpos: np.ndarray, qvel: np.ndarray
    ) -> np.ndarray:
        """The target the observation compares the state with, as rows ((TARGET_SIZE,) of one
        world, (n, TARGET_SIZE) of a batch: `pack_samples`, what a step reads from the
        tracks): the rows themselves, unless the vehicle has a symmetry that makes some of the
        target moot (new rows then: the tracks' are not written)."""
        return rows

    # -- Gymnasium API --------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        options = dict(options or {})
        self.check_reset_options(options)
        self._episode_scenario = options.get("scenario", self.scenario)
        return super().reset(seed=seed, options=options)

    def check_reset_options(self, options: dict[str, Any]) -> None:
        unknown = set(options) - self.reset_options
        if unknown:
            raise ValueError(
                f"unknown reset options {sorted(unknown)}; supported: {sorted(self.reset_options)}"
            )
        self._check_scenario(options.get("scenario", self.scenario))

    def reset_model(self) -> np.ndarray:
        draws = self.draw_episodes(self._episode_scenario, [self.np_random])  # a batch of one
        self._target, self.perturbation = draws.targets[0], draws.perturbations[0]
        self._task_rng_state = draws.task_rng_states[0]
        self.set_plant_factors(draws.plants[0])
        qpos, qvel = self.start_qpos_qvel(draws.starts)
        self.set_state(qpos[0], qvel[0])
        self._warnings_at_reset = self._divergence_warning_count()
        self._track = TargetTrack(self._target, self.model.opt.timestep, self.frame_skip)
        self._steps = 0
        data = self.data
        row = self._track.row(0, data.time)
        hover = self.hover_actions(unpack_samples(row[None]))
        self._trim = self.trim_actions(hover)[0]
        if self._disturbance is not None:
            self._disturbance.reset([0], [self.perturbation], hover)
        obs, errors = self.reset_observations(row, data.qpos, data.qvel, ALL_WORLDS)
        self._last_obs, self._errors = obs, (float(errors[0]), float(errors[1]))
        self._shown = self.target_rows_for_state(row, data.qpos, data.qvel)
        return self._last_obs

    def draw_episode(self, scenario: str, rng: np.random.Generator | None = None) -> EpisodeDraw:
        """An episode's draws from `rng` (default: `np_random`): `draw_episodes` of one world."""
        draws = self.draw_episodes(scenario, [self.np_random if rng is None else rng])
        start = RigidState(*(x[0] for x in draws.starts))
        return EpisodeDraw(
            start, draws.targets[0], draws.plants[0], draws.perturbations[0],
            draws.task_rng_states[0],
        )  # fmt: skip

    def draw_episodes(self, scenario: str, rngs: Sequence[np.random.Generator]) -> EpisodeDraws:
        """W episodes' draws, world i's from `rngs[i]` alone and in this order: the start and
        the target (`_sample_tasks`), then the plant's factors (after the task: the same seed,
        the same task), then the perturbations' (`Perturbations.draw`; {} when off). The
        batched env draws its resetting worlds' with their generators at once, each draw for
        draw its single env's."""
        task_rng_states = [rng.bit_generator.state for rng in rngs]  # copies
        starts, targets = self._sample_tasks(scenario, rngs)
        config, own = self.perturbations, self._np_random
        plants, perturbations = [], []
        try:
            for rng in rngs:
                self._np_random = rng  # `_sample_plant` reads np_random
                plants.append(self._sample_plant())
                perturbations.append({} if config is None else config.draw(rng))
        finally:
            self._np_random = own
        return EpisodeDraws(starts, targets, plants, perturbations, task_rng_states)

    def hover_actions(self, samples: TargetSample) -> np.ndarray:
        """The hover actions (W, nu) of W episodes (samples: their targets at step 0, a leading
        world axis): what the baseline, designed with `params`, commands on the target and
        moving with it (`baseline_hover_actions`): the hover or cruise action, which is not
        a = 0 on every vehicle. A lagged or delayed actuator starts from it; the effort
        penalty counts from it from revision 1 on (`trim_actions`). Where the vehicle knows
        it in closed form (`rest_trim`: a target at rest), that instead: each world's value
        depends on its own target alone, whatever the batch."""
        rest = self.rest_trim(samples)
        if rest is None:
            return self.baseline_hover_actions(samples)
        rows, action = rest
        hover = np.empty((len(rows), len(action)))
        hover[rows] = action
        if not rows.all():
            moving = TargetSample(*(x[~rows] for x in samples))
            hover[~rows] = self.baseline_hover_actions(moving)
        return hover

    def baseline_hover_actions(self, samples: TargetSample) -> np.ndarray:
        """The baseline's command on each target, moving with it (`on_target`), clipped to
        the action space (see `hover_actions`). One world (the single env's reset) takes the
        formulas' one-world branches, a third of the batch's cost at W = 1 (~70 against
        ~150 µs), with the same values (tests/test_reward.py)."""
        if len(samples.p) == 1:
            one = TargetSample(*(x[0] for x in samples))
            obs = observe(on_target(one), one)[0]
            return np.clip(self._trim_policy.act(obs), -1.0, 1.0)[None]
        obs, *_ = observe(on_target(samples), samples)
        return np.clip(self._trim_policy.act(obs), -1.0, 1.0)

    rest_trim_atol: ClassVar[float] = 1e-12
    """How far `rest_trim` may be from the baseline's command where it holds (actions are
    O(1)): rounding, unless the closed form is exact where the baseline's numbers are not."""

    def rest_trim(self, samples: TargetSample) -> tuple[np.ndarray, np.ndarray] | None:
        """The vehicle's hover action in closed form where it has one: (rows (W,) bools: the
        targets it holds for, the action (nu,) there), or None (the baseline's everywhere).
        It must equal `baseline_hover_actions` there to `rest_trim_atol` (tests/test_reward.py);
        the baseline costs ~0.3 ms a call (1 ms just after a batch's physics), the largest part
        of a reset."""
        return None

    def trim_actions(self, hover: np.ndarray) -> np.ndarray:
        """The actions (W, nu) the effort penalty counts from, given the episodes'
        `hover_actions`: those from task revision 1 on; revision 0 counts from 0."""
        return hover if self.task_revision >= 1 else np.zeros_like(hover)

    def reset_observations(
        self,
        first: np.ndarray,
        qpos: np.ndarray,
        qvel: np.ndarray,
        sel: Any,
        disturbance: Disturbances | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The first observations (m, dim) and errors (m, 2) of m worlds `sel` just reset to
        (qpos, qvel) (m, nq), (m, nv), their targets' rows at step 0 `first` (m, TARGET_SIZE),
        for the batched env and the single env alike (one world: no world axis, (dim,) and
        (2,)). With perturbations the observation is the sensed state's, and it fills each
        world's delay line (`Disturbances`)."""
        disturbance = self._disturbance if disturbance is None else disturbance
        rows = self.target_rows_for_state(first, qpos, qvel)
        obs, *errors = observe_mujoco(qpos, qvel, rows, self.error_scale)
        if disturbance is not None:
            true_state = state_from_mujoco(qpos[..., :7], qvel[..., :6])
            one = qpos.ndim == 1
            batch = RigidState(*(x[None] for x in true_state)) if one else true_state
            samples = unpack_samples(rows[None] if one else rows)
            sensed = obs[None] if one else obs
            if disturbance.config.senses:
                sensed = self.sensed_observation(batch, samples, None, sel, disturbance)
            disturbance.fill_observations(sel, sensed)
            obs = sensed[0] if one else sensed
        return obs, np.stack(errors, axis=-1)

    def start_qpos_qvel(self, starts: RigidState) -> tuple[np.ndarray, np.ndarray]:
        """The full MuJoCo (qpos, qvel), (W, nq) and (W, nv), of W start states (leading world
        axis): the free joint's from the book-frame state, the other joints' at rest."""
        qpos, qvel = state_to_mujoco(starts)
        full_qpos = np.repeat(self.init_qpos[None], len(qpos), axis=0)
        full_qvel = np.repeat(self.init_qvel[None], len(qvel), axis=0)
        full_qpos[:, :7], full_qvel[:, :6] = qpos, qvel
        return full_qpos, full_qvel

    def _get_reset_info(self) -> dict[str, Any]:
        info = {**self._info(False, False, False), "plant": dict(self.plant)}
        if self.perturbations is not None:
            info["perturbation"] = {k: v for k, v in self.perturbation.items() if k != "noise_seed"}
        return info

    def step(self, action: np.ndarray):
        if self._track is None:
            raise ResetNeeded("Cannot call env.step() before calling env.reset()")
        action = check_actions(action, self.action_space.shape)
        # MujocoEnv.do_simulation only re-checks the control's shape, which check_actions and
        # action_to_ctrl already fix
        disturbance = self._disturbance
        if disturbance is None:
            self._step_mujoco_simulation(self.action_to_ctrl(action), self.frame_skip)
        else:  # the batched env's formulas, on one world
            applied, wrench, flow = disturbance.step_inputs(
                action[None], self.data.qvel[None, :3], ALL_WORLDS, self.wind_drag
            )
            self._step_wrench = None if wrench is None else wrench[0]
            self._step_flow = None if flow is None else flow[0]
            self._step_mujoco_simulation(self.action_to_ctrl(applied[0]), self.frame_skip)
            disturbance.advance(ALL_WORLDS, np.zeros(1, dtype=np.int64))
        self._steps += 1
        step, sane = self._observe(action)
        diverged = not sane or self._divergence_warning_count() != self._warnings_at_reset
        crashed = self._crashed()
        far = step.position_error > self.max_distance_m
        step, crashed, far = hold_diverged(
            diverged, step, crashed, far, self._last_obs, self._errors
        )
        self._last_obs, self._errors = step.obs, (step.position_error, step.attitude_error)
        info = self._info(diverged, crashed, far)
        info["reward_terms"] = step.terms
        if self.render_mode == "human":
            self.render()
        return step.obs, float(step.reward), diverged or crashed or far, False, info

    # -- the episode, as a whole (copies, the batched env's call_world) ------------------------
    def episode(self) -> Episode | None:
        """This episode in mid-flight (None before the first reset); `load_episode` takes it."""
        if self._track is None:
            return None
        return Episode(
            self.np_random,
            self._task_rng_state,
            self._episode_scenario,
            get_state(self.model, self.data),
            dict(self.plant),
            self._track,
            self._steps,
            self._trim.copy(),
            self._errors,
            self._last_obs.copy(),
            dict(self.perturbation),
            self._disturbance,
        )

    def load_episode(self, episode: Episode) -> None:
        """Carry on `episode` (from `episode`, this env's or another of the same arguments):
        the next step is the one that episode would have taken, bit for bit."""
        self._np_random = episode.rng
        self._task_rng_state = episode.task_rng_state
        self._episode_scenario = episode.scenario
        self.set_plant_factors(episode.plant)
        mujoco.mj_setState(self.model, self.data, episode.physics, FULLPHYSICS)
        mujoco.mj_forward(self.model, self.data)
        self._warnings_at_reset = self._divergence_warning_count()
        self._track, self._target = episode.track, episode.track.target
        self._steps = episode.steps
        self._trim = episode.trim
        self._errors, self._last_obs = episode.errors, episode.last_obs
        self.perturbation = episode.perturbation
        self._disturbance = episode.disturbance
        self._shown = self._compared_row()  # the target, as a step compares the state with it

    # -- copies (copy.deepcopy, pickle) ----------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        """The constructor's arguments (EzPickle) and, in mid-episode, the `episode`, with the
        generator as its state and without the target's track (a target holds functions, which
        pickle cannot carry: the copy draws it again from the generator's state before the
        task). A copy's next step is then the original's, bit for bit."""
        state = utils.EzPickle.__getstate__(self)
        episode = self.episode()
        if episode is not None:
            fields = dict(vars(episode))
            fields["rng"] = episode.rng.bit_generator.state
            fields["disturbance"] = copy.deepcopy(episode.disturbance)
            del fields["track"]
            state["_episode"] = fields
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = dict(state)
        fields = state.pop("_episode", None)
        utils.EzPickle.__setstate__(self, state)
        if fields is None:
            return
        rng = _generator_at(fields["rng"])
        draw = self.draw_episode(fields["scenario"], _generator_at(fields["task_rng_state"]))
        track = TargetTrack(draw.target, self.model.opt.timestep, self.frame_skip)
        self.load_episode(Episode(**{**fields, "rng": rng, "track": track}))

    # -- model mismatch -------------------------------------------------------------------------
    def _sample_plant(self) -> dict[str, float]:
        """This episode's factors: the fixed ones as given, the ranges drawn uniformly."""
        factors = dict.fromkeys(self.mismatch_keys, 1.0)
        for key, value in self.mismatch.items():
            factors[key] = value if isinstance(value, float) else self.np_random.uniform(*value)
        return factors

    def set_plant_factors(self, factors: dict[str, float]) -> None:
        """Scale the nominal mass, inertia and actuator gains of the MjModel by `factors`.

        The MjModel is the true plant; `self.params` (and the baseline) stay nominal. MuJoCo's
        motors apply gain·gear·ctrl, so the gain scales a motor's force and its limit alike.
        """
        if factors == self.plant:
            return
        model, body, nominal = self.model, self.model.body("vehicle").id, self._nominal_plant
        model.body_mass[body] = nominal["mass"] * factors["mass"]
        model.body_inertia[body] = nominal["inertia"] * factors["inertia"]
        model.actuator_gainprm[:, 0] = nominal["actuator_gain"] * factors["actuator_gain"]
        self._apply_plant(factors)
        mujoco.mj_setConst(model, self.data)  # subtree masses, mean inertia (contact solver)
        self.plant = factors

    # -- helpers --------------------------------------------------------------------------------
    def _check_scenario(self, scenario: str) -> None:
        if not isinstance(scenario, str) or scenario not in self.scenarios:
            raise ValueError(f"unknown scenario {scenario!r}; choose one of {self.scenarios}")

    @property
    def episode_steps(self) -> int:
        """Env steps since the reset (0 at the episode's first observation)."""
        return self._steps

    def rigid_state(self) -> RigidState:
        """The vehicle's state in the book's frames (see `inertial_gym.models.frames`)."""
        return state_from_mujoco(self.data.qpos[:7], self.data.qvel[:6])

    def _compared_row(self) -> np.ndarray:
        """The target at this step as the observation compares the state with it: the track's
        row, through `target_rows_for_state`."""
        data = self.data
        return self.target_rows_for_state(
            self._track.row(self._steps, data.time), data.qpos, data.qvel
        )

    def _observe(self, action: np.ndarray) -> tuple[Tracking, bool]:
        """A step's observation (book frames), reward, errors and reward terms against the
        target (`_compared_row`), and whether the state is sane (`tracking_mujoco`, as the
        batched env's); records the target compared with (`target`). With perturbations, the
        observation reads the sensed state and leaves the delay line (`Disturbances`); the
        reward and the errors read the true state."""
        data = self.data
        qpos, qvel = data.qpos, data.qvel
        row = self._compared_row()
        step, sane = tracking_mujoco(
            qpos,
            qvel,
            row,
            action,
            self._weight_table,
            self._trim,
            np.array((self.success_position_m, self.success_attitude_rad)),
            self.error_scale,
            self.max_speed,
        )
        disturbance = self._disturbance
        if disturbance is not None:
            obs = step.obs
            if disturbance.config.senses:
                true_state = self.rigid_state()
                batch = RigidState(*(x[None] for x in true_state))
                samples = unpack_samples(row[None])
                obs = self.sensed_observation(batch, samples, data.sensordata[None], ALL_WORLDS)[0]
            step = step._replace(obs=disturbance.delay_observation(obs[None], ALL_WORLDS)[0])
        self._shown = row  # the marker moves there when a frame is drawn (`render`)
        return step, sane

    def observation(self) -> np.ndarray:
        """The observation of MuJoCo's present state (after `set_state`, say) against the target
        at MjData.time: a step's, without its sensors' noise or delay."""
        if self._track is None:
            raise ResetNeeded("Cannot call env.observation() before calling env.reset()")
        data = self.data
        return observe_mujoco(data.qpos, data.qvel, self._compared_row(), self.error_scale)[0]

    def sensed_observation(
        self,
        s: RigidState,
        sample: TargetSample,
        sensordata: np.ndarray | None,
        sel: Any,
        disturbance: Disturbances | None = None,
    ) -> np.ndarray:
        """The observations (m, dim) of m worlds of true states `s` (batched) as the sensors
        see them (`Disturbances.sense`): with `imu`, the gyro's rate and the accelerometer's
        reading from MuJoCo's `sensordata` (m, nsensordata) (None, at a reset: ω_r and −Rᵀg,
        see `inertial_gym.envs.perturbations`), appended to the observation."""
        disturbance = self._disturbance if disturbance is None else disturbance
        imu = None
        if disturbance.config.imu:
            if sensordata is None:
                imu = (s.omega_r, -self._gravity * s.R[:, 2, :])  # R^T g, g = (0, 0, g)
            else:
                gyro, accelerometer = (sensordata[:, c] for c in self._imu_columns)
                imu = (flip_vector(gyro), flip_vector(accelerometer))
        sensed, acceleration = disturbance.sense(s, sel, imu)
        obs = self._observation_of(sensed, sample)
        return obs if acceleration is None else np.concatenate([obs, acceleration], axis=-1)

    def _observation_of(self, s: RigidState, sample: TargetSample) -> np.ndarray:
        """The observation of state `s` (one world or a batch): `observe`'s, errors aside."""
        return observe(s, sample, self.error_scale)[0]

    def target(self) -> TargetSample | None:
        """The target (book frames) the last observation compared the state with (None before
        the first reset); the ``target`` mocap body shows it in every rendered frame."""
        return None if self._shown is None else unpack_samples(self._shown)

    def render(self) -> Any:
        """MujocoEnv's render, the target marker first moved to `target` (a step does not move
        it: nothing but a frame reads it)."""
        sample = self.target()
        if sample is not None:
            self.show_target(sample)
        return super().render()

    def show_target(self, sample: TargetSample) -> None:
        """Move the target marker (the mocap body ``target``) to the sample's pose (one world)."""
        self._shown = pack_samples(sample)
        self.data.mocap_pos[self._target_mocap] = flip_vector(sample.p)
        self.data.mocap_quat[self._target_mocap] = matrix_to_quat(flip_rotation(sample.R))

    def _info(self, diverged: bool, crashed: bool, far: bool) -> dict[str, Any]:
        limits = (self.success_position_m, self.success_attitude_rad)
        return step_info(float(self.data.time), *self._errors, limits, crashed, far, diverged)

    def _divergence_warning_count(self) -> int:
        count = self._warning_counts  # a view of MjData's counters (`_read_model`)
        bad_qpos, bad_qvel, bad_qacc = DIVERGENCE_WARNINGS
        return int(count[bad_qpos]) + int(count[bad_qvel]) + int(count[bad_qacc])
