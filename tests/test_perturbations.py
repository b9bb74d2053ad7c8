"""Perturbations (`inertial_gym.envs.perturbations`): each effect pinned to a closed form or an
invariant, the batched env identical to its single envs with every perturbation on, bad keywords
refused.

Tolerances: closed forms that the code computes in a different order are compared to 1e-12
(relative; a few ulps of values of order 1); statistics over N samples to 4 standard errors
(σ/√N for a mean, σ/√(2N) for a standard deviation), which a correct draw misses with
probability ~6e-5 and a wrong σ (×1.1 or more with N ≥ 5000) fails."""

from __future__ import annotations

import copy
import math
import warnings
from statistics import NormalDist

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import inertial_gym.envs  # noqa: F401  (registers the envs)
from inertial_gym.controllers import make_baseline
from inertial_gym.envs import ENV_IDS
from inertial_gym.envs.base import WIND_DRAG_AREA_M2
from inertial_gym.envs.conformance import batched_and_single, run_side_by_side
from inertial_gym.envs.perturbations import (
    AIR_DENSITY,
    MAX_DELAY_STEPS,
    Disturbances,
    check_perturbations,
)
from inertial_gym.envs.physics import get_state

SENSING = {
    "sensor_noise": {
        "position": 0.02,
        "attitude": 0.01,
        "velocity": 0.05,
        "rate": 0.02,
        "acceleration": 0.1,
    },
    "sensor_bias": {"position": 0.01, "rate": 0.005, "acceleration": 0.05},
    "bias_walk": {"rate": 0.002, "acceleration": 0.01},
    "imu": True,
}
ACTUATION = {"actuator_lag": (0.02, 0.1), "action_delay": (0, 2), "observation_delay": (0, 2)}


def everything(env_id: str) -> dict:
    """Every perturbation the env takes, with ranges where a keyword has them."""
    vehicle = gym.spec(env_id).entry_point
    kwargs = {**SENSING, **ACTUATION}
    if "Torpedo" in env_id:
        kwargs["current"] = {"speed": (0.1, 0.4), "gust": 0.05, "gust_time": 5.0}
        kwargs["push"] = {"force": 2e3, "torque": 1e3, "rate": 0.5, "duration": 0.5}
    elif any(name in vehicle for name in ("quadrotor", "hexarotor", "helicopter")):
        kwargs["wind"] = {"speed": (0.0, 6.0), "gust": 1.5, "gust_time": 1.0}
        kwargs["push"] = {"force": 10.0, "torque": 2.0, "rate": 1.0, "duration": 0.2}
    else:
        kwargs["push"] = {"force": 0.5, "torque": 0.05, "rate": 1.0, "duration": 0.2}
    return kwargs


@pytest.mark.slow
@pytest.mark.parametrize("env_id", [e for e in ENV_IDS if e.endswith("-v2")])
def test_batched_env_is_n_single_envs_with_every_perturbation(env_id):
    """Bit-identical physics states, observations and rewards to 1e-10 (test_vector's
    tolerances), auto-resets included, with every perturbation on and drawn per world."""
    batched, sync = batched_and_single(
        env_id, 3, AutoresetMode.SAME_STEP, max_episode_steps=25, **everything(env_id)
    )
    ended = run_side_by_side(batched, sync, steps=60, seed=3, scale=0.3)
    assert ended >= 6
    draws = [env.unwrapped.perturbation for env in sync.envs]
    assert len({d["actuator_lag"] for d in draws}) == 3  # each world drew its own


def test_next_step_autoreset_with_every_perturbation():
    """NEXT_STEP (Gymnasium's default): the ended worlds reset while the others step."""
    env_id = "inertial_gym/Torpedo-v2"
    batched, sync = batched_and_single(env_id, 3, max_episode_steps=20, **everything(env_id))
    assert run_side_by_side(batched, sync, steps=50, seed=5, scale=0.3) >= 6


