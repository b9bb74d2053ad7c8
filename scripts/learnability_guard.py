"""Measure CI's learnability guard (`inertial_gym.learning.learnability_guard`) over training
seeds and torch thread counts: one short PPO run is chaotic in its floating point, so its
margin is set from the distribution, not from one run.

    python scripts/learnability_guard.py --seeds 0-7 --threads 1 --steps 600000 \
        --checkpoint-freq 100000 --untrained-seeds 0-3

Each run's trained and untrained scores (and its checkpoints') are appended to the JSON
(default results/learning/guard/learnability_guard.json) as soon as the run ends; a (seed, threads,
steps) already there is skipped, so an interrupted measurement goes on where it stopped.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from inertial_gym.learning import learnability_guard

RESULTS = Path(__file__).resolve().parents[1] / "results" / "learning"


def ints(text: str) -> list[int]:
    """'0-7' → 0..7; '1,2' → [1, 2]."""
    values = []
    for part in text.split(","):
        low, _, high = part.partition("-")
        values.extend(range(int(low), int(high or low) + 1))
    return values


def summary(runs: list[dict]) -> str:
    """One row per run: the trained over the untrained mean position error and return, the
    fraction of the trained policy's episodes that failed, the untrained return."""
    rows = ["steps    seed threads error-ratio return-ratio failed untrained-return"]
    for r in sorted(runs, key=lambda r: (r["steps"], r["torch_threads"], r["seed"])):
        t, u = r["trained"], r["untrained"]
        rows.append(
            f"{r['steps']:<8} {r['seed']:>4} {r['torch_threads']:>7} "
            f"{t['mean_position_error_m'] / u['mean_position_error_m']:>11.3f} "
            f"{t['return_mean'] / u['return_mean']:>12.2f} {t['failed']:>6.3f} "
            f"{u['return_mean']:>16.1f}"
        )
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=ints, default=ints("0-7"), help="training seeds, e.g. 0-7")
    parser.add_argument("--threads", type=ints, default=[1], help="torch thread counts, e.g. 1,2")
    parser.add_argument("--steps", type=int, default=400_000, help="env steps per run")
    parser.add_argument("--checkpoint-freq", type=int, default=10**9, help="env steps")
    parser.add_argument("--untrained-seeds", type=ints, default=[], help="other initial networks")
    parser.add_argument("--out", type=Path, default=RESULTS / "guard" / "learnability_guard.json")
    parser.add_argument("--summary", action="store_true", help="print the JSON's table, run none")
    args = parser.parse_args(argv)
    if args.summary:
        print(summary(json.loads(args.out.read_text())["runs"]))
        return 0
    runs = json.loads(args.out.read_text())["runs"] if args.out.exists() else []
    done = {(r["seed"], r["torch_threads"], r["steps"]) for r in runs}
    for threads in args.threads:
        for seed in args.seeds:
            if (seed, threads, args.steps) in done:
                continue
            start = time.perf_counter()
            with tempfile.TemporaryDirectory() as tmp:
                result = learnability_guard(
                    Path(tmp) / "run",
                    args.steps,
                    seed=seed,
                    torch_threads=threads,
                    checkpoint_freq=args.checkpoint_freq,
                    untrained_seeds=args.untrained_seeds,
                )
            result["wall_s"] = round(time.perf_counter() - start, 1)
            runs.append(result)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            args.out.write_text(json.dumps({"runs": runs}, indent=1) + "\n")
            t, u = result["trained"], result["untrained"]
            print(
                f"seed {seed} threads {threads}: error {t['mean_position_error_m']:.3f} m vs "
                f"{u['mean_position_error_m']:.3f} m (ratio "
                f"{t['mean_position_error_m'] / u['mean_position_error_m']:.3f}), return "
                f"{t['return_mean']:.1f} vs {u['return_mean']:.1f}, failed {t['failed']:.2f}, "
                f"{result['wall_s']} s",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
