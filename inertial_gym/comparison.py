"""The book's baseline against trained RL policies on the same episodes, on nominal and perturbed
plants: their metrics, markdown tables, plots and side-by-side videos (`scripts/evaluate.py`).

Each policy runs on the same seeds (the same tasks and start states) on each plant: the nominal
one and perturbed ones (see PLANTS), where the env's `mismatch` changes the simulated vehicle
while the baseline, and the baseline inside a residual policy, keep the nominal parameters.
The RL policies are the SB3 zips NAME_ALGO.zip and NAME_ALGO_residual.zip (`policy_stem`) with
their VecNormalize statistics and metadata, as scripts/train.py saves them.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from inertial_gym import plots as figures
from inertial_gym.evaluation import (
    evaluate_episode,
    make_env,
    markdown_table,
    side_by_side_video,
)
from inertial_gym.plots import POLICY_LABELS
from inertial_gym.policies import env_name, load_policy, policy_metadata_path, policy_stem

PLANTS: dict[str, dict[str, float]] = {
    "nominal": {},
    "heavy": {"mass": 1.2, "inertia": 1.2},
    "light": {"mass": 0.8, "inertia": 0.8},
    "weak": {"actuator_gain": 0.8},
}
"""Named plants: the env's `mismatch` factors (±20 % mass and inertia, actuators 20 % weaker)."""
METRIC_COLUMNS = (
    ("return", "return", "{:.1f}"),
    ("mean_position_error_m", "mean pos. err. (m)", "{:.3g}"),
    ("final_position_error_m", "final pos. err. (m)", "{:.3g}"),
    ("mean_attitude_error_rad", "mean att. err. (rad)", "{:.3g}"),
    ("final_attitude_error_rad", "final att. err. (rad)", "{:.3g}"),
    ("effort", "effort ‖a‖²", "{:.3g}"),
)


# -- episodes -------------------------------------------------------------------------------------
def policy_specs(env_id: str, policies_dir: Path, algo: str) -> dict[str, str]:
    """{"baseline": "baseline", "rl": zip, "residual": zip} for the files that exist in
    `policies_dir` (a missing one is skipped with a note)."""
    specs = {"baseline": "baseline"}
    for key in ("rl", "residual"):
        path = Path(policies_dir) / f"{policy_stem(env_id, algo, key == 'residual')}.zip"
        if path.is_file():
            specs[key] = str(path)
        else:
            tqdm.write(f"note: no {path}; {POLICY_LABELS[key]} skipped for {env_id}")
    return specs


def evaluate_env(
    env_id: str,
    specs: dict[str, str],
    plants: Sequence[str],
    seeds: Sequence[int],
    bar: Any = None,
) -> tuple[list[dict[str, Any]], dict[tuple[str, str], list[dict]]]:
    """Every policy on every plant and seed: the records (`evaluate_episode`'s, with "policy"
    and "plant_name") and the traces by (policy, plant). `bar`, a tqdm bar, counts episodes."""
    records, traces = [], {}
    for plant in plants:
        env = make_env(env_id, mismatch=PLANTS[plant] or None)
        for key, spec in specs.items():
            policy = load_policy(env, spec)
            traces[key, plant] = []
            for seed in seeds:
                result = evaluate_episode(env, policy, seed)
                records.append({"policy": key, "plant_name": plant, **result["record"]})
                traces[key, plant].append(result["trace"])
                if bar is not None:
                    bar.update()
        env.close()
    return records, traces


