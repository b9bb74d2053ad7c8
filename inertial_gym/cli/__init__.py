"""The `inertial-gym` command (`inertial-gym COMMAND --help` for each): each command is a module
here whose `main(argv, prog)` parses its arguments; scripts/NAME.py runs the same `main`.

The command's module is imported after `common.prepare_mujoco`, since MuJoCo reads MUJOCO_GL
once, on its first import.
"""

from __future__ import annotations

import argparse
import importlib

from inertial_gym.cli.common import prepare_mujoco

# command: (its module here, and scripts/MODULE.py; what it does)
COMMANDS = {
    "run": ("run_baseline", "run a policy (the baseline by default): metrics tables, an mp4"),
    "train": ("train", "train an SB3 policy, plain or residual on the baseline"),
    "evaluate": ("evaluate", "the baseline against trained policies on the same episodes"),
    "video": ("render_video", "render one episode of a policy to an mp4"),
}


def parser() -> argparse.ArgumentParser:
    """The top-level parser: a command, and the arguments it leaves to the command."""
    top = argparse.ArgumentParser(
        prog="inertial-gym",
        description="MuJoCo Gymnasium envs of the vehicles of Jaulin's 'Mobile robotics: "
        "Inertial', with the book's controllers as baselines.",
        epilog="inertial-gym COMMAND --help: the command's arguments "
        "(the same as python scripts/MODULE.py's).",
    )
    commands = top.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        commands.add_parser(name, help=f"{help_text} (scripts/{module}.py)", add_help=False)
    return top


def main(argv: list[str] | None = None) -> None:
    """`inertial-gym COMMAND ARGS`: the command's `main` on ARGS (default: the command line's)."""
    args, rest = parser().parse_known_args(argv)
    prepare_mujoco()
    module = importlib.import_module(f"inertial_gym.cli.{COMMANDS[args.command][0]}")
    module.main(rest, prog=f"inertial-gym {args.command}")  # what it returns is for Python callers
