"""Residual RL on the integral baseline, and runs started from a trained policy's weights.

A residual policy may correct any baseline that `make_baseline` builds (`residual_baseline`,
train.py's --baseline integral): the wrappers and the loaded policy then keep the baseline's
integral per world. A run may start from another policy's weights and normalisation
(`init_from`, train.py's --init-from): staged training, a nominal policy fine-tuned under
perturbations.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import yaml
from conftest import load_script

from inertial_gym import evaluation, policies, training
from inertial_gym.controllers import make_baseline
from inertial_gym.envs.sb3 import VecResidualAction, make_sb3_vec_env
from inertial_gym.envs.wrappers import ResidualAction

pytest.importorskip("stable_baselines3")

QUAD = "inertial_gym/Quadrotor-v2"
HEAVY = {"mismatch": {"mass": 1.2, "inertia": 1.2}}
"""A plant the integral acts on: the book's law sags under it (results/integral_baseline.md)."""


def _baseline_actions(env_id: str, seed: int, steps: int, **settings) -> list[np.ndarray]:
    """The actions of `make_baseline(env, **settings)` along an episode, its state threaded."""
    env = gym.make(env_id, **HEAVY)
    baseline = make_baseline(env, **settings)
    obs, _ = env.reset(seed=seed)
    state, actions = None, []
    for _ in range(steps):
        action, state = baseline.predict(obs, state)
        actions.append(action)
        obs, *_ = env.step(action)
    return actions


def test_residual_on_the_integral_baseline_with_zero_correction_is_that_baseline():
    """Zero corrections: the wrapper's env receives the integral baseline's actions exactly,
    its integral carried from step to step and zeroed at the next reset; they differ from the
    book's law (so the settings reach the baseline)."""
    wrapped = ResidualAction(gym.make(QUAD, **HEAVY), baseline_settings={"integral": True})
    sent = []
    inner_step = wrapped.env.step
    wrapped.env.step = lambda a: (sent.append(a), inner_step(a))[1]
    for _ in range(2):  # the second episode starts from a zero integral again
        sent.clear()
        wrapped.reset(seed=3)
        for _ in range(150):
            wrapped.step(np.zeros(4, dtype=np.float32))
        expected = _baseline_actions(QUAD, 3, 150, integral=True)
        np.testing.assert_allclose(np.array(sent), np.array(expected), atol=1e-6)
    book = _baseline_actions(QUAD, 3, 150)
    assert np.max(np.abs(np.array(book) - np.array(expected))) > 1e-3
    with pytest.raises(ValueError, match="not both"):
        ResidualAction(
            gym.make(QUAD), baseline=make_baseline(gym.make(QUAD)), baseline_settings={"a": 1}
        )


def test_batched_residual_on_the_integral_baseline_keeps_one_integral_per_world():
    """VecResidualAction with zero corrections: world i receives the integral baseline's
    actions of its own episode (each world's integral its own)."""
    n = 3
    venv = make_sb3_vec_env(QUAD, n, **HEAVY)
    venv.seed(11)
    wrapped = VecResidualAction(venv, 0.2, 0.1, {"integral": True})
    sent = []
    inner = wrapped.venv.step_async
    wrapped.venv.step_async = lambda a: (sent.append(np.array(a)), inner(a))[1]
    wrapped.reset()  # SB3's seed(11): world i is the single env's episode of seed 11 + i
    for _ in range(100):
        wrapped.step(np.zeros((n, 4), dtype=np.float32))
    sent = np.array(sent)
    for world, seed in enumerate(range(11, 11 + n)):
        expected = np.array(_baseline_actions(QUAD, seed, 100, integral=True))
        np.testing.assert_allclose(sent[:, world], expected, atol=1e-5)


@pytest.mark.slow
def test_short_residual_run_on_the_integral_baseline_loads_with_it(tmp_path):
    """A residual run on the integral baseline records its settings; the loaded policy, whose
    untrained outputs lie within the deadband, acts as the integral baseline, its state the
    baseline's integral, over a whole episode of the evaluation loop."""
    out = tmp_path / "ri"
    overrides = {
        "n_timesteps": 1024,
        "n_envs": 8,
        "n_steps": 128,
        "residual_deadband": 0.5,
        "residual_baseline": {"integral": True},
        "env_kwargs": HEAVY,
    }
    training.train(
        QUAD,
        residual=True,
        overrides=overrides,
        vec_env="batched",
        out=out,
        progress=False,
        eval_freq=100_000,
        eval_episodes=2,
    )
    meta = yaml.safe_load((out / "model.yml").read_text())
    assert meta["residual_baseline"] == {"integral": True}
    env = gym.make(QUAD, **HEAVY)
    policy = policies.load_policy(env, str(out / "model.zip"))
    assert policy.baseline.integral
    raw, _ = policy.model.predict(policy.normalize(env.reset(seed=5)[0]), deterministic=True)
    assert np.all(np.abs(raw) < 0.5)  # within the deadband: the correction is zero
    record = evaluation.run_episode(env, policy, seed=5)
    reference = evaluation.run_episode(env, make_baseline(env, integral=True), seed=5)
    for key in ("return", "final_position_error_m", "mean_attitude_error_rad"):
        assert record[key] == pytest.approx(reference[key], rel=1e-9, abs=1e-12), key
    with pytest.raises(ValueError, match="residual run"):
        training.hyperparameters(QUAD, overrides={"residual_baseline": {"integral": True}})