def test_a_call_on_one_world_keeps_every_worlds_perturbation_state():
    """call_world loads a world into the sampler and stores it back (`Disturbances.take`,
    `put`): the batched env then goes on as its single envs."""
    env_id = "inertial_gym/Quadrotor-v2"
    batched, sync = batched_and_single(env_id, 3, max_episode_steps=30, **everything(env_id))
    batched.reset(seed=9)
    sync.reset(seed=9)
    rng = np.random.default_rng(0)
    for _ in range(10):
        actions = np.clip(0.3 * rng.standard_normal((3, 4)), -1, 1)
        batched.step(actions)
        sync.step(actions)
    batched.unwrapped.call_world("rigid_state", [0, 1, 2])
    for k in range(15):
        actions = np.clip(0.3 * rng.standard_normal((3, 4)), -1, 1)
        out_b, out_s = batched.step(actions), sync.step(actions)
        for i, env in enumerate(sync.envs):
            e = env.unwrapped
            np.testing.assert_array_equal(batched.unwrapped._state[i], get_state(e.model, e.data))
        np.testing.assert_allclose(out_b[0], out_s[0], rtol=0, atol=1e-10, err_msg=f"obs {k}")


def test_same_seed_same_episode_and_copies_go_on_alike():
    kwargs = everything("inertial_gym/Quadrotor-v2")
    a = gym.make("inertial_gym/Quadrotor-v2", **kwargs)
    b = gym.make("inertial_gym/Quadrotor-v2", **kwargs)
    obs_a, info_a = a.reset(seed=11)
    obs_b, info_b = b.reset(seed=11)
    assert info_a["perturbation"] == info_b["perturbation"]
    np.testing.assert_array_equal(obs_a, obs_b)
    action = np.full(4, 0.3)
    for _ in range(30):
        obs_a, *_ = a.step(action)
        obs_b, *_ = b.step(action)
    np.testing.assert_array_equal(obs_a, obs_b)
    c = copy.deepcopy(a.unwrapped)  # mid-episode: the gust, the delay lines, the noise table
    for _ in range(30):
        obs_a, r_a, *_ = a.step(action)
        obs_c, r_c, *_ = c.step(action)
        np.testing.assert_array_equal(obs_a, obs_c)
        assert r_a == r_c
    other = gym.make("inertial_gym/Quadrotor-v2", **kwargs)
    assert other.reset(seed=12)[1]["perturbation"] != info_a["perturbation"]


def test_steady_wind_drag_is_the_stated_law():
    """A steady wind (no gust): the force held over an env step is ½ρC_DA‖w − v‖(w − v) at
    the step's starting velocity; on a vehicle at rest in a 5 m/s wind, 7.65625 N along it."""
    env = gym.make("inertial_gym/Quadrotor-v2", wind={"speed": 5.0, "direction": 0.3}).unwrapped
    env.reset(seed=0)
    qpos = env.data.qpos.copy()
    env.set_state(qpos, np.zeros(env.model.nv))
    env.step(env._trim)
    body = env.model.body("vehicle").id
    w_mujoco = 5.0 * np.array([math.cos(0.3), -math.sin(0.3), 0.0])  # book (x, y, z) -> (x, -y, -z)
    expected = 0.5 * AIR_DENSITY * WIND_DRAG_AREA_M2 * 5.0 * w_mujoco
    np.testing.assert_allclose(env.data.xfrc_applied[body, :3], expected, rtol=1e-12)
    assert np.linalg.norm(expected) == pytest.approx(7.65625, rel=1e-12)
    np.testing.assert_array_equal(env.data.xfrc_applied[body, 3:], 0.0)
    for _ in range(20):  # later steps: the law at each step's starting velocity
        v = env.data.qvel[:3].copy()
        env.step(env._trim)
        d = w_mujoco - v
        law = 0.5 * AIR_DENSITY * WIND_DRAG_AREA_M2 * np.linalg.norm(d) * d
        np.testing.assert_allclose(env.data.xfrc_applied[body, :3], law, rtol=1e-12, atol=1e-15)


