"""WarpBackend (MuJoCo Warp, float32, here on Warp's CPU device) against BatchBackend (mj_step,
float64): the same worlds, states and controls give the same states to float32 rounding.

Tolerances (derived in docs/warp.md), with eps = 2**-23 ~ 1.2e-7 (float32), K = 40 steps (20 calls
of nstep=2) and Q, V the largest |qpos|, |qvel| of the model's reference trajectory (at least 1):

- free flight: each step rounds a coordinate of magnitude |x| to about eps * |x|, and K steps add
  up to at most eps * K * |x|: qpos within eps*K*Q, qvel within eps*K*V;
- contact (models with collision geoms): the contact distance is computed from world-frame
  coordinates known to eps * Q; the contact's critically damped spring of time constant tau
  (solref[0], at least 2 timesteps as MuJoCo's refsafe makes it) turns a distance error d into a
  velocity error d / tau and an acceleration error d / tau**2, so qvel gets eps*Q/tau more, qpos
  that times K*timestep, the accelerometer eps*Q/tau**2.

Numbers (seeds 0-3): the quadrotor's qpos bound is 3.8e-5 (Q 5.3 m) and it agrees to 2.1e-6;
the rolling disk (tau = 2 ms) has qvel bound 6.3e-4 and agrees to 1.8e-5, the torpedo (V 118 rad/s)
6.4e-4 and 2.7e-5: every model stays 18 to 90 times inside its bounds.

The first run compiles MuJoCo Warp's kernels for the CPU (about 26-30 s for the first model, 1 to
6 s for each further one: 45 s for the file on 2 cores; cached under ~/.cache/warp); afterwards the
file takes about 10 s.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest

pytest.importorskip("mujoco_warp")

import inertial_gym.envs  # noqa: F401  (registers the env ids)
from inertial_gym.envs.physics import (
    CTRL,
    XFRC_APPLIED,
    BatchBackend,
    get_state,
    state_slices,
)
from inertial_gym.envs.physics_warp import WarpBackend

ENV_NAMES = ("Quadrotor", "Hexarotor", "Helicopter", "Parallelepiped", "RollingDisk", "Torpedo")
NUM_WORLDS, CALLS, NSTEP = 4, 20, 2
EPS32 = float(np.finfo(np.float32).eps)  # 1.19e-7


def _worlds(name: str, num_worlds: int = NUM_WORLDS) -> tuple[mujoco.MjModel, np.ndarray]:
    """The model and the FULLPHYSICS states of `num_worlds` envs reset with seeds 0, 1, ..."""
    states, model = [], None
    for seed in range(num_worlds):
        env = gym.make(f"inertial_gym/{name}-v0").unwrapped
        env.reset(seed=seed)
        model = env.model
        states.append(get_state(env.model, env.data))
        env.close()
    return model, np.stack(states)


def _controls(model: mujoco.MjModel, n: int, seed: int = 0) -> np.ndarray:
    """Constant random controls within ctrlrange, (n, NSTEP, nu)."""
    low, high = model.actuator_ctrlrange.T
    ctrl = np.random.default_rng(seed).uniform(low, high, size=(n, model.nu))
    return np.repeat(ctrl[:, None], NSTEP, axis=1)


def _run(
    backend, state: np.ndarray, control: np.ndarray, calls: int = CALLS, **kwargs
) -> list[tuple]:
    """(state, sensordata) after each call, copied (the backends reuse their output arrays)."""
    out = []
    for _ in range(calls):
        state, sensordata, _ = (a.copy() for a in backend.step(state, control, **kwargs))
        out.append((state, sensordata))
    return out


def _contact_time_constant(model: mujoco.MjModel) -> float | None:
    """The stiffest contact's time constant (s): the smallest solref[0] of the collision geoms,
    at least 2 timesteps (MuJoCo's refsafe); None without collision geoms."""
    collides = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
    if not collides.any():
        return None
    timeconst = model.geom_solref[collides, 0]
    timeconst = timeconst[timeconst > 0]  # negative solref: direct stiffness, not a time constant
    return max(float(timeconst.min()) if timeconst.size else 0.0, 2 * model.opt.timestep)


def _tolerances(model: mujoco.MjModel, states: np.ndarray, steps: int) -> dict[str, float]:
    """Absolute tolerances of qpos, qvel (and of the accelerometer's contact term): float32
    rounding accumulated over `steps` steps, plus the contact spring's response to a distance
    rounded to eps * |qpos| (see the module docstring)."""
    s = state_slices(model)
    q = max(float(np.abs(states[..., s["qpos"]]).max()), 1.0)
    v = max(float(np.abs(states[..., s["qvel"]]).max()), 1.0)
    tau = _contact_time_constant(model)
    contact_v = 0.0 if tau is None else EPS32 * q / tau
    return {
        "qpos": EPS32 * steps * q + contact_v * steps * model.opt.timestep,
        "qvel": EPS32 * steps * v + contact_v,
        "acc_contact": 0.0 if tau is None else EPS32 * q / tau**2,
    }


def _assert_agree(model: mujoco.MjModel, reference: list[tuple], warp: list[tuple]) -> None:
    s = state_slices(model)
    ref_states = np.stack([state for state, _ in reference])
    steps = len(reference) * NSTEP
    tol = _tolerances(model, ref_states, steps)
    for part in ("qpos", "qvel"):
        want, got = ref_states[..., s[part]], np.stack([state[:, s[part]] for state, _ in warp])
        np.testing.assert_allclose(got, want, rtol=0, atol=tol[part], err_msg=part)
    np.testing.assert_array_equal(warp[-1][0][:, 0], reference[-1][0][:, 0])  # time: host float64
    for sensor in range(model.nsensor):
        adr, dim = model.sensor_adr[sensor], model.sensor_dim[sensor]
        want = np.stack([sd[:, adr : adr + dim] for _, sd in reference])
        got = np.stack([sd[:, adr : adr + dim] for _, sd in warp])
        kind, name = model.sensor_type[sensor], model.sensor(sensor).name
        if kind == mujoco.mjtSensor.mjSENS_CONTACT:  # a count: touching or not must agree
            np.testing.assert_array_equal(got > 0, want > 0, err_msg=name)
        elif kind == mujoco.mjtSensor.mjSENS_ACCELEROMETER:  # m/s^2, with the contact forces
            atol = EPS32 * steps * max(float(np.abs(want).max()), 1.0) + tol["acc_contact"]
            np.testing.assert_allclose(got, want, rtol=0, atol=atol, err_msg=name)
        elif kind == mujoco.mjtSensor.mjSENS_GYRO:  # rad/s: angular velocity, as qvel
            np.testing.assert_allclose(got, want, rtol=0, atol=tol["qvel"], err_msg=name)
        else:  # framequat: a function of qpos
            np.testing.assert_allclose(got, want, rtol=0, atol=tol["qpos"], err_msg=name)


@pytest.mark.slow
@pytest.mark.parametrize("name", ENV_NAMES)
def test_agrees_with_rollout(name):
    model, state = _worlds(name)
    control = _controls(model, NUM_WORLDS)
    reference = _run(BatchBackend(model, NUM_WORLDS, nthread=1), state, control)
    backend = WarpBackend(model, NUM_WORLDS, device="cpu")
    _assert_agree(model, reference, _run(backend, state, control))
    backend.close()


def test_subset_and_external_forces():
    """`worlds` steps only the given rows (the others keep their device state), and
    CTRL|XFRC_APPLIED applies a world-frame force at the body's center of mass."""
    model, state = _worlds("Quadrotor")
    backend = WarpBackend(model, NUM_WORLDS, device="cpu")
    backend.step(state, _controls(model, NUM_WORLDS))  # every world's device state: state + 2 steps
    before = backend.data.qpos.numpy()[[1, 3]].copy()

    worlds = np.array([2, 0])
    ctrl = _controls(model, 2, seed=1)
    xfrc = np.zeros((2, NSTEP, model.nbody, 6))
    xfrc[:, :, model.body("vehicle").id, 2] = 5.0  # 5 N up
    control = np.concatenate([ctrl, xfrc.reshape(2, NSTEP, -1)], axis=2)
    spec = CTRL | XFRC_APPLIED
    reference = _run(
        BatchBackend(model, len(worlds), nthread=1), state[worlds], control, 5, control_spec=spec
    )
    got = _run(backend, state[worlds], control, 5, control_spec=spec, worlds=worlds)
    _assert_agree(model, reference, got)
    np.testing.assert_array_equal(backend.data.qpos.numpy()[[1, 3]], before)  # not stepped
    backend.close()


def _plant(model: mujoco.MjModel, mass: float, inertia: float, gain: float) -> dict:
    """The plant fields of a world with the vehicle's mass and inertia and the motors' gains
    scaled (as the envs' `mismatch` does)."""
    body = model.body("vehicle").id
    fields = {name: getattr(model, name).copy() for name in ("body_mass", "body_inertia")}
    fields["body_mass"][body] *= mass
    fields["body_inertia"][body] *= inertia
    fields["actuator_gainprm"] = model.actuator_gainprm.copy()
    fields["actuator_gainprm"][:, 0] *= gain
    return fields


@pytest.mark.slow
def test_per_world_plants():
    """Per-world masses, inertias and gains (set_plant, then set again) match mj_step's."""
    model, state = _worlds("Quadrotor")
    control = _controls(model, NUM_WORLDS)
    plants = {1: _plant(model, 1.3, 1.0, 1.0), 2: _plant(model, 1.0, 1.5, 0.8)}
    backend = WarpBackend(model, NUM_WORLDS, device="cpu")

    def both_agree():
        reference = BatchBackend(model, NUM_WORLDS, nthread=1)
        for world, fields in plants.items():
            reference.set_plant(world, fields)
            backend.set_plant(world, fields)
        _assert_agree(model, _run(reference, state, control, 5), _run(backend, state, control, 5))

    both_agree()
    plants[3] = _plant(model, 0.8, 1.2, 1.1)
    plants[1] = _plant(model, 1.0, 1.0, 1.0)  # back to nominal
    both_agree()

    gravcomp = model.body_gravcomp.copy()
    gravcomp[model.body("vehicle").id] = 0.5  # zero -> nonzero: a flag MuJoCo Warp derives
    with pytest.raises(NotImplementedError, match="zero <-> nonzero"):
        backend.set_plant(0, {"body_gravcomp": gravcomp})
    with pytest.raises(NotImplementedError, match="geom_type"):
        backend.set_plant(0, {"geom_type": np.zeros_like(model.geom_type)})  # structure
    backend.close()


@pytest.mark.slow
def test_forked_child_gets_a_clear_error():
    """Warp's device state does not survive fork: the child's step says so at once."""
    import multiprocessing

    model, state = _worlds("Quadrotor")
    backend = WarpBackend(model, NUM_WORLDS, device="cpu")
    backend.step(state, _controls(model, NUM_WORLDS))

    def child(queue):
        try:
            backend.step(state, _controls(model, NUM_WORLDS))
            queue.put("stepped")
        except RuntimeError as error:
            queue.put(str(error))

    queue = multiprocessing.get_context("fork").Queue()
    process = multiprocessing.get_context("fork").Process(target=child, args=(queue,))
    process.start()
    process.join(60)
    assert not process.is_alive()
    assert "forked" in queue.get(timeout=5)
    backend.close()


def test_missing_warp_says_how_to_install(monkeypatch):
    """Without mujoco_warp the module's import fails with the install command."""
    monkeypatch.setitem(sys.modules, "mujoco_warp", None)  # `import mujoco_warp` raises ImportError
    path = Path(__file__).parents[1] / "envs" / "physics_warp.py"
    spec = importlib.util.spec_from_file_location("_physics_warp_without_warp", path)
    with pytest.raises(ImportError, match=r'pip install "inertial-gym\[warp\]"'):
        spec.loader.exec_module(importlib.util.module_from_spec(spec))


@pytest.mark.slow
def test_batched_env_on_warp_tracks_the_cpu_backend():
    """The whole batched env on Warp (float32) against the CPU backend (float64), the baseline
    flying 4 quadrotors for 1 s: float32's relative rounding (1.2e-7) on states of <= 20 m or
    m/s, summed over 100 mj_steps, stays below 20 * 1.2e-7 * 100 = 2.4e-4 (the stable closed
    loop damps it further); the episodes end alike."""
    import gymnasium as gym

    from inertial_gym.controllers import make_baseline

    kwargs = {"num_envs": 4, "vectorization_mode": "vector_entry_point"}
    cpu = gym.make_vec("inertial_gym/Quadrotor-v0", **kwargs)
    warp = gym.make_vec("inertial_gym/Quadrotor-v0", backend="warp", device="cpu", **kwargs)
    obs_cpu, _ = cpu.reset(seed=0)
    obs_warp, _ = warp.reset(seed=0)
    np.testing.assert_array_equal(obs_cpu, obs_warp)  # the resets are the single env's
    baseline = make_baseline(cpu)
    for _ in range(50):
        actions, _ = baseline.predict(obs_cpu)
        obs_cpu, _, term_cpu, trunc_cpu, _ = cpu.step(actions)
        obs_warp, _, term_warp, trunc_warp, _ = warp.step(actions)
        np.testing.assert_allclose(obs_warp, obs_cpu, rtol=0, atol=2.4e-4)
        np.testing.assert_array_equal(term_cpu | trunc_cpu, term_warp | trunc_warp)
    cpu.close()
    warp.close()
