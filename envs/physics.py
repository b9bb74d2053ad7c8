"""Physics backends of the batched envs: step N MuJoCo worlds of one model structure at once.

A backend holds nothing of the task: it takes the worlds' full physics states (MuJoCo's
``mjSTATE_FULLPHYSICS`` vectors: time, qpos, qvel, act, history, plugin state) and their
controls for `nstep` steps, and returns the states, the sensor readings after them and which
worlds diverged. The batched env (`inertial_gym.envs.vector`) keeps the states, so a world
reset is a row written, and the backends can be swapped without changing a result beyond their
arithmetic. A world's plant (its masses, inertias, gains: `set_plant`) costs only the values
that differ, not a model per world.

- `BatchBackend` (CPU, float64): MuJoCo's `mujoco.batch.Batch` on a persistent thread pool; the
  loop over worlds and steps is MuJoCo's C++, each step is `mj_step` itself, so a world here is
  bit-identical to the same world stepped by a single env. Per-world plant values are Batch's
  expanded model fields; MuJoCo's warning counters per world tell a divergence. `step` sets
  inputs before each step (a lagged actuator's); `step_held` holds them over the call (one
  `Batch.step`, no record per step), as an env step without a lag does.
- `DirectBackend` (CPU, float64): a few worlds by `mj_step` in the calling thread (the batched
  env's for N = 1), the same results as `BatchBackend` without its per-call costs.
- `inertial_gym.envs.physics_warp.WarpBackend` (GPU, float32): MuJoCo Warp.
"""

from __future__ import annotations

import copy
import ctypes
import os
from collections.abc import Callable, Mapping
from typing import Any

import mujoco
import numpy as np
from mujoco import batch

FULLPHYSICS = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
INTEGRATION = int(mujoco.mjtState.mjSTATE_INTEGRATION)
CTRL = int(mujoco.mjtState.mjSTATE_CTRL)
XFRC_APPLIED = int(mujoco.mjtState.mjSTATE_XFRC_APPLIED)

DIVERGENCE_WARNINGS = (
    int(mujoco.mjtWarning.mjWARN_BADQPOS),
    int(mujoco.mjtWarning.mjWARN_BADQVEL),
    int(mujoco.mjtWarning.mjWARN_BADQACC),
)
"""The warnings MuJoCo raises when it resets a world's state inside mj_step (bad qpos, qvel or
qacc): the single env and the CPU backend both read them as a divergence."""

_NUMBER = 1
"""The column of a warning's count in `mujoco.batch.Batch.warning` (mjWarningStat: lastinfo,
number)."""


def _abandon(inherited: object) -> None:
    """Never use or free a thread pool inherited through fork: its threads do not exist in this
    process, and freeing it (even at interpreter exit) would join them and abort. One extra
    reference that nothing releases keeps it (a few MB, once per fork)."""
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(inherited))


def state_slices(model: mujoco.MjModel) -> dict[str, slice]:
    """Where time, qpos and qvel lie in a FULLPHYSICS state vector (mj_getState's order: by
    mjtState bit, lowest first)."""
    sizes = {
        name: mujoco.mj_stateSize(model, int(getattr(mujoco.mjtState, f"mjSTATE_{name.upper()}")))
        for name in ("time", "qpos", "qvel")
    }
    slices, start = {}, 0
    for name, size in sizes.items():
        slices[name] = slice(start, start + size)
        start += size
    return slices


def _component_columns(model: mujoco.MjModel, part: int, whole: int) -> slice | np.ndarray:
    """The columns of a state vector of spec `part` within one of spec `whole` (both in
    mj_getState's order, by mjtState bit): a slice when they are contiguous."""
    columns, start, bit = [], 0, 1
    while bit <= whole:
        if whole & bit:
            size = mujoco.mj_stateSize(model, bit)
            if part & bit:
                columns.extend(range(start, start + size))
            start += size
        bit <<= 1
    columns = np.asarray(columns, dtype=np.intp)
    if columns.size and np.array_equal(columns, np.arange(columns[0], columns[0] + columns.size)):
        return slice(int(columns[0]), int(columns[0]) + columns.size)
    return columns


