"""Episodes of any policy on any inertial_gym env, one by one or all at once in the batched
env, their metrics (errors, success, effort, how they ended) and markdown tables of them.
`inertial_gym.comparison` runs several policies on the same episodes and compares them.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from inertial_gym.envs import ENV_IDS
from inertial_gym.policies import Policy, load_policy
from inertial_gym.rendering import VideoRecorder, check_rendering, frame_due, mp4_writer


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
    series: dict[str, list] = {"t": [], "pos_err": [], "att_err": [], "p": [], "p_target": []}
    if recorder is not None:
        recorder.capture(0.0)
    total_reward, effort, steps, end = 0.0, 0.0, 0, ""
    state = None  # a recurrent policy's (the integral baseline's); None stays None otherwise
    while not end:
        action, state = policy.predict(
            obs, state=state, episode_start=np.array([steps == 0]), deterministic=True
        )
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
            series["p_target"].append(unwrapped.target().p)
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


def evaluate_episode(env: gym.Env, policy: Policy, seed: int) -> dict[str, Any]:
    """One deterministic episode from `env.reset(seed=seed)`: {"record": its metrics
    (`run_episode`'s, without "seconds"), "trace": its time series (`run_episode`'s trace)}."""
    trace: dict[str, Any] = {}
    record = run_episode(env, policy, seed, trace=trace)
    record.pop("seconds")
    return {"record": record, "trace": trace}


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
    **env_kwargs: Any,
) -> list[dict[str, Any]]:
    """`run_episode` of every seed at once: one world per seed in the env's native batched env
    (world i is reset with seed i, so each world is the single env's episode of that seed) and
    one batched `predict` per step. The same metrics as `run_episode`, episode by episode.
    `env_kwargs` go to the env (`mismatch`, perturbations, ...)."""
    kwargs = dict(env_kwargs) if scenario is None else {**env_kwargs, "scenario": scenario}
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
    state, episode_start = None, np.ones(n, dtype=bool)  # no autoreset: one episode per world
    while running.any():
        action, state = policy.predict(
            obs, state=state, episode_start=episode_start, deterministic=True
        )
        episode_start = np.zeros(n, dtype=bool)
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


def side_by_side_video(
    env_id: str, specs: dict[str, str], seed: int, path: Path, seconds: float
) -> None:
    """The policies `specs` (name: `load_policy` spec) on one episode of `env_id` (nominal plant,
    `env.reset(seed=seed)`, at most `seconds` simulated), rendered at 320x240 next to each other,
    left to right in the order of `specs`, to the mp4 `path` at the env's render_fps, at most 25;
    a policy whose episode ends early holds its last frame."""
    check_rendering()
    frames_by_policy, fps = [], 25.0
    for spec in specs.values():
        env = make_env(env_id, render=True, width=320, height=240)
        policy = load_policy(env, spec)
        fps, dt = min(fps, env.metadata["render_fps"]), env.unwrapped.dt
        obs, _ = env.reset(seed=seed)
        frames, steps, done, state = [env.render()], 0, False, None
        while not done and steps * dt < seconds:
            action, state = policy.predict(
                obs, state=state, episode_start=np.array([steps == 0]), deterministic=True
            )
            obs, _, terminated, truncated, _ = env.step(action)
            steps += 1
            done = terminated or truncated
            if frame_due(steps * dt, len(frames), fps, dt):
                frames.append(env.render())
        frames_by_policy.append(frames)
        env.close()
    n = max(len(f) for f in frames_by_policy)
    with mp4_writer(path, fps) as writer:
        for k in tqdm(range(n), desc="video", unit="frame", leave=False, disable=None):
            row = [f[min(k, len(f) - 1)] for f in frames_by_policy]
            writer.append_data(np.concatenate(row, axis=1))
    tqdm.write(f"video: {path} ({n} frames; left to right: {', '.join(specs)})")
