"""Offscreen rendering: EGL checks with a one-line diagnosis, mp4 recording (one episode, or
several policies' episodes side by side), matplotlib.

MuJoCo reads MUJOCO_GL once, on its first import: set it (``MUJOCO_GL=egl`` on a machine
without a display) before importing anything that imports mujoco. `scripts/common.py` does so
for the scripts.
"""

from __future__ import annotations

import math
import os
import sys
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import imageio.v2 as imageio
import mujoco
from tqdm import tqdm

EGL_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri"


def rendering_error(problem: str, error: BaseException, *, on_import: bool = False) -> str:
    """One line saying why MuJoCo cannot render offscreen and what to install or set instead.

    `on_import`: MuJoCo itself failed to import, which MUJOCO_GL=disable avoids for scripts
    that render nothing.
    """
    backend = os.environ.get("MUJOCO_GL") or "glfw"
    cause = str(error).strip().split("\n")[0].split(". ")[0] or type(error).__name__
    install = f"the Debian packages {EGL_PACKAGES} (apt-get install {EGL_PACKAGES})"
    no_rendering = ", or disable to render nothing" if on_import else ""
    if backend == "egl":
        return (
            f"error: offscreen rendering needs EGL: {problem} ({cause}); "
            f"install {install}, or set MUJOCO_GL=osmesa or glfw{no_rendering}"
        )
    return (
        f"error: offscreen rendering failed with MUJOCO_GL={backend}: {problem} ({cause}); "
        f"set MUJOCO_GL=egl, which needs {install}{no_rendering}"
    )


def check_rendering() -> None:
    """Exit with one line if MuJoCo cannot open an offscreen OpenGL context (e.g. no EGL driver).

    A failed context inside Gymnasium's renderer also prints noise from its destructor, so this
    probes with a bare context first.
    """

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # glfw warns before it fails; the exit line says why
            context = mujoco.GLContext(16, 16)
            context.make_current()
            empty = mujoco.MjModel.from_xml_string("<mujoco/>")
            mujoco.MjrContext(empty, mujoco.mjtFontScale.mjFONTSCALE_100).free()
            context.free()
    except Exception as error:  # each backend fails its own way: ImportError, RuntimeError, ...
        sys.exit(rendering_error("no OpenGL context could be created", error))


def check_video_size(width: int, height: int) -> None:
    """H.264 in yuv420p (the format every player reads) needs even, positive sizes."""
    if width <= 0 or height <= 0 or width % 2 or height % 2:
        raise ValueError(f"video width and height must be even and positive, got {width}x{height}")


def mp4_writer(path: Path, fps: float) -> Any:
    """imageio's writer of an mp4 at `path` (H.264, yuv420p; its folder is created). Frames must
    have even sizes (`check_video_size`): macro_block_size=2, so imageio never rescales them."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    return imageio.get_writer(
        path,
        format="FFMPEG",
        fps=fps,
        codec="libx264",
        pixelformat="yuv420p",
        macro_block_size=2,
        ffmpeg_log_level="error",
    )


def frame_due(time_s: float, frames: int, fps: float, dt: float) -> bool:
    """Whether the next frame of a video at `fps` (frame k shows k / fps s after the reset; the
    video has `frames` so far) is due at `time_s`: the nearest state, of steps `dt` apart."""
    return time_s + dt / 2 >= frames / fps


class VideoRecorder:
    """Renders an env while an episode runs and writes the frames to an mp4 (H.264, yuv420p).

    Frame k shows the state nearest to k / fps seconds after the reset; `fps` defaults to the
    env's `render_fps` (one frame a step) and may be lower (steps are skipped), not higher.
    With `seconds`, frames stop after that much simulated time; the episode may go on.
    Exits with one line if MuJoCo cannot render offscreen. Use as a context manager.
    """

    def __init__(
        self,
        env: gym.Env,
        path: Path,
        fps: float | None = None,
        seconds: float | None = None,
        progress: bool = True,
    ) -> None:
        render_fps = env.metadata["render_fps"]
        self.fps = fps or render_fps
        if not 0 < self.fps <= render_fps:
            raise ValueError(f"fps must be in (0, {render_fps}] for {env.spec.id}, got {fps}")
        self.width, self.height = env.unwrapped.width, env.unwrapped.height
        check_video_size(self.width, self.height)
        check_rendering()
        self.env, self.path, self.frames = env, Path(path), 0
        self._dt = env.unwrapped.dt
        episode_s = env.spec.max_episode_steps * self._dt
        self._max_frames = math.ceil(min(seconds or episode_s, episode_s) * self.fps - 1e-9)
        self._writer = mp4_writer(self.path, self.fps)
        self._bar = tqdm(
            total=self._max_frames,
            desc="frames",
            unit="frame",
            leave=False,
            disable=None if progress else True,  # None: only on a terminal
        )

    def capture(self, time_s: float) -> None:
        """Render the current state if a frame is due at `time_s` seconds after the reset."""
        due = frame_due(time_s, self.frames, self.fps, self._dt)
        if self.frames >= self._max_frames or not due:
            return
        frame = self.env.render()
        if frame.shape != (self.height, self.width, 3):
            raise RuntimeError(f"the env rendered {frame.shape}, not {self.height, self.width}")
        self._writer.append_data(frame)
        self.frames += 1
        self._bar.update()

    @property
    def duration_s(self) -> float:
        """Length of the video written so far, s."""
        return self.frames / self.fps

    def close(self) -> None:
        self._bar.close()
        self._writer.close()

    def __enter__(self) -> VideoRecorder:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend (files only: no display is needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
