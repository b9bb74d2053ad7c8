"""Compare the book's baseline, a trained RL policy and a residual RL policy on the same episodes.

    python scripts/evaluate.py                                # every env, results/policies, 10 ep.
    python scripts/evaluate.py --env inertial_gym/Quadrotor-v0 --episodes 20 --video
    python scripts/evaluate.py --plants nominal heavy --out /tmp/eval

Each policy runs on the same seeds (the same tasks and start states) on each plant: the nominal
one and perturbed ones (`--plants`, see PLANTS), where the env's `mismatch` changes the simulated
vehicle while the baseline, and the baseline inside the residual policy, keep the nominal
parameters. Written to `--out` (default results/):

    metrics.json         one record per episode (what tests/test_results.py reproduces)
    evaluation.md        per env, a table of the metrics per policy and plant
    plots/ENV_errors.png      position and attitude error against time (median, quartiles)
    plots/ENV_trajectory.png  the path of each policy and the target's, one episode
    plots/ENV_bars.png        mean position error and success rate per policy and plant
    videos/ENV_side_by_side.mp4  (--video) the three policies on one episode, left to right

The RL policies are the SB3 zips `--policies`/NAME_ALGO.zip and NAME_ALGO_residual.zip with
their VecNormalize statistics and metadata (as scripts/train.py saves them); a missing one is
skipped with a note.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import common  # first: it picks MUJOCO_GL and checks EGL
import numpy as np
from tqdm import tqdm

from inertial_gym.envs import ENV_IDS
from inertial_gym.evaluation import env_ids, make_env, markdown_table, run_episode
from inertial_gym.policies import env_name, load_policy, policy_metadata_path, policy_stem
from inertial_gym.rendering import check_rendering, pyplot

PLANTS: dict[str, dict[str, float]] = {
    "nominal": {},
    "heavy": {"mass": 1.2, "inertia": 1.2},
    "light": {"mass": 0.8, "inertia": 0.8},
    "weak": {"actuator_gain": 0.8},
}
"""Named plants: the env's `mismatch` factors (±20 % mass and inertia, actuators 20 % weaker)."""
POLICY_LABELS = {"baseline": "baseline", "rl": "RL", "residual": "residual RL"}
COLORS = {"baseline": "tab:blue", "rl": "tab:orange", "residual": "tab:green"}
METRIC_COLUMNS = (
    ("return", "return", "{:.1f}"),
    ("mean_position_error_m", "mean pos. err. (m)", "{:.3g}"),
    ("final_position_error_m", "final pos. err. (m)", "{:.3g}"),
    ("mean_attitude_error_rad", "mean att. err. (rad)", "{:.3g}"),
    ("final_attitude_error_rad", "final att. err. (rad)", "{:.3g}"),
    ("effort", "effort ‖a‖²", "{:.3g}"),
)


# -- episodes -------------------------------------------------------------------------------------
def evaluate_episode(env: Any, policy: Any, seed: int) -> dict[str, Any]:
    """One deterministic episode from `env.reset(seed=seed)`: its metrics
    (`common.run_episode`'s) and its time series (the trace, not saved in metrics.json)."""
    trace: dict[str, Any] = {}
    record = run_episode(env, policy, seed, trace=trace)
    record.pop("seconds")
    return {"record": record, "trace": trace}


def policy_specs(env_id: str, policies_dir: Path, algo: str) -> dict[str, str]:
    """{"baseline": "baseline", "rl": zip, "residual": zip} for the files that exist."""
    specs = {"baseline": "baseline"}
    for key in ("rl", "residual"):
        path = policies_dir / f"{policy_stem(env_id, algo, key == 'residual')}.zip"
        if path.is_file():
            specs[key] = str(path)
        else:
            tqdm.write(f"note: no {path}; {POLICY_LABELS[key]} skipped for {env_id}")
    return specs


def evaluate_env(
    env_id: str,
    specs: dict[str, str],
    plants: list[str],
    seeds: list[int],
    bar: Any = None,
) -> tuple[list[dict[str, Any]], dict[tuple[str, str], list[dict]]]:
    """Every policy on every plant and seed: the records and the traces by (policy, plant)."""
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


def overview_table(rows: list[dict[str, Any]], plants: list[str]) -> str:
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


