"""Learning curves over seeds and the final evaluation (`inertial_gym.learning`), and the command
line that writes results/learning/ (scripts/learning_curves.py) on a run of a few thousand steps."""

from __future__ import annotations

import json
import os
import pickle
import re
import shutil
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from inertial_gym import learning
from inertial_gym.policies import load_statistics

ROOT = Path(__file__).resolve().parents[1]
BOX = "inertial_gym/Parallelepiped-v2"  # the fastest env: its baseline and random episodes


def _curve(successes, returns, step=100, wall=10.0):
    return [
        {"steps": step * (i + 1), "wall_s": wall * (i + 1), "success": s, "return_mean": r}
        for i, (s, r) in enumerate(zip(successes, returns, strict=True))
    ]


def test_aggregate_takes_mean_and_std_over_seeds_at_the_common_steps():
    a = _curve([0.0, 0.5, 1.0], [1.0, 2.0, 3.0])
    b = _curve([0.5, None], [3.0, 4.0])  # a shorter run; None: no success reported
    out = learning.aggregate([a, b])
    assert out["steps"] == [100, 200]  # the steps both runs evaluated
    assert out["success_mean"] == pytest.approx([0.25, 0.25])
    assert out["success_std"] == pytest.approx([0.25, 0.25])
    assert out["return_mean"] == pytest.approx([2.0, 3.0])
    assert out["return_std"] == pytest.approx([1.0, 1.0])
    assert out["wall_s_mean"] == pytest.approx([10.0, 20.0])
    assert learning.aggregate([]) == {"steps": []}


def test_first_reaching_and_the_normalised_score():
    curve = _curve([0.2, 0.95, 0.8, 1.0], [0, 0, 0, 0])
    assert learning.first_reaching(curve, 0.9)["steps"] == 200
    assert learning.first_reaching(curve, 1.0)["steps"] == 400
    assert learning.first_reaching(_curve([None], [0]), 0.5) is None
    assert learning.normalised_score(900.0, baseline=900.0, random=100.0) == 1.0
    assert learning.normalised_score(100.0, baseline=900.0, random=100.0) == 0.0
    assert learning.normalised_score(500.0, baseline=900.0, random=100.0) == 0.5


def test_evaluation_seeds_are_disjoint_from_training_and_its_evaluations():
    """A run with seed k < 100 seeds its 64 worlds k..k+63 and its evaluation worlds 10000 + k..."""
    seeds = set(learning.EVALUATION_SEEDS)
    assert len(seeds) == 50
    assert not seeds & set(range(0, 100 + 64))
    assert not seeds & set(range(10_000, 10_000 + 100 + 64))


@pytest.mark.slow
def test_evaluate_scores_the_references_and_reuses_known_summaries():
    seeds = learning.EVALUATION_SEEDS[:3]
    out = learning.evaluate(BOX, {}, seeds=seeds)
    assert set(out) == {"baseline", "random"}
    base, rand = out["baseline"], out["random"]
    assert base["score"] == pytest.approx(1.0) and rand["score"] == pytest.approx(0.0)
    assert base["episodes"] == 3 and base["success"] == 1.0  # the book's law holds the attitude
    assert base["return_mean"] > rand["return_mean"]
    assert sum(base["ends"].values()) == 3
    # a known summary is taken as it is (only the score is recomputed)
    known = {"baseline": dict(base), "random": dict(rand, return_mean=0.0)}
    again = learning.evaluate(BOX, {}, seeds=seeds, known=known)
    assert again["baseline"]["final_position_median_m"] == base["final_position_median_m"]
    assert again["random"]["score"] == pytest.approx(0.0)


