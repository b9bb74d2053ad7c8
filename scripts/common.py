"""Helpers shared by the scripts of this folder: policies, episodes, videos, tables, rendering.

The scripts import it as `common` (run as `python scripts/NAME.py`, their folder is on sys.path).
Import it before anything that imports mujoco: on a machine without a display it selects
MuJoCo's EGL backend (MuJoCo reads MUJOCO_GL once, on its first import), and it turns a missing
EGL into one line saying what to install instead of a traceback.
"""

from __future__ import annotations

import json
import math
import os
import pickle
import sys
import warnings
import zipfile
from collections import Counter
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Protocol

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

import gymnasium as gym
import imageio.v2 as imageio
import numpy as np
from tqdm import tqdm

EGL_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri"
SB3_ALGORITHMS = ("PPO", "SAC", "TD3", "A2C", "DDPG")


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


try:  # importing MuJoCo loads the MUJOCO_GL backend's libraries: a missing libEGL fails here
    import mujoco
except (AttributeError, OSError, RuntimeError) as import_error:
    sys.exit(
        rendering_error("MuJoCo could not load its OpenGL library", import_error, on_import=True)
    )

from inertial_gym.controllers import make_baseline  # noqa: E402 (after the guarded import)
from inertial_gym.controllers.base import residual_action  # noqa: E402
from inertial_gym.envs import ENV_IDS  # noqa: E402 (importing it registers the envs)
from inertial_gym.models.frames import flip_vector  # noqa: E402


class Policy(Protocol):
    """What the scripts need of a policy: stable-baselines3's `predict`."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...


# -- envs and policies ----------------------------------------------------------------------------
def env_name(env_id: str) -> str:
    """Short lower-case name for file names: "inertial_gym/Quadrotor-v0" -> "quadrotor"."""
    return env_id.split("/")[-1].rsplit("-v", 1)[0].lower()


def env_ids(choice: str) -> list[str]:
    """The env ids a script's `--env` stands for: one registered id, or "all" of ENV_IDS."""
    return list(ENV_IDS) if choice == "all" else [choice]


def make_env(
    env_id: str, *, render: bool = False, scenario: str | None = None, **kwargs: Any
) -> gym.Env:
    """`gym.make(env_id)` (with its TimeLimit), rendering to arrays if `render`.

    `scenario` and `kwargs` (e.g. `camera_name`, `width`, `height`) go to the env; a camera name
    the model does not have raises ValueError (MuJoCo would silently use its free camera).
    """
    if scenario is not None:
        kwargs["scenario"] = scenario
    env = gym.make(env_id, render_mode="rgb_array" if render else None, **kwargs)
    camera = kwargs.get("camera_name")
    if camera is not None and camera not in camera_names(env):
        env.close()
        raise ValueError(
            f"{env_id} has no camera {camera!r}; its cameras: {', '.join(camera_names(env))}"
        )
    return env


def camera_names(env: gym.Env) -> list[str]:
    """Names of the cameras in the env's MuJoCo model."""
    model = env.unwrapped.model
    return [model.camera(i).name for i in range(model.ncam)]


def sb3_algorithm(path: Path) -> str:
    """Which stable-baselines3 algorithm saved the model zip at `path`.

    The zip names only the policy class (shared by PPO and A2C, and by TD3 and DDPG), so this
    reads the hyperparameters saved next to it in the zip's `data` entry.
    """
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError) as error:
        raise ValueError(f"{path} is not a stable-baselines3 model zip ({error})") from None
    if "clip_range" in data:
        return "PPO"
    if "gae_lambda" in data:
        return "A2C"
    if "target_entropy" in data:
        return "SAC"
    if "policy_delay" in data:  # DDPG is TD3 without its delay and target-smoothing tricks
        return "DDPG" if data["policy_delay"] == 1 and data["target_noise_clip"] == 0 else "TD3"
    raise ValueError(f"cannot tell which of {', '.join(SB3_ALGORITHMS)} saved {path}")


class ZeroPolicy:
    """Zero actions (SB3's predict face): what the vehicle does with its actuators at 0."""

    def __init__(self, action_space: gym.spaces.Box) -> None:
        self.action_space = action_space

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        shape = np.shape(observation)[:-1] + self.action_space.shape
        return np.zeros(shape, dtype=self.action_space.dtype), state


def policy_stem(env_id: str, algo: str, residual: bool) -> str:
    """How train.py's run directories and results/policies name a trained policy:
    ENV_ALGO[_residual], e.g. "quadrotor_ppo_residual"."""
    return f"{env_name(env_id)}_{algo.lower()}{'_residual' if residual else ''}"