def test_the_helicopters_cruise_drag_is_a_twentieth_of_its_weight():
    """The drag law sees the air relative to the vehicle: the helicopter flying its loop's
    13 m/s through still air (a wind of speed 0) feels ½ρC_DA·13² against its velocity,
    5.17 N with its C_DA of 0.05 m², about 5 % of its weight (as a 4 m/s wind on the resting
    multirotors, whose 0.5 m² would put half its weight on it)."""
    env = gym.make("inertial_gym/Helicopter-v2", wind={"speed": 0.0}).unwrapped
    env.reset(seed=0)
    qvel = np.zeros(env.model.nv)
    qvel[:3] = (13.0, 0.0, 0.0)
    env.set_state(env.data.qpos.copy(), qvel)
    env.step(env._trim)
    force = env.data.xfrc_applied[env.model.body("vehicle").id, :3]
    expected = 0.5 * AIR_DENSITY * 0.05 * 13.0**2
    np.testing.assert_allclose(force, [-expected, 0.0, 0.0], rtol=1e-12, atol=1e-12)
    assert expected == pytest.approx(5.175, abs=1e-3)
    weight = env.params.mass * env.params.gravity
    assert 0.04 < expected / weight < 0.06


def test_current_is_the_water_velocity_of_the_hull_model():
    """A level torpedo drifting with the current, propeller and fins at zero, moves with the
    water: the hull and fins feel no force (their inputs are the velocity relative to it),
    its velocity stays the current's; without the current the same drift is braked."""
    c_book = np.array([0.3, 0.2, 0.0])
    current = {"speed": float(np.linalg.norm(c_book)), "direction": math.atan2(0.2, 0.3)}
    c_mujoco = c_book * (1.0, -1.0, -1.0)
    for kwargs, moves_with_water in (({"current": current}, True), ({}, False)):
        env = gym.make("inertial_gym/Torpedo-v2", **kwargs).unwrapped
        env.reset(seed=0)
        qpos, qvel = env.data.qpos.copy(), np.zeros(env.model.nv)
        qpos[3:7], qvel[:3] = (1.0, 0.0, 0.0, 0.0), c_mujoco
        env.set_state(qpos, qvel)
        env.step(np.zeros(4))
        body = env.model.body("vehicle").id
        if moves_with_water:
            np.testing.assert_allclose(env.data.qvel[:3], c_mujoco, atol=1e-12)
            np.testing.assert_allclose(env.data.xfrc_applied[body], 0.0, atol=1e-9)
        else:
            assert np.linalg.norm(env.data.qvel[:3]) < np.linalg.norm(c_mujoco) - 1e-4


def test_lag_step_response_is_the_first_order_closed_form():
    """A step of the action from 0 to 1 through τ = 0.1 s: u(t) = 1 − e^{−t/τ} at every MuJoCo
    step (1 − 1/e at t = τ), and the parallelepiped (no gravity, a principal axis from rest: no
    gyroscopic term, RK4 exact for a constant torque) spins up to ω = (T/I)·h·Σ_j u(jh)."""
    tau = 0.1
    env = gym.make("inertial_gym/Parallelepiped-v2", actuator_lag=tau).unwrapped
    env.reset(seed=0)
    env.set_state(env.data.qpos.copy(), np.zeros(env.model.nv))
    h = env.model.opt.timestep
    inertia = env.model.body_inertia[env.model.body("vehicle").id, 0]
    steps = 10  # env steps of frame_skip = 2 MuJoCo steps: 0.2 s
    for _ in range(steps):
        env.step(np.array([1.0, 0.0, 0.0]))
    t = h * np.arange(steps * env.frame_skip)
    u = 1.0 - np.exp(-t / tau)
    torque_max = env.model.actuator_gear[0, 3]
    assert env.data.qvel[3] == pytest.approx(torque_max * h * u.sum() / inertia, rel=1e-12)
    np.testing.assert_allclose(env.data.qvel[4:6], 0.0, atol=1e-15)
    d = env._disturbance  # the lag's state at t = τ (10 MuJoCo steps = 5 env steps)
    fresh = Disturbances(d.config, 1, 3, env.observation_dim)
    fresh.reset([0], [{"actuator_lag": tau}], np.zeros((1, 3)))
    for _ in range(5):
        applied = fresh.actuate(np.ones((1, 3)), slice(None))
    assert fresh.lag_u[0, 0] == pytest.approx(1.0 - math.exp(-1.0), rel=1e-12)
    assert applied[0, -1, 0] == pytest.approx(1.0 - math.exp(-9 * h / tau), rel=1e-12)


