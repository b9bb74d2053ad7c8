"""Trajectory targets: the vectorised evaluation of the stencil agrees with the scalar one."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from inertial_gym.envs.targets import (
    FIRST_TABLE_STEPS,
    TABLE_STEPS,
    TARGET_SIZE,
    StaticTargets,
    TargetSample,
    TargetTrack,
    TrajectoryTarget,
    advance_tracks,
    docking_attitude,
    docking_platform,
    level,
    make_tracks,
    pack_samples,
    rows_at_together,
    unpack_samples,
)
from inertial_gym.envs.torpedo import arc_leader
from inertial_gym.models import so3


def _targets() -> dict[str, TrajectoryTarget]:
    hexarotor = gym.make("inertial_gym/Hexarotor-v0").unwrapped
    hexarotor.reset(seed=3)
    return {
        "docking": TrajectoryTarget(docking_platform, docking_attitude, vectorized=True),
        "docking, level": TrajectoryTarget(docking_platform, level, vectorized=True),
        "torpedo arc": arc_leader(np.array([1.0, 2.0, 8.0]), 0.3, 1.1, -0.04),
        "torpedo line": arc_leader(np.array([1.0, 2.0, 8.0]), -2.0, 0.9, 0.0),
        "hexarotor platform": hexarotor.draw_episode("default").target,
    }


@pytest.mark.parametrize("name", list(_targets()))
def test_vectorized_stencil_matches_scalar_calls(name):
    vectorized = _targets()[name]
    assert vectorized.vectorized
    scalar = TrajectoryTarget(vectorized.position, vectorized.rotation, vectorized=False)
    for t in (0.0, 0.37, 3.0, 12.5):
        a, b = vectorized.at(t), scalar.at(t)
        # the second-derivative stencil's weights sum to 64 / (12 h^2) = 5.3e6 (h = 1e-3 s): one
        # ulp (2.2e-16) of difference in R or p becomes 1.2e-9 in R'' or p''; allow 8 ulps
        for field, x, y in zip(a._fields, a, b, strict=True):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-8, err_msg=f"{name}: {field}")
        assert vectorized.position(t).shape == (3,) and vectorized.rotation(t).shape == (3, 3)


def test_static_targets_rows_are_each_targets_track_rows():
    """`StaticTargets.rows` (a batch draw's poses packed at once) equals the row of each
    world's own `TargetTrack`, bit for bit, and item i is world i's `StaticTarget`."""
    rng = np.random.default_rng(3)
    positions, rotations = rng.normal(size=(5, 3)), so3.exp(rng.normal(size=(5, 3)))
    targets = StaticTargets(positions, rotations)
    rows = targets.rows()
    assert len(targets) == 5 and rows.shape == (5, TARGET_SIZE)
    for i in range(5):
        track = TargetTrack(targets[i], 0.01, 2)
        np.testing.assert_array_equal(rows[i], track.rows[0])
        np.testing.assert_array_equal(targets[i].at(3.0).R, rotations[i])


def test_a_sample_packs_as_a_batch_of_one_does():
    """`pack_samples` of one sample is the row of that sample as a batch of one, bit for bit,
    and `unpack_samples` gives the sample back."""
    rng = np.random.default_rng(0)
    sample = TargetSample(*(rng.normal(size=3) for _ in range(3)), so3.exp(rng.normal(size=3)),
                          rng.normal(size=3), rng.normal(size=3))  # fmt: skip
    row = pack_samples(sample)
    assert row.shape == (TARGET_SIZE,)
    np.testing.assert_array_equal(row, pack_samples(TargetSample(*(x[None] for x in sample)))[0])
    for field, unpacked in zip(sample, unpack_samples(row), strict=True):
        np.testing.assert_array_equal(unpacked, field)


@pytest.mark.parametrize("name", list(_targets()))
def test_track_tables_follow_each_other_and_keep_the_rows(name):
    """A track's tables hold `FIRST_TABLE_STEPS` steps, then twice the last up to
    `TABLE_STEPS` (16, 32, 64, 128, 128, ...), one after the other at MuJoCo's step times;
    every row equals the target tabulated over all those times in one call, bit for bit (a
    row does not depend on the table it sits in), and `row` reads them step after step."""
    target = _targets()[name]
    track = TargetTrack(target, 0.01, 2)
    sizes, times, rows = [len(track.rows)], [track.times], [track.rows]
    while track.start + len(track.times) < 600:
        start = track.start + len(track.times)
        track.advance()
        assert track.start == start
        sizes.append(len(track.rows))
        times.append(track.times)
        rows.append(track.rows)
    assert FIRST_TABLE_STEPS == 16 and TABLE_STEPS == 128
    assert sizes[:6] == [16, 32, 64, 128, 128, 128]
    times, rows = np.concatenate(times), np.concatenate(rows)
    np.testing.assert_array_equal(np.diff(times) > 0, True)
    np.testing.assert_array_equal(rows, pack_samples(target.at_times(times)))
    fresh = TargetTrack(target, 0.01, 2)  # `row`, step after step, reads those rows
    for step in range(0, 400, 7):
        np.testing.assert_array_equal(fresh.row(step, times[step]), rows[step], f"step {step}")
    off = pack_samples(TargetSample(*(x[None] for x in target.at(0.123))))[0]
    np.testing.assert_array_equal(fresh.row(0, 0.123), off)  # a time off the table


def _mixed_targets() -> list:
    """Targets of three compiled kernels (several of two), numpy ones and a static pose, in
    an order that interleaves them."""
    rng = np.random.default_rng(7)
    disk = gym.make("inertial_gym/RollingDisk-v2").unwrapped
    hexarotor = gym.make("inertial_gym/Hexarotor-v2").unwrapped
    platforms = [hexarotor.draw_episode("default", rng).target for _ in range(3)]
    circles = [disk.draw_episode("default", rng).target for _ in range(2)]
    leaders = [arc_leader(rng.normal(size=3), 0.3, 1.1, rate) for rate in (-0.04, 0.0, 0.02)]
    docking = TrajectoryTarget(docking_platform, docking_attitude, vectorized=True)
    still = StaticTargets(rng.normal(size=(1, 3)), np.eye(3)[None])[0]
    return [platforms[0], leaders[0], docking, circles[0], platforms[1], leaders[1], still,
            platforms[2], circles[1], leaders[2]]  # fmt: skip


def test_rows_at_together_are_each_targets_rows():
    """`rows_at_together` (one kernel call per pose kernel for all its targets) gives each
    target its own `rows_at`, bit for bit, whatever the other targets and their times."""
    targets = [t for t in _mixed_targets() if isinstance(t, TrajectoryTarget)]
    rng = np.random.default_rng(1)
    times = [np.sort(rng.uniform(0.0, 30.0, size)) for size in (5, 16, 1, 32, 7, 64, 3, 2, 9)]
    together = rows_at_together(targets, times)
    assert len(together) == len(targets)
    for target, t, rows in zip(targets, times, together, strict=True):
        np.testing.assert_array_equal(rows, target.rows_at(t))


def test_tracks_made_and_advanced_together_are_each_tracks():
    """`make_tracks` and `advance_tracks` (the batched env's resets and advances) hold the
    tables `TargetTrack` and its `advance` make one track at a time, bit for bit."""
    targets = _mixed_targets()
    together = make_tracks(targets, 0.01, 2)
    alone = [TargetTrack(target, 0.01, 2) for target in targets]
    for _ in range(4):
        for a, b in zip(together, alone, strict=True):
            assert a.start == b.start and a.static == b.static
            np.testing.assert_array_equal(a.times, b.times)
            np.testing.assert_array_equal(a.rows, b.rows)
        moving = [k for k, track in enumerate(together) if not track.static][1:]  # not all
        advance_tracks([together[k] for k in moving])
        for k in moving:
            alone[k].advance()


def test_rows_hold_the_closed_form_derivatives():
    """The compiled stencils (`rows_at`) against the derivatives in closed form: ex. 26.3's
    platform p_d(t) and an attitude turning about a fixed axis u, R_d = Exp(a(t) u) with
    a = 0.7 sin 1.3t, whose omega_d = a' u and omega_d' = a'' u (world frame). Tolerances: the
    stencils' rounding, eps |x| times their weights' sums over h (1.5 / h for x', 5.3 / h^2 for
    x''; |p| ~ 10 m): ~3e-12 and ~1e-8; their truncation (h^4) is far below."""
    u = np.array([2.0, -1.0, 2.0]) / 3.0

    def angle(t: np.ndarray) -> np.ndarray:
        return 0.7 * np.sin(1.3 * t)

    target = TrajectoryTarget(
        docking_platform, lambda t: so3.exp(angle(t)[..., None] * u), vectorized=True
    )
    t = np.array([0.0, 0.37, 3.0, 12.5])
    s = unpack_samples(target.rows_at(t))
    dp = np.stack([0.3 * np.cos(0.3 * t), -0.4 * np.sin(0.4 * t), 0.03 * np.cos(0.3 * t)], -1)
    ddp = np.stack([-0.09 * np.sin(0.3 * t), -0.16 * np.cos(0.4 * t), -0.009 * np.sin(0.3 * t)], -1)
    np.testing.assert_array_equal(s.p, docking_platform(t))
    np.testing.assert_array_equal(s.R, so3.exp(angle(t)[:, None] * u))
    np.testing.assert_allclose(s.dp, dp, rtol=0, atol=1e-10)
    np.testing.assert_allclose(s.ddp, ddp, rtol=0, atol=1e-7)
    da, dda = 0.91 * np.cos(1.3 * t), -1.183 * np.sin(1.3 * t)
    np.testing.assert_allclose(s.omega, da[:, None] * u, rtol=0, atol=1e-10)
    np.testing.assert_allclose(s.domega, dda[:, None] * u, rtol=0, atol=1e-7)
