"""Learning curves over training seeds, and the final evaluation of the trained policies.

`inertial_gym.training.train` writes each run's learning curve (`curve.json`: steps, wall clock,
return and success rate of every evaluation during training); here the runs of several training
seeds are read and aggregated (mean ± std over seeds at each evaluation), and their best models
are evaluated, with the baseline and uniform random actions, on `EVALUATION_SEEDS`, which no
training run uses (a run with seed k seeds its worlds k, k + 1, ... k + n_envs − 1 and its
evaluation worlds 10000 + k, ...). `scripts/learning_curves.py` is the command line.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from inertial_gym.evaluation import markdown_table, run_episodes_batched
from inertial_gym.policies import load_policy
from inertial_gym.training import CURVE_FILE

EVALUATION_SEEDS = tuple(range(20_000, 20_050))
"""The seeds of the final evaluation: 50 episodes, disjoint from every training seed (< 10000)
and from the evaluations during training (10000 + k + i)."""
REFERENCES = ("baseline", "random")
"""The policies every evaluation adds (the normalised score's 1 and 0)."""


def load_curve(run_dir: Path) -> list[dict[str, Any]]:
    """A run's evaluations during training (`train`'s curve.json), [] if it has none yet."""
    path = Path(run_dir) / CURVE_FILE
    return json.loads(path.read_text()) if path.is_file() else []


def aggregate(curves: Sequence[Sequence[dict[str, Any]]]) -> dict[str, list[float]]:
    """Mean and std over the runs at each number of steps that every run evaluated: success
    rate, return and wall clock (s)."""
    if not curves:
        return {"steps": []}
    common = set.intersection(*({row["steps"] for row in curve} for curve in curves))
    steps = sorted(common)
    rows = [{row["steps"]: row for row in curve} for curve in curves]
    out: dict[str, list[float]] = {"steps": steps}
    for key, name in (("success", "success"), ("return_mean", "return"), ("wall_s", "wall_s")):
        values = np.array([[run[s][key] or 0.0 for s in steps] for run in rows], dtype=float)
        out[f"{name}_mean"] = values.mean(axis=0).tolist() if steps else []
        out[f"{name}_std"] = values.std(axis=0).tolist() if steps else []
    return out


def normalised_score(value: float, baseline: float, random: float) -> float:
    """(R − R_random) / (R_baseline − R_random): 1 is the baseline's return, 0 random actions'."""
    return (value - random) / (baseline - random)


def evaluate(
    env_id: str,
    specs: dict[str, str],
    seeds: Sequence[int] = EVALUATION_SEEDS,
    known: dict[str, dict[str, Any]] | None = None,
) -> dict[str, dict[str, Any]]:
    """Each policy (name -> `load_policy` spec; the baseline and random actions added) on the
    nominal plant, one batched episode per seed: success rate, return, final and mean errors,
    how the episodes ended, and the normalised score. `known`: summaries of an earlier
    evaluation on the same seeds, taken as they are for the names they have."""
    env = gym.make(env_id)
    summaries: dict[str, dict[str, Any]] = {}
    for name, spec in {**{r: r for r in REFERENCES}, **specs}.items():
        if known and name in known:
            summaries[name] = dict(known[name])
            continue
        records = run_episodes_batched(env_id, load_policy(env, spec), list(seeds))
        ends: dict[str, int] = {}
        for record in records:
            ends[record["end"]] = ends.get(record["end"], 0) + 1
        final_p = [r["final_position_error_m"] for r in records]
        final_a = [r["final_attitude_error_rad"] for r in records]
        summaries[name] = {
            "episodes": len(records),
            "success": float(np.mean([r["success"] for r in records])),
            "return_mean": float(np.mean([r["return"] for r in records])),
            "final_position_median_m": float(np.median(final_p)),
            "final_attitude_median_rad": float(np.median(final_a)),
            "mean_position_error_m": float(np.mean([r["mean_position_error_m"] for r in records])),
            "failed": int(sum(r["failed"] for r in records)),
            "ends": ends,
        }
    env.close()
    base, rand = (summaries[r]["return_mean"] for r in REFERENCES)
    for summary in summaries.values():
        summary["score"] = normalised_score(summary["return_mean"], base, rand)
    return summaries


def first_reaching(curve: Sequence[dict[str, Any]], success: float) -> dict[str, Any] | None:
    """The first evaluation of a curve whose success rate is at least `success` (None: none)."""
    return next((row for row in curve if (row["success"] or 0.0) >= success), None)


def summary_rows(result: dict[str, Any]) -> list[list[str]]:
    """Table rows of one env's result (`scripts/learning_curves.py`'s JSON): each seed's best
    model, then the baseline."""
    rows = []
    for name, s in result["evaluation"].items():
        if name == "random":
            continue
        run = result["runs"].get(name, {})
        reached = run.get("first_90")
        rows.append(
            [
                result["env"].removeprefix("inertial_gym/"),
                name,
                f"{run['best_steps'] / 1e6:.2f}M" if run else "–",
                f"{reached['steps'] / 1e6:.2f}M, {reached['wall_s'] / 60:.1f}"
                if reached
                else ("never" if run else "–"),
                f"{100 * s['success']:.0f} %",
                f"{s['score']:.2f}",
                f"{s['final_position_median_m']:.3f}",
                f"{s['final_attitude_median_rad']:.3f}",
                str(s["failed"]),
            ]
        )
    seeds = [result["evaluation"][name] for name in result["runs"]]
    if len(seeds) > 1:
        rows.append(
            [
                result["env"].removeprefix("inertial_gym/"),
                f"**mean ± std, {len(seeds)} seeds**",
                "",
                "",
                _mean_std([100 * s["success"] for s in seeds], "{:.0f} %"),
                _mean_std([s["score"] for s in seeds], "{:.2f}"),
                _mean_std([s["final_position_median_m"] for s in seeds], "{:.3f}"),
                _mean_std([s["final_attitude_median_rad"] for s in seeds], "{:.3f}"),
                _mean_std([s["failed"] for s in seeds], "{:.1f}"),
            ]
        )
    return rows


def _mean_std(values: Sequence[float], fmt: str) -> str:
    return f"{fmt.format(np.mean(values))} ± {fmt.format(np.std(values))}"


def summary_table(results: Sequence[dict[str, Any]]) -> str:
    """One markdown table of every env's result."""
    headers = [
        "env",
        "policy",
        "best model at",
        "first ≥ 90 % (steps, min)",
        "success",
        "score",
        "final pos. (median, m)",
        "final att. (median, rad)",
        "failed",
    ]
    return markdown_table(headers, [row for result in results for row in summary_rows(result)])