@pytest.mark.parametrize("k", [1, 3])
def test_action_delay_shifts_the_applied_actions_by_k_steps(k):
    """The delayed env given a_0, a_1, ... runs bit for bit as the undelayed env given the
    trim action k times and then a_0, a_1, ..."""
    delayed = gym.make("inertial_gym/Hexarotor-v2", action_delay=k).unwrapped
    plain = gym.make("inertial_gym/Hexarotor-v2").unwrapped
    delayed.reset(seed=5)
    plain.reset(seed=5)
    trim = plain._trim.copy()
    rng = np.random.default_rng(0)
    actions = np.clip(trim + 0.2 * rng.standard_normal((30, 6)), -1, 1)
    for a in [trim] * k + list(actions[: 30 - k]):
        plain.step(a)
    for a in actions:
        delayed.step(a)
    np.testing.assert_array_equal(
        get_state(delayed.model, delayed.data), get_state(plain.model, plain.data)
    )


def test_observation_delay_shows_the_observation_of_d_steps_ago():
    d = 2
    delayed = gym.make("inertial_gym/Helicopter-v2", observation_delay=d)
    plain = gym.make("inertial_gym/Helicopter-v2")
    seen = [delayed.reset(seed=4)[0]]
    truth = [plain.reset(seed=4)[0]]
    action = np.zeros(4)
    for _ in range(10):
        seen.append(delayed.step(action)[0])
        truth.append(plain.step(action)[0])
    for t in range(len(seen)):
        np.testing.assert_array_equal(seen[t], truth[max(t - d, 0)])


def _noise_samples(n_worlds: int, steps: int, **kwargs) -> tuple[np.ndarray, np.ndarray]:
    """The position noise seen by the batched quadrotor with `kwargs`: obs minus the true obs
    of the same worlds without sensing, rotated back to the world frame, (steps+1, n, 3), and
    the worlds' biases."""
    noisy = gym.make_vec(
        "inertial_gym/Quadrotor-v2",
        num_envs=n_worlds,
        vectorization_mode="vector_entry_point",
        **kwargs,
    )
    clean = gym.make_vec(
        "inertial_gym/Quadrotor-v2", num_envs=n_worlds, vectorization_mode="vector_entry_point"
    )
    obs_n, _ = noisy.reset(seed=100)
    obs_c, _ = clean.reset(seed=100)
    samples = []
    baseline = make_baseline(clean)  # on the true observations: no crash, no reset
    for _ in range(steps + 1):
        R = obs_c[:, 3:12].reshape(-1, 3, 3)
        samples.append(-np.einsum("nij,nj->ni", R, obs_n[:, 0:3] - obs_c[:, 0:3]))
        action = baseline.predict(obs_c)[0]
        obs_n, *_ = noisy.step(action)
        obs_c, _, terminated, truncated, _ = clean.step(action)
        assert not (terminated | truncated).any()
    return np.array(samples), noisy.unwrapped._disturbance.bias[:, :3].copy()


def test_sensor_noise_has_the_stated_mean_and_standard_deviation():
    sigma = 0.02
    x, _ = _noise_samples(50, 40, sensor_noise={"position": sigma})
    x = x.reshape(-1)
    n = len(x)  # 50 worlds × 41 observations × 3 axes
    assert abs(x.mean()) < 4 * sigma / math.sqrt(n)
    assert abs(x.std() - sigma) < 4 * sigma / math.sqrt(2 * n)
    lag1 = np.corrcoef(x.reshape(41, -1)[:-1].ravel(), x.reshape(41, -1)[1:].ravel())[0, 1]
    assert abs(lag1) < 4 / math.sqrt(n)  # white


