"""The Python overhead of each env's step over its own physics, against Gymnasium's Hopper-v5.

    python scripts/benchmark_overhead.py                          # every latest env, 3 rounds
    python scripts/benchmark_overhead.py --against dca78a5        # this tree and that one

Per env: the time of `env.step` on the unwrapped env (random actions, resets included, as
an RL run's early episodes end) less the time spent inside MuJoCo's stepping functions during
those steps (`mujoco.mj_step`, and `mj_rnePostConstraint`, which Gymnasium's own envs call),
timed from inside by wrapping them: the physics subtracted is exactly the env's own, its
model, states and controls. Hopper-v5 is measured the same way in the same process, and every
figure is also given as a multiple of its overhead (the issue's goal: at most 1).

`--against REV` builds the tree of git revision REV into a temporary folder (`git worktree`,
`pip install --no-deps --target`) and measures it in its own processes, alternating with this
tree's round by round, so that a slow spell of the machine hits both alike. The tables give the
median of the rounds (and each round's figures).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import trees  # before inertial_gym: the other tree's process imports its own

trees.use_requested_site()
import common  # noqa: E402  (first of the project: it picks MUJOCO_GL and checks EGL)
import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from inertial_gym.envs import ALL_ENV_IDS, ENV_IDS  # noqa: E402

REFERENCE = "Hopper-v5"
_inside = [0.0]


def _timed(function):
    clock = time.perf_counter

    def call(*args, **kwargs):
        start = clock()
        try:
            return function(*args, **kwargs)
        finally:
            _inside[0] += clock() - start

    return call


def overhead(env_id: str, steps: int, seed: int) -> tuple[float, float]:
    """(µs per step outside MuJoCo's stepping functions, µs per step inside them) of the
    unwrapped `env_id` on `steps` uniform random actions, resetting where an episode ends."""
    env = gym.make(env_id).unwrapped
    env.reset(seed=seed)
    space = env.action_space
    actions = np.random.default_rng(seed).uniform(space.low, space.high, (steps, *space.shape))
    actions = actions.astype(space.dtype)
    for action in actions[:50]:  # warm-up: caches, lazy allocations
        if any(env.step(action)[2:4]):
            env.reset()
    _inside[0] = 0.0
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    total = time.perf_counter() - start
    env.close()
    return 1e6 * (total - _inside[0]) / steps, 1e6 * _inside[0] / steps


def measure(env_ids: list[str], steps: int, seed: int) -> dict[str, list[float]]:
    """{env id: [overhead µs, physics µs]} of Hopper-v5 and `env_ids`, in this process."""
    mujoco.mj_step = _timed(mujoco.mj_step)
    mujoco.mj_rnePostConstraint = _timed(mujoco.mj_rnePostConstraint)
    return {env_id: list(overhead(env_id, steps, seed)) for env_id in [REFERENCE, *env_ids]}


def _median(rounds: list[dict[str, list[float]]], env_id: str, k: int) -> float:
    return statistics.median(r[env_id][k] for r in rounds)


def report(results: dict[str, list[dict[str, list[float]]]], env_ids: list[str]) -> str:
    """A markdown table per tree: overhead, physics and overhead / Hopper-v5's, and with two
    trees, this one's over the other's."""
    from inertial_gym.evaluation import markdown_table

    names = list(results)
    headers = ["env"]
    for name in names:
        headers += [f"{name}: overhead (µs/step)", f"{name}: / {REFERENCE}"]
    if len(names) == 2:
        headers.append(f"{names[0]} / {names[1]}")
    headers.append("physics (µs/step)")
    rows = []
    for env_id in [REFERENCE, *env_ids]:
        row = [env_id.removeprefix("inertial_gym/")]
        for name in names:
            rounds = results[name]
            ours = _median(rounds, env_id, 0)
            reference = statistics.median(r[env_id][0] / r[REFERENCE][0] for r in rounds)
            row += [f"{ours:.1f}", f"{reference:.2f}"]
        if len(names) == 2:
            a, b = (_median(results[n], env_id, 0) for n in names)
            row.append(f"{a / b:.2f}")
        row.append(f"{_median(results[names[0]], env_id, 1):.1f}")
        rows.append(row)
    return markdown_table(headers, rows)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = common.script_parser(__doc__)
    common.add_env_argument(
        parser,
        ALL_ENV_IDS,
        "all",
        allow_all=True,
        nargs="+",
        what="the envs ('all': the latest version of each; Hopper-v5 is always measured)",
    )
    parser.add_argument("--steps", type=int, default=3000, help="steps per env (default: 3000)")
    parser.add_argument("--rounds", type=int, default=3, help="rounds per tree (default: 3)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the actions (default: 0)")
    parser.add_argument("--against", metavar="REV", help="also measure git revision REV")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.steps < 1 or args.rounds < 1:
        parser.error("--steps and --rounds must be at least 1")
    if args.env == "all" or "all" in args.env:
        args.env = list(ENV_IDS)
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    if args.child:
        trees.print_figures(measure(args.env, args.steps, args.seed))
        return
    argv = ["--steps", str(args.steps), "--seed", str(args.seed), "--env", *args.env]
    with trees.trees(args.against) as sites:
        results = trees.measure_rounds(__file__, argv, sites, args.rounds)
    print(
        f"median of {args.rounds} rounds, {args.steps} steps per env per round; "
        f"{os.cpu_count()} CPUs, mujoco {mujoco.__version__}, gymnasium {gym.__version__}\n"
    )
    print(report(results, args.env))
    print(
        "\noverhead = step time - time inside mj_step (and mj_rnePostConstraint), random actions,"
        "\nresets included. Compare the ratios: the machine is shared and noisy."
    )


if __name__ == "__main__":
    main()
