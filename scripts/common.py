"""What every script here imports first (`import common`; run as `python scripts/NAME.py`, this
folder is on sys.path): on a machine without a display it selects MuJoCo's EGL backend (MuJoCo
reads MUJOCO_GL once, on its first import), and it turns a missing EGL into one line saying what
to install instead of a traceback. What the scripts do lives in the package: policies in
`inertial_gym.policies`, episodes and tables in `inertial_gym.evaluation`, the policy-vs-baseline
comparison in `inertial_gym.comparison` (its figures in `inertial_gym.plots`), training in
`inertial_gym.training`, rendering and videos in `inertial_gym.rendering`.
"""

from __future__ import annotations

import argparse
import os
import sys

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

from inertial_gym.rendering import rendering_error

try:  # importing MuJoCo loads the MUJOCO_GL backend's libraries: a missing libEGL fails here
    import mujoco  # noqa: F401
except (AttributeError, OSError, RuntimeError) as import_error:
    sys.exit(
        rendering_error("MuJoCo could not load its OpenGL library", import_error, on_import=True)
    )


def script_parser(doc: str) -> argparse.ArgumentParser:
    """An argument parser whose --help shows the script's docstring as written."""
    return argparse.ArgumentParser(
        description=doc, formatter_class=argparse.RawDescriptionHelpFormatter
    )


def add_timing_arguments(
    parser: argparse.ArgumentParser, seconds: float, repeats: int, what: str
) -> None:
    """--seconds and --repeats of a benchmark: `what` says what the seconds are spent on."""
    parser.add_argument(
        "--seconds",
        type=float,
        default=seconds,
        help=f"{what}, all repeats together (s; default: {seconds:g})",
    )
    parser.add_argument(
        "--repeats", type=int, default=repeats, help=f"interleaved runs (default: {repeats})"
    )
