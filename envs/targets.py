"""Target poses p_d(t), R_d(t) and the derivatives the chapter-5 controllers feed forward.

Book frames (z down). A target is any object with `at(t) -> TargetSample`. Derivatives of
trajectories given in closed form are taken by 5-point central differences (h = 1e-3 s: error
O(h^4) ~ 1e-12 for the smooth, slow trajectories used here), which keeps each trajectory a
one-line formula.

An env does not evaluate its target at every step: a `TargetTrack` tabulates it at the env's
step times (MuJoCo's own time sums, so the same floats), `TABLE_STEPS` steps in one vectorised
call, and a step reads a row. The single env and the batched env read the same rows, so their
targets agree to the bit, and a batched step needs no call per world.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numba
import numpy as np

from inertial_gym.controllers.inertial import rates_into
from inertial_gym.models import so3
from inertial_gym.models.frames import RigidState


class TargetSample(NamedTuple):
    """p_d (m), p_d' (m/s), p_d'' (m/s^2) in the world frame; R_d; omega_d, omega_d' (world)."""

    p: np.ndarray
    dp: np.ndarray
    ddp: np.ndarray
    R: np.ndarray
    omega: np.ndarray
    domega: np.ndarray


_STENCIL_H = 1e-3
_D1 = np.array([1.0, -8.0, 0.0, 8.0, -1.0]) / (12.0 * _STENCIL_H)
_D2 = np.array([-1.0, 16.0, -30.0, 16.0, -1.0]) / (12.0 * _STENCIL_H**2)
_OFFSETS = np.arange(-2, 3) * _STENCIL_H


class StaticTarget:
    """A fixed pose."""

    def __init__(self, position: np.ndarray, rotation: np.ndarray) -> None:
        zero = np.zeros(3)
        self._sample = TargetSample(
            np.asarray(position, float), zero, zero, np.asarray(rotation, float), zero, zero
        )

    def at(self, t: float) -> TargetSample:
        return self._sample


class StaticTargets(Sequence):
    """W fixed poses, positions (W, 3) and rotations (W, 3, 3): what a vehicle's `_sample_tasks`
    draws for W episodes at once. Item i is world i's `StaticTarget`; `rows` packs them all as
    their tracks' rows (`TargetTrack`), without a target object per world."""

    def __init__(self, positions: np.ndarray, rotations: np.ndarray) -> None:
        self.positions, self.rotations = np.asarray(positions, float), np.asarray(rotations, float)

    def __len__(self) -> int:
        return len(self.positions)

    def __getitem__(self, i: int) -> StaticTarget:  # type: ignore[override]
        return StaticTarget(self.positions[i], self.rotations[i])

    def rows(self) -> np.ndarray:
        """(W, TARGET_SIZE): each world's `TargetTrack` row, bit for bit (`pack_samples`)."""
        zero = np.zeros_like(self.positions)  # a fixed pose's rates, as `StaticTarget`'s
        return pack_samples(TargetSample(self.positions, zero, zero, self.rotations, zero, zero))


TARGET_SIZE = 24
"""Length of a tabulated sample: p, p', p'' (3 each), R (9, row-major), omega, omega' (3 each)."""
_FIELD_SLICES = (slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 18), slice(18, 21), slice(21, 24))
TABLE_STEPS = 128
"""The most env steps a `TargetTrack` tabulates at once (tables double from
`FIRST_TABLE_STEPS` up to it)."""
FIRST_TABLE_STEPS = 16
"""Env steps the first table holds; each next one holds twice the last, up to `TABLE_STEPS`
(16, 32, 64, 128, 128, ...). A table costs a few compiled calls (~6 µs hot, 2-4x that just
after a step's physics) plus its rows' poses, so an episode that ends early (a learner's first
episodes: the hexarotor's end after ~46 random steps) pays for 48 rows, not 144, and a long
one a call or two more. First table against a 128-step one (min of 7 x 100, hot): hexarotor
11/17 µs (the book's numpy platform 41/55), rolling disk 7/9, helicopter 8/10, torpedo 6/7."""