def test_bias_is_drawn_per_episode_and_walks_with_the_stated_spread():
    """The initial bias: N(0, σ_b²) across worlds; its walk after k steps: variance σ_w²·k·Δt."""
    sigma_b, sigma_w, steps = 0.05, 0.1, 50
    x, _ = _noise_samples(400, 0, sensor_bias={"position": sigma_b})
    b0 = x[0].ravel()
    assert abs(b0.std() - sigma_b) < 4 * sigma_b / math.sqrt(2 * b0.size)
    x, _ = _noise_samples(100, steps, bias_walk={"position": sigma_w})
    walked = (x[-1] - x[0]).ravel()
    spread = sigma_w * math.sqrt(steps * 0.02)
    assert abs(walked.std() - spread) < 4 * spread / math.sqrt(2 * walked.size)
    assert abs(walked.mean()) < 4 * spread / math.sqrt(walked.size)


def test_gust_is_an_ornstein_uhlenbeck_process():
    """Stationary σ from the first step on, lag-1 autocorrelation e^{−Δt/T}."""
    sigma, T = 1.5, 0.5
    config = check_perturbations({"wind": {"gust": sigma, "gust_time": T}}, "wind", 0.02, 0.01, 2)
    n, steps = 200, 100
    d = Disturbances(config, n, 4, 39)
    d.reset(
        list(range(n)), [config.draw(np.random.default_rng(i)) for i in range(n)], np.zeros((n, 4))
    )
    gusts = [d.gust.copy()]
    worlds = np.arange(n)
    for _ in range(steps):
        d.advance(slice(None), worlds)
        gusts.append(d.gust.copy())
    g = np.array(gusts)  # (steps + 1, n, 3)
    m = g.size
    assert abs(g[0].std() - sigma) < 4 * sigma / math.sqrt(2 * g[0].size)  # stationary at once
    assert abs(g.std() - sigma) < 0.05 * sigma  # correlated samples: a looser bound
    a = math.exp(-0.02 / T)
    lag1 = (g[1:] * g[:-1]).mean() / (g * g).mean()
    assert lag1 == pytest.approx(a, abs=8 / math.sqrt(m))


def test_pushes_have_the_stated_size_duration_and_rate():
    rate, duration, dt = 2.0, 0.1, 0.02
    push = {"force": 3.0, "torque": 0.5, "rate": rate, "duration": duration}
    config = check_perturbations({"push": push}, "wind", dt, 0.01, 2)
    n, steps = 100, 500
    d = Disturbances(config, n, 4, 39)
    d.reset(
        list(range(n)), [config.draw(np.random.default_rng(i)) for i in range(n)], np.zeros((n, 4))
    )
    worlds, starts, idle, pushed = np.arange(n), 0, 0, []
    for _ in range(steps):
        was_idle = d.push_left <= 1
        before = d.push_left.copy()
        d.advance(slice(None), worlds)
        started = d.push_left > np.maximum(before - 1, 0)
        starts += int(started.sum())
        idle += int(was_idle.sum())
        active = d.push_left > 0
        pushed.append(active)
        np.testing.assert_allclose(np.linalg.norm(d.push[active, :3], axis=1), 3.0, rtol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(d.push[active, 3:], axis=1), 0.5, rtol=1e-12)
        np.testing.assert_array_equal(d.push[~active], 0.0)
    p = rate * dt  # a start per idle step, binomial
    assert abs(starts / idle - p) < 4 * math.sqrt(p * (1 - p) / idle)
    active = np.array(pushed).T  # (n, steps)
    for world in active:  # a push that ends in the window lasted 5 steps (10, 15: back to back)
        edges = np.diff(np.concatenate([[0], world.astype(int), [0]]))
        begins, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        lengths = (ends - begins)[ends < steps]
        assert np.all(lengths % 5 == 0) and np.all(lengths > 0)