@pytest.mark.slow
def test_a_run_started_from_a_policy_starts_from_its_weights_and_statistics(tmp_path):
    """init_from with a zero learning rate: the new run's network is the policy's it started
    from (an update with a zero rate moves no weight), and its observation statistics go on
    from the policy's; a policy of another algorithm or of other spaces is refused."""
    source = tmp_path / "source"
    options = {"vec_env": "batched", "progress": False, "eval_freq": 100_000, "eval_episodes": 2}
    small = {"n_timesteps": 1024, "n_envs": 8, "n_steps": 128, "normalize_until": None}
    training.train(QUAD, overrides=small, out=source, **options)
    staged = tmp_path / "staged"
    training.train(
        QUAD,
        overrides={**small, "learning_rate": 0.0},
        out=staged,
        init_from=source / "model.zip",
        **options,
    )
    meta = yaml.safe_load((staged / "model.yml").read_text())
    assert meta["init_from"] == str(source / "model.zip")
    env = gym.make(QUAD)
    before = policies.load_policy(env, str(source / "model.zip"))
    after = policies.load_policy(env, str(staged / "model.zip"))
    x = np.random.default_rng(0).normal(size=(5, *env.observation_space.shape))
    same = [p.model.predict(x, deterministic=True)[0] for p in (after, before)]
    np.testing.assert_allclose(*same, atol=1e-6)
    # the statistics started from the source's (its 1024 steps) and went on with this run's
    assert after.obs_rms.count == pytest.approx(2 * before.obs_rms.count, rel=0.01)
    with pytest.raises(ValueError, match="PPO's, not SAC's"):
        training.train(QUAD, "SAC", init_from=source / "model.zip", out=tmp_path / "x", **options)
    with pytest.raises(ValueError, match="observation_space"):
        imu = {**small, "env_kwargs": {"imu": True}}
        training.train(
            QUAD, overrides=imu, init_from=source / "model.zip", out=tmp_path / "y", **options
        )


def test_a_residual_penalty_takes_the_corrections_mean_square_from_the_reward():
    """`penalty` λ: each step's reward is the env's less λ·mean(c²) of the correction after the
    deadband (0 within it), in the single and the batched wrapper alike."""
    corrections = [np.zeros(4), np.full(4, 0.05), np.array([1.0, -1.0, 0.55, 0.0])]
    expected_cost = [0.0, 0.0, (1.0 + 1.0 + 0.25 + 0.0) / 4]  # 0.55 -> (0.55 - 0.1)/0.9 = 0.5
    plain = ResidualAction(gym.make(QUAD), deadband=0.1)
    taxed = ResidualAction(gym.make(QUAD), deadband=0.1, penalty=2.0)
    plain.reset(seed=1)
    taxed.reset(seed=1)
    for c, cost in zip(corrections, expected_cost, strict=True):
        r_plain = plain.step(c.astype(np.float32))[1]
        r_taxed = taxed.step(c.astype(np.float32))[1]
        assert r_taxed == pytest.approx(r_plain - 2.0 * cost, abs=1e-6)
    venvs = []
    for penalty in (0.0, 2.0):
        venv = make_sb3_vec_env(QUAD, 3)
        venv.seed(1)
        venvs.append(VecResidualAction(venv, 0.2, 0.1, penalty=penalty))
        venvs[-1].reset()
    batch = np.stack(corrections).astype(np.float32)
    rewards = [v.step(batch)[1] for v in venvs]
    np.testing.assert_allclose(rewards[1], rewards[0] - 2.0 * np.array(expected_cost), atol=1e-5)
    with pytest.raises(ValueError, match="penalty"):
        ResidualAction(gym.make(QUAD), penalty=-1.0)


def test_the_command_line_names_the_staged_and_integral_runs():
    """train.py: --baseline integral sets the residual's baseline and its run directory,
    --perturbed hard the hard stage's keywords; --baseline without --residual is refused."""
    from pathlib import Path

    from inertial_gym import robustness

    train = load_script("train")
    args = train.parse_args(["--env", QUAD, "--residual", "--baseline", "integral", "--perturbed"])
    values = train.overrides(args)
    assert values["residual_baseline"] == {"integral": True}
    assert values["env_kwargs"] == robustness.training_perturbations("quadrotor")
    assert train.default_out(args) == Path("runs/quadrotor_ppo_residual_integral_robust")
    args = train.parse_args(["--env", QUAD, "--perturbed", "hard", "--init-from", "x.zip"])
    assert train.overrides(args)["env_kwargs"] == robustness.training_perturbations(
        "quadrotor", "hard"
    )
    assert args.init_from == Path("x.zip")
    assert train.default_out(args) == Path("runs/quadrotor_ppo_robust_hard")
    assert train.default_out(train.parse_args(["--env", QUAD])) == Path("runs/quadrotor_ppo")
    with pytest.raises(SystemExit):
        train.parse_args(["--env", QUAD, "--baseline", "integral"])