# -- plots ----------------------------------------------------------------------------------------
def plot_errors(env_id: str, traces: dict, plants: list[str], path: Path) -> None:
    """Position and attitude error against time: median over episodes, interquartile band."""
    plt = pyplot()
    shown = [p for p in ("nominal", "heavy") if p in plants] or plants[:1]
    fig, axes = plt.subplots(2, len(shown), figsize=(6 * len(shown), 6), squeeze=False)
    for col, plant in enumerate(shown):
        for row, (key, label) in enumerate(
            (("pos_err", "position error (m)"), ("att_err", "attitude error (rad)"))
        ):
            ax = axes[row, col]
            for policy in POLICY_LABELS:
                runs = traces.get((policy, plant))
                if not runs:
                    continue
                n = max(len(r["t"]) for r in runs)
                values = np.full((len(runs), n), np.nan)
                for i, r in enumerate(runs):
                    values[i, : len(r[key])] = r[key]
                t = np.arange(1, n + 1) * (runs[0]["t"][0])
                values = np.maximum(values, 1e-9)  # log scale; the box's position error is 0
                median = np.nanmedian(values, axis=0)
                q1, q3 = np.nanpercentile(values, [25, 75], axis=0)
                ax.plot(t, median, color=COLORS[policy], label=POLICY_LABELS[policy])
                ax.fill_between(t, q1, q3, color=COLORS[policy], alpha=0.2)
            ax.set_yscale("log")
            ax.set_xlabel("time (s)")
            ax.set_ylabel(label)
            ax.grid(True, which="both", alpha=0.3)
            if row == 0:
                ax.set_title(f"{env_id}, {plant} plant")
                ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_trajectory(env_id: str, traces: dict, path: Path) -> None:
    """North-east path and altitude of each policy on the first episode of the nominal plant."""
    plt = pyplot()
    fig, (top, side) = plt.subplots(1, 2, figsize=(12, 5))
    first = None
    for policy in POLICY_LABELS:
        runs = traces.get((policy, "nominal"))
        if not runs:
            continue
        r = runs[0]
        first = first or r
        top.plot(r["p"][:, 1], r["p"][:, 0], color=COLORS[policy], label=POLICY_LABELS[policy])
        side.plot(r["t"], -r["p"][:, 2], color=COLORS[policy], label=POLICY_LABELS[policy])
    if first is not None:
        top.plot(first["p_target"][:, 1], first["p_target"][:, 0], "k--", label="target")
        side.plot(first["t"], -first["p_target"][:, 2], "k--", label="target")
        top.plot(first["p"][0, 1], first["p"][0, 0], "ko", label="start")
        top.plot(
            first["p_target"][-1, 1], first["p_target"][-1, 0], "k*", ms=12, label="target, end"
        )
    top.set_xlabel("east y (m)")
    top.set_ylabel("north x (m)")
    top.set_aspect("equal", adjustable="datalim")
    top.set_title(f"{env_id}: path from above (nominal plant, first seed)")
    side.set_xlabel("time (s)")
    side.set_ylabel("height −z (m)")
    for ax in (top, side):
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_bars(env_id: str, rows: list[dict[str, Any]], plants: list[str], path: Path) -> None:
    """Final position error (mean over the episodes, log scale) and success rate, grouped by
    plant, one bar per policy."""
    plt = pyplot()
    policies = [p for p in POLICY_LABELS if any(r["policy"] == p for r in rows)]
    key, ylabel = "final_position_error_m", "final position error (m)"
    if all(r[key] == 0.0 for r in rows):  # a task of attitude only (the parallelepiped)
        key, ylabel = "final_attitude_error_rad", "final attitude error (rad)"
    fig, (err_ax, ok_ax) = plt.subplots(1, 2, figsize=(12, 4))
    width = 0.8 / len(policies)
    x = np.arange(len(plants))
    for i, policy in enumerate(policies):
        by_plant = {r["plant"]: r for r in rows if r["policy"] == policy}
        errors = [by_plant[p][key] if p in by_plant else np.nan for p in plants]
        success = [by_plant[p]["success_rate"] if p in by_plant else np.nan for p in plants]
        offset = (i - (len(policies) - 1) / 2) * width
        kwargs = {"width": width, "color": COLORS[policy], "label": POLICY_LABELS[policy]}
        err_ax.bar(x + offset, errors, **kwargs)
        ok_ax.bar(x + offset, success, **kwargs)
    for ax, label in ((err_ax, ylabel), (ok_ax, "success rate")):
        ax.set_xticks(x, plants)
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
    err_ax.set_yscale("log")
    ok_ax.set_ylim(0, 1)
    err_ax.set_title(env_id)
    ok_ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


