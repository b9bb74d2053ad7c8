"""Compare the book's baseline, a trained RL policy and a residual RL policy on the same episodes.

    inertial-gym evaluate                                # every env, results/policies, 10 ep.
    inertial-gym evaluate --env-version 0 --policies results/v0/policies --out results/v0
    inertial-gym evaluate --env inertial_gym/Quadrotor-v2 --episodes 20 --video
    inertial-gym evaluate --plants nominal heavy --out /tmp/eval

(`python scripts/evaluate.py` takes the same arguments.) Each policy runs on the same seeds (the
same tasks and start states) on each plant: the nominal one and perturbed ones (`--plants`, see
PLANTS), where the env's `mismatch` changes the simulated vehicle while the baseline, and the
baseline inside the residual policy, keep the nominal parameters. Written to `--out` (default
results/):

    metrics.json         one record per episode (tests/test_training.py reproduces some)
    evaluation.md        per env, a table of the metrics per policy and plant
    plots/ENV_errors.png      position and attitude error against time (median, quartiles)
    plots/ENV_trajectory.png  the path of each policy and the target's, one episode
    plots/ENV_bars.png        mean position error and success rate per policy and plant
    videos/ENV_side_by_side.mp4  (--video) the three policies on one episode, left to right

The RL policies are the SB3 zips `--policies`/NAME_ALGO.zip and NAME_ALGO_residual.zip with
their VecNormalize statistics and metadata (as `inertial-gym train` saves them); a missing one is
skipped with a note.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from inertial_gym.cli.common import add_env_argument, command_line, script_parser
from inertial_gym.comparison import PLANTS, compare
from inertial_gym.envs import ALL_ENV_IDS, with_version
from inertial_gym.envs.tracking import LATEST_VERSION
from inertial_gym.evaluation import env_ids


def parse_args(argv: list[str] | None = None, prog: str | None = None) -> argparse.Namespace:
    parser = script_parser(__doc__, prog)
    add_env_argument(parser, ALL_ENV_IDS, "all", allow_all=True)
    parser.add_argument(
        "--env-version",
        type=int,
        default=LATEST_VERSION,
        help=f"with --env all: the envs' version (default {LATEST_VERSION}, the latest, that of "
        "results/policies; results/v0/ holds version 0's policies and results)",
    )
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


def main(argv: list[str] | None = None, prog: str | None = None) -> list[dict[str, Any]]:
    """`inertial-gym evaluate`: `argv` (default: the command line's) parsed as `prog`; returns
    the episodes' records. The command line is written beside the results."""
    args = parse_args(argv, prog)
    command = command_line("evaluate.py", argv, prog)
    try:
        result = compare(
            [with_version(i, args.env_version) for i in env_ids(args.env)]
            if args.env == "all"
            else [args.env],
            [args.seed + i for i in range(args.episodes)],
            args.plants,
            args.policies,
            args.out,
            command=command,
            algo=args.algo,
            plots=not args.no_plots,
            video=args.video,
            video_seconds=args.video_seconds,
        )
    except (ValueError, ImportError) as error:
        sys.exit(f"error: {error}")
    print(result.summary())
    print(f"written: {args.out / 'evaluation.md'}, {args.out / 'metrics.json'}, {args.out}/plots")
    return result.records
