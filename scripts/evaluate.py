"""`inertial-gym evaluate` as a script: `python scripts/evaluate.py --help` says what it does
(inertial_gym.cli.evaluate)."""

import common  # noqa: F401 (first: it picks MUJOCO_GL and checks EGL)

from inertial_gym.cli.evaluate import main

if __name__ == "__main__":
    main()