@pytest.mark.parametrize(
    "env_id, kwargs, message",
    [
        ("inertial_gym/Parallelepiped-v2", {"wind": {"speed": 1.0}}, "no wind or current"),
        ("inertial_gym/Quadrotor-v2", {"current": {"speed": 1.0}}, "it takes 'wind'"),
        ("inertial_gym/Quadrotor-v2", {"wind": {"sped": 1.0}}, "unknown wind keys"),
        ("inertial_gym/Quadrotor-v2", {"wind": {"speed": -1.0}}, "speed"),
        ("inertial_gym/Quadrotor-v2", {"actuator_lag": (0.2, 0.1)}, "low <= high"),
        ("inertial_gym/Quadrotor-v2", {"action_delay": 1.5}, "integer"),
        ("inertial_gym/Quadrotor-v2", {"sensor_noise": {"gps": 1.0}}, "unknown sensor_noise"),
        ("inertial_gym/Quadrotor-v2", {"push": {"force": 1.0, "rate": 100.0}}, "below 1/dt"),
        ("inertial_gym/Quadrotor-v2", {"observation_delay": float("nan")}, "integer"),
        ("inertial_gym/Quadrotor-v2", {"sensor_noise": {"acceleration": 0.1}}, "imu=True"),
        ("inertial_gym/Quadrotor-v2", {"imu": 1}, "True or False"),
    ],
)
def test_bad_perturbations_are_refused(env_id, kwargs, message):
    with pytest.raises((ValueError, TypeError), match=message):
        gym.make(env_id, **kwargs)


def test_off_by_default_and_reported_when_on():
    env = gym.make("inertial_gym/Quadrotor-v2")
    _, info = env.reset(seed=0)
    assert env.unwrapped.perturbations is None and "perturbation" not in info
    env = gym.make("inertial_gym/Quadrotor-v2", wind={"speed": (1.0, 2.0)}, action_delay=2)
    _, info = env.reset(seed=0)
    assert set(info["perturbation"]) == {"wind_speed", "wind_direction", "action_delay"}
    assert 1.0 <= info["perturbation"]["wind_speed"] <= 2.0


def test_imu_reads_the_specific_force_and_the_last_steps_rate():
    """The accelerometer reads a_r^mes = Rᵀ(p̈ − g) ((3.3)): 0 in free fall (no thrust), and
    −4βω²/m along the body's z with four rotors at speed ω; the gyro reads the rate of the
    last MuJoCo step (the sensors are computed before it integrates)."""
    env = gym.make("inertial_gym/Quadrotor-v2", imu=True).unwrapped
    assert env.observation_space.shape == (42,)
    obs, _ = env.reset(seed=0)
    g = 9.81
    R = obs[3:12].reshape(3, 3)
    np.testing.assert_allclose(obs[39:42], -g * R[2], rtol=1e-12)  # at the reset: −Rᵀg
    for _ in range(3):
        obs, *_ = env.step(-np.ones(4))  # rotors stopped: free fall
    np.testing.assert_allclose(obs[39:42], 0.0, atol=1e-9)
    p = env.params
    for a in (0.0, 0.5):
        for _ in range(3):
            obs, *_ = env.step(np.full(4, a))
        omega = p.omega_max * (a + 1.0) / 2.0
        expected = np.array([0.0, 0.0, -4.0 * p.beta * omega**2 / p.mass])
        np.testing.assert_allclose(obs[39:42], expected, rtol=1e-9, atol=1e-9)
    qvel = env.data.qvel[3:6].copy()
    first = copy.deepcopy(env.data)
    obs, *_ = env.step(np.full(4, 0.5))
    mujoco.mj_step(env.model, first)  # the env step's first of its 2 MuJoCo steps
    rate = first.qvel[3:6] * (1.0, -1.0, -1.0)
    np.testing.assert_allclose(obs[15:18], rate, rtol=1e-12, atol=1e-15)
    assert not np.allclose(obs[15:18], qvel * (1.0, -1.0, -1.0), rtol=0, atol=1e-9)