def pack_samples(sample: TargetSample) -> np.ndarray:
    """A sample as rows (..., TARGET_SIZE): one sample's row (TARGET_SIZE,), a (n,)-batched
    sample's (n, TARGET_SIZE); `unpack_samples` inverted."""
    p, dp, ddp, R, omega, domega = sample
    return np.concatenate([p, dp, ddp, R.reshape(R.shape[:-2] + (9,)), omega, domega], axis=-1)


def unpack_samples(rows: np.ndarray) -> TargetSample:
    """Rows (..., TARGET_SIZE) as a sample of views (R as (..., 3, 3))."""
    fields = [rows[..., part] for part in _FIELD_SLICES]
    fields[3] = fields[3].reshape(rows.shape[:-1] + (3, 3))
    return TargetSample(*fields)


class TargetTrack:
    """One episode's target at the env's step times, tabulated `TABLE_STEPS` steps at a time.

    `timestep`: MuJoCo's (s); `frame_skip`: its steps per env step. Step k's time is the sum of
    k·frame_skip timesteps added one at a time from 0, as MuJoCo adds them, so the float equals
    MjData.time. `rows` (m, TARGET_SIZE) holds steps `start` to `start + m - 1` at `times`
    (m = `FIRST_TABLE_STEPS` for the first table, then twice the last up to `TABLE_STEPS`; a
    static target's one row, broadcast to `TABLE_STEPS`, its `times` [0]); `advance` tabulates
    the next ones.
    """

    def __init__(
        self,
        target: StaticTarget | TrajectoryTarget,
        timestep: float,
        frame_skip: int,
        rows: np.ndarray | None = None,
    ) -> None:
        """`rows`: the first table's, already made (`make_tracks`: `target.rows_at` of
        `first_times`); by default the track makes them."""
        self.target, self.timestep, self.frame_skip = target, timestep, frame_skip
        self.static = isinstance(target, StaticTarget)
        self.start = 0
        if self.static:  # one row, read at every step: no step times to tabulate
            self.times = np.zeros(1)
            row = pack_samples(self.target.at(0.0))
            self.rows = np.broadcast_to(row, (TABLE_STEPS, TARGET_SIZE))
            self._row = row  # writable, as the kernels take their arrays (`row`)
            return
        self.times = self.first_times(timestep, frame_skip)
        self.rows = target.rows_at(self.times) if rows is None else rows

    @staticmethod
    def first_times(timestep: float, frame_skip: int) -> np.ndarray:
        """The first table's times: step 0 at time 0, then `FIRST_TABLE_STEPS` - 1 steps."""
        times = np.empty(FIRST_TABLE_STEPS)
        times[0] = 0.0
        _step_times(0.0, timestep, frame_skip, times[1:])
        return times

    def following_times(self) -> tuple[int, np.ndarray]:
        """The next table's first step and times (twice the last table's steps, up to
        `TABLE_STEPS`), the track unchanged (`advance` then `take_table`)."""
        times = np.empty(min(2 * len(self.times), TABLE_STEPS))
        _step_times(self.times[-1], self.timestep, self.frame_skip, times)
        return self.start + len(self.times), times

    def take_table(self, start: int, times: np.ndarray, rows: np.ndarray) -> None:
        """Hold the table of steps `start`... at `times` (`following_times`), its `rows`."""
        self.start, self.times, self.rows = start, times, rows

    def advance(self) -> None:
        """Tabulate the next steps: twice the last table's, up to `TABLE_STEPS`."""
        start, times = self.following_times()
        self.take_table(start, times, self.target.rows_at(times))

    def row(self, step: int, time: float) -> np.ndarray:
        """The target at env step `step` (0: the reset), MjData.time `time`, as its row
        (TARGET_SIZE,) (`pack_samples`): the table's own (a view, not to be written), as a
        step's kernel reads it. A static target needs no table; a time off the table (a state
        set by hand) is evaluated directly."""
        if self.static:
            return self._row
        while step >= self.start + len(self.times):
            self.advance()
        k = step - self.start
        if k < 0 or self.times[k] != time:
            return self.target.rows_at(np.array([time]))[0]
        return self.rows[k]


