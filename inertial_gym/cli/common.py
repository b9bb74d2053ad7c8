"""What every command does first, and the argument helpers the commands and scripts share.

MuJoCo reads MUJOCO_GL once, on its first import, so `prepare_mujoco` runs before anything that
imports mujoco: the `inertial-gym` command calls it before it imports the command's module, and
`scripts/common.py` when a script imports it.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence


def prepare_mujoco() -> None:
    """Select MuJoCo's EGL backend on a machine without a display, unless MUJOCO_GL says
    otherwise, and exit with one line saying what to install if MuJoCo cannot load its OpenGL
    library (importing it loads the backend's)."""
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"
    from inertial_gym.rendering import rendering_error  # after MUJOCO_GL: it imports mujoco

    try:
        import mujoco  # noqa: F401
    except (AttributeError, OSError, RuntimeError) as import_error:
        problem = "MuJoCo could not load its OpenGL library"
        sys.exit(rendering_error(problem, import_error, on_import=True))


def command_line(script: str, argv: list[str] | None, prog: str | None) -> str:
    """How a command was run, for the files it writes: `prog` (default: ``python
    scripts/SCRIPT``) and its arguments, `argv` (default: the process's)."""
    return " ".join([prog or f"python scripts/{script}", *(sys.argv[1:] if argv is None else argv)])


def script_parser(doc: str, prog: str | None = None) -> argparse.ArgumentParser:
    """An argument parser whose --help shows the command's docstring as written; `prog`: its
    name in the usage line (default: the script's file name)."""
    return argparse.ArgumentParser(
        prog=prog, description=doc, formatter_class=argparse.RawDescriptionHelpFormatter
    )


def add_env_argument(
    parser: argparse.ArgumentParser,
    ids: Sequence[str],
    default: str | list[str],
    *,
    allow_all: bool = False,
    nargs: str | None = None,
    what: str = "the env",
) -> None:
    """--env, one of `ids` (or "all" where `allow_all`), listed once in its help: argparse would
    list the choices in the usage line and again in the help."""
    choices = [*ids, "all"] if allow_all else list(ids)
    shown = default if isinstance(default, str) else " ".join(default)
    parser.add_argument(
        "--env",
        default=default,
        choices=choices,
        nargs=nargs,
        metavar="ID",
        help=f"{what} (default: {shown}), one of: {', '.join(choices)}",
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
