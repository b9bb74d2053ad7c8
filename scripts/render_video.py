"""`inertial-gym video` as a script: `python scripts/render_video.py --help` says what it does
(inertial_gym.cli.render_video)."""

import common  # noqa: F401 (first: it picks MUJOCO_GL and checks EGL)

from inertial_gym.cli.render_video import main

if __name__ == "__main__":
    main()
