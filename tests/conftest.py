import os

# Offscreen rendering everywhere the tests run (CI has no display): Mesa's EGL.
os.environ.setdefault("MUJOCO_GL", "egl")