def vecnormalize_path(policy: Path) -> Path:
    """Where the VecNormalize statistics of the SB3 zip `policy` are kept: NAME.vecnormalize.pkl."""
    return Path(policy).with_suffix(".vecnormalize.pkl")


def policy_metadata_path(policy: Path) -> Path:
    """Where train.py writes how the SB3 zip `policy` was trained: NAME.yml."""
    return Path(policy).with_suffix(".yml")


class TrainedPolicy:
    """A stable-baselines3 model with the observation normalisation it was trained with and, for
    a residual policy, the baseline its action corrects (SB3's predict face, raw observations).

    metadata: what train.py saved next to the zip (algo, residual_scale, ...; may be empty).
    """

    def __init__(
        self,
        model: Any,
        normalizer: Any = None,
        baseline: Policy | None = None,
        metadata: dict[str, Any] | None = None,
    ) -> None:
        self.model, self.normalizer, self.baseline = model, normalizer, baseline
        self.metadata = metadata or {}
        self.residual_scale = self.metadata.get("residual_scale")
        if self.residual_scale is not None and baseline is None:
            raise ValueError("a residual policy needs the baseline it corrects")

    @property
    def obs_rms(self) -> Any:
        """The saved observation statistics (SB3's RunningMeanStd), or None."""
        return None if self.normalizer is None else self.normalizer.obs_rms

    def normalize(self, observation: np.ndarray) -> np.ndarray:
        """VecNormalize's observation transform with the saved statistics."""
        if self.normalizer is None:
            return observation
        return self.normalizer.normalize_obs(observation)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        observation = np.asarray(observation, dtype=np.float64)
        action, state = self.model.predict(
            self.normalize(observation), state, episode_start, deterministic
        )
        if self.residual_scale is not None:
            base, _ = self.baseline.predict(observation)
            action = residual_action(base, action, self.residual_scale).astype(np.float32)
        return action, state


def load_policy(env: gym.Env, spec: str) -> Policy:
    """The env's baseline for spec "baseline", zero actions for "zero" (the passive dynamics,
    e.g. the parallelepiped's flips), else the stable-baselines3 model saved at `spec`, with
    the VecNormalize statistics and the metadata that train.py saved next to it (a residual
    policy then adds its correction to the env's baseline).

    Raises ValueError if the file is missing, is not an SB3 zip, or was trained on other spaces,
    and ImportError if stable-baselines3 is not installed (`pip install inertial-gym[rl]`).
    """
    if spec == "baseline":
        return make_baseline(env)
    if spec == "zero":
        return ZeroPolicy(env.action_space)
    path = Path(spec)
    if not path.is_file():
        raise ValueError(f"no policy file {path}: give 'baseline' or a stable-baselines3 .zip")
    algorithm = sb3_algorithm(path)
    try:
        import stable_baselines3  # here: the baseline needs neither SB3 nor torch
    except ImportError as error:
        raise ImportError(f"loading {path} needs stable-baselines3: {error}") from None

    model = getattr(stable_baselines3, algorithm).load(path, device="cpu")
    for name in ("observation_space", "action_space"):
        trained, wanted = getattr(model, name).shape, getattr(env, name).shape
        if trained != wanted:
            raise ValueError(
                f"{path} ({algorithm}) was trained with an {name} of shape {trained}, "
                f"but {env.spec.id} has {wanted}"
            )
    metadata: dict[str, Any] = {}
    if policy_metadata_path(path).is_file():
        import yaml

        metadata = yaml.safe_load(policy_metadata_path(path).read_text()) or {}
        trained_on = metadata.get("env")
        if trained_on and trained_on != env.spec.id:
            raise ValueError(f"{path} was trained on {trained_on}, not on {env.spec.id}")
    normalizer = None
    if vecnormalize_path(path).is_file():
        with open(vecnormalize_path(path), "rb") as file:
            normalizer = pickle.load(file)  # SB3's VecNormalize, pickled without its envs
    return TrainedPolicy(
        model,
        normalizer=normalizer,
        baseline=make_baseline(env) if metadata.get("residual_scale") is not None else None,
        metadata=metadata,
    )


def policy_label(spec: str) -> str:
    """Short name of a policy spec for file names: "baseline" or the zip's stem."""
    return spec if spec in ("baseline", "zero") else Path(spec).stem