@dataclass(frozen=True)
class TrajectoryTarget:
    """A pose given by closed-form functions of time: position(t) -> (3,), rotation(t) -> (3, 3).

    `vectorized`: the functions also take an array of times (n,) and return (n, 3) and
    (n, 3, 3); the five stencil points are then one call each instead of five. `pose`, if
    given, returns both at once (vectorised), for a path whose two share their work.
    `kernel`: (poses, args) of a compiled target (`compiled_target`), which `rows_at_together`
    runs for many targets of the same kernel in one call.
    """

    position: Callable[[float], np.ndarray]
    rotation: Callable[[float], np.ndarray]
    vectorized: bool = False
    pose: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None
    kernel: tuple[Callable[..., None], tuple[np.ndarray, ...]] | None = None

    def at(self, t: float) -> TargetSample:
        sample = self.at_times(np.array([t]))
        return TargetSample(*(x[0] for x in sample))

    def at_times(self, times: np.ndarray) -> TargetSample:
        """The samples at times (n,) s, each field with a leading axis n (views of `rows_at`)."""
        return unpack_samples(self.rows_at(times))

    def rows_at(self, times: np.ndarray) -> np.ndarray:
        """The samples at times (n,) s packed as rows (n, TARGET_SIZE) (`pack_samples`), as a
        `TargetTrack` tabulates them: the poses at each time's five stencil points (one call of
        `pose` or of the vectorised functions for all of them), then `_stencil_rows`."""
        ts = _stencil_points(times)
        if self.pose is not None:
            ps, Rs = self.pose(ts.ravel())
        elif self.vectorized:
            ps, Rs = self.position(ts.ravel()), self.rotation(ts.ravel())
        else:
            ps = np.array([[self.position(s) for s in row] for row in ts])
            Rs = np.array([[self.rotation(s) for s in row] for row in ts])
        return _rows_of_poses(ps, Rs, len(times))


def _stencil_points(times: np.ndarray) -> np.ndarray:
    """(n, 5): the stencil's five points around each of the times (n,)."""
    ts = np.empty((len(times), len(_OFFSETS)))
    _stencil_times(times, _OFFSETS, ts)
    return ts


def _rows_of_poses(ps: np.ndarray, Rs: np.ndarray, n: int) -> np.ndarray:
    """The rows (n, TARGET_SIZE) of n times' poses at their five stencil points each, ps
    (5n, 3) or (n, 5, 3) and Rs (5n, 3, 3) or (n, 5, 3, 3) (`_stencil_rows`)."""
    rows = np.empty((n, TARGET_SIZE))
    ps = np.ascontiguousarray(ps).reshape(n, len(_OFFSETS), 3)
    Rs = np.ascontiguousarray(Rs).reshape(n, len(_OFFSETS), 3, 3)
    _stencil_rows(ps, Rs, _D1, _D2, rows)
    return rows


def rows_at_together(
    targets: Sequence[TrajectoryTarget], times: Sequence[np.ndarray]
) -> list[np.ndarray]:
    """`targets[k].rows_at(times[k])` for every k, bit for bit: the compiled targets of one
    kernel (`compiled_target`) in calls of it over many targets' stencil points at once (up
    to `_CHUNK_ROWS` rows a call: the batched env's new and next tables of a step), any other
    target alone."""
    out: list[np.ndarray | None] = [None] * len(targets)
    groups: dict[Any, list[int]] = {}
    for k, target in enumerate(targets):
        if target.kernel is None:
            out[k] = target.rows_at(times[k])
        else:
            groups.setdefault(target.kernel[0], []).append(k)
    for poses, members in groups.items():
        for chunk in _chunks(members, [len(times[k]) for k in members]):
            rows = _kernel_rows(poses, [targets[k] for k in chunk], [times[k] for k in chunk])
            for k, part in zip(chunk, rows, strict=True):
                out[k] = part
    return out  # type: ignore[return-value]


