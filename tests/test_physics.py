"""The CPU backends against each other: `DirectBackend` (mj_step in the calling thread, the
batched env's for one world) gives `BatchBackend`'s results (mujoco.batch) bit for bit."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from inertial_gym.envs import ENV_IDS
from inertial_gym.envs.physics import (
    CTRL,
    XFRC_APPLIED,
    BatchBackend,
    DirectBackend,
    get_state,
    state_slices,
)

NUM_WORLDS, NSTEP, CALLS = 3, 4, 6


def _worlds(env_id: str) -> tuple[mujoco.MjModel, np.ndarray]:
    states = []
    for seed in range(NUM_WORLDS):
        env = gym.make(env_id).unwrapped
        env.reset(seed=seed)
        states.append(get_state(env.model, env.data))
    return env.model, np.stack(states)


def _run(backends: list, model: mujoco.MjModel, state: np.ndarray) -> list[list[np.ndarray]]:
    """CALLS calls of each backend on the same inputs: random controls and a random wrench on
    every body, every other call on worlds 0 and 2 only; the outputs of each, in order."""
    rng = np.random.default_rng(0)
    low, high = model.actuator_ctrlrange.T
    ncontrol = model.nu + 6 * model.nbody
    outputs: list[list[np.ndarray]] = [[] for _ in backends]
    for call in range(CALLS):
        worlds = None if call % 2 == 0 else np.array([0, 2])
        n = NUM_WORLDS if worlds is None else len(worlds)
        control = np.zeros((n, NSTEP, ncontrol))
        control[..., : model.nu] = rng.uniform(low, high, (n, NSTEP, model.nu))
        control[..., model.nu :] = rng.normal(size=(n, NSTEP, 6 * model.nbody))
        rows = state if worlds is None else state[worlds]
        for k, backend in enumerate(backends):
            out = [a.copy() for a in backend.step(rows, control, CTRL | XFRC_APPLIED, worlds)]
            outputs[k].append(out)
        state = state.copy()
        state[slice(None) if worlds is None else worlds] = outputs[0][-1][0]
    return outputs


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_direct_backend_is_the_batch_backend(env_id):
    """Random controls (and a wrench on every body), a heavier plant in world 1, a subset of
    worlds: the same states, sensor data and flags, to the bit."""
    model, state = _worlds(env_id)
    body = model.body("vehicle").id
    heavy = {"body_mass": np.where(np.arange(model.nbody) == body, 1.3, 1.0) * model.body_mass}
    nominal = BatchBackend(model, NUM_WORLDS, nthread=1)
    backends = [BatchBackend(model, NUM_WORLDS, nthread=1), DirectBackend(model, NUM_WORLDS)]
    for backend in backends:
        backend.set_plant(1, heavy)
    outputs = _run([*backends, nominal], model, state)
    for batch, direct in zip(outputs[0], outputs[1], strict=True):
        for a, b in zip(batch, direct, strict=True):
            np.testing.assert_array_equal(a, b)
    first_state = outputs[0][0][0]
    assert not np.array_equal(first_state[1], outputs[2][0][0][1])  # the plant acts
    np.testing.assert_array_equal(first_state[0], outputs[2][0][0][0])  # on world 1 only


def test_direct_backend_flags_a_divergence_as_the_batch_backend():
    """A world whose velocity MuJoCo finds bad is reset inside mj_step: both backends say so
    and return the same state."""
    model, state = _worlds(ENV_IDS[0])
    qvel = state_slices(model)["qvel"]
    state[1, qvel] = 1e300
    control = np.zeros((NUM_WORLDS, NSTEP, model.nu))
    outs = [
        backend.step(state, control, CTRL)
        for backend in (
            BatchBackend(model, NUM_WORLDS, nthread=1),
            DirectBackend(model, NUM_WORLDS),
        )
    ]
    np.testing.assert_array_equal(outs[0][2], [False, True, False])
    for a, b in zip(*outs, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_held_controls_are_the_steps_with_those_controls(env_id):
    """`step_held` (controls written once, mj_step(nstep): the env's step without a lag) of
    both backends gives what `step` gives with the controls repeated each step, to the bit:
    states, sensor data, flags; all worlds and a subset, with and without a wrench."""
    model, state = _worlds(env_id)
    rng = np.random.default_rng(1)
    low, high = model.actuator_ctrlrange.T
    ncontrol = model.nu + 6 * model.nbody
    for spec, width in ((CTRL, model.nu), (CTRL | XFRC_APPLIED, ncontrol)):
        for worlds in (None, np.array([0, 2])):
            n = NUM_WORLDS if worlds is None else len(worlds)
            control = rng.normal(size=(n, width))
            control[:, : model.nu] = rng.uniform(low, high, (n, model.nu))
            rows = state if worlds is None else state[worlds]
            repeated = np.repeat(control[:, None], NSTEP, axis=1)
            for backend in (BatchBackend(model, NUM_WORLDS, nthread=2), DirectBackend(model, 3)):
                expected = [a.copy() for a in backend.step(rows, repeated, spec, worlds)]
                held = backend.step_held(rows, control, NSTEP, spec, worlds)
                for a, b in zip(held, expected, strict=True):
                    np.testing.assert_array_equal(a, b)
                assert not np.array_equal(held[0], rows)  # it stepped


def test_held_controls_flag_a_divergence():
    """A world MuJoCo resets inside mj_step is flagged by `step_held` of both backends, which
    agree on every world's state (the reset world goes on from its reset state)."""
    model, state = _worlds(ENV_IDS[0])
    state[1, state_slices(model)["qvel"]] = 1e300
    control = np.zeros((NUM_WORLDS, model.nu))
    outs = [
        backend.step_held(state, control, NSTEP, CTRL)
        for backend in (BatchBackend(model, NUM_WORLDS, nthread=2), DirectBackend(model, 3))
    ]
    np.testing.assert_array_equal(outs[0][2], [False, True, False])
    for a, b in zip(*outs, strict=True):
        np.testing.assert_array_equal(a, b)