# -- side-by-side video ---------------------------------------------------------------------------
def side_by_side_video(
    env_id: str, specs: dict[str, str], seed: int, path: Path, seconds: float
) -> None:
    """The policies on one episode (nominal plant), rendered next to each other, left to right
    in the order of `specs`; a policy whose episode ends early holds its last frame."""
    import imageio.v2 as imageio

    check_rendering()
    frames_by_policy, fps = [], 25.0
    for spec in specs.values():
        env = make_env(env_id, render=True, width=320, height=240)
        policy = load_policy(env, spec)
        fps, dt = min(fps, env.metadata["render_fps"]), env.unwrapped.dt
        obs, _ = env.reset(seed=seed)
        frames, steps, done = [env.render()], 0, False
        while not done and steps * dt < seconds:
            action, _ = policy.predict(obs, deterministic=True)
            obs, _, terminated, truncated, _ = env.step(action)
            steps += 1
            done = terminated or truncated
            if steps * dt + dt / 2 >= len(frames) / fps:  # frame k shows the time k / fps
                frames.append(env.render())
        frames_by_policy.append(frames)
        env.close()
    n = max(len(f) for f in frames_by_policy)
    path.parent.mkdir(parents=True, exist_ok=True)
    with imageio.get_writer(
        path,
        format="FFMPEG",
        fps=fps,
        codec="libx264",
        pixelformat="yuv420p",
        macro_block_size=2,
        ffmpeg_log_level="error",
    ) as writer:
        for k in tqdm(range(n), desc="video", unit="frame", leave=False, disable=None):
            row = [f[min(k, len(f) - 1)] for f in frames_by_policy]
            writer.append_data(np.concatenate(row, axis=1))
    tqdm.write(f"video: {path} ({n} frames; left to right: {', '.join(specs)})")


# -- command line ---------------------------------------------------------------------------------
def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = common.script_parser(__doc__)
    parser.add_argument("--env", default="all", choices=[*ENV_IDS, "all"])
    parser.add_argument("--episodes", type=int, default=10, help="per policy and plant")
    parser.add_argument("--seed", type=int, default=1000, help="first seed (default: 1000)")
    parser.add_argument(
        "--plants", nargs="+", default=list(PLANTS), choices=list(PLANTS), help="default: all"
    )
    parser.add_argument("--policies", type=Path, default=Path("results/policies"))
    parser.add_argument("--algo", default="ppo", help="the policies' file suffix (default: ppo)")
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--video", action="store_true", help="a side-by-side video per env")
    parser.add_argument("--video-seconds", type=float, default=10.0)
    parser.add_argument("--no-plots", action="store_true")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    return args


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    args = parse_args(argv)
    ids = env_ids(args.env)
    seeds = [args.seed + i for i in range(args.episodes)]
    specs = {env_id: policy_specs(env_id, args.policies, args.algo) for env_id in ids}
    total = sum(len(s) for s in specs.values()) * len(args.plants) * len(seeds)
    records, sections, all_rows = [], [], []
    (args.out / "plots").mkdir(parents=True, exist_ok=True)
    with tqdm(total=total, desc="episodes", unit="ep", disable=None) as bar:
        for env_id in ids:
            try:
                env_records, traces = evaluate_env(env_id, specs[env_id], args.plants, seeds, bar)
            except (ValueError, ImportError) as error:
                sys.exit(f"error: {error}")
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
            if not args.no_plots:
                plot_errors(env_id, traces, args.plants, args.out / "plots" / f"{name}_errors.png")
                plot_trajectory(env_id, traces, args.out / "plots" / f"{name}_trajectory.png")
                plot_bars(env_id, rows, args.plants, args.out / "plots" / f"{name}_bars.png")
            if args.video:
                video = args.out / "videos" / f"{name}_side_by_side.mp4"
                side_by_side_video(env_id, specs[env_id], seeds[0], video, args.video_seconds)
    command = " ".join(["python scripts/evaluate.py", *(sys.argv[1:] if argv is None else argv)])
    header = (
        "# Evaluation: the book's baselines against RL\n\n"
        f"Written by `{command}`"
        f". {len(seeds)} episodes per policy and plant, seeds {seeds[0]}-{seeds[-1]}, the same "
        "for every policy. Plants: "
        + "; ".join(f"{k} {v or '(as designed)'}" for k, v in PLANTS.items() if k in args.plants)
        + ". Means over the episodes; effort is the mean ‖a‖² of the env's actions; crash/out "
        "counts crashes, leaving the arena and diverged physics.\n"
    )
    overview = (
        "## Overview: final errors (means over the episodes) and success rates\n\n"
        + overview_table(all_rows, args.plants)
        + "\n"
    )
    report = "\n".join([header, overview, "\n\n".join(sections), ""])
    (args.out / "evaluation.md").write_text(report)
    (args.out / "metrics.json").write_text(json.dumps(records, indent=1) + "\n")
    print(header)
    print(overview)
    for section in sections:
        print(section.split("\n\n![")[0] + "\n")
    print(f"written: {args.out / 'evaluation.md'}, {args.out / 'metrics.json'}, {args.out}/plots")
    return records


if __name__ == "__main__":
    main()