_CHUNK_ROWS = 2048
"""The most rows `rows_at_together` makes in one kernel call: their stencil points' poses
(~1 MB) stay in the cache between the kernel writing them and the stencils reading them. A
batched step that advanced 1,024 tables of 128 rows at once (the baseline flying: every
world's table ends at the same step) wrote 63 MB of poses before reading them, and its
stencils took 74 ms against 6 ms for the same rows one table at a time."""


def _chunks(members: list[int], sizes: list[int]) -> list[list[int]]:
    """`members` in consecutive runs of at most `_CHUNK_ROWS` rows (a larger table alone)."""
    chunks, chunk, rows = [], [], 0
    for k, size in zip(members, sizes, strict=True):
        if chunk and rows + size > _CHUNK_ROWS:
            chunks.append(chunk)
            chunk, rows = [], 0
        chunk.append(k)
        rows += size
    return [*chunks, chunk] if chunk else chunks


def _kernel_rows(
    poses: Callable[..., None], targets: list[TrajectoryTarget], times: list[np.ndarray]
) -> list[np.ndarray]:
    """Each target's rows at its times, its poses from one call of their shared kernel."""
    sizes = np.array([len(t) for t in times])
    ts = _stencil_points(np.concatenate(times))
    bounds = np.zeros(len(targets) + 1, dtype=np.int64)
    np.cumsum(sizes * len(_OFFSETS), out=bounds[1:])
    columns = zip(*(target.kernel[1] for target in targets), strict=True)
    args = [np.concatenate(column) for column in columns]
    ps, Rs = np.empty((ts.size, 3)), np.empty((ts.size, 3, 3))
    poses(ts.ravel(), bounds, *args, ps, Rs)
    rows = _rows_of_poses(ps, Rs, len(ts))
    return np.split(rows, np.cumsum(sizes)[:-1])


def make_tracks(
    targets: Sequence[StaticTarget | TrajectoryTarget], timestep: float, frame_skip: int
) -> list[TargetTrack]:
    """`TargetTrack(target, timestep, frame_skip)` of each target, bit for bit, their first
    tables made together (`rows_at_together`)."""
    moving = [k for k, target in enumerate(targets) if not isinstance(target, StaticTarget)]
    first = TargetTrack.first_times(timestep, frame_skip)
    rows = dict(
        zip(
            moving,
            rows_at_together([targets[k] for k in moving], [first] * len(moving)),
            strict=True,
        )
    )
    return [
        TargetTrack(target, timestep, frame_skip, rows.get(k)) for k, target in enumerate(targets)
    ]


def advance_tracks(tracks: Sequence[TargetTrack]) -> None:
    """`advance` each of the (moving targets') tracks, bit for bit, their next tables made
    together (`rows_at_together`)."""
    following = [track.following_times() for track in tracks]
    rows = rows_at_together([track.target for track in tracks], [t for _, t in following])
    for track, (start, times), table in zip(tracks, following, rows, strict=True):
        track.take_table(start, times, table)


@numba.njit(cache=True)
def _step_times(first, timestep, frame_skip, out):
    """The times (n,) of the n env steps after time `first`, into `out`: frame_skip timesteps
    added one at a time to the sum, as MuJoCo adds them (the same floats as MjData.time)."""
    t = first
    for k in range(out.shape[0]):
        for _ in range(frame_skip):
            t += timestep
        out[k] = t


@numba.njit(cache=True)
def _stencil_times(times, offsets, out):
    """out (n, 5): each of the times (n,) plus the stencil's `offsets` (5,)."""
    for n in range(times.shape[0]):
        for k in range(offsets.shape[0]):
            out[n, k] = times[n] + offsets[k]


