"""What changes along a training run: every checkpoint evaluated with its own VecNormalize
statistics and with a reference checkpoint's, and how far its statistics and weights moved.

    python scripts/checkpoint_drift.py runs/learning/quadrotor_ppo_seed0
    python scripts/checkpoint_drift.py RUN [RUN ...] --reference 2000000 --episodes 50

A policy acts on observations normalised by the running statistics VecNormalize kept while it
trained. When a run's evaluations decline late, this tells the two possible causes apart:

- own: the checkpoint's network with its own statistics (as training and train.py evaluate it);
- reference statistics: the same network with the reference checkpoint's statistics (default:
  the run's best model's, saved with it): if the decline is the statistics' drift, this one
  holds the reference's level;
- reference network: the reference's network with the checkpoint's statistics: if the
  statistics alone break a good network, this one declines.

Each evaluation is one batched episode per seed of `inertial_gym.learning.EVALUATION_SEEDS`
(nominal plant; no training run uses them). The drift of the statistics (the observation
means' shift in the reference's standard deviations, the ratio of the standard deviations and
of the return's) and of the network (relative L2 distance of its parameters from the
reference's, the mean log σ of its exploration) come with each row. Writes OUT/NAME.json per
run and OUT/NAME.png (success and return of the three against env steps, and the drifts).
"""

from __future__ import annotations

import json
from pathlib import Path

import common  # first: it picks MUJOCO_GL and checks EGL
import gymnasium as gym
import numpy as np
import yaml
from tqdm import tqdm

from inertial_gym import learning
from inertial_gym.policies import load_statistics, policy_metadata_path, vecnormalize_path
from inertial_gym.rendering import pyplot


def parameters(policy) -> np.ndarray:
    """The flattened parameters of a loaded policy's network."""
    return np.concatenate(
        [p.detach().cpu().numpy().ravel() for p in policy.model.policy.parameters()]
    )


def log_std(policy) -> float | None:
    """The mean log σ of the policy's exploration noise (None for a deterministic actor)."""
    value = getattr(policy.model.policy, "log_std", None)
    return None if value is None else float(value.detach().mean())


def diagnose(run_dir: Path, reference_steps: int | None, episodes: int) -> dict:
    best = run_dir / "best_model.zip"
    metadata = yaml.safe_load(policy_metadata_path(best).read_text())
    env_id = metadata["env"]
    checkpoints = learning.run_checkpoints(run_dir)
    if not checkpoints:
        raise SystemExit(f"{run_dir}: no checkpoints with VecNormalize statistics")
    if reference_steps is None:
        reference = (int(metadata["trained_timesteps"]), best, vecnormalize_path(best))
    else:
        matches = [c for c in checkpoints if abs(c[0] - reference_steps) < 0.01 * reference_steps]
        if not matches:
            raise SystemExit(f"{run_dir}: no checkpoint at {reference_steps} steps")
        reference = matches[0]
    seeds = learning.EVALUATION_SEEDS[:episodes]
    env = gym.make(env_id)
    shape = env.observation_space.shape
    reference_statistics = load_statistics(reference[2], shape)
    reference_parameters = parameters(
        learning.with_statistics(env, reference[1], reference_statistics)
    )
    rows = []
    for steps, model, statistics_path in tqdm(checkpoints, desc=run_dir.name, unit="checkpoint"):
        statistics = load_statistics(statistics_path, shape)
        own = learning.with_statistics(env, model, statistics)
        theta = parameters(own)
        rows.append(
            {
                "steps": steps,
                "own": learning.evaluate_policy(env_id, own, seeds),
                "reference_statistics": learning.evaluate_policy(
                    env_id, learning.with_statistics(env, model, reference_statistics), seeds
                ),
                "reference_network": learning.evaluate_policy(
                    env_id, learning.with_statistics(env, reference[1], statistics), seeds
                ),
                "statistics_drift": learning.statistics_drift(statistics, reference_statistics),
                "parameter_distance": float(
                    np.linalg.norm(theta - reference_parameters)
                    / np.linalg.norm(reference_parameters)
                ),
                "log_std": log_std(own),
            }
        )
        r = rows[-1]
        tqdm.write(
            f"  {steps:>9,}  own {100 * r['own']['success']:3.0f} % "
            f"({r['own']['failed']} failed)  ref. statistics "
            f"{100 * r['reference_statistics']['success']:3.0f} % "
            f"({r['reference_statistics']['failed']})  ref. network "
            f"{100 * r['reference_network']['success']:3.0f} % "
            f"({r['reference_network']['failed']})  obs std ratio "
            f"{r['statistics_drift']['std_ratio_min']:.2f}-"
            f"{r['statistics_drift']['std_ratio_max']:.2f}  weights "
            f"{r['parameter_distance']:.3f}"
        )
    env.close()
    return {
        "run": str(run_dir),
        "env": env_id,
        "reference": {"steps": reference[0], "model": str(reference[1])},
        "evaluation_seeds": [seeds[0], seeds[-1]],
        "rows": rows,
    }


def plot(result: dict, path: Path) -> None:
    plt = pyplot()
    steps = np.array([r["steps"] for r in result["rows"]]) / 1e6
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.2))
    labels = {
        "own": "its own statistics",
        "reference_statistics": "its network, reference statistics",
        "reference_network": "reference network, its statistics",
    }
    for key, label in labels.items():
        axes[0].plot(steps, [100 * r[key]["success"] for r in result["rows"]], "o-", label=label)
        axes[1].plot(steps, [r[key]["return_mean"] for r in result["rows"]], "o-", label=label)
    axes[0].set_ylabel("success (%)")
    axes[1].set_ylabel("mean return")
    drift = [r["statistics_drift"] for r in result["rows"]]
    axes[2].plot(steps, [d["std_ratio_min"] for d in drift], "o-", label="obs std ratio, min")
    axes[2].plot(steps, [d["std_ratio_max"] for d in drift], "o-", label="obs std ratio, max")
    axes[2].plot(steps, [d["return_std_ratio"] for d in drift], "o-", label="return std ratio")
    axes[2].plot(
        steps, [r["parameter_distance"] for r in result["rows"]], "o-", label="weights: rel. L2"
    )
    axes[2].set_ylabel("against the reference")
    for ax in axes:
        ax.axvline(result["reference"]["steps"] / 1e6, color="grey", ls=":", lw=1)
        ax.set_xlabel("env steps (M)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(
        f"{result['env']}, {Path(result['run']).name}: checkpoints on "
        f"{len(learning.EVALUATION_SEEDS[: result['rows'][0]['own']['episodes']])} fresh "
        f"episodes; reference (dotted) at {result['reference']['steps']:,} steps"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = common.script_parser(__doc__)
    parser.add_argument("runs", type=Path, nargs="+", help="train.py run directories")
    parser.add_argument("--reference", type=int, help="the reference checkpoint's env steps")
    parser.add_argument("--episodes", type=int, default=50, help="per evaluation (≤ 50)")
    parser.add_argument("--out", type=Path, default=Path("results/learning/drift"))
    args = parser.parse_args()
    if not 1 <= args.episodes <= len(learning.EVALUATION_SEEDS):
        parser.error(f"--episodes must be within 1-{len(learning.EVALUATION_SEEDS)}")
    args.out.mkdir(parents=True, exist_ok=True)
    for run_dir in args.runs:
        result = diagnose(run_dir, args.reference, args.episodes)
        name = run_dir.name
        (args.out / f"{name}.json").write_text(json.dumps(result, indent=1))
        plot(result, args.out / f"{name}.png")
        print(f"written: {args.out / name}.json, .png")


if __name__ == "__main__":
    main()
