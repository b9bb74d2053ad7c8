"""`inertial-gym run` as a script: `python scripts/run_baseline.py --help` says what it does
(inertial_gym.cli.run_baseline)."""

import common  # noqa: F401 (first: it picks MUJOCO_GL and checks EGL)

from inertial_gym.cli.run_baseline import main

if __name__ == "__main__":
    main()