def test_summary_table_has_a_row_per_seed_the_mean_and_the_baseline():
    def summary(success, score):
        return {
            "success": success,
            "score": score,
            "final_position_median_m": 0.01,
            "final_attitude_median_rad": 0.02,
            "failed": 0,
            "return_mean": 0.0,
        }

    result = {
        "env": BOX,
        "runs": {
            "seed 0": {"best_steps": 1_500_000, "first_90": {"steps": 1_000_000, "wall_s": 120}},
            "seed 1": {"best_steps": 2_000_000, "first_90": None},
        },
        "evaluation": {
            "baseline": summary(1.0, 1.0),
            "random": summary(0.0, 0.0),
            "seed 0": summary(1.0, 1.1),
            "seed 1": summary(0.5, 0.7),
        },
    }
    table = learning.summary_table([result])
    lines = table.splitlines()
    assert len(lines) == 2 + 4  # header, rule; baseline, two seeds, their mean (no random)
    table = re.sub(" +", " ", table)
    assert "| seed 0 | 1.50M | 1.00M, 2.0 | 100 % | 1.10 |" in table
    assert "never" in table and "random" not in table
    assert "75 % ± 25 %" in table and "0.90 ± 0.20" in table


@pytest.mark.slow
def test_learning_curves_script_trains_evaluates_and_writes_its_results(tmp_path):
    """One seed of a 8,192-step run (two PPO updates of the YAML's 64 worlds × 64 steps), in its
    own process as a user runs it: the run, its curve, the JSON, the figure, the README table and
    the best policy; run again, the finished seed is not trained again."""
    command = [
        sys.executable,
        str(ROOT / "scripts" / "learning_curves.py"),
        "--env",
        BOX,
        "--seeds",
        "3",
        "--timesteps",
        "8192",
        "--eval-freq",
        "4096",
        "--eval-episodes",
        "2",
        "--runs",
        str(tmp_path / "runs"),
        "--out",
        str(tmp_path / "out"),
        "--policies",
        str(tmp_path / "policies"),
        "--no-progress",
    ]
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    done = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    result = json.loads((tmp_path / "out" / "parallelepiped_ppo.json").read_text())
    assert result["env"] == BOX and result["best"] == "seed 3"
    assert [row["steps"] for row in result["curves"]["seed 3"]] == [4096, 8192]
    assert result["evaluation_seeds"] == [20_000, 20_049]
    assert set(result["evaluation"]) == {"baseline", "random", "seed 3"}
    assert result["evaluation"]["seed 3"]["episodes"] == 50
    assert np.isfinite(result["evaluation"]["seed 3"]["score"])
    assert (tmp_path / "out" / "parallelepiped_ppo.png").stat().st_size > 10_000
    readme = re.sub(" +", " ", (tmp_path / "out" / "README.md").read_text())
    assert "| Parallelepiped-v2 | seed 3 |" in readme
    for name in ("parallelepiped_ppo.zip", "parallelepiped_ppo.vecnormalize.pkl"):
        assert (tmp_path / "policies" / name).is_file()
    again = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
    assert again.returncode == 0, again.stderr[-3000:]
    assert "finished (8,192 steps)" in again.stdout
    assert "evaluating 0 best models" in again.stdout  # the unchanged best model's evaluation
    # a seed added to a result whose run folder is gone: the old seed is kept, not retrained
    shutil.rmtree(tmp_path / "runs" / "parallelepiped_ppo_seed3")
    at = command.index("--seeds") + 2
    more = [*command[:at], "4", *command[at:]]
    added = subprocess.run(more, capture_output=True, text=True, env=env, timeout=600)
    assert added.returncode == 0, added.stderr[-3000:]
    assert "seed 3 kept from" in added.stdout and "evaluating 1 best models" in added.stdout
    merged = json.loads((tmp_path / "out" / "parallelepiped_ppo.json").read_text())
    assert list(merged["runs"]) == ["seed 3", "seed 4"]
    for key in ("curves", "runs"):
        assert merged[key]["seed 3"] == result[key]["seed 3"]
    assert merged["evaluation"]["seed 3"] == result["evaluation"]["seed 3"]
    assert len(merged["mean_over_seeds"]["steps"]) == 2


def test_replace_summary_rewrites_only_the_marked_block():
    text = f"head\n{learning.SUMMARY_BEGIN}\nold\n{learning.SUMMARY_END}\ntail\n"
    new = learning.replace_summary(text, "new table\n")
    assert new == f"head\n{learning.SUMMARY_BEGIN}\nnew table\n{learning.SUMMARY_END}\ntail\n"
    assert learning.replace_summary(new, "new table") == new
    with pytest.raises(ValueError, match="block"):
        learning.replace_summary("no markers", "x")


