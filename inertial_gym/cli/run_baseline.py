"""Run a policy headless on inertial_gym envs and print per-episode metrics and a summary.

    inertial-gym run                                    # quadrotor baseline, 5 episodes, video
    inertial-gym run --env all --episodes 10 --no-video
    inertial-gym run --scenario book --policy runs/ppo.zip --video out/{env}_ppo.mp4
    inertial-gym run --env all --episodes 1000 --batched --summary-only

(`python scripts/run_baseline.py` takes the same arguments.) The first episode of each env is
also rendered to an mp4 (the first `--video-seconds` of it). `--batched` runs all the episodes of
an env at once, one world each in its native batched env (the same seeds give the same episodes
as one by one), and renders no video.
"""

from __future__ import annotations

import argparse
import sys
import time

import gymnasium as gym
from tqdm import tqdm

from inertial_gym.cli.common import add_env_argument, script_parser
from inertial_gym.envs import ALL_ENV_IDS, DEFAULT_ENV_ID, ENV_IDS
from inertial_gym.evaluation import (
    env_ids,
    episodes_table,
    make_env,
    run_episode,
    run_episodes_batched,
    summary_table,
)
from inertial_gym.policies import Policy, env_name, load_policy, policy_label
from inertial_gym.rendering import VideoRecorder

DEFAULT_ENV = DEFAULT_ENV_ID
DEFAULT_VIDEO = "out/{env}_{policy}.mp4"
DEFAULT_VIDEO_FPS = 25


def parse_args(argv: list[str] | None = None, prog: str | None = None) -> argparse.Namespace:
    parser = script_parser(__doc__, prog)
    add_env_argument(parser, ALL_ENV_IDS, DEFAULT_ENV, allow_all=True)
    parser.add_argument("--episodes", type=int, default=5, help="episodes per env (default: 5)")
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of the first episode, +1 for each next one (default: 0)",
    )
    parser.add_argument(
        "--scenario", help="the env's scenario, e.g. book (default: the env's default one)"
    )
    parser.add_argument(
        "--policy",
        default="baseline",
        metavar="baseline|zero|PATH.zip",
        help="the env's baseline controller (default), zero actions, or an SB3 model zip",
    )
    video = parser.add_mutually_exclusive_group()
    video.add_argument(
        "--video",
        default=DEFAULT_VIDEO,
        help="mp4 of the first episode; {env} and {policy} are replaced (default: %(default)s)",
    )
    video.add_argument("--no-video", action="store_true", help="render nothing")
    parser.add_argument(
        "--batched",
        action="store_true",
        help="every episode at once in the native batched env (no video)",
    )
    parser.add_argument(
        "--summary-only", action="store_true", help="print the summary, not every episode"
    )
    parser.add_argument(
        "--video-seconds",
        type=float,
        default=5.0,
        help="length of the video, simulated s (default: 5)",
    )
    parser.add_argument(
        "--video-fps",
        type=float,
        help=f"frames per second (default: {DEFAULT_VIDEO_FPS}, or the env's rate if lower)",
    )
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    if args.batched:
        args.no_video = True
    if args.env == "all" and len(ENV_IDS) > 1 and not args.no_video and "{env}" not in args.video:
        parser.error("--video needs {env} in its path when several envs run")
    return args


def run(args: argparse.Namespace) -> list[dict]:
    """Run every episode and return their metrics; print where each video went."""
    ids = env_ids(args.env)
    results = []
    with tqdm(total=len(ids) * args.episodes, desc="episodes", unit="ep", disable=None) as bar:
        for env_id in ids:
            try:
                env = make_env(env_id, render=not args.no_video, scenario=args.scenario)
                policy = load_policy(env, args.policy)
            except (ValueError, ImportError) as error:
                sys.exit(f"error: {error}")
            if args.batched:
                seeds = range(args.seed, args.seed + args.episodes)
                start = time.perf_counter()
                results += run_episodes_batched(env_id, policy, seeds, scenario=args.scenario)
                elapsed = time.perf_counter() - start
                steps = sum(r["steps"] for r in results[-args.episodes :])
                tqdm.write(
                    f"{env_id}: {args.episodes} episodes at once, {steps:,d} steps in "
                    f"{elapsed:.1f} s ({steps / elapsed:,.0f} steps/s, policy included)"
                )
                bar.update(args.episodes)
                env.close()
                continue
            for i in range(args.episodes):
                seed = args.seed + i
                if i == 0 and not args.no_video:
                    results.append(record_episode(env, policy, seed, args))
                else:
                    results.append(run_episode(env, policy, seed))
                bar.update()
            env.close()
    return results


def record_episode(env: gym.Env, policy: Policy, seed: int, args: argparse.Namespace) -> dict:
    """`run_episode` while rendering its first `--video-seconds` to the `--video` path."""
    path = args.video.format(env=env_name(env.spec.id), policy=policy_label(args.policy))
    fps = args.video_fps or min(DEFAULT_VIDEO_FPS, env.metadata["render_fps"])
    with VideoRecorder(env, path, fps, args.video_seconds) as video:
        result = run_episode(env, policy, seed, recorder=video)
    tqdm.write(f"video: {path} ({video.frames} frames, {video.duration_s:.2f} s at {fps:g} fps)")
    return result


def main(argv: list[str] | None = None, prog: str | None = None) -> None:
    """`inertial-gym run`: `argv` (default: the command line's) parsed as `prog`."""
    args = parse_args(argv, prog)
    results = run(args)
    scenario = args.scenario or "default"
    if not args.summary_only:
        print(f"\n## Episodes (policy {args.policy}, scenario {scenario})\n")
        print(episodes_table(results))
    episodes = f"{args.episodes} episode{'' if args.episodes == 1 else 's'}"
    print(f"\n## Summary (mean ± std over {episodes} per env)\n")
    print(summary_table(results))