@numba.njit(cache=True)
def _stencil_rows(ps, Rs, d1, d2, rows):
    """The rows (n, TARGET_SIZE) of poses at n times from their five stencil points each, ps
    (n, 5, 3) and Rs (n, 5, 3, 3): p and R the middle point's, p', p'', R', R'' the stencils
    `d1`, `d2` (sums over the points in order), omega_d and omega_d' from R, R', R''
    (`controllers.inertial.rates_into`, §5.3 steps 1-2)."""
    dR, ddR = np.empty((3, 3)), np.empty((3, 3))
    for n in range(ps.shape[0]):
        row = rows[n]
        for j in range(3):
            first = second = 0.0
            for k in range(5):
                first += d1[k] * ps[n, k, j]
                second += d2[k] * ps[n, k, j]
            row[j], row[3 + j], row[6 + j] = ps[n, 2, j], first, second
        for i in range(3):
            for j in range(3):
                first = second = 0.0
                for k in range(5):
                    first += d1[k] * Rs[n, k, i, j]
                    second += d2[k] * Rs[n, k, i, j]
                row[9 + 3 * i + j], dR[i, j], ddR[i, j] = Rs[n, 2, i, j], first, second
        rates_into(Rs[n, 2], dR, ddR, row[18:21], row[21:24])


def compiled_target(poses: Callable[..., None], *args: Any) -> TrajectoryTarget:
    """The `TrajectoryTarget` of a compiled pose kernel `poses(t, bounds, *args, ps, Rs)`:
    for K targets, each argument with a leading axis K (target k's own value at [k]), it
    writes the positions (n, 3) and rotations (n, 3, 3) at times t (n,), target k's at
    t[bounds[k]:bounds[k + 1]] (bounds (K + 1,) int64). This target is K = 1 (`args` given
    without the axis): `pose` takes scalar or any shape of times (a table's stencil points in
    one call), `position` and `rotation` are its halves; `rows_at_together` runs the kernel
    once for many such targets."""
    own = tuple(np.asarray(arg, dtype=np.float64)[None] for arg in args)

    def pose(t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=np.float64)
        ts = t.reshape(-1)
        ps, Rs = np.empty((len(ts), 3)), np.empty((len(ts), 3, 3))
        poses(ts, np.array([0, len(ts)]), *own, ps, Rs)
        return ps.reshape(t.shape + (3,)), Rs.reshape(t.shape + (3, 3))

    def position(t: float | np.ndarray) -> np.ndarray:
        return pose(t)[0]

    def rotation(t: float | np.ndarray) -> np.ndarray:
        return pose(t)[1]

    return TrajectoryTarget(position, rotation, vectorized=True, pose=pose, kernel=(poses, own))


def course_start() -> RigidState:
    """The course's initial state of the docking exercises (§5, ex. 26.3): p = (10, 0, −20)
    (book frame: 20 m up), R = R_euler(0.2, 0.3, 0.4), at rest."""
    return RigidState(
        np.array([10.0, 0.0, -20.0]),
        so3.euler_to_matrix(np.array([0.2, 0.3, 0.4])),
        np.zeros(3),
        np.zeros(3),
    )


def docking_platform(t: float | np.ndarray, depth_offset: float = -10.0) -> np.ndarray:
    """Ex. 26.3's platform p_d(t) = (sin 0.3t, cos 0.4t, 0.1 sin 0.3t), shifted by the course's
    z offset (-10 m, i.e. 10 m above the floor in the book's z-down frame). t: s, scalar or (n,)."""
    t = np.asarray(t, dtype=float)
    return np.stack([np.sin(0.3 * t), np.cos(0.4 * t), depth_offset + 0.1 * np.sin(0.3 * t)], -1)


def docking_attitude(t: float | np.ndarray) -> np.ndarray:
    """Ex. 26.3's platform attitude R_d(t) = Exp(sin t, cos 2t, t). t: s, scalar or (n,)."""
    t = np.asarray(t, dtype=float)
    return so3.exp(np.stack([np.sin(t), np.cos(2 * t), t], -1))


def level(t: float | np.ndarray) -> np.ndarray:
    """R_d(t) = I, a level target heading north, for scalar or (n,) times."""
    return np.broadcast_to(np.eye(3), np.shape(t) + (3, 3))
