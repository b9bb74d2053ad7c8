"""Render one episode of a policy offscreen to an mp4 (H.264, yuv420p: plays everywhere).

    inertial-gym video                                              # quadrotor baseline
    inertial-gym video --scenario book --seconds 10 --camera free --out out/book.mp4
    inertial-gym video --policy runs/ppo.zip --fps 25 --width 1280 --height 720

(`python scripts/render_video.py` takes the same arguments.) Without a display it renders with
EGL (MUJOCO_GL=egl); set MUJOCO_GL to choose another backend.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from inertial_gym.cli.common import add_env_argument, script_parser
from inertial_gym.envs import ALL_ENV_IDS, DEFAULT_ENV_ID
from inertial_gym.evaluation import make_env, run_episode
from inertial_gym.policies import env_name, load_policy, policy_label
from inertial_gym.rendering import VideoRecorder, check_video_size

DEFAULT_ENV = DEFAULT_ENV_ID


def parse_args(argv: list[str] | None = None, prog: str | None = None) -> argparse.Namespace:
    parser = script_parser(__doc__, prog)
    add_env_argument(parser, ALL_ENV_IDS, DEFAULT_ENV)
    parser.add_argument(
        "--policy",
        default="baseline",
        metavar="baseline|zero|PATH.zip",
        help="the env's baseline controller (default), zero actions, or an SB3 model zip",
    )
    parser.add_argument(
        "--scenario", help="the env's scenario, e.g. book (default: the env's default one)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the episode (default: 0)")
    parser.add_argument(
        "--camera",
        default="track",
        help="a camera of the model ('track' follows the vehicle) or 'free' (default: %(default)s)",
    )
    parser.add_argument(
        "--width", type=int, default=640, help="frame width, even (px; default: 640)"
    )
    parser.add_argument(
        "--height", type=int, default=480, help="frame height, even (px; default: 480)"
    )
    parser.add_argument(
        "--fps", type=float, help="frames per second (default: the env's render_fps; lower skips)"
    )
    parser.add_argument(
        "--seconds", type=float, help="stop the episode after this many simulated s"
    )
    parser.add_argument("--out", type=Path, help="mp4 path (default: out/ENV_POLICY.mp4)")
    args = parser.parse_args(argv)
    try:
        check_video_size(args.width, args.height)
    except ValueError as error:
        parser.error(str(error))
    if args.seconds is not None and args.seconds <= 0:
        parser.error("--seconds must be positive")
    if args.out is None:
        args.out = Path("out") / f"{env_name(args.env)}_{policy_label(args.policy)}.mp4"
    return args


def main(argv: list[str] | None = None, prog: str | None = None) -> None:
    """`inertial-gym video`: `argv` (default: the command line's) parsed as `prog`."""
    args = parse_args(argv, prog)
    camera = None if args.camera == "free" else args.camera
    try:
        env = make_env(
            args.env,
            render=True,
            scenario=args.scenario,
            camera_name=camera,
            width=args.width,
            height=args.height,
        )
        policy = load_policy(env, args.policy)
        video = VideoRecorder(env, args.out, args.fps, args.seconds)
    except (ValueError, ImportError) as error:
        sys.exit(f"error: {error}")
    with video:
        result = run_episode(env, policy, args.seed, max_seconds=args.seconds, recorder=video)
    env.close()
    print(
        f"wrote {video.path}: {video.frames} frames, {video.duration_s:.2f} s at {video.fps:g} fps"
        f" ({args.width}x{args.height}, camera {args.camera}); episode: {result['end']} after"
        f" {result['seconds']:.2f} s, final position error {result['final_position_error_m']:.3g} m"
    )
