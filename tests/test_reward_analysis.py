"""results/v0/reward_analysis/reward_analysis.py (the archived v0 study): its core function on
the quadrotor, one short episode per policy.

The reward's terms must add up to the env's own reward at every step (with the default weights
and with others, so that nothing is hard-coded), the per-policy numbers must be those of the
episodes, and the measurements must tell the baseline from random actions.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from types import ModuleType, SimpleNamespace
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import inertial_gym.envs  # noqa: F401  (registers the envs)

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "results" / "v0" / "reward_analysis" / "reward_analysis.py"
ENV_ID = "inertial_gym/Quadrotor-v0"
MAX_STEPS = 300  # 6 s: the baseline gets near its target, random actions crash
NEAR_M = 0.3
pytestmark = pytest.mark.filterwarnings("ignore:.*is out of date")  # -v0: the reward analysed


@pytest.fixture(scope="module")
def script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("reward_analysis_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # it puts scripts/ on the path for scripts/common.py
    return module


@pytest.fixture(scope="module")
def policies(script: ModuleType) -> tuple[str, ...]:
    if importlib.util.find_spec("stable_baselines3") is None:
        return ("baseline", "zero", "random")
    return script.POLICIES


@pytest.fixture(scope="module")
def analysis(script: ModuleType, policies: tuple[str, ...]) -> dict[str, Any]:
    return script.analyse_env(
        ENV_ID,
        policies=policies,
        episodes=1,
        max_steps=MAX_STEPS,
        near_m=NEAR_M,
        policy_dir=ROOT / "results" / "v0" / "policies",
        keep_steps=True,
    )


def episode(analysis: dict[str, Any], name: str) -> dict[str, Any]:
    (only,) = analysis["episodes"][name]
    return only


@pytest.mark.slow
def test_every_policy_ran_the_same_evaluation_seed(
    analysis: dict[str, Any], policies: tuple[str, ...]
) -> None:
    assert set(analysis["episodes"]) == set(policies)
    for name in policies:
        run = episode(analysis, name)
        assert run["seed"] == 20_000  # not a training seed (0, 1) nor its evaluation's (10000)
        assert 1 <= run["steps"] <= MAX_STEPS
        assert run["end"] in ("stopped", "crashed", "out of arena", "diverged")


def test_terms_sum_to_the_env_reward_at_every_step(
    analysis: dict[str, Any], policies: tuple[str, ...]
) -> None:
    weights = analysis["weights"]
    assert weights == {"alive": 1.0, "position": 0.2, "attitude": 0.1, "rate": 0.01, "action": 0.01}
    for name in policies:
        run = episode(analysis, name)
        terms, rewards = run["_terms"], run["_rewards"]
        assert terms.shape == (run["steps"], 5) and rewards.shape == (run["steps"],)
        np.testing.assert_allclose(terms.sum(axis=1), rewards, rtol=0, atol=1e-9, err_msg=name)
        assert np.all(terms[:, 0] == weights["alive"]) and np.all(terms[:, 1:] <= 0)
        np.testing.assert_allclose(terms[:, 1], -0.2 * run["_position_error"], atol=1e-12)
        np.testing.assert_allclose(terms[:, 2], -0.1 * run["_attitude_error"], atol=1e-12)
        effort = np.sum(run["_actions"] ** 2, axis=1)
        np.testing.assert_allclose(terms[:, 4], -0.01 * effort, atol=1e-12)
        assert run["return"] == pytest.approx(rewards.sum(), abs=1e-9)
    assert np.any(episode(analysis, "random")["_terms"][:, 3] < 0)  # random actions spin it
    assert np.any(episode(analysis, "random")["_terms"][:, 4] < 0)
    assert np.all(episode(analysis, "zero")["_terms"][:, 4] == 0)


def test_terms_follow_the_env_weights_not_the_defaults(script: ModuleType) -> None:
    weights = {"alive": 2.0, "position": 0.7, "attitude": 0.3, "rate": 0.05, "action": 0.2}
    result = script.analyse_env(
        ENV_ID,
        policies=("baseline", "random"),
        episodes=1,
        max_steps=60,
        env_kwargs={"reward_weights": weights},
        keep_steps=True,
    )
    assert result["weights"] == weights
    assert result["costs"]["per_step_at_0.1_m"] == pytest.approx(0.07)
    assert result["costs"]["break_even_position_error_m"] == pytest.approx(2.0 / 0.7)
    for name in ("baseline", "random"):
        run = episode(result, name)
        np.testing.assert_allclose(run["_terms"].sum(axis=1), run["_rewards"], rtol=0, atol=1e-9)
        assert np.all(run["_terms"][:, 0] == 2.0)


def test_reward_terms_of_one_step(script: ModuleType) -> None:
    """The analysis reads the v0 terms from the step's info, in its order (`TERMS`)."""
    env = gym.make("inertial_gym/Quadrotor-v0")
    env.reset(seed=0)
    _, reward, *_, info = env.step(np.array([0.5, -1.0, 0.0, 0.0], dtype=np.float32))
    terms = script.reward_terms(info)
    assert terms.tolist() == [info["reward_terms"][term] for term in script.TERMS]
    assert terms.sum() == pytest.approx(reward, rel=0, abs=1e-9)  # v0 has no other term
    assert terms[0] == 1.0 and terms[4] == pytest.approx(-0.01 * 1.25, rel=1e-12)


