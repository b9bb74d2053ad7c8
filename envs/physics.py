"""Physics backends of the batched envs: step N MuJoCo worlds of one model structure at once.

A backend holds nothing of the task: it takes the worlds' full physics states (MuJoCo's
``mjSTATE_FULLPHYSICS`` vectors: time, qpos, qvel, act, history, plugin state) and their
controls for `nstep` steps, and returns the states and sensor readings after them. The batched
env (`inertial_gym.envs.vector`) keeps the states, so a world reset is a row written, and the
backends can be swapped without changing a result beyond their arithmetic.

- `RolloutBackend` (CPU, float64): MuJoCo's `mujoco.rollout` on a persistent thread pool, one
  MjData per thread; the loop over worlds and steps is MuJoCo's C++. Each step is `mj_step`
  itself, so a world here is bit-identical to the same world stepped by a single env.
- `inertial_gym.envs.physics_warp.WarpBackend` (GPU, float32): MuJoCo Warp.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import mujoco
import numpy as np
from mujoco import rollout

FULLPHYSICS = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
CTRL = int(mujoco.mjtState.mjSTATE_CTRL)
XFRC_APPLIED = int(mujoco.mjtState.mjSTATE_XFRC_APPLIED)


SERIAL_WORLDS = 16
"""Below this many worlds a call runs on the calling thread (see `RolloutBackend.step`)."""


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


class RolloutBackend:
    """N worlds on `mujoco.rollout`'s persistent thread pool (float64, bit-identical to mj_step).

    `models`: one MjModel shared by every world, or one per world (a mismatched plant each).
    `nthread`: threads of the pool (default: every core; 0 runs on the calling thread).
    """

    name = "cpu"

    def __init__(
        self,
        models: mujoco.MjModel | Sequence[mujoco.MjModel],
        num_worlds: int,
        nthread: int | None = None,
    ) -> None:
        shared = isinstance(models, mujoco.MjModel)
        self.num_worlds = num_worlds
        self.models = [models] * num_worlds if shared else list(models)
        if len(self.models) != num_worlds:
            raise ValueError(f"got {len(self.models)} models for {num_worlds} worlds")
        model = self.models[0]
        self.nstate = mujoco.mj_stateSize(model, FULLPHYSICS)
        self.nsensordata = model.nsensordata
        self.nthread = default_threads() if nthread is None else nthread
        self._pool = rollout.Rollout(nthread=self.nthread)
        self._serial = rollout.Rollout(nthread=0)  # small batches: waking threads costs more
        self._data = [mujoco.MjData(model) for _ in range(max(self.nthread, 1))]
        self._outputs: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        self._subset_models: dict[bytes, list[mujoco.MjModel]] = {}

    def set_model(self, world: int, model: mujoco.MjModel) -> None:
        """World `world` simulates `model` from now on (same structure, other values)."""
        self.models[world] = model
        self._subset_models.clear()

    def step(
        self,
        state: np.ndarray,
        control: np.ndarray,
        control_spec: int = CTRL,
        worlds: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Step the worlds from `state` (n, nstate) with `control` (n, nstep, ncontrol) held per
        step; returns the states (n, nstate) and sensor data (n, nsensordata) after the last step.

        `worlds`: the indices of the n worlds stepped (their models), default all N. The output
        arrays are reused by the next call of the same shape: copy what must outlive it.
        """
        n, nstep = control.shape[:2]
        if worlds is None:
            models = self.models
        else:
            key = worlds.tobytes()
            models = self._subset_models.get(key)
            if models is None:
                models = [self.models[i] for i in worlds]
                self._subset_models = {key: models}  # the last subset only
        out = self._outputs.get((n, nstep))
        if out is None:
            out = (np.empty((n, nstep, self.nstate)), np.empty((n, nstep, self.nsensordata)))
            self._outputs[(n, nstep)] = out
        states, sensordata = out
        chunk = max(1, n // max(self.nthread, 1))  # one chunk per thread: the least dispatch
        # Waking the pool costs about 85 µs (2 cores): below SERIAL_WORLDS the calling thread
        # alone is faster; same mj_step, same bits.
        serial = n < SERIAL_WORLDS or self.nthread < 2
        (self._serial if serial else self._pool).rollout(
            models,
            self._data[:1] if serial else self._data,
            np.ascontiguousarray(state),
            np.ascontiguousarray(control),
            control_spec=control_spec,
            skip_checks=True,
            nstep=nstep,
            state=states,
            sensordata=sensordata,
            chunk_size=chunk,
        )
        return states[:, -1], sensordata[:, -1]

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._serial.close()
            self._pool = None