# -- rendering and videos -------------------------------------------------------------------------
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
        self._half_step = env.unwrapped.dt / 2
        episode_s = env.spec.max_episode_steps * env.unwrapped.dt
        self._max_frames = math.ceil(min(seconds or episode_s, episode_s) * self.fps - 1e-9)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = imageio.get_writer(
            self.path,
            format="FFMPEG",
            fps=self.fps,
            codec="libx264",
            pixelformat="yuv420p",
            macro_block_size=2,
            ffmpeg_log_level="error",
        )  # macro_block_size=2: sizes are even (checked), so imageio never rescales
        self._bar = tqdm(
            total=self._max_frames,
            desc="frames",
            unit="frame",
            leave=False,
            disable=None if progress else True,  # None: only on a terminal
        )

    def capture(self, time_s: float) -> None:
        """Render the current state if a frame is due at `time_s` seconds after the reset."""
        if self.frames >= self._max_frames or time_s + self._half_step < self.frames / self.fps:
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


# -- episodes -------------------------------------------------------------------------------------
def run_episode(
    env: gym.Env,
    policy: Policy,
    seed: int,
    *,
    max_seconds: float | None = None,
    recorder: VideoRecorder | None = None,
    trace: dict[str, list] | None = None,
) -> dict[str, Any]:
    """Run one deterministic episode from `env.reset(seed=seed)` and return its metrics.

    The episode ends when the env terminates or truncates, or after `max_seconds` of simulated
    time. Errors are the env's `info` after each step (means over the steps, "final" at the end);
    `success` is `info["is_success"]` at the end and `end` says why the episode stopped;
    `failed` is a crash, leaving the arena or diverged physics; `effort` is the mean ‖a‖² of the
    actions the env received (clipped to its [-1, 1] units); `plant` holds the factors of the
    simulated plant (see the envs' `mismatch`). `recorder`, if given, captures frames as the
    episode runs; `trace`, if given (a dict), receives per-step arrays: t, pos_err, att_err, and
    the vehicle's and the target's positions p, p_target (book frame, m).
    """
    obs, info = env.reset(seed=seed)
    unwrapped = env.unwrapped
    dt = unwrapped.dt
    plant = dict(info.get("plant", {}))
    target = unwrapped.model.body("target").mocapid[0]
    series: dict[str, list] = {"t": [], "pos_err": [], "att_err": [], "p": [], "p_target": []}
    if recorder is not None:
        recorder.capture(0.0)
    total_reward, effort, steps, end = 0.0, 0.0, 0, ""
    while not end:
        action, _ = policy.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        applied = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        steps += 1
        total_reward += float(reward)
        effort += float(applied @ applied)
        series["pos_err"].append(info["position_error"])
        series["att_err"].append(info["attitude_error"])
        if trace is not None:
            series["t"].append(steps * dt)
            series["p"].append(unwrapped.rigid_state().p)
            series["p_target"].append(flip_vector(unwrapped.data.mocap_pos[target]))
        end = episode_end(info, terminated, truncated)
        if not end and max_seconds is not None and steps * dt >= max_seconds - dt / 2:
            end = "stopped"
        if recorder is not None:
            recorder.capture(steps * dt)
    if trace is not None:
        trace.update({key: np.asarray(values) for key, values in series.items()})
    return episode_record(
        env.spec.id,
        seed,
        plant,
        total_reward,
        (series["pos_err"][-1], float(np.mean(series["pos_err"]))),
        (series["att_err"][-1], float(np.mean(series["att_err"]))),
        effort / steps,
        bool(info["is_success"]),
        end,
        steps,
        dt,
    )


def episode_record(
    env_id: str,
    seed: int,
    plant: dict[str, float],
    total_reward: float,
    position_error: tuple[float, float],
    attitude_error: tuple[float, float],
    effort: float,
    success: bool,
    end: str,
    steps: int,
    dt: float,
) -> dict[str, Any]:
    """One episode's metrics as `run_episode` returns them; errors as (final, mean)."""
    return {
        "env": env_id,
        "seed": seed,
        "plant": plant,
        "return": total_reward,
        "final_position_error_m": position_error[0],
        "mean_position_error_m": position_error[1],
        "final_attitude_error_rad": attitude_error[0],
        "mean_attitude_error_rad": attitude_error[1],
        "effort": effort,
        "success": success,
        "failed": end in ("crashed", "out of arena", "diverged"),
        "end": end,
        "steps": steps,
        "seconds": steps * dt,
    }


