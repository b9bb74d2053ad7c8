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
from collections.abc import Callable, Hashable, Sequence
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
        summaries[name] = evaluate_policy(env_id, load_policy(env, spec), seeds)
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
    seeds, _ = _seeds_and_first_90(result)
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


# -- the READMEs' summary -------------------------------------------------------------------------
RESIDUAL_RTOL = 0.05
"""How much larger than the baseline's a residual policy's mean final error may be and still
count as "at least as good" in the summary: the two digits the tables show (a residual policy
that adds almost nothing ends within 0.1-1.3 % of its baseline)."""
SUMMARY_BEGIN = "<!-- summary: written by scripts/summarize_results.py -->"
SUMMARY_END = "<!-- end of summary -->"
"""The markers of the block that `scripts/summarize_results.py` rewrites in README.md and
results/README.md."""


def _error(value: float) -> str:
    if value < 0.1:
        return f"{100 * value:.2g} cm"
    return f"{value:.2g} m"


def _seeds_and_first_90(result: dict[str, Any]) -> tuple[list[dict], list[dict]]:
    """A result's best models' evaluations, one per training seed, and the first evaluations
    during training at ≥ 90 % of the seeds that reached one."""
    seeds = [result["evaluation"][name] for name in result["runs"]]
    reached = [run["first_90"] for run in result["runs"].values() if run["first_90"]]
    return seeds, reached


def learning_summary(results: Sequence[dict[str, Any]]) -> str:
    """One row per env of `scripts/learning_curves.py`'s results: success and normalised score
    over the seeds (mean ± std, and the best seed's), where the seeds' evaluations first reached
    ≥ 90 % (median of the seeds that did), and the best seed's final errors."""
    headers = [
        "env",
        "seeds",
        "success (mean ± std)",
        "score (mean ± std)",
        "best seed: success, score",
        "first ≥ 90 % (median: steps, min)",
        "best seed: final pos., att. (median)",
    ]
    rows = []
    for result in results:
        seeds, reached = _seeds_and_first_90(result)
        best = result["evaluation"][result["best"]]
        first = (
            f"{np.median([r['steps'] for r in reached]) / 1e6:.2f}M, "
            f"{np.median([r['wall_s'] for r in reached]) / 60:.1f} "
            f"({len(reached)} of {len(seeds)})"
            if reached
            else "never"
        )
        rows.append(
            [
                result["env"].removeprefix("inertial_gym/"),
                str(len(seeds)),
                _mean_std([100 * s["success"] for s in seeds], "{:.0f} %"),
                _mean_std([s["score"] for s in seeds], "{:.2f}"),
                f"{100 * best['success']:.0f} %, {best['score']:.2f}",
                first,
                f"{_error(best['final_position_median_m'])}, "
                f"{best['final_attitude_median_rad']:.2g} rad",
            ]
        )
    return markdown_table(headers, rows)


def algorithm_label(result: dict[str, Any]) -> str:
    """How tables and figures name the algorithm of one of `scripts/learning_curves.py`'s
    results: "SAC (sbx)", "PPO (sb3)"."""
    return f"{result['algo']} ({result.get('library', 'sb3')})"


def envs_by(
    results: Sequence[dict[str, Any]], key: Callable[[dict[str, Any]], Hashable]
) -> dict[Hashable, list[str]]:
    """The envs of `scripts/learning_curves.py`'s results (names without "inertial_gym/")
    grouped by ``key(result)``, e.g. how the runs shared the machine; groups and names in the
    results' order."""
    groups: dict[Hashable, list[str]] = {}
    for result in results:
        groups.setdefault(key(result), []).append(result["env"].removeprefix("inertial_gym/"))
    return groups


def algorithms_summary(results: Sequence[dict[str, Any]]) -> str:
    """One row per env and algorithm of `scripts/learning_curves.py`'s results: the training
    seeds, the best models' success rate and score over them (mean ± std, and the lowest
    success), when their evaluations during training first reached ≥ 90 % (the median's env
    steps, the range of minutes, how many seeds did)."""
    headers = [
        "env",
        "algorithm",
        "seeds",
        "success: mean ± std (min)",
        "score: mean ± std",
        "first ≥ 90 %: steps (median), min (range)",
    ]
    rows = []
    for result in sorted(results, key=lambda r: (r["env"], algorithm_label(r))):
        seeds, reached = _seeds_and_first_90(result)
        minutes = [r["wall_s"] / 60 for r in reached]
        first = (
            f"{np.median([r['steps'] for r in reached]) / 1e6:.2f}M, "
            f"{min(minutes):.1f}–{max(minutes):.1f} ({len(reached)} of {len(seeds)})"
            if reached
            else "never"
        )
        success = [100 * s["success"] for s in seeds]
        rows.append(
            [
                result["env"].removeprefix("inertial_gym/"),
                algorithm_label(result),
                str(len(seeds)),
                f"{_mean_std(success, '{:.0f} %')} ({min(success):.0f} %)",
                _mean_std([s["score"] for s in seeds], "{:.2f}"),
                first,
            ]
        )
    return markdown_table(headers, rows)


