"""The Python overhead of each env's step over its own physics, against Gymnasium's Hopper-v5.

    python scripts/benchmark_overhead.py                          # every latest env, 3 rounds
    python scripts/benchmark_overhead.py --against dca78a5        # this tree and that one

Per env: the time of `env.step` on the unwrapped env (random actions, resets included, as
an RL run's early episodes end) less the time spent inside MuJoCo's stepping functions during
those steps (`mujoco.mj_step`, and `mj_rnePostConstraint`, which Gymnasium's own envs call),
timed from inside by wrapping them: the physics subtracted is exactly the env's own, its
model, states and controls. Hopper-v5 is measured the same way in the same process, taking
turns with each env (`--block` steps each), and every env's figure is also given as a multiple
of the overhead Hopper-v5 had alongside it (the issue's goal: at most 1): a slow spell of the
shared machine then weighs on both, where one measured after the other could meet a different
one. Hopper-v5's own row is its turns with itself.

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


class _Stepper:
    """One unwrapped env stepped on uniform random actions, resetting where an episode ends,
    a block of steps at a time; `run` gives the block's (seconds in all, seconds inside
    MuJoCo's stepping functions)."""

    def __init__(self, env_id: str, steps: int, seed: int) -> None:
        self.env = gym.make(env_id).unwrapped
        self.env.reset(seed=seed)
        space = self.env.action_space
        actions = np.random.default_rng(seed).uniform(space.low, space.high, (steps, *space.shape))
        self.actions, self.next = actions.astype(space.dtype), 0
        for action in self.actions[:50]:  # warm-up: caches, lazy allocations
            if any(self.env.step(action)[2:4]):
                self.env.reset()

    def run(self, n: int) -> tuple[float, float]:
        env, actions = self.env, self.actions[self.next : self.next + n]
        self.next += len(actions)
        _inside[0] = 0.0
        start = time.perf_counter()
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        return time.perf_counter() - start, _inside[0]


def overhead(env_id: str, steps: int, seed: int, block: int) -> list[float]:
    """[µs per step outside MuJoCo's stepping functions, µs per step inside them, Hopper-v5's
    µs per step outside them alongside] of the unwrapped `env_id` on `steps` uniform random
    actions, resetting where an episode ends, and of Hopper-v5 on as many: the two take
    turns, `block` steps each, so that a slow spell of the machine hits both alike."""
    ours, reference = _Stepper(env_id, steps, seed), _Stepper(REFERENCE, steps, seed)
    figures = np.zeros(3)  # seconds: ours outside, ours inside, the reference's outside
    for _ in range(0, steps, block):
        total, inside = ours.run(block)
        figures[:2] += total - inside, inside
        total, inside = reference.run(block)
        figures[2] += total - inside
    ours.env.close()
    reference.env.close()
    return (1e6 * figures / steps).tolist()


def measure(env_ids: list[str], steps: int, seed: int, block: int) -> dict[str, list[float]]:
    """{env id: `overhead`} of Hopper-v5 (alongside itself) and `env_ids`, in this process."""
    mujoco.mj_step = _timed(mujoco.mj_step)
    mujoco.mj_rnePostConstraint = _timed(mujoco.mj_rnePostConstraint)
    return {env_id: overhead(env_id, steps, seed, block) for env_id in [REFERENCE, *env_ids]}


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
            reference = statistics.median(r[env_id][0] / r[env_id][2] for r in rounds)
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
    parser.add_argument(
        "--block", type=int, default=250, help="steps per turn of each env (default: 250)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the actions (default: 0)")
    parser.add_argument("--against", metavar="REV", help="also measure git revision REV")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if min(args.steps, args.rounds, args.block) < 1:
        parser.error("--steps, --rounds and --block must be at least 1")
    if args.env == "all" or "all" in args.env:
        args.env = list(ENV_IDS)
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    if args.child:
        trees.print_figures(measure(args.env, args.steps, args.seed, args.block))
        return
    argv = ["--steps", str(args.steps), "--block", str(args.block), "--seed", str(args.seed)]
    argv += ["--env", *args.env]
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
