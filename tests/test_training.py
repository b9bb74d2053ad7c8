"""RL pipeline: residual wrapper, train.py (plain, residual, resume), evaluate.py, results/.

The training runs are a few thousand steps: they prove the pipeline (files, normalisation,
metadata, loading), not the learning, which results/ documents.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

from inertial_gym import evaluation, policies
from inertial_gym.controllers import make_baseline
from inertial_gym.envs.wrappers import ResidualAction

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
QUAD = "inertial_gym/Quadrotor-v0"


@pytest.fixture
def scripts(monkeypatch):
    """train and evaluate, imported as a user runs them (their folder on sys.path)."""
    monkeypatch.syspath_prepend(str(ROOT / "scripts"))
    import evaluate
    import train

    return train, evaluate


def test_residual_wrapper_with_zero_correction_is_the_baseline():
    wrapped = ResidualAction(gym.make(QUAD), scale=0.2)
    plain = gym.make(QUAD)
    baseline = make_baseline(plain)
    obs_w, _ = wrapped.reset(seed=4)
    obs, _ = plain.reset(seed=4)
    for _ in range(200):
        obs_w, r_w, *_ = wrapped.step(np.zeros(4, dtype=np.float32))
        obs, r, *_ = plain.step(baseline.act(obs))
        np.testing.assert_array_equal(obs_w, obs)
        assert r_w == r


def test_residual_correction_is_bounded_by_its_scale():
    env = ResidualAction(gym.make(QUAD), scale=0.1)
    obs, _ = env.reset(seed=0)
    sent = []
    inner_step = env.env.step
    env.env.step = lambda a: (sent.append(a), inner_step(a))[1]  # spy on what the env receives
    for correction in (np.ones(4), -np.ones(4), 50 * np.ones(4)):
        base = env.baseline.act(obs)
        obs, *_ = env.step(correction.astype(np.float32))
        assert np.all(np.abs(sent[-1] - base) <= 0.1 + 1e-12)
        assert np.all(np.abs(sent[-1]) <= 1.0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(4, np.nan))
    with pytest.raises(ValueError, match="scale"):
        ResidualAction(gym.make(QUAD), scale=0.0)


def test_config_layers_and_overrides(scripts):
    train, _ = scripts
    args = train.parse_args(
        ["--env", "inertial_gym/Torpedo-v0", "--residual", "--n-envs", "3"]
        + ["--set", "PPO.learning_rate=1e-4", "eval_episodes=2", "--mismatch", "drag=0.5:2"]
    )
    config = train.resolve_config(args)
    assert config["n_envs"] == 3 and config["eval_episodes"] == 2
    assert config["algo_kwargs"]["learning_rate"] == 1e-4
    assert config["algo_kwargs"]["policy_kwargs"]["log_std_init"] == -1.5  # the residual layer
    assert config["residual_scale"] == 0.2 and config["mismatch"] == {"drag": [0.5, 2.0]}
    for bad in (["--set", "nonsense=1"], ["--set", "PPO"], ["--mismatch", "mass"]):
        with pytest.raises(ValueError):
            train.resolve_config(train.parse_args(bad))


def test_short_training_plain_with_subprocesses(scripts, tmp_path):
    train, evaluate = scripts
    out = tmp_path / "run"
    train.main(
        ["--timesteps", "2048", "--n-envs", "2", "--out", str(out), "--no-progress"]
        + ["--set", "PPO.n_steps=512", "eval_freq=1024", "eval_episodes=1"]
    )
    for name in ("model", "best_model"):
        for ext in ("zip", "vecnormalize.pkl", "yml"):
            assert (out / f"{name}.{ext}").is_file()
    meta = yaml.safe_load((out / "model.yml").read_text())
    assert meta["trained_timesteps"] == 2048 and meta["residual_scale"] is None
    assert meta["mismatch"] == {"mass": [0.8, 1.2], "inertia": [0.8, 1.2]}  # the YAML default
    env = gym.make(QUAD)
    policy = policies.load_policy(env, str(out / "best_model.zip"))
    assert policy.obs_rms is not None and policy.residual_scale is None
    obs, _ = env.reset(seed=0)
    normalized = policy.normalize(obs)
    assert normalized.shape == obs.shape and np.all(np.abs(normalized) <= 10.0)
    result = evaluate.evaluate_episode(env, policy, seed=0)
    assert result["record"]["steps"] == len(result["trace"]["t"]) >= 1


def test_short_training_residual_and_resume(scripts, tmp_path):
    train, _ = scripts
    out = tmp_path / "residual"
    common_args = ["--residual", "--out", str(out), "--no-progress", "--no-subprocess"]
    overrides = ["--set", "PPO.n_steps=512", "checkpoint_freq=1024", "eval_freq=100000"]
    train.main(["--timesteps", "1024", *common_args, *overrides])
    train.main(["--timesteps", "2048", "--resume", *common_args, *overrides])
    meta = yaml.safe_load((out / "model.yml").read_text())
    assert meta["trained_timesteps"] == 2048 and meta["residual_scale"] == 0.2
    assert (out / "checkpoints" / "rl_model_2048_steps.zip").is_file()
    env = gym.make(QUAD)
    policy = policies.load_policy(env, str(out / "model.zip"))
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    base = make_baseline(env).act(obs)
    assert np.all(np.abs(action - base) <= 0.2 + 1e-6)  # a correction of the baseline


def test_short_training_on_the_batched_env_residual(scripts, tmp_path):
    """--vec-env batched: the native batched env behind SB3 (VecResidualAction adds the
    baseline evaluated on all worlds at once); the policy loads and corrects the baseline."""
    train, _ = scripts
    out = tmp_path / "batched"
    train.main(
        ["--timesteps", "2048", "--n-envs", "16", "--vec-env", "batched", "--residual"]
        + ["--out", str(out), "--no-progress", "--set", "PPO.n_steps=64", "eval_freq=1024"]
        + ["eval_episodes=1"]
    )
    meta = yaml.safe_load((out / "model.yml").read_text())
    assert meta["trained_timesteps"] == 2048 and meta["vec_env"] == "batched"
    monitor = (out / "monitor" / "batched.monitor.csv").read_text().splitlines()
    assert len(monitor) >= 2  # the header lines; episodes are 1000 steps, longer than the run
    env = gym.make(QUAD)
    policy = policies.load_policy(env, str(out / "model.zip"))
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    assert np.all(np.abs(action - make_baseline(env).act(obs)) <= 0.2 + 1e-6)


@pytest.mark.parametrize("algo", ["SAC", "TD3"])
def test_short_training_off_policy(scripts, tmp_path, algo):
    train, _ = scripts
    out = tmp_path / algo
    train.main(
        ["--algo", algo, "--timesteps", "300", "--out", str(out), "--no-progress"]
        + ["--no-subprocess", "--set", f"{algo}.learning_starts=100", "eval_freq=100000"]
    )
    policy = policies.load_policy(gym.make(QUAD), str(out / "model.zip"))
    assert type(policy.model).__name__ == algo
    assert yaml.safe_load((out / "model.yml").read_text())["algo"] == algo


def _committed(policy: str, plant: str) -> list[dict]:
    records = json.loads((RESULTS / "metrics.json").read_text())
    return [
        r
        for r in records
        if r["env"] == QUAD and r["policy"] == policy and r["plant_name"] == plant
    ]


@pytest.mark.parametrize(("policy", "plant"), [("rl", "nominal"), ("residual", "heavy")])
def test_committed_policies_reproduce_the_committed_metrics(scripts, policy, plant):
    """The quadrotor's committed zips, on the committed seeds: the same episodes. MuJoCo and the
    MLP are deterministic on one machine; 1e-6 relative absorbs a BLAS that sums differently."""
    _, evaluate = scripts
    committed = _committed(policy, plant)[:2]
    assert committed, "results/metrics.json has no such records"
    env = evaluation.make_env(QUAD, mismatch=evaluate.PLANTS[plant] or None)
    suffix = "_residual" if policy == "residual" else ""
    spec = str(RESULTS / "policies" / f"quadrotor_ppo{suffix}.zip")
    loaded = policies.load_policy(env, spec)
    for record in committed:
        again = evaluate.evaluate_episode(env, loaded, record["seed"])["record"]
        assert again["steps"] == record["steps"] and again["end"] == record["end"]
        for key in ("return", "mean_position_error_m", "final_position_error_m", "effort"):
            assert again[key] == pytest.approx(record[key], rel=1e-6, abs=1e-9), key


def test_results_cover_every_env_and_policy():
    records = json.loads((RESULTS / "metrics.json").read_text())
    from inertial_gym.envs import ENV_IDS

    for env_id in ENV_IDS:
        policies = {r["policy"] for r in records if r["env"] == env_id}
        assert policies == {"baseline", "rl", "residual"}, env_id
    for name in ("evaluation.md", "README.md"):
        assert (RESULTS / name).is_file()


def test_evaluate_writes_tables_plots_and_a_side_by_side_video(scripts, tmp_path):
    _, evaluate = scripts
    import imageio.v2 as imageio

    env_id = "inertial_gym/Parallelepiped-v0"
    records = evaluate.main(
        ["--env", env_id, "--episodes", "1", "--plants", "nominal", "weak"]
        + ["--policies", str(RESULTS / "policies"), "--out", str(tmp_path)]
        + ["--video", "--video-seconds", "1"]
    )
    assert {(r["policy"], r["plant_name"]) for r in records} == {
        (p, plant) for p in ("baseline", "rl", "residual") for plant in ("nominal", "weak")
    }
    assert json.loads((tmp_path / "metrics.json").read_text()) == records
    report = (tmp_path / "evaluation.md").read_text()
    assert "## Overview" in report and "| residual RL | weak" in report
    for kind in ("errors", "trajectory", "bars"):
        assert (tmp_path / "plots" / f"parallelepiped_{kind}.png").stat().st_size > 10_000
    with imageio.get_reader(tmp_path / "videos" / "parallelepiped_side_by_side.mp4") as reader:
        frames = [frame for frame in reader]
    assert frames[0].shape == (240, 3 * 320, 3)  # the three policies side by side
    assert len(frames) == 26  # 1 s at 25 fps, and the frame at t = 0