def _final_error_key(records: Sequence[dict[str, Any]]) -> str:
    """The record key of an env's final error: the position's, or the attitude's where the env
    has no position task (every final position error 0, the parallelepiped)."""
    if all(r["final_position_error_m"] == 0.0 for r in records):
        return "final_attitude_error_rad"
    return "final_position_error_m"


def robustness_summary(records: Sequence[dict[str, Any]], plants: Sequence[str]) -> str:
    """One row per env and policy of scripts/evaluate.py's records (results/metrics.json): on
    each plant the success rate, the mean final error (position; attitude where the env has no
    position task) and the failed episodes (crashed, out of the arena, diverged)."""
    from inertial_gym.plots import POLICY_LABELS

    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault((r["env"], r["policy"], r["plant_name"]), []).append(r)
    headers = ["env", "policy", *plants]
    rows = []
    for env_id in dict.fromkeys(r["env"] for r in records):
        key = _final_error_key([r for r in records if r["env"] == env_id])
        for policy in POLICY_LABELS:
            line = [env_id.removeprefix("inertial_gym/"), POLICY_LABELS[policy]]
            for plant in plants:
                runs = groups.get((env_id, policy, plant))
                if not runs:
                    line.append("–")
                    continue
                mean = float(np.mean([r[key] for r in runs]))
                error = f"{mean:.2g} rad" if key == "final_attitude_error_rad" else _error(mean)
                failed = sum(r["failed"] for r in runs)
                line.append(
                    f"{100 * np.mean([r['success'] for r in runs]):.0f} %, {error}"
                    + (f", {failed}/{len(runs)} failed" if failed else "")
                )
            if len(line) > 2 and any(cell != "–" for cell in line[2:]):
                rows.append(line)
    return markdown_table(headers, rows)


def residual_against_baseline(
    records: Sequence[dict[str, Any]], plants: Sequence[str], rtol: float = 0.0
) -> list[tuple[str, str, bool]]:
    """(env, plant, ok) for each env and plant of scripts/evaluate.py's records: ok when residual
    RL is at least as good as the baseline it corrects, that is its mean final position error
    (attitude where the env has no position task) is at most the baseline's × (1 + rtol) and it
    has no more failed episodes."""
    out = []
    for env_id in dict.fromkeys(r["env"] for r in records):
        mine = [r for r in records if r["env"] == env_id]
        key = _final_error_key(mine)
        for plant in plants:
            runs = {
                policy: [r for r in mine if r["policy"] == policy and r["plant_name"] == plant]
                for policy in ("baseline", "residual")
            }
            if not runs["baseline"] or not runs["residual"]:
                continue
            error = {k: float(np.mean([r[key] for r in v])) for k, v in runs.items()}
            failed = {k: sum(r["failed"] for r in v) for k, v in runs.items()}
            ok = (
                error["residual"] <= error["baseline"] * (1.0 + rtol)
                and failed["residual"] <= failed["baseline"]
            )
            out.append((env_id, plant, ok))
    return out


def replace_summary(text: str, summary: str) -> str:
    """`text` with the block between SUMMARY_BEGIN and SUMMARY_END replaced by `summary`."""
    head, begin, rest = text.partition(SUMMARY_BEGIN)
    _, end, tail = rest.partition(SUMMARY_END)
    if not begin or not end:
        raise ValueError(f"no {SUMMARY_BEGIN} ... {SUMMARY_END} block")
    return f"{head}{SUMMARY_BEGIN}\n{summary.strip()}\n{SUMMARY_END}{tail}"