def run_episodes_batched(
    env_id: str,
    policy: Policy,
    seeds: Sequence[int],
    *,
    scenario: str | None = None,
    backend: str = "cpu",
) -> list[dict[str, Any]]:
    """`run_episode` of every seed at once: one world per seed in the env's native batched env
    (world i is reset with seed i, so each world is the single env's episode of that seed) and
    one batched `predict` per step. The same metrics as `run_episode`, episode by episode."""
    kwargs = {} if scenario is None else {"scenario": scenario}
    envs = gym.make_vec(
        env_id,
        num_envs=len(seeds),
        vectorization_mode="vector_entry_point",
        autoreset_mode=gym.vector.AutoresetMode.DISABLED,
        backend=backend,
        **kwargs,
    )
    n = len(seeds)
    obs, info = envs.reset(seed=list(seeds))
    plants = envs.unwrapped.plants
    running = np.ones(n, dtype=bool)
    steps = np.zeros(n, dtype=int)
    total_reward, effort = np.zeros(n), np.zeros(n)
    pos_sum, att_sum = np.zeros(n), np.zeros(n)
    ends = [""] * n
    final: dict[str, np.ndarray] = {}
    while running.any():
        action, _ = policy.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = envs.step(action)
        applied = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        steps += running
        total_reward += np.where(running, reward, 0.0)
        effort += np.where(running, np.sum(applied**2, axis=-1), 0.0)
        pos_sum += np.where(running, info["position_error"], 0.0)
        att_sum += np.where(running, info["attitude_error"], 0.0)
        for key in ("position_error", "attitude_error", "is_success"):
            final[key] = np.where(running, info[key], final.get(key, info[key]))
        for i in np.flatnonzero(running & (terminated | truncated)):
            world_info = {key: info[key][i] for key in ("crashed", "out_of_arena", "diverged")}
            ends[i] = episode_end(world_info, bool(terminated[i]), bool(truncated[i]))
        running &= ~(terminated | truncated)
    dt = envs.unwrapped.sampler.dt
    envs.close()
    return [
        episode_record(
            env_id,
            int(seed),
            plants[i],
            float(total_reward[i]),
            (float(final["position_error"][i]), float(pos_sum[i] / steps[i])),
            (float(final["attitude_error"][i]), float(att_sum[i] / steps[i])),
            float(effort[i] / steps[i]),
            bool(final["is_success"][i]),
            ends[i],
            int(steps[i]),
            dt,
        )
        for i, seed in enumerate(seeds)
    ]


def episode_end(info: dict[str, Any], terminated: bool, truncated: bool) -> str:
    """Why an inertial_gym episode stopped at this step ("" while it goes on)."""
    if info["crashed"]:
        return "crashed"
    if info["out_of_arena"]:
        return "out of arena"
    if info["diverged"]:
        return "diverged"
    if terminated:
        return "terminated"
    return "time limit" if truncated else ""


# -- tables ---------------------------------------------------------------------------------------
EPISODE_COLUMNS = (
    ("return", "return"),
    ("final_position_error_m", "final pos. err. (m)"),
    ("mean_position_error_m", "mean pos. err. (m)"),
    ("final_attitude_error_rad", "final att. err. (rad)"),
    ("mean_attitude_error_rad", "mean att. err. (rad)"),
)


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub-flavoured markdown table, columns padded to their widest cell."""
    widths = [max(len(str(cell)) for cell in column) for column in zip(headers, *rows, strict=True)]

    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(str(c).ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    return "\n".join([line(headers), line(["-" * w for w in widths]), *map(line, rows)])


def _number(x: float) -> str:
    return f"{x:.1f}" if abs(x) >= 100 else f"{x:.3g}"


def episodes_table(results: Sequence[dict[str, Any]]) -> str:
    """One row per episode of `run_episode` results."""
    headers = ["env", "seed", *(label for _, label in EPISODE_COLUMNS), "success", "end", "steps"]
    rows = [
        [
            r["env"],
            str(r["seed"]),
            *(_number(r[key]) for key, _ in EPISODE_COLUMNS),
            "yes" if r["success"] else "no",
            r["end"],
            str(r["steps"]),
        ]
        for r in results
    ]
    return markdown_table(headers, rows)


def summary_table(results: Sequence[dict[str, Any]]) -> str:
    """One row per env: mean ± std (over episodes) of each metric, successes and how runs ended."""
    headers = [
        "env",
        "episodes",
        *(label for _, label in EPISODE_COLUMNS),
        "success",
        "ends",
        "steps",
    ]
    rows = []
    for env_id in dict.fromkeys(r["env"] for r in results):
        runs = [r for r in results if r["env"] == env_id]
        ends = Counter(r["end"] for r in runs)
        rows.append(
            [
                env_id,
                str(len(runs)),
                *(_mean_std([r[key] for r in runs]) for key, _ in EPISODE_COLUMNS),
                f"{sum(r['success'] for r in runs)}/{len(runs)}",
                ", ".join(f"{n}× {end}" for end, n in ends.items()),
                _mean_std([r["steps"] for r in runs], "{:.0f}".format),
            ]
        )
    return markdown_table(headers, rows)


def _mean_std(values: Sequence[float], fmt: Callable[[float], str] = _number) -> str:
    return f"{fmt(float(np.mean(values)))} ± {fmt(float(np.std(values)))}"


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend (files only: no display is needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
