"""One table of a hyperparameter sweep's runs: each run's settings, its speed, its learning curve
and its best model on the 50 fresh episodes of `inertial_gym.learning.EVALUATION_SEEDS`.

    python scripts/sweep_table.py runs/offpolicy/S3 runs/offpolicy/T1 \\
        --out results/sweeps/quadrotor_offpolicy.json --about "SAC and TD3 trials, ..."

Each RUN is a `scripts/train.py` run directory (curve.json, best_model.zip and its metadata),
possibly stopped by a wall-clock limit (`timeout 720 python scripts/train.py ...`): its speed is
the env steps of its last evaluation over that evaluation's wall clock. The runs must be on one
env; the baseline's and random actions' returns on the same episodes come with them (the
normalised score). A run whose best model is unchanged keeps the evaluation OUT already holds.
Prints the markdown table and writes OUT (JSON).
"""

from __future__ import annotations

import json
from pathlib import Path

import common  # first: it picks MUJOCO_GL and checks EGL
import yaml

from inertial_gym import learning
from inertial_gym.evaluation import markdown_table
from inertial_gym.policies import policy_metadata_path


def run_record(run_dir: Path) -> dict:
    metadata = yaml.safe_load(policy_metadata_path(run_dir / "best_model.zip").read_text())
    curve = learning.load_curve(run_dir)
    if not curve:
        raise SystemExit(f"{run_dir}: no evaluation in its curve.json")
    last = curve[-1]
    return {
        "name": run_dir.name,
        "dir": str(run_dir),
        "env": metadata["env"],
        "algo": metadata["algo"],
        "n_envs": metadata["n_envs"],
        "algo_kwargs": metadata["algo_kwargs"],
        "action_noise": metadata.get("action_noise"),
        "command": metadata["command"],
        "steps": last["steps"],
        "wall_s": round(last["wall_s"], 1),
        "steps_per_s": round(last["steps"] / last["wall_s"]),
        "best_at_steps": int(metadata["trained_timesteps"]),
        "first_90": learning.first_reaching(curve, 0.9),
        "curve": [
            [row["steps"], round(row["wall_s"], 1), round(row["return_mean"], 1), row["success"]]
            for row in curve
        ],
    }


def main() -> None:
    parser = common.script_parser(__doc__)
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--out", type=Path, required=True, help="the sweep's JSON")
    parser.add_argument("--about", default="", help="what the sweep is, for the JSON")
    args = parser.parse_args()
    records = [run_record(run_dir) for run_dir in args.runs]
    envs = {r["env"] for r in records}
    if len(envs) != 1:
        raise SystemExit(f"the runs are on several envs: {sorted(envs)}")
    env_id = envs.pop()
    previous = json.loads(args.out.read_text()) if args.out.is_file() else {}
    known = {
        r["name"]: r["evaluation"]
        for r in previous.get("runs", [])
        if any(r["name"] == n["name"] and r["best_at_steps"] == n["best_at_steps"] for n in records)
    }
    known.update({name: previous["references"][name] for name in previous.get("references", {})})
    evaluation = learning.evaluate(
        env_id, {r["name"]: str(Path(r["dir"]) / "best_model.zip") for r in records}, known=known
    )
    for record in records:
        record["evaluation"] = evaluation[record["name"]]
    result = {
        "about": args.about or previous.get("about", ""),
        "env": env_id,
        "evaluation_seeds": [learning.EVALUATION_SEEDS[0], learning.EVALUATION_SEEDS[-1]],
        "references": {name: evaluation[name] for name in learning.REFERENCES},
        "runs": records,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1))
    rows = []
    for r in records:
        e = r["evaluation"]
        rows.append(
            [
                r["name"],
                r["algo"],
                f"{r['steps_per_s']:,}",
                f"{r['steps'] / 1e6:.2f}M in {r['wall_s'] / 60:.1f} min",
                f"{e['return_mean']:,.0f}",
                f"{e['score']:.2f}",
                f"{100 * e['success']:.0f} %",
                f"{e['final_position_median_m']:.2f}",
                str(e["failed"]),
            ]
        )
    base = evaluation["baseline"]
    rows.append(["baseline", "–", "–", "–", f"{base['return_mean']:,.0f}", "1.00", "", "", ""])
    print(
        markdown_table(
            [
                "run",
                "algo",
                "steps/s",
                "steps",
                "return",
                "score",
                "success",
                "final pos. (median, m)",
                "failed",
            ],
            rows,
        )
    )
    print(f"written: {args.out}")


if __name__ == "__main__":
    main()