def test_a_reward_with_other_terms_is_refused(script: ModuleType) -> None:
    weights = {"alive": 1.0, "position": 0.05, "attitude": 0.05, "rate": 0.01, "action": 0.02}
    env = SimpleNamespace(spec=SimpleNamespace(id="x"), unwrapped=SimpleNamespace())
    env.unwrapped.reward_weights = {**weights, "success": 0.0, "precision_scale": 0.2}
    assert script.v0_weights(env) == weights  # terms that are off, and a scale, are fine
    env.unwrapped.reward_weights = {**weights, "success": 1.0}
    with pytest.raises(ValueError, match="success"):
        script.v0_weights(env)


def test_the_baseline_is_near_the_target_more_than_random(analysis: dict[str, Any]) -> None:
    p = analysis["policies"]
    base, rand = p["baseline"], p["random"]
    assert base["near_fraction"] > 0.3 > rand["near_fraction"]
    assert base["return_mean"] > rand["return_mean"]
    assert base["failed_fraction"] == 0 and base["ends"] == {"stopped": 1}
    assert rand["failed_fraction"] == 1  # random rotor speeds crash within 6 s
    assert analysis["scores"]["baseline"] == 1 and analysis["scores"]["random"] == 0
    for name, s in p.items():  # the near-target numbers are those of the episode's steps
        run = episode(analysis, name)
        near = run["_position_error"] < NEAR_M
        assert s["near_fraction"] == pytest.approx(near.mean())
        assert s["near_reward_per_step"] == (
            pytest.approx(run["_rewards"][near].mean()) if near.any() else None
        )
        assert s["per_step"]["position"] == pytest.approx(run["_terms"][:, 1].mean())
        assert s["negative_step_fraction"] == pytest.approx(np.mean(run["_rewards"] < 0))
    # baseline observations vary less than random actions' (what VecNormalize has to scale)
    std = analysis["observations"]["std"]
    assert np.max(std["baseline"]) < np.max(std["random"])


def test_trim_and_noise(analysis: dict[str, Any], policies: tuple[str, ...]) -> None:
    run = episode(analysis, "baseline")
    settled = run["_actions"][int(run["steps"] * 0.8) :]
    trim = analysis["trim"]
    np.testing.assert_allclose(trim["action"], settled.mean(axis=0), atol=1e-12)
    assert trim["penalty_per_step"] == pytest.approx(0.01 * np.sum(settled.mean(axis=0) ** 2))
    assert np.max(np.abs(trim["action"])) < 0.05  # the quadrotor hovers near a = 0
    if "ppo" not in policies:
        return
    noise = analysis["noise"]
    sigma = np.array(noise["ppo"]["std"])
    assert sigma.shape == (4,) and np.all((sigma > 0) & (sigma < 1))
    residual = noise["ppo_residual"]
    np.testing.assert_allclose(
        residual["std_in_action_units"], np.array(residual["std"]) * residual["residual_scale"]
    )
    assert set(analysis["observations"]["normalizers"]) == {"ppo", "ppo_residual"}


@pytest.mark.slow
def test_report_figure_and_json(
    script: ModuleType, analysis: dict[str, Any], tmp_path: Path
) -> None:
    ready = {k: v for k, v in analysis.items() if k != "episodes"}
    assert json.loads(json.dumps(ready))["env"] == ENV_ID
    text = script.markdown([ready], "test", 1.0)
    assert "## Findings" in text and f"## {ENV_ID}" in text and "**Quadrotor-v0.**" in text
    figure = tmp_path / "plots" / "reward_components.png"
    script.plot_components([ready], figure)
    assert figure.stat().st_size > 10_000