def results_summary(results_dir: Path) -> str:
    """The READMEs' summary of `results_dir` (results/): the learning table of learning/*.json
    and the robustness table of metrics.json, with the lines that say where they come from."""
    from inertial_gym.comparison import PLANTS
    from inertial_gym.envs import ENV_IDS

    results_dir = Path(results_dir)
    learned = {
        (r := json.loads(path.read_text()))["env"]: r
        for path in (results_dir / "learning").glob("*.json")
    }
    ordered = [learned[env_id] for env_id in ENV_IDS if env_id in learned]
    records = json.loads((results_dir / "metrics.json").read_text())
    first, last = EVALUATION_SEEDS[0], EVALUATION_SEEDS[-1]
    seeds = sorted({r["seed"] for r in records})
    return "\n".join(
        [
            f"PPO over training seeds (`scripts/learning_curves.py`; each seed's best model on "
            f"the 50 episodes {first}–{last}, nominal plant; score: (R − R_random)/(R_baseline "
            "− R_random); first ≥ 90 %: the evaluations during training, in env steps and "
            "minutes of a run on one core):",
            "",
            learning_summary(ordered),
            "",
            f"The baseline, plain PPO and residual PPO (`results/policies`, `scripts/evaluate.py`) "
            f"on the same {len(seeds)} episodes (seeds {seeds[0]}–{seeds[-1]}) per plant: "
            "success, mean final error (position; attitude for the parallelepiped), failed "
            "episodes (crashed, left the arena, diverged). heavy: mass and inertia × 1.2; light: "
            "× 0.8; weak: actuator gains × 0.8.",
            "",
            robustness_summary(records, list(PLANTS)),
            "",
            _residual_line(records, [p for p in PLANTS if p != "nominal"]),
        ]
    )


def _residual_line(records: Sequence[dict[str, Any]], plants: Sequence[str]) -> str:
    cases = residual_against_baseline(records, plants, rtol=RESIDUAL_RTOL)
    worse = [f"{e.removeprefix('inertial_gym/')} {p}" for e, p, ok in cases if not ok]
    return (
        f"Residual PPO is at least as good as the baseline it corrects (mean final error at most "
        f"{100 * RESIDUAL_RTOL:.0f} % above the baseline's, no more failed episodes) in "
        f"{sum(ok for *_, ok in cases)} of the {len(cases)} (env, plant) cases of the "
        f"{', '.join(plants)} plants" + (f"; not in: {', '.join(worse)}." if worse else ".")
    )


def run_checkpoints(run_dir: Path) -> list[tuple[int, Path, Path]]:
    """Each checkpoint of a `training.train` run: (env steps, its SB3 zip, its VecNormalize
    statistics), oldest first; checkpoints without statistics are left out."""
    found = []
    for path in (Path(run_dir) / "checkpoints").glob("rl_model_*_steps.zip"):
        steps = int(path.stem.split("_")[2])
        statistics = path.parent / f"rl_model_vecnormalize_{steps}_steps.pkl"
        if statistics.is_file():
            found.append((steps, path, statistics))
    return sorted(found)


def with_statistics(env: gym.Env, model: Path, statistics: Any) -> Any:
    """The trained policy `model` (an SB3 zip) acting with other VecNormalize `statistics`
    (`load_statistics` of another file): e.g. a late checkpoint's network with an earlier
    checkpoint's statistics. ValueError if they are of another shape than the env's
    observations."""
    shape, wanted = statistics.obs_rms.mean.shape, env.observation_space.shape
    if shape != wanted:
        raise ValueError(
            f"statistics of observations of shape {shape} for {model}, but the env's have {wanted}"
        )
    policy = load_policy(env, str(model))
    policy.normalizer = statistics
    return policy


def statistics_drift(statistics: Any, reference: Any) -> dict[str, float]:
    """How far the VecNormalize `statistics` are from the `reference` ones (`load_statistics`):
    the shift of each observation's mean in units of the reference's standard deviation
    (median and largest over the observation), the ratio of the standard deviations
    (smallest, median, largest) and of the return's standard deviation (the reward scale)."""
    eps = statistics.epsilon
    reference_std = np.sqrt(reference.obs_rms.var + eps)
    shift = np.abs(statistics.obs_rms.mean - reference.obs_rms.mean) / reference_std
    ratio = np.sqrt(statistics.obs_rms.var + eps) / reference_std
    return {
        "mean_shift_median": float(np.median(shift)),
        "mean_shift_max": float(np.max(shift)),
        "std_ratio_min": float(np.min(ratio)),
        "std_ratio_median": float(np.median(ratio)),
        "std_ratio_max": float(np.max(ratio)),
        "return_std_ratio": float(np.sqrt(statistics.ret_rms.var / reference.ret_rms.var)),
    }


def evaluate_policy(
    env_id: str, policy: Any, seeds: Sequence[int] = EVALUATION_SEEDS
) -> dict[str, Any]:
    """One policy on the nominal plant, one batched episode per seed: success rate, return,
    final and mean errors, how many episodes failed (crash, arena, divergence) and how each
    ended."""
    records = run_episodes_batched(env_id, policy, list(seeds))
    ends: dict[str, int] = {}
    for record in records:
        ends[record["end"]] = ends.get(record["end"], 0) + 1
    final_p = [r["final_position_error_m"] for r in records]
    final_a = [r["final_attitude_error_rad"] for r in records]
    return {
        "episodes": len(records),
        "success": float(np.mean([r["success"] for r in records])),
        "return_mean": float(np.mean([r["return"] for r in records])),
        "final_position_median_m": float(np.median(final_p)),
        "final_attitude_median_rad": float(np.median(final_a)),
        "mean_position_error_m": float(np.mean([r["mean_position_error_m"] for r in records])),
        "failed": int(sum(r["failed"] for r in records)),
        "ends": ends,
    }


