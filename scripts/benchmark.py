"""Time each env against its raw MuJoCo physics and its baseline controller.

    python scripts/benchmark.py                          # every env, about 5 s each
    python scripts/benchmark.py --env inertial_gym/Quadrotor-v2 --seconds 5 --repeats 10
    python scripts/benchmark.py --against 9058036        # that revision's tree too, in one run

Per env: steps/s of the `gym.make` env (wrappers and TimeLimit included, resets counted) and of
the unwrapped env, both on random actions; steps/s of `frame_skip` raw `mujoco.mj_step` calls on
a copy of the env's model with its own MjData; their ratios; the Python cost of a step beyond the
physics; and the baseline's cost per `predict` call (one observation) and per observation in a
batch. Every figure is the best of `--repeats` interleaved runs, since a shared machine is noisy.
`--against REV` measures the tree of git revision REV too, each round one run of each tree in its
own process (`trees`), and prints both side by side.
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import trees  # before inertial_gym: the other tree's process imports its own

trees.use_requested_site()
import common  # noqa: E402  (first of the project: it picks MUJOCO_GL and checks EGL)
import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from inertial_gym.envs import ALL_ENV_IDS  # noqa: E402
from inertial_gym.evaluation import env_ids, make_env, markdown_table  # noqa: E402
from inertial_gym.policies import Policy, load_policy  # noqa: E402

Block = Callable[[], int]
"""Runs a short block of work and returns how many items (steps, observations) it did."""


def env_block(env: gym.Env, actions: np.ndarray, max_steps: int, block: int = 50) -> Block:
    """Steps `env` on the pre-drawn `actions`, resetting on termination, truncation or max_steps.

    The unwrapped env never truncates, so the reset after `max_steps` keeps both envs' episodes
    (and their share of reset time) alike.
    """
    env.reset(seed=0)
    i = since_reset = 0

    def run() -> int:
        nonlocal i, since_reset
        for _ in range(block):
            _, _, terminated, truncated, _ = env.step(actions[i % len(actions)])
            i += 1
            since_reset += 1
            if terminated or truncated or since_reset == max_steps:
                env.reset()
                since_reset = 0
        return block

    return run


def raw_block(env: gym.Env, rng: np.random.Generator, block: int = 50) -> Block:
    """`frame_skip` × `mj_step` per env step on a copy of the env's model and a fresh MjData.

    Each block starts again from the env's reset state with random controls in the actuators'
    ranges, so the vehicle flies (rather than lying on the floor) as in the env's episodes.
    """
    unwrapped = env.unwrapped
    model = copy.copy(unwrapped.model)
    data = mujoco.MjData(model)
    unwrapped.reset(seed=0)
    qpos, qvel = unwrapped.data.qpos.copy(), unwrapped.data.qvel.copy()
    low, high = model.actuator_ctrlrange.T
    frame_skip = unwrapped.frame_skip

    def run() -> int:
        mujoco.mj_resetData(model, data)
        data.qpos[:], data.qvel[:] = qpos, qvel
        data.ctrl[:] = rng.uniform(low, high)
        for _ in range(block):
            mujoco.mj_step(model, data, nstep=frame_skip)
        return block

    return run


def policy_block(policy: Policy, observations: np.ndarray, batched: bool, calls: int) -> Block:
    """`predict` on one observation at a time, or on the whole (n, obs_dim) batch per call."""

    def run() -> int:
        if batched:
            for _ in range(calls):
                policy.predict(observations, deterministic=True)
            return calls * len(observations)
        for k in range(calls):
            policy.predict(observations[k % len(observations)], deterministic=True)
        return calls

    return run


def best_rates(blocks: dict[str, Block], seconds: float, repeats: int) -> dict[str, float]:
    """Items per second of each block: the best of `repeats` runs of seconds / repeats each.

    The repeats are interleaved (every block once, then again) so that a slow spell of the
    machine hits every figure alike.
    """
    best = dict.fromkeys(blocks, 0.0)
    for _ in range(repeats):
        for name, block in blocks.items():
            block()  # warm-up: caches, lazy allocations
            items, start = 0, time.perf_counter()
            while (elapsed := time.perf_counter() - start) < seconds / repeats:
                items += block()
            best[name] = max(best[name], items / elapsed)
    return best


def observations(env: gym.Env, actions: np.ndarray) -> np.ndarray:
    """Observations met while stepping `env` on `actions` (one per action), for the policies."""
    obs, _ = env.reset(seed=1)
    seen = []
    for action in actions:
        seen.append(obs)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            obs, _ = env.reset()
    return np.array(seen)


def figures(env_id: str, seconds: float, repeats: int, batch: int, seed: int) -> dict[str, float]:
    """The rates (items/s) of `env_id`'s blocks: "make", "unwrapped", "raw" and, with a
    baseline, "call" and "batch"."""
    env, bare, scratch = make_env(env_id), make_env(env_id).unwrapped, make_env(env_id)
    rng = np.random.default_rng(seed)
    space = env.action_space
    actions = rng.uniform(space.low, space.high, (10_000, *space.shape)).astype(space.dtype)
    max_steps = env.spec.max_episode_steps
    blocks = {
        "make": env_block(env, actions, max_steps),
        "unwrapped": env_block(bare, actions, max_steps),
        "raw": raw_block(scratch, rng),
    }
    try:
        policy = load_policy(env, "baseline")
    except ValueError:  # a vehicle without a baseline yet
        policy = None
    else:
        obs = observations(scratch, actions[:batch])
        blocks["call"] = policy_block(policy, obs, batched=False, calls=100)
        blocks["batch"] = policy_block(policy, obs, batched=True, calls=4)
    rate = best_rates(blocks, seconds, repeats)
    for e in (env, bare, scratch):
        e.close()
    return rate


def row(env_id: str, rate: dict[str, float]) -> list[str]:
    """One table row (`HEADERS`) of `figures`."""
    us = {name: 1e6 / r for name, r in rate.items()}
    policy = "call" in rate
    return [
        env_id,
        f"{rate['make']:,.0f}",
        f"{rate['unwrapped']:,.0f}",
        f"{rate['raw']:,.0f}",
        f"{rate['make'] / rate['raw']:.2f}",
        f"{rate['unwrapped'] / rate['raw']:.2f}",
        f"{us['make'] - us['raw']:.1f}",
        f"{us['unwrapped'] - us['raw']:.1f}",
        f"{us['call']:.1f}" if policy else "n/a",
        f"{us['batch']:.2f}" if policy else "n/a",
    ]


HEADERS = [
    "env",
    "gym.make (steps/s)",
    "unwrapped (steps/s)",
    "raw mj_step (steps/s)",
    "make/raw",
    "unwrapped/raw",
    "overhead make (µs/step)",
    "overhead unwrapped (µs/step)",
    "baseline (µs/call)",
    "baseline batched (µs/obs)",
]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = common.script_parser(__doc__)
    common.add_env_argument(parser, ALL_ENV_IDS, "all", allow_all=True)
    common.add_timing_arguments(parser, 1.0, 5, "time per figure per env (the best run kept)")
    parser.add_argument(
        "--batch", type=int, default=256, help="observations per batched call (default: 256)"
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of the random actions (default: 0)"
    )
    parser.add_argument(
        "--against", metavar="REV", help="also measure git revision REV, round by round"
    )
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.seconds <= 0 or args.repeats < 1 or args.batch < 1:
        parser.error("--seconds must be positive, --repeats and --batch at least 1")
    return args


def compared(results: dict[str, list[dict]], ids: list[str]) -> tuple[list[str], list[list]]:
    """The two trees side by side (`--against`): the best of each tree's rounds."""
    (this, that), table = list(results), []
    for env_id in ids:
        best = {t: {k: max(r[env_id][k] for r in results[t]) for k in results[t][0][env_id]}
                for t in (this, that)}  # fmt: skip
        a, b = best[this], best[that]
        cells = [env_id, f"{a['make']:,.0f}", f"{b['make']:,.0f}", f"{a['make'] / b['make']:.2f}"]
        for t in (a, b):
            cells.append(f"{1e6 / t['make'] - 1e6 / t['raw']:.1f}")
        for t in (a, b):
            cells.append(f"{1e6 / t['call']:.1f}" if "call" in t else "n/a")
        table.append(cells)
    headers = ["env", f"{this}: steps/s", f"{that}: steps/s", f"{this} / {that}"]
    headers += [f"{t}: overhead make (µs/step)" for t in (this, that)]
    headers += [f"{t}: baseline (µs/call)" for t in (this, that)]
    return headers, table


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    ids = env_ids(args.env)
    if args.child:
        found = {e: figures(e, args.seconds, args.repeats, args.batch, args.seed) for e in ids}
        trees.print_figures(found)
        return
    versions = f"mujoco {mujoco.__version__}, gymnasium {gym.__version__}, numpy {np.__version__}"
    per_run = args.seconds / args.repeats
    print(f"best of {args.repeats} interleaved runs of {per_run:.2g} s per figure")
    print(f"{os.cpu_count()} CPUs; {versions}\n")
    if args.against:  # each round one run of each tree, in its own process
        child = ["--env", args.env, "--batch", str(args.batch), "--seed", str(args.seed)]
        child += ["--repeats", "1", "--seconds", str(per_run)]
        with trees.trees(args.against) as sites:
            results = trees.measure_rounds(__file__, child, sites, args.repeats)
        print(markdown_table(*compared(results, ids)))
        print("\nsteps/s of the gym.make env; overhead = its step time - frame_skip x mj_step.")
        return
    rows = [row(e, figures(e, args.seconds, args.repeats, args.batch, args.seed)) for e in ids]
    print(markdown_table(HEADERS, rows))
    print(
        "\noverhead = env step time - frame_skip x mj_step time. The machine is shared and noisy:"
        "\nabsolute rates vary from run to run; compare the ratios and the overheads."
    )


if __name__ == "__main__":
    main()