def test_the_baselines_fly_on_the_imu_observation():
    """The baseline reads its 33 values of the 42 (the accelerometer's after them): with a
    perfect IMU it holds the nominal precision (its rate one MuJoCo step old)."""
    env = gym.make("inertial_gym/Quadrotor-v2", imu=True)
    baseline = make_baseline(env)
    obs, _ = env.reset(seed=1000)
    truncated = False
    while not truncated:  # the 1000 steps of the time limit
        obs, _, terminated, truncated, info = env.step(baseline.predict(obs)[0])
        assert not terminated
    assert info["position_error"] < 1e-3  # 4e-5 m after 16 s; the ideal sensors' 2e-5 m


# -- issue 23: tiny rates, bounded delays and magnitudes, the delay lines as rings -----------
def test_a_push_rate_below_float_resolution_is_taken_exactly():
    """rate·Δt = 2e-19 (1 − rate·Δt rounds to 1, which made NormalDist raise): the push starts
    with exactly that probability, P(ξ > t) = rate·Δt, i.e. practically never; a rate whose
    rate·Δt underflows to 0 is no push, as rate 0."""
    env = gym.make("inertial_gym/Quadrotor-v2", push={"force": 1.0, "rate": 1e-17}).unwrapped
    env.reset(seed=0)
    for _ in range(20):
        env.step(env._trim)
    d = env._disturbance
    assert d.push_left[0] == 0 and not d.push.any()
    p = 1e-17 * env.dt
    assert NormalDist().cdf(-d._push_threshold) == pytest.approx(p, rel=1e-9)
    assert (
        check_perturbations({"push": {"force": 1.0, "rate": 1e-323}}, None, 0.02, 0.01, 2) is None
    )


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"action_delay": MAX_DELAY_STEPS + 1}, "action_delay must be at most 1000"),
        ({"action_delay": 10**9}, "action_delay must be at most"),
        ({"observation_delay": 10**7}, "observation_delay must be at most"),
        ({"observation_delay": (0, 10**7)}, r"observation_delay\[1\] must be at most"),
        ({"wind": {"speed": 1e300}}, r"wind\['speed'\] must be at most 1e\+50"),
        ({"wind": {"speed": (0.0, 1e51)}}, r"wind\['speed'\]\[1\] must be at most"),
        ({"wind": {"gust": 1e300}}, r"wind\['gust'\]"),
        ({"push": {"force": 1e300}}, r"push\['force'\]"),
        ({"push": {"force": 1.0, "duration": 1e300}}, r"push\['duration'\]"),
        ({"sensor_noise": {"velocity": 1e308}}, r"sensor_noise\['velocity'\]"),
        ({"bias_walk": {"position": 1e308}}, r"bias_walk\['position'\]"),
        ({"actuator_lag": 1e300}, "actuator_lag must be at most"),
    ],
)
def test_delays_and_magnitudes_past_their_bounds_are_refused(kwargs, message):
    """A delay past `MAX_DELAY_STEPS` (10**9 allocated 29.8 GiB; 10**7 cost 1.4 s a step) and a
    number past `MAX_MAGNITUDE` (the drag law, the noise overflowed float64) are refused at
    construction, naming the keyword, by the single and the batched env alike."""
    with pytest.raises(ValueError, match=message):
        gym.make("inertial_gym/Quadrotor-v2", **kwargs)
    with pytest.raises(ValueError, match=message):
        gym.make_vec(
            "inertial_gym/Quadrotor-v2",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            **kwargs,
        )


def test_the_delay_bound_is_the_shortest_time_limit():
    assert MAX_DELAY_STEPS == min(gym.spec(env_id).max_episode_steps for env_id in ENV_IDS)
    env = gym.make("inertial_gym/Quadrotor-v2", action_delay=MAX_DELAY_STEPS)
    assert env.unwrapped.perturbations.action_delay == MAX_DELAY_STEPS