@pytest.mark.parametrize("readme", ["README.md", "results/README.md"])
def test_the_readmes_summary_is_that_of_the_committed_results(readme):
    """README.md's and results/README.md's summary tables are what scripts/summarize_results.py
    makes of results/learning/*.json and results/metrics.json: they cannot drift apart."""
    text = (ROOT / readme).read_text()
    summary = learning.results_summary(ROOT / "results")
    assert learning.replace_summary(text, summary) == text, (
        f"{readme} is out of date: python scripts/summarize_results.py"
    )
    for env_id in ("Quadrotor-v2", "RollingDisk-v2"):
        assert f"| {env_id} " in text


def test_residual_against_baseline_compares_final_errors_and_failures():
    def record(env, policy, plant, position, attitude=0.01, failed=False):
        return {
            "env": env,
            "policy": policy,
            "plant_name": plant,
            "final_position_error_m": position,
            "final_attitude_error_rad": attitude,
            "failed": failed,
        }

    quad, box = "inertial_gym/Quadrotor-v2", BOX
    records = [
        record(quad, "baseline", "heavy", 2.0, failed=True),
        record(quad, "residual", "heavy", 0.02),  # better: smaller error, no failure
        record(quad, "baseline", "weak", 0.01),
        record(quad, "residual", "weak", 0.005, failed=True),  # smaller error, but it failed
        record(box, "baseline", "heavy", 0.0, attitude=1e-6),  # no position task: the attitude
        record(box, "residual", "heavy", 0.0, attitude=2e-6),
        record(box, "baseline", "light", 0.0, attitude=1e-6),
        record(box, "residual", "light", 0.0, attitude=1e-6),
    ]
    cases = learning.residual_against_baseline(records, ["heavy", "light", "weak"])
    assert cases == [
        (quad, "heavy", True),
        (quad, "weak", False),
        (box, "heavy", False),
        (box, "light", True),
    ]
    assert (box, "heavy", True) in learning.residual_against_baseline(records, ["heavy"], 1.0)


def test_statistics_drift_is_measured_in_the_references_units(tmp_path):
    """Means shifted by one reference σ in one observation, twice the σ in another, the return's
    σ halved (statistics saved and read back with `load_statistics`): the figures say so, and
    statistics against themselves drift by nothing."""
    from stable_baselines3.common.running_mean_std import RunningMeanStd
    from stable_baselines3.common.vec_env import VecNormalize

    def saved(name, mean, var, ret_var):
        stats = VecNormalize.__new__(VecNormalize)  # the pickled fields, without an env
        stats.obs_rms, stats.ret_rms = RunningMeanStd(shape=(3,)), RunningMeanStd(shape=())
        stats.obs_rms.mean, stats.obs_rms.var = np.array(mean), np.array(var)
        stats.ret_rms.var, stats.epsilon = np.array(ret_var), 1e-8
        stats.norm_obs, stats.clip_obs = True, 10.0
        stats.venv, stats.class_attributes, stats.returns = None, {}, np.zeros(1)
        stats.observation_space = gym.spaces.Box(-np.inf, np.inf, (3,))
        path = tmp_path / name
        with open(path, "wb") as file:
            pickle.dump(stats, file)
        return load_statistics(path)

    reference = saved("a.pkl", [0.0, 0.0, 1.0], [4.0, 1.0, 1.0], 16.0)
    late = saved("b.pkl", [2.0, 0.0, 1.0], [4.0, 4.0, 1.0], 4.0)
    drift = learning.statistics_drift(late, reference)
    assert drift["mean_shift_max"] == pytest.approx(1.0) and drift["mean_shift_median"] == 0.0
    assert drift["std_ratio_max"] == pytest.approx(2.0) and drift["std_ratio_min"] == 1.0
    assert drift["return_std_ratio"] == pytest.approx(0.5)
    same = learning.statistics_drift(reference, reference)
    assert same["mean_shift_max"] == 0.0 and same["std_ratio_max"] == pytest.approx(1.0)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """A 8,192-step PPO run on the box with a checkpoint every 4,096 steps."""
    from inertial_gym import training

    out = tmp_path_factory.mktemp("run") / "box"
    training.train(
        BOX,
        overrides={"n_timesteps": 8192},
        vec_env="batched",
        out=out,
        progress=False,
        eval_freq=4096,
        eval_episodes=2,
        checkpoint_freq=4096,
    )
    return out