LEARNABILITY_SEEDS = tuple(range(30_000, 30_032))
"""The learnability guard's evaluation episodes: 32, disjoint from training's and the others."""
LEARNABILITY_OVERRIDES = {
    "n_envs": 64,
    "n_steps": 64,
    "batch_size": 1024,
    "learning_rate": 3e-4,  # constant: the YAML's linear decay is for full runs
    "env_kwargs": {"mismatch": None},
    "normalize_until": None,  # the statistics update throughout (the freeze is for full runs)
}
"""The learnability guard's PPO settings over the default env's YAML entry."""


def learnability_scores(records: Sequence[dict[str, Any]]) -> dict[str, float]:
    """One policy's candidate measures of learning over its evaluation episodes: the mean and
    median of each episode's mean position error (m), the median final position error (m), the
    mean return, the mean episode length (steps) and the fractions that succeeded and failed."""
    mean_errors = [r["mean_position_error_m"] for r in records]
    return {
        "mean_position_error_m": float(np.mean(mean_errors)),
        "median_position_error_m": float(np.median(mean_errors)),
        "median_final_position_error_m": float(
            np.median([r["final_position_error_m"] for r in records])
        ),
        "return_mean": float(np.mean([r["return"] for r in records])),
        "steps_mean": float(np.mean([r["steps"] for r in records])),
        "success": float(np.mean([r["success"] for r in records])),
        "failed": float(np.mean([r["failed"] for r in records])),
    }


def learnability_guard(
    out: Path,
    steps: int,
    *,
    seed: int = 0,
    torch_threads: int = 1,
    checkpoint_freq: int = 10**9,
    untrained_seeds: Sequence[int] = (),
) -> dict[str, Any]:
    """CI's guard of learnability, shared by its test and `scripts/learnability_guard.py`: PPO
    (`LEARNABILITY_OVERRIDES`) on 64 batched worlds of the default env for `steps` env steps
    with training seed `seed`, into `out`; then `learnability_scores` on `LEARNABILITY_SEEDS`
    of the trained policy and of the untrained one (the same network before training: PPO's
    initialisation of seed `seed`), both with the trained VecNormalize statistics, and of the
    untrained networks of `untrained_seeds`. Every `checkpoint_freq` env steps a checkpoint is
    saved and scored too (its weights are those of the last update before it)."""
    from stable_baselines3 import PPO

    from inertial_gym import policies, training
    from inertial_gym.envs import DEFAULT_ENV_ID
    from inertial_gym.envs.sb3 import make_sb3_vec_env

    env_id = DEFAULT_ENV_ID
    overrides = {**LEARNABILITY_OVERRIDES, "n_timesteps": int(steps)}
    config = training.hyperparameters(env_id, "PPO", False, overrides)
    run = training.train(
        env_id,
        seed=seed,
        overrides=overrides,
        vec_env="batched",
        out=Path(out),
        progress=False,
        eval_freq=10**9,  # no evaluation during the run: the final model is scored below
        checkpoint_freq=checkpoint_freq,
        torch_threads=torch_threads,
    )
    trained = policies.load_policy(gym.make(env_id), str(run / "model.zip"))
    seeds = list(LEARNABILITY_SEEDS)

    def score(policy: Any) -> dict[str, float]:
        return learnability_scores(run_episodes_batched(env_id, policy, seeds))

    def untrained(network_seed: int) -> dict[str, float]:
        model = PPO(
            config["policy"],
            make_sb3_vec_env(env_id, 1),
            seed=network_seed,
            device="cpu",
            policy_kwargs=config.get("policy_kwargs"),
        )
        return score(policies.TrainedPolicy(model, normalizer=trained.normalizer))

    checkpoints = []
    for path in sorted(
        (run / "checkpoints").glob("rl_model_*_steps.zip"),
        key=lambda p: int(p.stem.split("_")[-2]),
    ):
        at = int(path.stem.split("_")[-2])
        statistics = path.parent / f"rl_model_vecnormalize_{at}_steps.pkl"
        policy = policies.TrainedPolicy(
            PPO.load(path, device="cpu"), normalizer=policies.load_statistics(statistics)
        )
        checkpoints.append({"steps": at, **score(policy)})
    return {
        "seed": seed,
        "torch_threads": torch_threads,
        "steps": int(steps),
        "trained": score(trained),
        "untrained": untrained(seed),
        "untrained_others": {str(s): untrained(s) for s in untrained_seeds},
        "checkpoints": checkpoints,
    }
