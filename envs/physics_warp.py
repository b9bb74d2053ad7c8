"""MuJoCo Warp physics backend: N worlds of one model structure stepped by MuJoCo Warp (float32).

`WarpBackend` has the interface and the semantics of `inertial_gym.envs.physics.BatchBackend`:
`step` takes the worlds' ``mjSTATE_FULLPHYSICS`` vectors (float64: time, qpos, qvel, act, history;
MuJoCo's mj_getState order) and their controls for `nstep` steps, and returns the states and
the sensor readings after the last step, as float64 numpy arrays (and an all-False divergence
mask: MuJoCo Warp does not reset a bad world, its NaNs stay in the state for the env to see).
The arithmetic is Warp's float32, so a world agrees with `mj_step` to float32 rounding, not bit
for bit (docs/warp.md derives the tolerance).

What stays on the device between calls: the `mujoco_warp.Model` (with its per-world fields), the
`mujoco_warp.Data` of all N worlds, the staging buffers and, on CUDA, one captured graph per
(nstep, control_spec, subset or not). What a call moves: up, the given rows of time, qpos, qvel,
act (and history) and the controls (ctrl, xfrc_applied); down, the same rows of qpos, qvel, act
(and history), the sensor data and the overflow flags. Time is advanced on the host in float64
(t += timestep, nstep times: the same additions as mj_step), not read back in float32.

Worlds subset (`worlds`): all N worlds are stepped on the device (one launch of fixed size, so one
CUDA graph serves every subset), but only the n given rows are uploaded and returned; the other
worlds are put back to the state they had before the call, so a world outside the subset never
drifts (a free-falling or runaway world would otherwise grow without bound between its calls).

Per-world plants (`set_plant`): every `mujoco_warp.Model` field with a leading ``*`` axis
(masses, inertias, actuator gains, gravcomp, subtree masses, invweight0, ...) can differ per
world: the given values are written into one scratch MjModel, mj_setConst derives the rest, and a
field that then differs from the nominal model gets an (N, ...) array on the device, one row per
world. Any other difference (a structural field, an option, or a batched field turning
zero <-> nonzero, which changes flags MuJoCo Warp derives once from the first model) raises
NotImplementedError.

Import this module only when the backend is wanted: it imports warp and mujoco_warp, and raises
ImportError with the install command when they are missing.
"""

from __future__ import annotations

import copy
import dataclasses
import os
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import mujoco
import numpy as np

from inertial_gym.envs.physics import CTRL, FULLPHYSICS, XFRC_APPLIED

try:
    import mujoco_warp as mjw
    import warp as wp
except ImportError as error:  # the optional extra is not installed
    raise ImportError(
        "WarpBackend needs MuJoCo Warp (mujoco-warp and warp-lang): "
        'pip install "inertial-gym[warp]"'
    ) from error

_STATE_COMPONENTS = ("time", "qpos", "qvel", "act", "history", "plugin")
"""The components of mjSTATE_FULLPHYSICS, in mj_getState's order (by mjtState bit)."""


# -- kernels: move the rows of the n stepped worlds between the staging buffers and the Data ----
# A launch covers the buffers' capacity N; threads past `count[0]` (the n of this call) return, so
# the launches (and a CUDA graph of them) do not depend on n.


@wp.kernel
def _put_state(
    count: wp.array(dtype=wp.int32),
    worlds: wp.array(dtype=wp.int32),
    rows: wp.array2d(dtype=wp.float32),
    nq: int,
    nv: int,
    na: int,
    nhistory: int,
    time: wp.array(dtype=wp.float32),
    qpos: wp.array2d(dtype=wp.float32),
    qvel: wp.array2d(dtype=wp.float32),
    act: wp.array2d(dtype=wp.float32),
    history: wp.array2d(dtype=wp.float32),
):
    """Row i of `rows` (a FULLPHYSICS vector) into world `worlds[i]` of the Data."""
    i = wp.tid()
    if i >= count[0]:
        return
    w = worlds[i]
    time[w] = rows[i, 0]
    adr = 1
    for j in range(nq):
        qpos[w, j] = rows[i, adr + j]
    adr += nq
    for j in range(nv):
        qvel[w, j] = rows[i, adr + j]
    adr += nv
    for j in range(na):
        act[w, j] = rows[i, adr + j]
    adr += na
    for j in range(nhistory):
        history[w, j] = rows[i, adr + j]


