"""What every script here imports first (`import common`; run as `python scripts/NAME.py`, this
folder is on sys.path): `inertial_gym.cli.common.prepare_mujoco` selects MuJoCo's EGL backend on a
machine without a display and turns a missing EGL into one line saying what to install instead
of a traceback; the argument helpers are the package's. What the scripts do lives in the
package: the commands of `inertial-gym` in `inertial_gym.cli`, policies in
`inertial_gym.policies`, episodes and tables in `inertial_gym.evaluation`, the policy-vs-baseline
comparison in `inertial_gym.comparison` (its figures in `inertial_gym.plots`), training in
`inertial_gym.training`, rendering and videos in `inertial_gym.rendering`.
"""

from __future__ import annotations

from inertial_gym.cli.common import (
    add_env_argument,
    add_timing_arguments,
    prepare_mujoco,
    script_parser,
)

prepare_mujoco()

__all__ = ["add_env_argument", "add_timing_arguments", "script_parser"]
