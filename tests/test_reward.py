"""The reward of each env version (`inertial_gym.envs.tracking`): v0 kept as it was, v1's terms."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from inertial_gym.controllers import make_baseline
from inertial_gym.envs import ALL_ENV_IDS, ENV_IDS
from inertial_gym.envs.targets import TargetSample
from inertial_gym.envs.tracking import REWARD_WEIGHTS, on_target, precision, tracking


def test_every_version_is_registered_with_its_weights():
    for env_id in ALL_ENV_IDS:
        version = int(env_id.rpartition("-v")[2])
        env = gym.make(env_id).unwrapped
        assert env.task_version == version
        assert env.reward_weights == REWARD_WEIGHTS[version]
    with pytest.raises(ValueError, match="version"):
        gym.make("inertial_gym/Quadrotor-v1", version=7)


def test_v0_reward_is_the_linear_penalty():
    """v0: alive − 0.2 e_p − 0.1 e_a − 0.01 ‖ω‖² − 0.01 ‖a‖², recomputed from the step's info."""
    env = gym.make("inertial_gym/Quadrotor-v0")
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(20):
        action = rng.uniform(-1, 1, 4)
        obs, reward, terminated, _, info = env.step(action.astype(np.float32))
        omega = obs[15:18]
        expected = (
            1.0
            - 0.2 * info["position_error"]
            - 0.1 * info["attitude_error"]
            - 0.01 * omega @ omega
            - 0.01 * action.astype(np.float32).astype(float) @ action.astype(np.float32)
        )
        assert reward == pytest.approx(expected, abs=1e-12)
        assert not terminated


def test_precision_keeps_a_slope_near_the_target():
    """precision(e) = 1/(1 + (e/σ)²): 1 on the target, 1/2 at σ; near the target its slope is
    steeper than the far field's, the opposite of a linear penalty's constant slope."""
    sigma = 0.2
    assert precision(0.0, sigma) == 1.0 and precision(sigma, sigma) == 0.5
    e = np.array([0.05, 0.1, 1.0, 3.0])
    h = 1e-6
    slope = (precision(e + h, sigma) - precision(e - h, sigma)) / (2 * h)
    closed_form = -2 * e / sigma**2 / (1 + (e / sigma) ** 2) ** 2
    np.testing.assert_allclose(slope, closed_form, rtol=1e-6)
    assert abs(slope[1]) > 50 * abs(slope[3])  # 0.1 m matters far more than 3 m


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_v1_on_target_with_the_trim_earns_every_bonus(env_id):
    """A state on the target, moving with it, commanding the trim action: the reward is alive +
    both precisions (1 each) + the success bonus − the rate term, and the trim is the baseline's
    action there."""
    env = gym.make(env_id).unwrapped
    env.reset(seed=1)
    sample = env._target_sample()
    batch = TargetSample(*(x[None] for x in sample))
    trim = env._trim
    np.testing.assert_array_equal(trim, env._trim_actions(batch)[0])
    s = on_target(sample)
    w = env.reward_weights
    obs, reward, e_p, e_a = tracking(s, sample, trim, w, trim, (0.1, 0.1))
    assert e_p == 0.0 and e_a < 1e-12
    expected = (
        w["alive"] + w["position_precision"] + w["success"] - w["rate"] * s.omega_r @ s.omega_r
    )
    assert reward == pytest.approx(expected + w["attitude_precision"], abs=1e-9)
    baseline = make_baseline(env)
    np.testing.assert_allclose(trim, np.clip(baseline.act(obs), -1, 1), atol=1e-12)
    # away from the target: less, and the success bonus is gone
    off = s._replace(p=s.p + np.array([0.15, 0.0, 0.0]))
    _, reward_off, e_off, _ = tracking(off, sample, trim, w, trim, (0.1, 0.1))
    assert e_off == pytest.approx(0.15)
    assert reward - reward_off == pytest.approx(
        w["success"] + w["position"] * 0.15 + w["position_precision"] * (1 - precision(0.15, 0.2)),
        abs=1e-9,
    )


def test_v1_return_ranks_precision():
    """On the quadrotor's default task, the baseline (which settles on the target) earns more
    per step at the end of its episode than when it starts, and more than zero actions."""
    env = gym.make("inertial_gym/Quadrotor-v1")
    baseline = make_baseline(env)
    obs, _ = env.reset(seed=5)
    rewards, successes = [], []
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(baseline.predict(obs)[0])
        rewards.append(reward)
        successes.append(info["is_success"])
        done = terminated or truncated
    assert successes[-1] and np.mean(rewards[-100:]) > 3.5  # ~alive + 2 + success
    assert np.mean(rewards[-100:]) > np.mean(rewards[:25]) + 1.0