@wp.kernel
def _put_control(
    count: wp.array(dtype=wp.int32),
    worlds: wp.array(dtype=wp.int32),
    control: wp.array3d(dtype=wp.float32),
    step: int,
    nu: int,
    nbody: int,
    with_ctrl: int,
    with_xfrc: int,
    ctrl: wp.array2d(dtype=wp.float32),
    xfrc_applied: wp.array2d(dtype=wp.spatial_vector),
):
    """Step `step`'s control of row i (ctrl (nu), then xfrc_applied (nbody*6): mj_setState's
    order) into world `worlds[i]`."""
    i = wp.tid()
    if i >= count[0]:
        return
    w = worlds[i]
    adr = 0
    if with_ctrl:
        for j in range(nu):
            ctrl[w, j] = control[i, step, j]
        adr = nu
    if with_xfrc:
        for b in range(nbody):
            k = adr + 6 * b
            xfrc_applied[w, b] = wp.spatial_vector(
                control[i, step, k + 0],
                control[i, step, k + 1],
                control[i, step, k + 2],
                control[i, step, k + 3],
                control[i, step, k + 4],
                control[i, step, k + 5],
            )


@wp.kernel
def _get_state(
    count: wp.array(dtype=wp.int32),
    worlds: wp.array(dtype=wp.int32),
    nq: int,
    nv: int,
    na: int,
    nhistory: int,
    nsensordata: int,
    qpos: wp.array2d(dtype=wp.float32),
    qvel: wp.array2d(dtype=wp.float32),
    act: wp.array2d(dtype=wp.float32),
    history: wp.array2d(dtype=wp.float32),
    sensordata: wp.array2d(dtype=wp.float32),
    overflow: wp.array(dtype=wp.int32),
    rows: wp.array2d(dtype=wp.float32),
    sensor_rows: wp.array2d(dtype=wp.float32),
    overflow_rows: wp.array(dtype=wp.int32),
):
    """World `worlds[i]`'s state (time left out: the host keeps it), sensor data and overflow
    flags into row i."""
    i = wp.tid()
    if i >= count[0]:
        return
    w = worlds[i]
    adr = 1
    for j in range(nq):
        rows[i, adr + j] = qpos[w, j]
    adr += nq
    for j in range(nv):
        rows[i, adr + j] = qvel[w, j]
    adr += nv
    for j in range(na):
        rows[i, adr + j] = act[w, j]
    adr += na
    for j in range(nhistory):
        rows[i, adr + j] = history[w, j]
    for j in range(nsensordata):
        sensor_rows[i, j] = sensordata[w, j]
    overflow_rows[i] = overflow[w]


@wp.kernel
def _mark_stepped(
    count: wp.array(dtype=wp.int32),
    worlds: wp.array(dtype=wp.int32),
    stepped: wp.array(dtype=wp.int32),
):
    """stepped[w] = 1 for the worlds of this call (the array is zeroed before)."""
    i = wp.tid()
    if i < count[0]:
        stepped[worlds[i]] = 1


@wp.kernel
def _restore_unstepped(
    stepped: wp.array(dtype=wp.int32),
    nq: int,
    nv: int,
    na: int,
    nhistory: int,
    time_saved: wp.array(dtype=wp.float32),
    qpos_saved: wp.array2d(dtype=wp.float32),
    qvel_saved: wp.array2d(dtype=wp.float32),
    act_saved: wp.array2d(dtype=wp.float32),
    history_saved: wp.array2d(dtype=wp.float32),
    time: wp.array(dtype=wp.float32),
    qpos: wp.array2d(dtype=wp.float32),
    qvel: wp.array2d(dtype=wp.float32),
    act: wp.array2d(dtype=wp.float32),
    history: wp.array2d(dtype=wp.float32),
):
    """Put the worlds outside this call's subset back to their state before the call."""
    w = wp.tid()
    if stepped[w]:
        return
    time[w] = time_saved[w]
    for j in range(nq):
        qpos[w, j] = qpos_saved[w, j]
    for j in range(nv):
        qvel[w, j] = qvel_saved[w, j]
    for j in range(na):
        act[w, j] = act_saved[w, j]
    for j in range(nhistory):
        history[w, j] = history_saved[w, j]


