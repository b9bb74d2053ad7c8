"""Native batched envs: N worlds of one vehicle in one process, stepped as arrays.

`InertialVectorEnv` is a `gymnasium.vector.VectorEnv` with the observation, action, reward,
termination, truncation and auto-reset semantics of N copies of the vehicle's single env in a
`gymnasium.vector.SyncVectorEnv` (tested: the physics states are bit-identical, observations
and rewards agree to ~1e-12). Each vehicle module defines its own (``QuadrotorVectorEnv`` ...),
registered as the env id's ``vector_entry_point``::

    envs = gymnasium.make_vec("inertial_gym/Quadrotor-v0", num_envs=1024,
                              vectorization_mode="vector_entry_point")

How a step runs, with no Python loop over worlds:

- **Physics**: a backend (`inertial_gym.envs.physics`) steps every world from the state vectors
  the env keeps: `mujoco.batch` on a thread pool ("cpu", float64) or MuJoCo Warp ("warp"). A
  mismatched world's plant is the few values `InertialEnv.plant_fields` names, per world.
- **Targets**: each world's target is tabulated at its step times (`TargetTrack`, the rows the
  single env reads too) and a step gathers one row per world; a static target's one row is
  kept apart from the tables (a batch draw's `StaticTargets` write them all at once).
- **Observation, reward, termination**: `tracking_states` (the compiled kernel of
  `tracking_mujoco`, the single env's, reading the states and target rows in place),
  `is_success` and the vehicle's hooks on arrays with a leading world axis; the baselines
  take the (N, 33) observations as they are.

Resets (at the start and as worlds end) draw each world's episode, the task and the plant,
with one single env of the vehicle, the *sampler*, given each world's own generator
(`InertialEnv.draw_episodes`, all the resetting worlds at once): draw for draw the single
env's. The rest of a reset runs on arrays over the worlds being reset, with the single env's
formulas: the start states, the trim, the first observation and the infos. The batched env
calls the sampler through its public names only (see `inertial_gym.envs.base`); `call_world`
hands it a world's `Episode` and takes it back.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from inertial_gym.envs.base import Episode, InertialEnv
from inertial_gym.envs.checks import (
    check_actions,
    check_integer,
    check_number,
    check_reward_weights,
)
from inertial_gym.envs.perturbations import Disturbances
from inertial_gym.envs.physics import (
    CTRL,
    XFRC_APPLIED,
    BatchBackend,
    DirectBackend,
    get_state,
    state_slices,
)
from inertial_gym.envs.targets import (
    TABLE_STEPS,
    TARGET_SIZE,
    StaticTargets,
    TargetTrack,
    advance_tracks,
    make_tracks,
    unpack_samples,
)
from inertial_gym.envs.tracking import (
    INFO_KEYS,
    REWARD_TERMS,
    WEIGHT_KEYS,
    hold_diverged,
    step_info,
    tracking_mujoco,
    tracking_states,
    weight_table,
)
from inertial_gym.models.frames import state_from_mujoco

BACKENDS = ("cpu", "warp")
TASK_LIMITS = ("success_position_m", "success_attitude_rad", "max_distance_m")
PER_WORLD_ATTRIBUTES = frozenset({"plant", "reward_weights", *TASK_LIMITS})
"""The single-env attributes a batched env keeps per world (`get_world_attr`); ``plant`` is
drawn at each reset (`mismatch`) and read-only."""
_INFO_MASKS = [f"_{key}" for key in (*INFO_KEYS, "reward_terms")]
_TERM_MASKS = [f"_{key}" for key in REWARD_TERMS]
"""A step's info's masks (in one allocation, `step`): the info's keys', the reward terms'."""
READ_ONLY_ATTRIBUTES = frozenset({"plant", "frame_skip", "mismatch", "model", "data", "params"})
"""Attributes a batched env fixed at construction (its backend and arrays depend on them)."""


def _make_backend(
    name: str, model: mujoco.MjModel, num_worlds: int, nthread: int | None, device: str | None
) -> Any:
    """The backend `name` (one of BACKENDS, checked by the env before anything is built)."""
    if name == "cpu":  # one world: mj_step in this thread costs less than a pool's call
        if num_worlds == 1:
            return DirectBackend(model, num_worlds)
        return BatchBackend(model, num_worlds, nthread=nthread)
    from inertial_gym.envs.physics_warp import WarpBackend  # needs the "warp" extra

    return WarpBackend(model, num_worlds, device=device)


