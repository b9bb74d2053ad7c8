"""`inertial-gym train` as a script: `python scripts/train.py --help` says what it does
(inertial_gym.cli.train)."""

import common  # noqa: F401 (first: it picks MUJOCO_GL and checks EGL)

from inertial_gym.cli.train import default_out, main, overrides, parse_args

__all__ = ["default_out", "main", "overrides", "parse_args"]  # what tests/ call in-process

if __name__ == "__main__":
    main()