def test_an_overwhelming_flow_within_the_bound_diverges_cleanly():
    """A 1e20 m/s wind (taken at face value, below `MAX_MAGNITUDE`): the first step ends the
    episode with the divergence flag and the last sane observation, single and batched; no
    float64 overflow on the way."""
    kwargs = {"wind": {"speed": 1e20, "direction": 0.0}}
    env = gym.make("inertial_gym/Quadrotor-v2", **kwargs)
    envs = gym.make_vec(
        "inertial_gym/Quadrotor-v2", num_envs=2, vectorization_mode="vector_entry_point", **kwargs
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        obs0, _ = env.reset(seed=0)
        obs, reward, terminated, _, info = env.step(np.zeros(4))
        assert terminated and info["diverged"] and reward == 0.0
        np.testing.assert_array_equal(obs, obs0)
        batch0, _ = envs.reset(seed=0)
        batch, rewards, terminated, _, info = envs.step(np.zeros((2, 4)))
        assert terminated.all() and info["diverged"].all() and not rewards.any()
        np.testing.assert_array_equal(batch, batch0)


def test_a_push_longer_than_any_episode_lasts_to_its_end():
    """duration 1e40 s (at the bound): 5e41 steps, more than an int64 counts, held as 2**62."""
    push = {"force": 1.0, "rate": 49.0, "duration": 1e40}  # rate·Δt = 0.98
    env = gym.make("inertial_gym/Quadrotor-v2", push=push).unwrapped
    env.reset(seed=0)
    for _ in range(30):
        env.step(env._trim)
    d = env._disturbance
    assert 0 < d.push_left[0] <= 2**62 and np.linalg.norm(d.push[0, :3]) == pytest.approx(1.0)


@pytest.mark.parametrize("which", ["action", "observation"])
def test_delay_lines_are_rings_that_keep_the_delay_laws(which):
    """Per world a delay drawn from (0, 5) on a line of 6 (a ring with its own head): over 40
    steps (the heads wrap several times) each world's output at step t is exactly the input of
    step t − k, the trim (actions) or the reset's (observations) before; a call on a subset of
    the worlds moves only theirs."""
    n, dim, steps = 6, 3, 40
    key = f"{which}_delay"
    config = check_perturbations({key: (0, 5)}, None, 0.02, 0.01, 2)
    d = Disturbances(config, n, dim, dim)
    draws = [{key: k} for k in range(n)]  # world i delayed i steps
    start = np.full((n, dim), -1.0)
    d.reset(list(range(n)), draws, start)
    d.fill_observations(slice(None), start)
    step = d.actuate if which == "action" else d.delay_observation
    inputs = [start]
    for t in range(1, steps + 1):
        inputs.append(t + np.arange(n * dim, dtype=float).reshape(n, dim) / 100)
        out = step(inputs[t], slice(None))
        if which == "action":
            out = out[:, 0]  # no lag: the same action in every MuJoCo step
        for i in range(n):
            np.testing.assert_array_equal(out[i], inputs[max(t - i, 0)][i], err_msg=f"{t} {i}")
    heads = d.action_head if which == "action" else d.observation_head
    before = heads.copy()
    step(np.zeros((2, dim)), np.array([1, 4]))
    assert (heads != before).tolist() == [False, True, False, False, True, False]


def test_a_batch_of_one_torpedo_with_every_perturbation_is_the_single_env():
    """One world (`DirectBackend`): the torpedo's substeps run as its single env runs them
    (`substep_world`, `step_mujoco` on the world's MjData), lag, current, pushes and a drawn
    hull (drag, damping) included: bit-identical states, as for three worlds
    (`substep_controls` on the pool)."""
    env_id = "inertial_gym/Torpedo-v2"
    hull = {"drag": (0.7, 1.3), "damping": (0.7, 1.3)}
    batched, sync = batched_and_single(
        env_id, 1, AutoresetMode.SAME_STEP, max_episode_steps=25, mismatch=hull,
        **everything(env_id),
    )  # fmt: skip
    assert type(batched.unwrapped.backend).__name__ == "DirectBackend"
    assert run_side_by_side(batched, sync, steps=60, seed=4, scale=0.3) >= 2