def _check_time_limit(value: Any) -> int | None:
    """`max_episode_steps` as `gymnasium.make` takes it (its `TimeLimit`: a positive int; -1:
    no limit), or None (no limit): the int, or None for no limit; TypeError or ValueError
    naming it otherwise (a bool, a float or a string is not an int)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(
            "max_episode_steps must be a positive integer, or -1 or None for no time limit, "
            f"got {type(value).__name__} {value!r}"
        )
    if value == -1:
        return None
    if value < 1:
        raise ValueError(
            "max_episode_steps must be a positive integer, or -1 or None for no time limit, "
            f"got {value!r}"
        )
    return int(value)


class InertialVectorEnv(VectorEnv):
    """N worlds of `env_class`, batched; see the module docstring.

    Arguments: `num_envs`; `max_episode_steps` (a positive int, as `gymnasium.make` takes it;
    -1 or None: never truncated; `gymnasium.make_vec` passes the registration's time limit
    unless given one, and passes a None given as it is); `backend` ("cpu" or "warp"); `nthread`
    (the CPU backend's threads, default every core); `device` (Warp's, e.g. "cuda:0" or
    "cpu"); `autoreset_mode` (Gymnasium's `AutoresetMode`, default NEXT_STEP as
    SyncVectorEnv; SAME_STEP puts the final observation and info in ``info["final_obs"]``
    and ``info["final_info"]``); every other keyword goes to the single env (scenario,
    mismatch, reward_weights, ...). `render_mode="rgb_array"` renders world 0.

    The observations `step` and `reset` return are the env's own array, not a copy: the env
    never writes into an array it has returned (a later write copies it first), so the
    caller may keep it as SyncVectorEnv's.

    A batched env cannot be copied or pickled (a TypeError says so): its backend's MuJoCo
    batch, Warp arrays and threads cannot. Make another with the same arguments and seed (the
    same episodes, draw for draw); a single env copies and pickles mid-episode.
    """

    env_class: ClassVar[type[InertialEnv]]

    def __init__(
        self,
        num_envs: int = 1,
        *,
        max_episode_steps: int | None = None,
        backend: str = "cpu",
        nthread: int | None = None,
        device: str | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **kwargs: Any,
    ) -> None:
        if not isinstance(num_envs, int | np.integer) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if backend not in BACKENDS:
            raise ValueError(f"unknown backend {backend!r}; choose one of {BACKENDS}")
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        self.num_envs = int(num_envs)
        self.max_episode_steps = _check_time_limit(max_episode_steps)
        self._sampler = sampler = self.env_class(**kwargs)
        self.render_mode = sampler.render_mode
        self.metadata = {
            **sampler.metadata,
            "render_modes": ["rgb_array"],
            "autoreset_mode": self.autoreset_mode,
        }
        self.single_observation_space = sampler.observation_space
        self.single_action_space = sampler.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

        n, model = self.num_envs, sampler.model
        self._slices = state_slices(model)
        qpos_columns, qvel_columns = self._slices["qpos"], self._slices["qvel"]
        self._state_columns = (qpos_columns.start, model.nq, qvel_columns.start, model.nv)
        self._time_column = self._slices["time"].start
        self._frame_skip = sampler.frame_skip
        self._timestep = model.opt.timestep
        # a CTRL | XFRC_APPLIED control vector: ctrl, then every body's xfrc_applied
        self._ncontrol = model.nu + 6 * model.nbody
        self._per_world_plant = bool(sampler.mismatch)
        self.backend = _make_backend(backend, model, n, nthread, device)
        self._state = np.zeros((n, self.backend.nstate))
        self._obs = np.zeros((n, self.single_observation_space.shape[0]))
        self._obs_returned = False  # `_obs` is the array the last step or reset returned
        self._errors = np.zeros((n, 2))  # position (m) and attitude (rad) errors of the last obs
        self._steps = np.zeros(n, dtype=np.int64)  # env steps since each world's reset
        self._rows = np.zeros((n, TABLE_STEPS, TARGET_SIZE))  # each world's target table
        self._static_rows = np.zeros((n, TARGET_SIZE))  # a static target's row, not in a table
        self._row_start = np.zeros(n, dtype=np.int64)  # the step of the table's first row
        self._row_count = np.zeros(n, dtype=np.int64)  # the rows of the table (`TargetTrack`)
        self._static = np.zeros(n, dtype=bool)  # static targets read row 0 forever
        self._tracks: list[Any] = [None] * n
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._task_rng_states: list[dict[str, Any] | None] = [None] * n
        self._scenarios: list[str] = [sampler.scenario] * n  # each world's episode's
        # a world's physics state after its reset: MuJoCo's reset state (mj_resetData, as the
        # single env's reset) with the start's qpos and qvel written in
        mujoco.mj_resetData(model, sampler.data)
        self._reset_state = get_state(model, sampler.data)
        self._plant_arrays = np.ones((n, len(sampler.mismatch_keys)))
        self._trims = np.zeros((n, model.nu))  # each world's trim action (`trim_actions`)
        self._needs_reset = np.zeros(n, dtype=bool)
        self._world_index = np.arange(n)
        # each world's reward weights, as `tracking_mujoco` reads them (`weight_table`)
        self._weight_table = np.repeat(weight_table(sampler.reward_weights)[None], n, axis=0)
        # each world's TASK_LIMITS, a column each (`_limits` holds views of them); the first two
        # are the success thresholds `tracking_mujoco` reads
        table = np.array([[getattr(sampler, name) for name in TASK_LIMITS]] * n, dtype=float)
        self._limits = {name: table[:, k] for k, name in enumerate(TASK_LIMITS)}
        self._success_limits = table[:, :2]
        config = sampler.perturbations
        self._disturbance = (
            None
            if config is None
            else Disturbances(config, n, model.nu, self.single_observation_space.shape[0])
        )
        self._one_world = n == 1 and config is None  # `_step_one` steps it

    def __reduce_ex__(self, protocol: Any) -> Any:
        """Refused: copy.copy, copy.deepcopy and pickle all come here (see the class's
        docstring)."""
        raise TypeError(
            f"{type(self).__name__} cannot be copied or pickled (its physics backend cannot); "
            "make another with the same arguments and reset it with the same seed, or copy a "
            "single env (gymnasium.make)"
        )

    # -- the single env's face --------------------------------------------------------------
    @property
    def vehicle(self) -> str:
        """The vehicle's name (as the single env's)."""
        return self.env_class.vehicle

    @property
    def baseline_class(self) -> type:
        """The single env's baseline (`make_baseline` reads it)."""
        return self.env_class.baseline_class

    @property
    def sampler(self) -> InertialEnv:
        """The single env that draws the tasks and plants (and renders world 0)."""
        return self._sampler

    @property
    def frame_skip(self) -> int:
        """MuJoCo steps per env step (the single env's)."""
        return self._frame_skip

    @property
    def physics_states(self) -> np.ndarray:
        """Every world's MuJoCo state (N, nstate), `mjSTATE_FULLPHYSICS` as the backend steps
        it (a copy)."""
        return self._state.copy()

    @property
    def episode_steps(self) -> np.ndarray:
        """Each world's env steps since its reset (0 at its episode's first observation)."""
        return self._steps.copy()

    @property
    def plants(self) -> list[dict[str, float]]:
        """The plant factors of every world (see the single env's `mismatch`)."""
        keys = self._sampler.mismatch_keys
        return [dict(zip(keys, row.tolist(), strict=True)) for row in self._plant_arrays]

    # -- per-world attributes and methods (what SB3's VecEnv asks of each env) -----------------
    def get_world_attr(self, name: str, worlds: Sequence[int]) -> list[Any]:
        """Attribute `name` of each world as its single env would answer: ``plant`` and the
        `PER_WORLD_ATTRIBUTES` per world; any other attribute is one all worlds share (the
        sampler's: ``scenario``, ``params``, ``frame_skip``, ``mismatch``, ...)."""
        if name == "plant":
            plants = self.plants
            return [plants[i] for i in worlds]
        if name == "reward_weights":
            column = {key: k for k, key in enumerate(WEIGHT_KEYS)}
            keys = self._sampler.default_reward_weights
            return [{k: float(self._weight_table[i, column[k]]) for k in keys} for i in worlds]
        if name in TASK_LIMITS:
            return [float(self._limits[name][i]) for i in worlds]
        value = getattr(self._sampler, name)
        return [value] * len(worlds)

    def set_world_attr(self, name: str, value: Any, worlds: Sequence[int]) -> None:
        """Set attribute `name` of the worlds `worlds`, checked as the single env's constructor
        checks it: the `PER_WORLD_ATTRIBUTES` per world; a shared attribute only for all worlds
        at once (it is the sampler's: the worlds' next resets read it)."""
        worlds = list(worlds)
        if name == "reward_weights":
            checked = check_reward_weights(value, self._sampler.default_reward_weights)
            self._weight_table[worlds] = weight_table(checked)
        elif name in TASK_LIMITS:
            self._limits[name][worlds] = check_number(name, value)
        elif name in READ_ONLY_ATTRIBUTES:
            raise AttributeError(
                f"{name} of a batched env is fixed at construction; make a new env to change it"
            )
        elif sorted(set(worlds)) != list(range(self.num_envs)):
            raise ValueError(
                f"{name} is shared by all worlds of a batched env: set it for every index, or "
                f"set one of the per-world attributes {sorted(PER_WORLD_ATTRIBUTES)}"
            )
        else:
            setattr(self._sampler, name, value)

    def call_world(self, name: str, worlds: Sequence[int], *args: Any, **kwargs: Any) -> list:
        """Call the single env's method `name` on each world in turn: the sampler takes the
        world's episode (state, plant, target, step count, generator, task limits), runs the
        method, and the world takes back whatever it changed."""
        results = []
        for i in worlds:
            self._load_world(int(i))
            results.append(getattr(self._sampler, name)(*args, **kwargs))
            self._store_world(int(i))
        return results

    # -- Gymnasium VectorEnv API ------------------------------------------------------------
    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every world, or those of ``options["reset_mask"]`` (an (N,) bool array).

        `seed`: an int seeds world i with seed + i (as SyncVectorEnv), a list one per world.
        Other options (e.g. ``scenario``) go to every world's reset.
        """
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        worlds = self._world_index if mask is None else np.flatnonzero(self._check_mask(mask))
        seeds = self._check_seeds(seed)  # every check before any world changes
        self._sampler.check_reset_options(options)
        infos = self._reset_worlds(worlds, [seeds[i] for i in worlds], options, {})
        self._needs_reset[worlds] = False
        return self._returned_obs(), infos

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        actions = check_actions(actions, self.action_space.shape)
        if self._one_world and not self._needs_reset[0]:
            values, bools = self._step_one(actions[0])
            resetting = None
        else:
            values, bools, resetting = self._step_batch(actions)
        rewards, terminated, truncated = values[0], bools[0], bools[1]
        terms = dict(zip(REWARD_TERMS, values[4:], strict=True))
        infos = step_info(
            values[1],
            values[2],
            values[3],
            (self._limits["success_position_m"], self._limits["success_attitude_rad"]),
            bools[2],
            bools[3],
            bools[4],
        )
        masks = np.ones((len(_INFO_MASKS) + len(_TERM_MASKS), self.num_envs), dtype=bool)
        info_masks, term_masks = masks[: len(_INFO_MASKS)], masks[len(_INFO_MASKS) :]
        infos.update(zip(_INFO_MASKS, info_masks, strict=True))
        infos["reward_terms"] = terms
        terms.update(zip(_TERM_MASKS, term_masks, strict=True))
        done = terminated | truncated
        if resetting is not None:  # NEXT_STEP: these worlds were reset instead of stepped
            worlds = np.flatnonzero(resetting)
            infos = self._reset_worlds(worlds, [None] * len(worlds), {}, infos)
            self._needs_reset[resetting] = False
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            self._needs_reset |= done
        elif self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            infos = self._reset_same_step(done, infos)
            resetting = done
        if resetting is not None:  # a reset's info has no reward, as the single env's
            for key in REWARD_TERMS:
                terms[key][resetting] = 0.0
                terms[f"_{key}"][resetting] = False
            infos["_reward_terms"][resetting] = False
            if resetting.all():  # no world's info has them (as SyncVectorEnv's)
                del infos["reward_terms"], infos["_reward_terms"]
        return self._returned_obs(), rewards, terminated, truncated, infos

    def _step_batch(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, Any]:
        """The worlds' step as arrays: this step's values (rows: the reward, the time, the
        errors, the reward's terms in `REWARD_TERMS`' order) and flags (rows: terminated,
        truncated, crashed, out_of_arena, diverged), each (·, N) and fresh (the caller keeps
        them), and the worlds NEXT_STEP resets instead of stepping them (a mask, or None)."""
        n = self.num_envs
        stepped = resetting = None
        if self.autoreset_mode == AutoresetMode.NEXT_STEP and self._needs_reset.any():
            resetting = self._needs_reset.copy()
            stepped = np.flatnonzero(~resetting)
            if self._disturbance is None and 64 * (n - stepped.size) <= n:
                # at most 1/64 of the worlds are being reset: all are stepped, and those few's
                # results are dropped (zeroed below; their reset writes their state,
                # observation and errors): arrays over all worlds cost less than gathers over
                # all but a few (at 4096 worlds ~0.5 ms a step against ~0.1 ms of physics),
                # and the others' steps are the same (each world's physics and formulas are
                # its own). Not with perturbations: a world's step advances their draws.
                stepped = None
        values, bools = np.zeros((4 + len(REWARD_TERMS), n)), np.zeros((5, n), dtype=bool)
        if stepped is None or stepped.size:
            self._step_worlds(actions, stepped, values, bools)
            if stepped is None and resetting is not None:  # the dropped results (above)
                values[:, resetting], bools[:, resetting] = 0.0, False
        values[1] = self._state[:, self._time_column]
        values[2:4] = self._errors.T
        return values, bools, resetting

    def render(self) -> np.ndarray | None:
        """World 0 through the sampler's renderer (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; make the env with one")
            return None
        if self.render_mode != "rgb_array":
            raise ValueError("a batched env renders only render_mode='rgb_array' (world 0)")
        sampler, data = self._sampler, self._sampler.data
        mujoco.mj_setState(sampler.model, data, self._state[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
        sampler.show_target(unpack_samples(self._target_rows(slice(0, 1))[0]))
        mujoco.mj_forward(sampler.model, data)
        return sampler.render()

    def close_extras(self, **kwargs: Any) -> None:
        self.backend.close()
        self._sampler.close()

    # -- the hot path -----------------------------------------------------------------------
    def _step_one(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`_step_batch` of a batch of one world without perturbations, on the one-world
        branches of the formulas (`tracking_mujoco`, `crashed_state`, `hold_diverged` on
        floats and bools, as the single env runs them): at N = 1 the batched branches' arrays
        and checks cost more than the world's step. The same values (tests/test_vector.py)."""
        sampler, time_column = self._sampler, self._time_column
        before = self._state[0]
        expected_time = float(before[time_column])  # MuJoCo adds the timestep once per mj_step
        for _ in range(self._frame_skip):
            expected_time = expected_time + self._timestep
        ctrl = sampler.action_to_ctrl(action)
        states, sensordata, reset = self._physics(before[None], ctrl[None], None)
        state, sensordata = states[0], sensordata[0]
        self._state[0] = state
        steps = int(self._steps[0]) + 1
        self._steps[0] = steps
        qpos, qvel = state[self._slices["qpos"]], state[self._slices["qvel"]]
        rows = sampler.target_rows_for_state(self._target_rows(0), qpos, qvel)
        task = (self._weight_table[0], self._trims[0], self._success_limits[0],
                sampler.error_scale, sampler.max_speed)  # fmt: skip
        step, sane = tracking_mujoco(qpos, qvel, rows, action, *task)
        time = float(state[time_column])
        diverged = bool(reset[0]) or time != expected_time or not sane  # as `_step_worlds`
        crashed = bool(sampler.crashed_state(qpos, qvel, sensordata))
        far = step.position_error > float(self._limits["max_distance_m"][0])
        if diverged:
            last_errors = (float(self._errors[0, 0]), float(self._errors[0, 1]))
            step, crashed, far = hold_diverged(True, step, crashed, far, self._obs[0], last_errors)
        self._obs, self._obs_returned = step.obs[None], False  # a fresh array (`_step_worlds`)
        self._errors[0] = step.position_error, step.attitude_error
        truncated = self.max_episode_steps is not None and steps >= self.max_episode_steps
        terms = [step.terms[key] for key in REWARD_TERMS]
        values = [step.reward, time, step.position_error, step.attitude_error, *terms]
        flags = [diverged or crashed or far, truncated, crashed, far, diverged]
        return np.array(values)[:, None], np.array(flags)[:, None]

    def _step_worlds(
        self,
        actions: np.ndarray,
        stepped: np.ndarray | None,
        values: np.ndarray,
        bools: np.ndarray,
    ) -> None:
        """Step the worlds `stepped` (None: all) and write their results into `values` and
        `bools` (`_step_batch`'s rows)."""
        disturbance, sampler = self._disturbance, self._sampler
        sel: Any = slice(None) if stepped is None else stepped
        action = actions[sel]
        before = self._state[sel]
        expected_time = before[:, self._time_column]  # MuJoCo adds the timestep once per mj_step
        for _ in range(self._frame_skip):
            expected_time = expected_time + self._timestep
        if disturbance is None:
            ctrl, wrench, flow = sampler.action_to_ctrl(action), None, None
        else:  # the single env's formulas (`InertialEnv.step`) on the stepped worlds
            applied, wrench, flow = disturbance.step_inputs(
                action, before[:, self._slices["qvel"]][:, :3], sel, sampler.wind_drag
            )
            ctrl = sampler.action_to_ctrl(applied)
        state, sensordata, reset = self._physics(before, ctrl, stepped, wrench, flow)
        if disturbance is not None:
            disturbance.advance(sel, self._world_index[sel])
        self._state[sel] = state
        self._steps[sel] += 1
        qpos, qvel = state[:, self._slices["qpos"]], state[:, self._slices["qvel"]]
        rows = sampler.target_rows_for_state(self._target_rows(sel), qpos, qvel)
        task = (self._weight_table[sel], self._trims[sel], self._success_limits[sel],
                sampler.error_scale, sampler.max_speed)  # fmt: skip
        # the kernel reads the states and the rows in place (`tracking_states`)
        states = self._state if stepped is None else self._state[sel]
        step, sane = tracking_states(states, self._state_columns, rows, action, *task)
        # MuJoCo reset a world after a bad qpos/qvel/qacc (the backend's warning counters, or
        # its clock went back), or the state left sane bounds: the single env's test
        diverged = reset | (state[:, self._time_column] != expected_time) | np.logical_not(sane)
        if disturbance is not None:
            obs = step.obs
            if disturbance.config.senses:
                true_state = state_from_mujoco(qpos[:, :7], qvel[:, :6])
                sample = unpack_samples(rows)
                obs = sampler.sensed_observation(true_state, sample, sensordata, sel, disturbance)
            step = step._replace(obs=disturbance.delay_observation(obs, sel))
        crashed = sampler.crashed_state(qpos, qvel, sensordata)
        far = step.position_error > self._limits["max_distance_m"][sel]
        if diverged.any():  # (else `hold_diverged` returns the step)
            last_errors = (self._errors[sel, 0], self._errors[sel, 1])
            step, crashed, far = hold_diverged(
                diverged, step, crashed, far, self._obs[sel], last_errors
            )
        if type(sel) is slice:  # every world: the formulas' fresh array becomes `_obs`
            self._obs, self._obs_returned = step.obs, False
        else:
            self._owned_obs()[sel] = step.obs
        self._errors[sel, 0], self._errors[sel, 1] = step.position_error, step.attitude_error
        values[0, sel] = step.reward
        for k, key in enumerate(REWARD_TERMS):
            values[4 + k, sel] = step.terms[key]
        bools[0, sel] = diverged | crashed | far
        if self.max_episode_steps is not None:
            bools[1, sel] = self._steps[sel] >= self.max_episode_steps
        bools[2, sel], bools[3, sel], bools[4, sel] = crashed, far, diverged

    def _physics(
        self,
        state: np.ndarray,
        ctrl: np.ndarray,
        worlds: np.ndarray | None,
        wrench: np.ndarray | None = None,
        flow: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """frame_skip steps of the worlds with `ctrl` (n, nu) held, or (n, frame_skip, nu) one
        row per step (a lagged actuator), and the disturbance `wrench` (n, 6; MuJoCo frame,
        the vehicle's xfrc_applied) held (a vehicle with state-dependent forces refreshes them
        every step instead: `InertialEnv.substep_controls`, which also takes the `flow`; a
        backend in the calling thread runs the vehicle's `substep_world` on each world, its
        single env's call); returns the states, the sensor data and whether MuJoCo reset a
        world in a step."""
        hook = self._sampler.substep_controls
        if hook is None:  # held controls: one backend call for the env step (`step_held`)
            spec, control = CTRL, ctrl
            if wrench is not None:
                spec, control = CTRL | XFRC_APPLIED, np.zeros(ctrl.shape[:-1] + (self._ncontrol,))
                control[..., : ctrl.shape[-1]] = ctrl
                start = self._sampler.xfrc_column
                control[..., start : start + 6] = wrench if ctrl.ndim == 2 else wrench[:, None]
            if ctrl.ndim == 2:
                return self.backend.step_held(state, control, self._frame_skip, spec, worlds)
            return self.backend.step(state, control, spec, worlds)
        plants = self._plant_arrays if worlds is None else self._plant_arrays[worlds]
        each, world_step = getattr(self.backend, "step_each", None), self._sampler.substep_world
        if each is not None and world_step is not None:  # the single env's call, world by world

            def advance(row: int, model: mujoco.MjModel, data: mujoco.MjData) -> None:
                f = None if flow is None else flow[row]
                w = None if wrench is None else wrench[row]
                if ctrl.ndim == 2:
                    world_step(model, data, ctrl[row], plants[row], self._frame_skip, f, w)
                    return
                for u in ctrl[row]:  # a lagged actuator: one row per mj_step
                    world_step(model, data, u, plants[row], 1, f, w)

            return each(state, worlds, advance)
        reset = np.zeros(len(state), dtype=bool)
        for j in range(self._frame_skip):
            qpos, qvel = state[:, self._slices["qpos"]], state[:, self._slices["qvel"]]
            control, spec = hook(
                qpos, qvel, ctrl if ctrl.ndim == 2 else ctrl[:, j], plants, flow, wrench
            )
            state, sensordata, reset_now = self.backend.step(
                state, control[:, None, :], spec, worlds
            )
            state = state.copy()  # the backend reuses its output arrays
            reset |= reset_now
        return state, sensordata, reset

    def _returned_obs(self) -> np.ndarray:
        """`_obs`, given to the caller of `step` or `reset` without a copy (N × dim floats: at
        4096 worlds a copy cost ~0.2 ms a step): nothing writes into it from then on
        (`_owned_obs`), and the next step over every world makes a new one."""
        self._obs_returned = True
        return self._obs

    def _owned_obs(self) -> np.ndarray:
        """`_obs` to write into: a copy of it first if the caller holds it (`_returned_obs`)."""
        if self._obs_returned:
            self._obs, self._obs_returned = self._obs.copy(), False
        return self._obs

    def _target_rows(self, sel: int | slice | np.ndarray) -> np.ndarray:
        """Each stepped world's target row at its step (a static target's one row, from
        `_static_rows`: a gather from the (N, TABLE_STEPS, TARGET_SIZE) tables would touch a
        page per world); one world's row (TARGET_SIZE,) for an int `sel`."""
        if type(sel) is int:  # one world: the same rule on scalars
            if self._static[sel]:
                return self._static_rows[sel]
            if self._steps[sel] - self._row_start[sel] >= self._row_count[sel]:
                self._advance_track(sel)
            return self._rows[sel, self._steps[sel] - self._row_start[sel]]
        static = self._static[sel]
        if static.all():  # (read only, as every caller reads them: a view for a slice)
            return self._static_rows[sel]
        worlds = self._world_index[sel]
        out = self._static_rows[worlds]  # a copy; the moving targets' rows replace theirs
        moving = worlds[~static]
        col = self._steps[moving] - self._row_start[moving]
        late = col >= self._row_count[moving]
        if late.any():
            self._advance_tracks(moving[late].tolist())
            col = self._steps[moving] - self._row_start[moving]
        out[~static] = self._rows[moving, col]
        return out

    def _advance_track(self, world: int) -> None:
        track = self._tracks[world]
        track.advance()
        self._set_rows(world, track)

    def _advance_tracks(self, worlds: list[int]) -> None:
        """`_advance_track` of each world, their next tables made together (`advance_tracks`:
        one call per pose kernel)."""
        tracks = [self._tracks[i] for i in worlds]
        advance_tracks(tracks)
        for i, track in zip(worlds, tracks, strict=True):
            self._set_rows(i, track)

    # -- resets -----------------------------------------------------------------------------
    def _reset_worlds(
        self,
        worlds: np.ndarray,
        seeds: list[int | None],
        options: dict[str, Any],
        infos: dict[str, Any],
    ) -> dict[str, Any]:
        """Reset `worlds` (seeded by `seeds`) and add their reset infos to `infos`.

        Each world draws its episode with its own generator, as its single env would, draw
        for draw: the sampler's `draw_episodes` of all of them at once (a vehicle whose
        `_sample_tasks` works on arrays transforms their draws together); the rest runs on
        arrays over the worlds, with the single env's formulas: the start states
        (`start_qpos_qvel`), the first observation (`observe_mujoco`, step 0 of each world's
        `TargetTrack`), the info.
        """
        if len(worlds) == 0:
            return infos
        sampler = self._sampler
        scenario = options.get("scenario", sampler.scenario)
        ids = worlds.tolist()
        for i, seed in zip(ids, seeds, strict=True):
            if seed is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seed)
        draws = sampler.draw_episodes(scenario, [self._rngs[i] for i in ids])
        plants = draws.plants
        for j, i in enumerate(ids):
            self._task_rng_states[i] = draws.task_rng_states[j]
            self._scenarios[i] = scenario
        self._set_targets(worlds, draws.targets)
        self._set_world_plants(worlds, plants)
        qpos, qvel = sampler.start_qpos_qvel(draws.starts)
        self._steps[worlds] = 0
        first = self._target_rows(worlds)
        hover = sampler.hover_actions(unpack_samples(first))
        self._trims[worlds] = sampler.trim_actions(hover)
        disturbance = self._disturbance
        if disturbance is not None:
            disturbance.reset(ids, draws.perturbations, hover)
        state = np.repeat(self._reset_state[None], len(worlds), axis=0)
        state[:, self._slices["qpos"]] = qpos
        state[:, self._slices["qvel"]] = qvel
        self._state[worlds] = state
        obs, errors = sampler.reset_observations(first, qpos, qvel, worlds, disturbance)
        self._owned_obs()[worlds] = obs
        self._errors[worlds] = errors
        never = np.zeros(len(worlds), dtype=bool)
        limits = (
            self._limits["success_position_m"][worlds],
            self._limits["success_attitude_rad"][worlds],
        )
        values = {
            **step_info(np.zeros(len(worlds)), *errors.T, limits, never, never, never),
            "plant": {key: np.array([p[key] for p in plants]) for key in sampler.mismatch_keys},
        }
        if disturbance is not None:
            values["perturbation"] = disturbance.infos(ids)
        return self._add_infos(infos, values, worlds)

    def _add_infos(
        self, infos: dict[str, Any], values: dict[str, Any], worlds: np.ndarray
    ) -> dict[str, Any]:
        """`VectorEnv._add_info` for many worlds at once: `values` holds one array per key (or
        a dict of them) over `worlds`; each key gets its (N,) array and its `_key` mask."""
        for key, value in values.items():
            if isinstance(value, dict):
                array = self._add_infos(infos.get(key, {}), value, worlds)
            else:
                array = infos.get(key)
                if array is None:
                    array = np.zeros(self.num_envs, dtype=value.dtype)
                array[worlds] = value
            mask = infos.get(f"_{key}")
            if mask is None:
                mask = np.zeros(self.num_envs, dtype=bool)
            mask[worlds] = True
            infos[key], infos[f"_{key}"] = array, mask
        return infos

    def _set_targets(self, worlds: np.ndarray, targets: Sequence[Any]) -> None:
        """The resetting worlds' targets (`EpisodeDraws.targets`): each one's track, or for a
        batch of static poses (`StaticTargets`) their rows at once, each world's track made
        only when it is asked for (`_track`)."""
        if not isinstance(targets, StaticTargets):  # their first tables made together
            tracks = make_tracks(targets, self._timestep, self._frame_skip)
            for i, track in zip(worlds.tolist(), tracks, strict=True):
                self._set_track(i, track)
            return
        self._static_rows[worlds] = targets.rows()
        self._static[worlds], self._row_start[worlds] = True, 0
        self._row_count[worlds] = TABLE_STEPS  # as a static track's broadcast rows
        for j, i in enumerate(worlds.tolist()):
            self._tracks[i] = (targets, j)

    def _track(self, i: int) -> TargetTrack | None:
        """World i's track (None before its first reset), made now for a static pose of a
        batch draw (`_set_targets`): the track its single env would hold."""
        track = self._tracks[i]
        if isinstance(track, tuple):
            targets, j = track
            track = self._tracks[i] = TargetTrack(targets[j], self._timestep, self._frame_skip)
        return track

    def _set_track(self, i: int, track: TargetTrack) -> None:
        self._tracks[i] = track
        self._set_rows(i, track)
        self._static[i] = track.static

    def _set_rows(self, i: int, track: TargetTrack) -> None:
        count = len(track.rows)
        if track.static:  # static targets read row 0 only (`_target_rows`)
            self._static_rows[i] = track.rows[0]
        else:
            self._rows[i, :count] = track.rows
        self._row_count[i], self._row_start[i] = count, track.start

    def _set_world_plants(self, worlds: np.ndarray, plants: list[dict[str, float]]) -> None:
        """`_set_world_plant` of each resetting world: the factors as one write when the
        worlds share the nominal model."""
        if self._per_world_plant:
            for i, plant in zip(worlds.tolist(), plants, strict=True):
                self._set_world_plant(i, plant)
            return
        keys = self._sampler.mismatch_keys
        self._plant_arrays[worlds] = [[plant[key] for key in keys] for plant in plants]

    def _set_world_plant(self, i: int, plant: dict[str, float]) -> None:
        """World i's plant: its factors, and the MjModel fields they give (the sampler's
        `set_plant_factors` computes them) in the backend when plants differ between worlds."""
        sampler = self._sampler
        self._plant_arrays[i] = [plant[key] for key in sampler.mismatch_keys]
        if self._per_world_plant:
            sampler.set_plant_factors(plant)
            model = sampler.model
            self.backend.set_plant(i, {name: getattr(model, name) for name in sampler.plant_fields})

    def _store_world(self, i: int) -> None:
        """World i takes the single env's episode (after a call on it: `call_world`)."""
        sampler = self._sampler
        episode = sampler.episode()
        if episode is None:  # neither the world nor the single env has been reset
            return
        self._rngs[i] = episode.rng
        self._task_rng_states[i] = episode.task_rng_state
        self._scenarios[i] = episode.scenario
        self._state[i] = episode.physics
        self._owned_obs()[i] = episode.last_obs
        self._errors[i] = episode.errors
        self._steps[i] = episode.steps
        self._trims[i] = episode.trim
        self._set_track(i, episode.track)
        self._set_world_plant(i, episode.plant)
        if self._disturbance is not None:
            self._disturbance.put(i, episode.disturbance)

    def _load_world(self, i: int) -> None:
        """The single env takes world i's episode, as if it had run it (see `call_world`)."""
        sampler = self._sampler
        sampler.reward_weights = self.get_world_attr("reward_weights", [i])[0]
        for name in TASK_LIMITS:
            setattr(sampler, name, float(self._limits[name][i]))
        disturbance = self._disturbance
        track = self._track(i)
        if track is None:  # not reset yet: there is no episode to carry on
            return
        sampler.load_episode(
            Episode(
                self._rngs[i],
                self._task_rng_states[i],
                self._scenarios[i],
                self._state[i].copy(),
                self.plants[i],
                track,
                int(self._steps[i]),
                self._trims[i].copy(),
                tuple(self._errors[i].tolist()),
                self._obs[i].copy(),
                {} if disturbance is None else dict(disturbance.draws[i]),
                None if disturbance is None else disturbance.take(i),
            )
        )

    def _reset_same_step(self, done: np.ndarray, infos: dict[str, Any]) -> dict[str, Any]:
        """SAME_STEP: the ended worlds' final observation and info, then their reset."""
        final_obs = np.full(self.num_envs, None, dtype=object)
        final_info: dict[str, Any] = {}
        for key in INFO_KEYS:
            final_info[key] = np.where(done, infos[key], np.zeros_like(infos[key]))
            final_info[f"_{key}"] = done.copy()
        final_info["reward_terms"] = {
            key: np.where(done, value, 0.0) if not key.startswith("_") else done.copy()
            for key, value in infos["reward_terms"].items()
        }
        final_info["_reward_terms"] = done.copy()
        worlds = np.flatnonzero(done)
        for i in worlds:
            final_obs[i] = self._obs[i].copy()
        infos = self._reset_worlds(worlds, [None] * len(worlds), {}, infos)
        infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
        infos["final_info"], infos["_final_info"] = final_info, done.copy()
        return infos

    # -- checks -----------------------------------------------------------------------------
    def _check_seeds(self, seed: Any) -> list[int | None]:
        """One seed per world: None, an int (world i: seed + i) or a list of N ints or Nones;
        every seed a non-negative int (not a bool), as numpy's generators take."""
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            seeds: list[Any] = [int(seed) + i for i in range(self.num_envs)]
        elif isinstance(seed, list | tuple | np.ndarray):
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"expected {self.num_envs} seeds, got {len(seeds)}")
        else:
            raise TypeError(f"seed must be None, an int or a list of ints, got {seed!r}")
        return [
            None if s is None else check_integer(f"seed of world {i}", s, low=0)
            for i, s in enumerate(seeds)
        ]

    def _check_mask(self, mask: Any) -> np.ndarray:
        mask = np.asarray(mask)
        if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
            raise ValueError(f"reset_mask must be a bool array of shape ({self.num_envs},)")
        return mask
