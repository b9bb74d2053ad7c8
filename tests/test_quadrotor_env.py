"""Quadrotor-specific behaviour of inertial_gym/Quadrotor-v0."""

import gymnasium as gym
import numpy as np
import pytest

import inertial_gym.envs  # noqa: F401
from inertial_gym.controllers import make_baseline
from inertial_gym.models.frames import flip_vector
from inertial_gym.models.quadrotor import QuadrotorParams


def test_zero_thrust_falls_and_crashes():
    env = gym.make("inertial_gym/Quadrotor-v0")
    env.reset(seed=0)
    for _ in range(1000):
        _, _, terminated, truncated, info = env.step(-np.ones(4))
        if terminated or truncated:
            break
    assert terminated and info["crashed"] and not info["diverged"]
    assert info["time"] < 2.0  # free fall from <= 5.5 m takes ~1 s


def test_hover_action_holds_still():
    """a = 2 w_hover / w_max - 1 on all rotors: thrust equals weight, the body stays put."""
    env = gym.make("inertial_gym/Quadrotor-v0")
    env.reset(seed=0)
    inner = env.unwrapped
    inner.set_state(np.r_[0, 0, 3.0, 1, 0, 0, 0], np.zeros(6))
    params = inner.params
    a = np.full(4, 2 * params.hover_speed / params.omega_max - 1)
    for _ in range(100):
        env.step(a)
    # a passes through float64 unchanged, so the thrust is exact: drift ~1e-13 m in 2 s.
    assert np.allclose(inner.data.qpos[:3], [0, 0, 3.0], atol=1e-9)


def test_observation_is_in_book_frame():
    env = gym.make("inertial_gym/Quadrotor-v0")
    env.reset(seed=0)
    inner = env.unwrapped
    inner.set_state(np.r_[1.0, 2.0, 3.0, 1, 0, 0, 0], np.r_[0.5, 0, 0.2, 0, 0, 0.1])
    obs = inner.observation()
    target_book = inner._target.at(0.0).p
    p_book = flip_vector([1.0, 2.0, 3.0])
    assert np.allclose(obs[0:3], target_book - p_book)  # level: R = I
    assert np.allclose(obs[3:12], np.eye(3).ravel())
    assert np.allclose(obs[12:15], [0.5, 0, -0.2])  # climbing = negative z in the book
    assert np.allclose(obs[15:18], [0, 0, -0.1])  # turning left = negative yaw rate (z down)


def test_mass_parameter_changes_hover_thrust():
    heavy = gym.make("inertial_gym/Quadrotor-v0", params=QuadrotorParams(mass=12.0))
    assert heavy.unwrapped.model.body("vehicle").mass == 12.0
    assert heavy.unwrapped.params.hover_speed > QuadrotorParams().hover_speed


@pytest.mark.parametrize("scenario", ["default", "book"])
def test_render_fps_matches_dt(scenario):
    env = gym.make("inertial_gym/Quadrotor-v0", scenario=scenario, frame_skip=5)
    assert env.unwrapped.metadata["render_fps"] == 20
    assert env.unwrapped.dt == pytest.approx(0.05)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["default", "book"])
def test_baseline_stays_upright(scenario):
    """Half-turn heading errors (seeds 2-4) and the book's 10 m dive do not flip the vehicle:
    the tilt stays inside the baseline's 0.8 rad force cone plus a small attitude lag."""
    env = gym.make("inertial_gym/Quadrotor-v0", scenario=scenario)
    policy = make_baseline(env)
    for seed in (2, 3, 4) if scenario == "default" else (0,):
        obs, _ = env.reset(seed=seed)
        max_tilt, done = 0.0, False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
            R = obs[3:12].reshape(3, 3)
            max_tilt = max(max_tilt, float(np.arccos(np.clip(R[2, 2], -1.0, 1.0))))
            done = terminated or truncated
        assert info["is_success"] and max_tilt < 0.9, (seed, max_tilt)