# -- model fields: which may differ per world ----------------------------------------------------


def _model_fields() -> tuple[list[str], list[str]]:
    """The `mujoco_warp.Model` fields that mirror an MjModel attribute of the same name, split in
    (batched: spec with a leading ``*`` axis, one row per world allowed; shared: all others)."""
    probe = mujoco.MjModel.from_xml_string("<mujoco/>")
    batched, shared = [], []
    for field in dataclasses.fields(mjw.Model):
        if field.name == "opt" or not hasattr(probe, field.name):
            continue
        shape = getattr(field.type, "shape", None)
        if isinstance(field.type, wp.array) and shape and shape[0] == "*":
            batched.append(field.name)
        else:
            shared.append(field.name)
    return batched, shared


def _option_fields() -> list[str]:
    """The `mujoco_warp.Option` fields that mirror an MjOption attribute of the same name."""
    probe = mujoco.MjModel.from_xml_string("<mujoco/>").opt
    return [f.name for f in dataclasses.fields(mjw.Option) if hasattr(probe, f.name)]


_BATCHED_FIELDS, _SHARED_FIELDS = _model_fields()
_OPTION_FIELDS = _option_fields()


def _equal(a: Any, b: Any) -> bool:
    """Same shape, type and bytes (a byte compare: quicker than np.array_equal on the small
    arrays of a model, and equal NaNs count as equal)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def _check_same_structure(reference: mujoco.MjModel, model: mujoco.MjModel) -> list[str]:
    """The batched fields in which `model` differs from `reference`; NotImplementedError if it
    differs in anything MuJoCo Warp cannot hold per world."""
    if model is reference:
        return []
    shared = [
        name
        for name in _SHARED_FIELDS
        if not _equal(getattr(reference, name), getattr(model, name))
    ]
    options = [
        f"opt.{name}"
        for name in _OPTION_FIELDS
        if not _equal(getattr(reference.opt, name), getattr(model.opt, name))
    ]
    if shared or options:
        raise NotImplementedError(
            "WarpBackend: the worlds' models differ in fields that MuJoCo Warp shares between "
            f"all worlds ({', '.join(shared + options)}); only per-world values of batched "
            "fields (masses, inertias, actuator gains, gravcomp, ...) are supported"
        )
    differing = []
    for name in _BATCHED_FIELDS:
        a, b = np.asarray(getattr(reference, name)), np.asarray(getattr(model, name))
        if _equal(a, b):
            continue
        if not np.array_equal(a != 0, b != 0):
            raise NotImplementedError(
                f"WarpBackend: per-world field {name} turns zero <-> nonzero between the worlds' "
                "models; MuJoCo Warp derives flags from which values are nonzero once, from the "
                "first model, so such models cannot share one Warp model"
            )
        differing.append(name)
    return differing


class _Plan:
    """The staging buffers (and, on CUDA, the graph) of one (nstep, control_spec, subset)."""

    def __init__(self, backend: WarpBackend, nstep: int, ncontrol: int, pinned: bool) -> None:
        capacity, device = backend.num_worlds, backend.device
        self.nstep, self.ncontrol = nstep, ncontrol
        shapes = {
            "count": ((1,), wp.int32),
            "worlds": ((capacity,), wp.int32),
            "state": ((capacity, backend.nstate), wp.float32),
            "control": ((capacity, nstep, ncontrol), wp.float32),
            "state_out": ((capacity, backend.nstate), wp.float32),
            "sensor_out": ((capacity, max(backend.nsensordata, 1)), wp.float32),
            "overflow_out": ((capacity,), wp.int32),
        }
        self.device_buffers = {
            k: wp.zeros(s, dtype=t, device=device) for k, (s, t) in shapes.items()
        }
        if device.is_cpu:  # the device's memory is the host's: stage in place
            self.host_buffers = self.device_buffers
        else:
            self.host_buffers = {
                k: wp.zeros(s, dtype=t, device="cpu", pinned=pinned) for k, (s, t) in shapes.items()
            }
        self.host = {k: v.numpy() for k, v in self.host_buffers.items()}  # views, no copies
        self.graph: Any = None
        self.launches = 0

    def upload(self, names: Sequence[str], rows: int) -> None:
        """Copy the first `rows` rows of the named host buffers to the device (no-op on CPU)."""
        if self.host_buffers is self.device_buffers:
            return
        for name in names:
            src, dst = self.host_buffers[name], self.device_buffers[name]
            per_row = int(np.prod(src.shape[1:])) if src.ndim > 1 else 1
            wp.copy(dst, src, count=rows * per_row if name != "count" else 1)

    def download(self, names: Sequence[str], rows: int) -> None:
        """Copy the first `rows` rows of the named device buffers to the host (no-op on CPU)."""
        if self.host_buffers is self.device_buffers:
            return
        for name in names:
            src, dst = self.device_buffers[name], self.host_buffers[name]
            per_row = int(np.prod(src.shape[1:])) if src.ndim > 1 else 1
            wp.copy(dst, src, count=rows * per_row)


class WarpBackend:
    """N worlds on MuJoCo Warp (float32; on a CUDA GPU, or on Warp's CPU device).

    `model`: the worlds' nominal model (per-world values: `set_plant`, see the module docstring).
    `nthread`: accepted for `BatchBackend`'s signature and ignored (Warp picks its own threads).
    `device`: a Warp device ("cuda:0", "cpu", ...); None: Warp's default ("cuda:0" when there is
    a GPU, else "cpu").
    `nconmax`, `njmax`: MuJoCo Warp's contact and constraint-row capacities per world (None: a
    bound from the model's collision geoms; a step that overflows them raises RuntimeError).
    `quiet`: raise Warp's (global) log level to warnings, so that the "Module ... load" line of
    each of MuJoCo Warp's kernel modules is not printed at every start.
    """

    name = "warp"

    def __init__(
        self,
        model: mujoco.MjModel,
        num_worlds: int,
        nthread: int | None = None,
        device: str | None = None,
        nconmax: int | None = None,
        njmax: int | None = None,
        quiet: bool = True,
    ) -> None:
        if quiet:
            wp.config.log_level = max(wp.config.log_level, wp.LOG_WARNING)
        self.num_worlds = num_worlds
        self.nthread = nthread
        self.device = wp.get_device(device) if device is not None else wp.get_preferred_device()
        self._reference = copy.copy(model)  # the nominal values
        self._scratch = copy.copy(model)  # where set_plant derives a world's constants
        self._scratch_data = mujoco.MjData(self._scratch)
        self._scratch_fields: set[str] = set()
        self._pid = os.getpid()
        self.nstate = mujoco.mj_stateSize(model, FULLPHYSICS)
        self.nsensordata = model.nsensordata
        self.timestep = float(model.opt.timestep)
        sizes = {
            name: mujoco.mj_stateSize(
                model, int(getattr(mujoco.mjtState, f"mjSTATE_{name.upper()}"))
            )
            for name in _STATE_COMPONENTS
        }
        if sizes["plugin"]:
            raise NotImplementedError("WarpBackend: plugin state is not supported by MuJoCo Warp")
        self._sizes = sizes
        self._nbody = model.nbody

        with wp.ScopedDevice(self.device):
            self.model = mjw.put_model(model)
            data = mujoco.MjData(model)
            mujoco.mj_forward(model, data)  # every world starts valid: qpos0, unit quaternions
            nconmax, njmax = self._capacities(model, nconmax, njmax)
            self.data = mjw.put_data(model, data, nworld=num_worlds, nconmax=nconmax, njmax=njmax)
        self.nconmax, self.njmax = nconmax, njmax

        self._per_world: dict[str, np.ndarray] = {}  # host copies of the (N, ...) fields
        self._dirty: set[str] = set()

        self._saved = None  # the pre-call states of all worlds (subset calls only)
        self._stepped = None
        self._plans: dict[tuple[int, int, bool], _Plan] = {}
        self._outputs: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        self._use_graph = self.device.is_cuda
        self._closed = False

    # -- setup helpers ------------------------------------------------------------------------
    @staticmethod
    def _capacities(
        model: mujoco.MjModel, nconmax: int | None, njmax: int | None
    ) -> tuple[int, int]:
        """Contacts and constraint rows per world: 4 contacts per geom that can collide with
        some other geom (a box or cylinder on a plane makes up to 4), each with its rows
        (condim 3: 4 for the pyramidal cone, 3 for the elliptic), plus joint limits; at least
        MuJoCo Warp's own defaults (48 and 64)."""
        collides = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
        ncontact = 4 * int(collides.sum())
        condim = int(model.geom_condim[collides].max()) if collides.any() else 1
        rows = (
            condim if model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC else max(1, 2 * (condim - 1))
        )
        if nconmax is None:
            nconmax = max(48, ncontact)
        if njmax is None:
            njmax = max(64, nconmax * rows + 2 * model.njnt + model.neq * 6)
        return nconmax, njmax

    def _batch_field(self, name: str) -> None:
        """Give field `name` one row per world on the device (if it has not already) and keep a
        host copy of it; the rows start as the reference model's."""
        array = getattr(self.model, name)
        if array.shape[0] != self.num_worlds:
            host = array.numpy()  # typed arrays (vec2, ...) have more numpy axes than Warp shape
            values = np.broadcast_to(host, (self.num_worlds, *host.shape[1:])).copy()
            with wp.ScopedDevice(self.device):
                array = wp.array(values, dtype=array.dtype, device=self.device)
            array._is_batched = True  # as mujoco_warp.put_model marks its batched fields
            setattr(self.model, name, array)
            for plan in self._plans.values():  # the graphs hold the old array's address:
                plan.graph, plan.launches = None, 0  # run eagerly once more, then capture again
        self._per_world[name] = array.numpy()
        reference = np.asarray(getattr(self._reference, name), dtype=self._per_world[name].dtype)
        if reference.size != self._per_world[name][0].size or not np.allclose(
            self._per_world[name][0].reshape(-1), reference.reshape(-1), rtol=1e-6, atol=0.0
        ):  # put_model changed this field's values on the way: a raw MjModel row would be wrong
            raise NotImplementedError(
                f"WarpBackend: per-world field {name} is not a plain copy of MjModel.{name}"
            )

    def _write_row(self, world: int, model: mujoco.MjModel) -> None:
        """World `world`'s values of the per-world fields from `model` (uploaded before the next
        step)."""
        for name, values in self._per_world.items():
            row = np.asarray(getattr(model, name), dtype=values.dtype)
            values[world] = row.reshape(values.shape[1:])
            self._dirty.add(name)

    def _sync_fields(self) -> None:
        """Upload the per-world fields changed since the last step (on the CPU device the host
        copies are the device arrays themselves: nothing to do)."""
        if not self.device.is_cpu:
            for name in self._dirty:
                getattr(self.model, name).assign(self._per_world[name])
        self._dirty.clear()

    # -- interface ----------------------------------------------------------------------------
    def set_plant(self, world: int, fields: Mapping[str, np.ndarray]) -> None:
        """World `world` simulates these values of MjModel fields (e.g. ``body_mass``) from its
        next step on, with the constants mj_setConst derives from them (MuJoCo Warp's batched
        fields only; NotImplementedError otherwise)."""
        scratch, reference = self._scratch, self._reference
        for name in self._scratch_fields:  # back to nominal, then this world's values
            getattr(scratch, name)[...] = getattr(reference, name)
        self._scratch_fields.update(fields)
        for name, values in fields.items():
            getattr(scratch, name)[...] = values
        mujoco.mj_setConst(scratch, self._scratch_data)
        for name in _check_same_structure(reference, scratch):
            if name not in self._per_world:
                self._batch_field(name)
        self._write_row(world, scratch)

    def step_held(
        self,
        state: np.ndarray,
        control: np.ndarray,
        nstep: int,
        control_spec: int = CTRL,
        worlds: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`step` with `control` (n, ncontrol) held for `nstep` steps (as the CPU backends')."""
        held = np.repeat(np.asarray(control)[:, None, :], nstep, axis=1)
        return self.step(state, held, control_spec, worlds)

    def step(
        self,
        state: np.ndarray,
        control: np.ndarray,
        control_spec: int = CTRL,
        worlds: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Step the worlds from `state` (n, nstate) with `control` (n, nstep, ncontrol) held per
        step; returns the states (n, nstate) and sensor data (n, nsensordata) after the last step
        and (n,) False (MuJoCo Warp does not reset a diverged world: see the module docstring).

        States are FULLPHYSICS vectors (time s, qpos, qvel, act, history: MuJoCo's units and
        frames); `control` is ctrl (nu) and, with XFRC_APPLIED in `control_spec`, xfrc_applied
        (nbody x 6: force N then torque N m, world frame, at each body's center of mass). An
        input left out of `control_spec` is zero, as in `mujoco.rollout`. The sensor data are
        those of the last step's mj_forward (before its integration), as `mujoco.rollout`'s.

        `worlds`: the indices of the n worlds stepped (their models), default all N. The output
        arrays are reused by the next call of the same shape: copy what must outlive it.
        """
        if self._closed:
            raise RuntimeError("WarpBackend is closed")
        if os.getpid() != self._pid:
            raise RuntimeError(
                "WarpBackend: this process was forked from the one that made the backend; "
                "Warp's device state does not survive fork: make the env in the child, or use "
                "the 'spawn' or 'forkserver' start method"
            )
        if control_spec & ~(CTRL | XFRC_APPLIED):
            raise ValueError(
                "WarpBackend: control_spec may hold only mjSTATE_CTRL and mjSTATE_XFRC_APPLIED"
            )
        n, nstep = control.shape[:2]
        nu, nbody = self._reference.nu, self._nbody
        ncontrol = nu * bool(control_spec & CTRL) + 6 * nbody * bool(control_spec & XFRC_APPLIED)
        if control.shape[2] != ncontrol or state.shape != (n, self.nstate):
            raise ValueError(
                f"expected state ({n}, {self.nstate}) and control ({n}, {nstep}, {ncontrol}), "
                f"got {state.shape} and {control.shape}"
            )
        subset = worlds is not None
        if n > self.num_worlds or (not subset and n != self.num_worlds):
            raise ValueError(f"{n} rows for {self.num_worlds} worlds (give `worlds` for a subset)")
        if subset and (
            len(worlds) != n or (n and (worlds.min() < 0 or worlds.max() >= self.num_worlds))
        ):  # a kernel would write out of bounds
            raise ValueError(f"`worlds` must hold {n} indices in [0, {self.num_worlds})")

        key = (nstep, control_spec, subset)
        plan = self._plans.get(key)
        if plan is None:
            plan = self._plans[key] = _Plan(self, nstep, ncontrol, pinned=self.device.is_cuda)
        host = plan.host
        host["count"][0] = n
        host["worlds"][:n] = np.arange(n) if worlds is None else worlds
        host["state"][:n] = state
        host["control"][:n] = control

        with wp.ScopedDevice(self.device):
            self._sync_fields()
            plan.upload(("count", "worlds", "state", "control"), n)
            if plan.graph is not None:
                wp.capture_launch(plan.graph)
            else:
                self._launch(plan, control_spec, subset)
                plan.launches += 1
                if self._use_graph and plan.launches == 1:  # compiled now: capture the next call's
                    self._capture(plan, control_spec, subset)
            plan.download(("state_out", "sensor_out", "overflow_out"), n)
            wp.synchronize_device(self.device)

        overflow = host["overflow_out"][:n]
        if overflow.any():
            bad = np.flatnonzero(overflow)
            raise RuntimeError(
                "WarpBackend: MuJoCo Warp overflowed its contact/constraint buffers (flags "
                f"{sorted(set(overflow[bad].tolist()))}) in rows {bad[:10].tolist()}: raise "
                f"nconmax (now {self.nconmax}) or njmax (now {self.njmax})"
            )
        out = self._outputs.get((n, nstep))
        if out is None:
            out = (np.empty((n, self.nstate)), np.empty((n, self.nsensordata)))
            self._outputs = {(n, nstep): out}  # the last shape only, as the output contract says
        states, sensordata = out
        states[:, 1:] = host["state_out"][:n, 1:]
        time = np.array(state[:, 0], dtype=np.float64)
        for _ in range(nstep):
            time += self.timestep  # the same float64 additions as mj_step's
        states[:, 0] = time
        sensordata[:] = host["sensor_out"][:n, : self.nsensordata]
        return states, sensordata, np.zeros(n, dtype=bool)

    def close(self) -> None:
        """Free the graphs and device buffers (the backend cannot step afterwards)."""
        self._plans.clear()
        self._outputs.clear()
        self._saved = None
        self._stepped = None
        self.model = None
        self.data = None
        self._closed = True

    # -- the device sequence of one call -------------------------------------------------------
    def _capture(self, plan: _Plan, control_spec: int, subset: bool) -> None:
        """Record the call's launches as a CUDA graph (replayed by the next calls)."""
        try:
            with wp.ScopedCapture(device=self.device) as capture:
                self._launch(plan, control_spec, subset)
        except Exception as error:  # e.g. no memory pool for allocations in the capture
            warnings.warn(
                f"WarpBackend: CUDA graph capture failed ({error}); launching eagerly", stacklevel=3
            )
            self._use_graph = False
            return
        plan.graph = capture.graph

    def _launch(self, plan: _Plan, control_spec: int, subset: bool) -> None:
        """Upload kernels, nstep x (controls, mjw.step), download kernel: all on the device."""
        m, d, b = self.model, self.data, plan.device_buffers
        size = self._sizes
        nq, nv, na, nh = size["qpos"], size["qvel"], size["act"], size["history"]
        dims = self.num_worlds
        if subset:
            self._save_states()
            self._stepped.zero_()
            wp.launch(_mark_stepped, dim=dims, inputs=[b["count"], b["worlds"], self._stepped])
        wp.launch(
            _put_state,
            dim=dims,
            inputs=[b["count"], b["worlds"], b["state"], nq, nv, na, nh],
            outputs=[d.time, d.qpos, d.qvel, d.act, d.history],
        )
        with_ctrl, with_xfrc = (
            int(bool(control_spec & CTRL)),
            int(bool(control_spec & XFRC_APPLIED)),
        )
        if not with_ctrl:
            d.ctrl.zero_()
        if not with_xfrc:
            d.xfrc_applied.zero_()
        d.overflow.zero_()
        for step in range(plan.nstep):
            wp.launch(
                _put_control,
                dim=dims,
                inputs=[
                    b["count"],
                    b["worlds"],
                    b["control"],
                    step,
                    m.nu,
                    m.nbody,
                    with_ctrl,
                    with_xfrc,
                ],
                outputs=[d.ctrl, d.xfrc_applied],
            )
            mjw.step(m, d)
        wp.launch(
            _get_state,
            dim=dims,
            inputs=[
                b["count"],
                b["worlds"],
                nq,
                nv,
                na,
                nh,
                self.nsensordata,
                d.qpos,
                d.qvel,
                d.act,
                d.history,
                d.sensordata,
                d.overflow,
            ],
            outputs=[b["state_out"], b["sensor_out"], b["overflow_out"]],
        )
        if subset:
            s = self._saved
            wp.launch(
                _restore_unstepped,
                dim=dims,
                inputs=[
                    self._stepped,
                    nq,
                    nv,
                    na,
                    nh,
                    s["time"],
                    s["qpos"],
                    s["qvel"],
                    s["act"],
                    s["history"],
                ],
                outputs=[d.time, d.qpos, d.qvel, d.act, d.history],
            )

    def _save_states(self) -> None:
        """Copy all worlds' states aside (the buffers are made on the first subset call)."""
        d = self.data
        fields = ("time", "qpos", "qvel", "act", "history")
        if self._saved is None:
            self._saved = {name: wp.empty_like(getattr(d, name)) for name in fields}
            self._stepped = wp.zeros(self.num_worlds, dtype=wp.int32, device=self.device)
        for name in fields:
            wp.copy(self._saved[name], getattr(d, name))