def _script(name, *args):
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    command = [sys.executable, str(ROOT / "scripts" / name), *map(str, args)]
    done = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


@pytest.mark.slow
def test_checkpoint_drift_evaluates_each_checkpoint_three_ways(short_run, tmp_path):
    """Each checkpoint with its own statistics, with the reference's, and the reference's
    network with its statistics; the reference checkpoint against itself is all three at once
    (the same episodes: the same summaries) with no drift."""
    assert [steps for steps, _, _ in learning.run_checkpoints(short_run)] == [4096, 8192]
    _script(
        "checkpoint_drift.py", short_run, "--reference", 4096, "--episodes", 2, "--out", tmp_path
    )
    result = json.loads((tmp_path / "box.json").read_text())
    assert result["env"] == BOX and result["reference"]["steps"] == 4096
    first, second = result["rows"]
    assert first["own"] == first["reference_statistics"] == first["reference_network"]
    assert first["parameter_distance"] == 0.0 and first["statistics_drift"]["mean_shift_max"] == 0
    assert second["parameter_distance"] > 0.0 and second["statistics_drift"]["mean_shift_max"] > 0
    assert second["own"]["episodes"] == 2
    assert (tmp_path / "box.png").stat().st_size > 10_000


@pytest.mark.slow
def test_sweep_table_evaluates_each_run_once(short_run, tmp_path):
    """A run's settings, speed, curve and its best model on the 50 fresh episodes; written
    again with the best model unchanged, its evaluation is kept, not recomputed."""
    out = tmp_path / "sweep.json"
    printed = _script("sweep_table.py", short_run, "--out", out, "--about", "a test")
    result = json.loads(out.read_text())
    (run,) = result["runs"]
    assert run["algo"] == "PPO" and run["steps"] == 8192 and run["steps_per_s"] > 0
    assert [row[0] for row in run["curve"]] == [4096, 8192]
    assert run["evaluation"]["episodes"] == 50 and set(result["references"]) == {
        "baseline",
        "random",
    }
    assert "| box " in re.sub(" +", " ", printed) and "| baseline " in re.sub(" +", " ", printed)
    run["evaluation"]["return_mean"] = 12345.0  # a marker: kept if not recomputed
    out.write_text(json.dumps(result))
    _script("sweep_table.py", short_run, "--out", out)
    again = json.loads(out.read_text())
    assert again["runs"][0]["evaluation"]["return_mean"] == 12345.0 and again["about"] == "a test"


def test_the_algorithms_table_and_figures_are_those_of_the_committed_results(tmp_path):
    """scripts/compare_algorithms.py on the committed results: a figure per env, a row per env
    and algorithm, each with its seeds' lowest success, and results/algorithms/README.md is
    what it writes (they cannot drift apart)."""
    from conftest import load_script

    compare = load_script("compare_algorithms")
    sources = [str(ROOT / "results" / name) for name in ("learning", "one_minute", "offpolicy")]
    compare.main(["--results", *sources, "--out", str(tmp_path)])
    written = (tmp_path / "README.md").read_text()
    assert written == (ROOT / "results" / "algorithms" / "README.md").read_text()
    results = compare.read_results([Path(s) for s in sources])
    for result in results:
        env = result["env"].removeprefix("inertial_gym/")
        seeds = [result["evaluation"][name]["success"] for name in result["runs"]]
        row = f"| {env} | {learning.algorithm_label(result)} | {len(seeds)} |"
        line = next(line for line in re.sub(" +", " ", written).splitlines() if row in line)
        assert f"({100 * min(seeds):.0f} %)" in line
    from inertial_gym.envs import ENV_IDS

    assert {result["env"] for result in results} == set(ENV_IDS)  # every env's latest version
    assert len(list(tmp_path.glob("*.png"))) == len(ENV_IDS)