# -- tables ---------------------------------------------------------------------------------------
def summarize(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (env, policy, plant): means of the metrics, success and failure rates."""
    groups: dict[tuple[str, str, str], list[dict]] = {}
    for r in records:
        groups.setdefault((r["env"], r["policy"], r["plant_name"]), []).append(r)
    rows = []
    for (env_id, policy, plant), runs in groups.items():
        row = {"env": env_id, "policy": policy, "plant": plant, "episodes": len(runs)}
        for key, _, _ in METRIC_COLUMNS:
            row[key] = float(np.mean([r[key] for r in runs]))
        row["success_rate"] = float(np.mean([r["success"] for r in runs]))
        row["failure_rate"] = float(np.mean([r["failed"] for r in runs]))
        rows.append(row)
    return rows


def env_table(rows: list[dict[str, Any]]) -> str:
    """One row per policy and plant of `summarize`'s rows: the metrics, success and crash rates."""
    headers = [
        "policy",
        "plant",
        "episodes",
        *(label for _, label, _ in METRIC_COLUMNS),
        "success",
        "crash/out",
    ]
    cells = [
        [
            POLICY_LABELS[row["policy"]],
            row["plant"],
            str(row["episodes"]),
            *(fmt.format(row[key]) for key, _, fmt in METRIC_COLUMNS),
            f"{row['success_rate']:.0%}",
            f"{row['failure_rate']:.0%}",
        ]
        for row in rows
    ]
    return markdown_table(headers, cells)


def overview_table(rows: list[dict[str, Any]], plants: Sequence[str]) -> str:
    """One row per env and plant: each policy's final position and attitude errors (means over
    the episodes) and its success rate."""
    policies = [p for p in POLICY_LABELS if any(r["policy"] == p for r in rows)]
    headers = ["env", "plant"]
    for policy in policies:
        label = POLICY_LABELS[policy]
        headers += [f"{label}: final pos. (m)", f"{label}: final att. (rad)", f"{label}: success"]
    by_key = {(r["env"], r["plant"], r["policy"]): r for r in rows}
    cells = []
    for env_id in dict.fromkeys(r["env"] for r in rows):
        for plant in plants:
            line = [env_id.split("/")[-1], plant]
            for policy in policies:
                r = by_key.get((env_id, plant, policy))
                line += (
                    [
                        f"{r['final_position_error_m']:.2g}",
                        f"{r['final_attitude_error_rad']:.2g}",
                        f"{r['success_rate']:.0%}",
                    ]
                    if r
                    else ["-", "-", "-"]
                )
            cells.append(line)
    return markdown_table(headers, cells)


def training_notes(specs: dict[str, str]) -> list[str]:
    """One line per trained policy: how it was trained (from its metadata)."""
    import yaml

    lines = []
    for key, spec in specs.items():
        meta_path = policy_metadata_path(Path(spec))
        if key == "baseline" or not meta_path.is_file():
            continue
        meta = yaml.safe_load(meta_path.read_text())
        wall = meta.get("run_wall_clock_s")
        lines.append(
            f"- {POLICY_LABELS[key]}: {meta['algo']}, the best evaluation of a "
            f"{meta.get('run_timesteps', meta['n_timesteps'])}-step run "
            f"(at {meta.get('trained_timesteps')} steps"
            + (f"; the run took {wall / 60:.1f} min" if wall else "")
            + f"), trained on plants drawn from {meta.get('mismatch')}: `{meta.get('command')}`"
        )
    return lines


# -- the whole comparison -------------------------------------------------------------------------
@dataclass
class Comparison:
    """What `compare` found: every episode's record and the report's parts (markdown)."""

    records: list[dict[str, Any]]
    header: str
    overview: str
    sections: list[str]
    """One per env: its table, the training notes and the links to its plots."""

    @property
    def report(self) -> str:
        """evaluation.md's text."""
        return "\n".join([self.header, self.overview, "\n\n".join(self.sections), ""])

    def summary(self) -> str:
        """The report without the plots' links, as the command line prints it."""
        return "\n".join(
            [
                self.header,
                self.overview,
                *(section.split("\n\n![")[0] + "\n" for section in self.sections),
            ]
        )


def compare(
    env_ids: Sequence[str],
    seeds: Sequence[int],
    plants: Sequence[str],
    policies_dir: Path,
    out: Path,
    *,
    command: str,
    algo: str = "ppo",
    plots: bool = True,
    video: bool = False,
    video_seconds: float = 10.0,
    progress: bool = True,
) -> Comparison:
    """The baseline and the trained policies in `policies_dir` (`policy_specs`) on every env,
    plant (names of PLANTS) and seed, written to `out`:

        metrics.json         one record per episode
        evaluation.md        per env, a table of the metrics per policy and plant
        plots/ENV_errors.png      position and attitude error against time (median, quartiles)
        plots/ENV_trajectory.png  the path of each policy and the target's, one episode
        plots/ENV_bars.png        final error and success rate per policy and plant
        videos/ENV_side_by_side.mp4  (`video`) the policies on the first seed, left to right

    `command` is what the report says wrote it. Raises ValueError or ImportError where a policy
    cannot be loaded (`load_policy`).
    """
    out = Path(out)
    seeds = list(seeds)
    specs = {env_id: policy_specs(env_id, policies_dir, algo) for env_id in env_ids}
    total = sum(len(s) for s in specs.values()) * len(plants) * len(seeds)
    records, sections, all_rows = [], [], []
    (out / "plots").mkdir(parents=True, exist_ok=True)
    with tqdm(
        total=total, desc="episodes", unit="ep", disable=None if progress else True
    ) as bar:  # disable=None: only on a terminal
        for env_id in env_ids:
            env_records, traces = evaluate_env(env_id, specs[env_id], plants, seeds, bar)
            records += env_records
            rows = summarize(env_records)
            all_rows += rows
            name = env_name(env_id)
            sections.append(
                "\n".join(
                    [
                        f"## {env_id}",
                        "",
                        env_table(rows),
                        "",
                        *training_notes(specs[env_id]),
                        "",
                        f"![errors](plots/{name}_errors.png) "
                        f"![trajectory](plots/{name}_trajectory.png) "
                        f"![bars](plots/{name}_bars.png)",
                    ]
                )
            )
            if plots:
                figures.plot_errors(env_id, traces, plants, out / "plots" / f"{name}_errors.png")
                figures.plot_trajectory(env_id, traces, out / "plots" / f"{name}_trajectory.png")
                figures.plot_bars(env_id, rows, plants, out / "plots" / f"{name}_bars.png")
            if video:
                path = out / "videos" / f"{name}_side_by_side.mp4"
                side_by_side_video(env_id, specs[env_id], seeds[0], path, video_seconds)
    header = (
        "# Evaluation: the book's baselines against RL\n\n"
        f"Written by `{command}`"
        f". {len(seeds)} episodes per policy and plant, seeds {seeds[0]}-{seeds[-1]}, the same "
        "for every policy. Plants: "
        + "; ".join(f"{k} {v or '(as designed)'}" for k, v in PLANTS.items() if k in plants)
        + ". Means over the episodes; effort is the mean ‖a‖² of the env's actions; crash/out "
        "counts crashes, leaving the arena and diverged physics.\n"
    )
    overview = (
        "## Overview: final errors (means over the episodes) and success rates\n\n"
        + overview_table(all_rows, plants)
        + "\n"
    )
    result = Comparison(records, header, overview, sections)
    (out / "evaluation.md").write_text(result.report)
    (out / "metrics.json").write_text(json.dumps(records, indent=1) + "\n")
    return result