def _reset_by_mujoco(counts: np.ndarray) -> bool:
    """A world's warning counters (MjData.warning.number) say MuJoCo reset it in mj_step."""
    bad_qpos, bad_qvel, bad_qacc = DIVERGENCE_WARNINGS
    return bool(counts[bad_qpos] or counts[bad_qvel] or counts[bad_qacc])


def _write(rows: np.ndarray, ids: np.ndarray | None, columns: slice | np.ndarray, values) -> None:
    """rows[ids, columns] = values: every row (ids None) or those of `ids`."""
    if ids is None:
        rows[:, columns] = values
    elif isinstance(columns, slice):
        rows[ids, columns] = values
    else:
        rows[np.ix_(ids, columns)] = values


def get_state(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The FULLPHYSICS state vector of `data`."""
    state = np.empty(mujoco.mj_stateSize(model, FULLPHYSICS))
    mujoco.mj_getState(model, data, state, FULLPHYSICS)
    return state


def default_threads() -> int:
    """Every core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


class DirectBackend:
    """A few worlds stepped by `mj_step` in the calling thread, one MjData (and MjModel: its
    plant) per world: what `BatchBackend` computes, without its thread pool and its call's
    bookkeeping, which cost more than one world's physics (the batched env takes it for N = 1:
    a batch of one as fast as the single env). Same interface and results as `BatchBackend`.
    """

    name = "cpu"
    nthread = 1  # the calling thread

    def __init__(self, model: mujoco.MjModel, num_worlds: int):
        self.num_worlds = num_worlds
        self.nstate = mujoco.mj_stateSize(model, FULLPHYSICS)
        self.nsensordata = model.nsensordata
        self._models = [copy.copy(model) for _ in range(num_worlds)]  # mj_copyModel
        self._data = [mujoco.MjData(m) for m in self._models]
        self._counts = [data.warning.number for data in self._data]  # views: MjData's memory
        self._stale: set[int] = set()

    def set_plant(self, world: int, fields: Mapping[str, np.ndarray]) -> None:
        """As `BatchBackend.set_plant`: world `world`'s model takes these field values."""
        for name, values in fields.items():
            getattr(self._models[world], name)[...] = values
        self._stale.add(world)

    def step(
        self,
        state: np.ndarray,
        control: np.ndarray,
        control_spec: int = CTRL,
        worlds: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """As `BatchBackend.step` (a world MuJoCo reset stops there)."""

        def advance(row: int, model: mujoco.MjModel, data: mujoco.MjData, counts) -> bool:
            for j in range(control.shape[1]):
                mujoco.mj_setState(model, data, control[row, j], control_spec)
                mujoco.mj_step(model, data)
                if _reset_by_mujoco(counts):
                    return True
            return False

        return self._run(state, worlds, advance)

    def step_held(
        self,
        state: np.ndarray,
        control: np.ndarray,
        nstep: int,
        control_spec: int = CTRL,
        worlds: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """As `BatchBackend.step_held`: `mj_step(nstep)` with the inputs set once, the single
        env's own call."""

        def advance(row: int, model: mujoco.MjModel, data: mujoco.MjData, counts) -> bool:
            mujoco.mj_setState(model, data, control[row], control_spec)
            mujoco.mj_step(model, data, nstep)
            return _reset_by_mujoco(counts)

        return self._run(state, worlds, advance)

    def step_each(
        self,
        state: np.ndarray,
        worlds: np.ndarray | None,
        advance: Callable[[int, mujoco.MjModel, mujoco.MjData], None],
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each world of `worlds` (default all) from its row of `state`, advanced by the
        caller's `advance(row, model, data)` on its own MjModel and MjData (a vehicle's step
        of one world, `InertialEnv.substep_world`); the states, sensor data and whether
        MuJoCo reset a world on the way (its warning counters, as `step_held` reads them)."""

        def run(row: int, model: mujoco.MjModel, data: mujoco.MjData, counts) -> bool:
            advance(row, model, data)
            return _reset_by_mujoco(counts)

        return self._run(state, worlds, run)

    def _run(
        self, state: np.ndarray, worlds: np.ndarray | None, advance: Callable[..., bool]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each world of `worlds` (default all) from its row of `state`, its derived constants
        brought up to date and its warning counters zeroed, stepped by `advance(row, model,
        data, counts)` (True: MuJoCo reset it); the states, sensor data and those flags."""
        n = len(state)
        ids = range(self.num_worlds) if worlds is None else np.asarray(worlds).tolist()
        states, sensordata = np.empty((n, self.nstate)), np.empty((n, self.nsensordata))
        diverged = np.zeros(n, dtype=bool)
        bad_qpos, bad_qvel, bad_qacc = DIVERGENCE_WARNINGS
        for row, i in enumerate(ids):
            model, data, counts = self._models[i], self._data[i], self._counts[i]
            if i in self._stale:
                mujoco.mj_setConst(model, data)
                self._stale.discard(i)
            mujoco.mj_setState(model, data, state[row], FULLPHYSICS)
            counts[bad_qpos] = counts[bad_qvel] = counts[bad_qacc] = 0  # (a list index: 8x)
            diverged[row] = advance(row, model, data, counts)
            mujoco.mj_getState(model, data, states[row], FULLPHYSICS)
            sensordata[row] = data.sensordata
        return states, sensordata, diverged

    def close(self) -> None:
        self._models, self._data, self._counts = [], [], []


class BatchBackend:
    """N worlds on `mujoco.batch.Batch`'s persistent thread pool (float64, bit-identical to
    mj_step).

    `model`: the worlds' model (copied: later changes to it do not reach the worlds; use
    `set_plant`). `nthread`: threads of the pool, the caller's included (default: every core;
    0 or 1: the calling thread alone).

    Fork: a process forked from one whose pool ran inherits a pool without threads. The backend
    sees the new process id at its next call and rebuilds its pool there (same states, same
    plants), so a forked child steps as its parent would.
    """

    name = "cpu"

    def __init__(self, model: mujoco.MjModel, num_worlds: int, nthread: int | None = None):
        self.num_worlds = num_worlds
        self.nthread = default_threads() if nthread is None else max(1, nthread)
        self.nstate = mujoco.mj_stateSize(model, FULLPHYSICS)
        self.nsensordata = model.nsensordata
        self._model = copy.copy(model)  # the nominal values, for a rebuild after fork
        self._columns = _component_columns(model, FULLPHYSICS, INTEGRATION)
        self._plant_fields: dict[str, None] = {}  # the expanded fields, in order of use
        self._stale: set[int] = set()  # worlds whose derived constants need mj_setConst
        self._outputs: dict[tuple[int, int], dict] = {}
        self._input_columns: dict[int, slice | np.ndarray] = {}  # `step_held`'s, by spec
        self._sensordata = np.empty((num_worlds, self.nsensordata))  # bound in `_new_batch`
        self._pid = os.getpid()
        self._batch: batch.Batch | None = self._new_batch()

    def _new_batch(self) -> batch.Batch:
        b = batch.Batch(self._model, self.num_worlds, nthread=self.nthread)
        b.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        # bound before any step: the batch copies it out after each call from then on
        self._sensordata = b.bind("sensordata")
        return b

    def _live_batch(self) -> batch.Batch:
        """The batch, rebuilt (plants carried over) in a process forked since the last call."""
        if self._batch is None:
            raise RuntimeError("BatchBackend is closed")
        if os.getpid() != self._pid:
            inherited = self._batch
            _abandon(inherited)
            fresh = self._new_batch()
            for name in self._plant_fields:
                fresh.expand(name)[...] = inherited.expanded(name)
            if self._plant_fields:
                self._stale = set(range(self.num_worlds))
            self._batch, self._pid, self._outputs = fresh, os.getpid(), {}
        return self._batch

    def set_plant(self, world: int, fields: Mapping[str, np.ndarray]) -> None:
        """World `world` simulates these values of MjModel fields (e.g. ``body_mass``) from its
        next step on; the constants MuJoCo derives from them (mj_setConst: subtree masses,
        inverse weights, ...) follow. Only these values are stored per world."""
        b = self._live_batch()
        for name, values in fields.items():
            b.expand(name)[world] = values
            self._plant_fields[name] = None
        self._stale.add(world)

    def step(
        self,
        state: np.ndarray,
        control: np.ndarray,
        control_spec: int = CTRL,
        worlds: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Step the worlds from `state` (n, nstate) with `control` (n, nstep, ncontrol) set
        before each step; returns the states (n, nstate), sensor data (n, nsensordata) after the
        last step, and (n,) bools: MuJoCo reset the world in a step (a bad qpos, qvel or qacc)
        and stopped stepping it.

        `worlds`: the indices of the n worlds stepped, default all N. Inputs outside
        `control_spec` keep the value of the world's previous call (zero if never set). The
        output arrays are reused by the next call of the same shape: copy what must outlive it.
        """
        b, ids = self._load(state, worlds)
        n, nstep = control.shape[:2]
        out = self._outputs.get((n, nstep))
        if out is None:
            out = {
                FULLPHYSICS: np.empty((n, nstep, self.nstate)),
                "sensordata": np.empty((n, nstep, self.nsensordata)),
            }
            self._outputs = {(n, nstep): out}  # the last shape only, as the contract says
        b.rollout(
            nstep,
            control,
            control_spec,
            record=(FULLPHYSICS, "sensordata"),
            ids=ids,
            out=out,
        )
        return out[FULLPHYSICS][:, -1], out["sensordata"][:, -1], self._reset_worlds(b, ids)

    def step_held(
        self,
        state: np.ndarray,
        control: np.ndarray,
        nstep: int,
        control_spec: int = CTRL,
        worlds: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`step` with `control` (n, ncontrol) held for `nstep` steps: the inputs are written
        into the worlds' rows once and MuJoCo's `Batch.step` runs mj_step(nstep), without a
        record of each step (at 4096 quadrotor worlds, 2 steps a call: ~3 % less time than
        `step`, the same states and sensor data bit for bit). A world MuJoCo resets goes on
        from its reset state to the end of the call, as the single env's mj_step(nstep)
        does (`step` stops it there); it is flagged either way. The returned arrays are
        fresh."""
        b, ids = self._load(state, worlds)
        columns = self._input_columns.get(control_spec)
        if columns is None:
            columns = _component_columns(self._model, control_spec, INTEGRATION)
            self._input_columns[control_spec] = columns
        _write(b.state, ids, columns, control)
        b.step(ids, nstep)
        if ids is None:  # copies: the batch's rows and bound sensors change at its next call
            states, sensordata = b.state[:, self._columns].copy(), self._sensordata.copy()
        else:
            states, sensordata = b.state[ids][:, self._columns], self._sensordata[ids]
        return states, sensordata, self._reset_worlds(b, ids)

    def _load(self, state: np.ndarray, worlds: np.ndarray | None) -> tuple[batch.Batch, Any]:
        """The batch, its stale worlds' derived constants brought up to date, with `state`
        written into the rows of `worlds` (default all) and their warning counters zeroed;
        the worlds as `Batch` ids (None: all)."""
        b = self._live_batch()
        if self._stale:
            b.set_const(np.fromiter(sorted(self._stale), dtype=np.int32))
            self._stale.clear()
        ids = None if worlds is None else np.asarray(worlds, dtype=np.int32)
        _write(b.state, ids, self._columns, state)
        if ids is None:
            b.warning[:, DIVERGENCE_WARNINGS, _NUMBER] = 0
        else:
            b.warning[np.ix_(ids, DIVERGENCE_WARNINGS, [_NUMBER])] = 0
        return b, ids

    @staticmethod
    def _reset_worlds(b: batch.Batch, ids: np.ndarray | None) -> np.ndarray:
        """Which of the stepped worlds MuJoCo reset (their warning counters rose)."""
        stepped = b.warning if ids is None else b.warning[ids]
        return stepped[:, DIVERGENCE_WARNINGS, _NUMBER].any(axis=1)

    def close(self) -> None:
        if self._batch is not None and os.getpid() != self._pid:
            _abandon(self._batch)
        self._batch = None
