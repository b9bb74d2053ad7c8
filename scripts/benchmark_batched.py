"""Steps per second of the native batched envs against the physics alone and the single env.

    python scripts/benchmark_batched.py                         # every env, N = 1 16 256 1024
    python scripts/benchmark_batched.py --env inertial_gym/Quadrotor-v0 --num-envs 1024 4096
    python scripts/benchmark_batched.py --backend warp --num-envs 1024 4096 8192   # on a GPU

Per env and N: env steps per second (all worlds together) of
- the single env (`gym.make`, one world) for reference;
- the batched env (`gym.make_vec(..., vectorization_mode="vector_entry_point")`) with the
  baseline flying every world (the policy's time is not counted: only `step`), so episodes run
  to the time limit as a trained policy's do;
- the physics alone, two ways, on the same backend and worlds (`mujoco.rollout` on the same
  thread pool for "cpu"): with the env's own calls (one call of `frame_skip` steps per env step;
  the torpedo: one call per MuJoCo step, its forces depend on the state), which is the limit of
  an env that takes new actions every step; and with 50 env steps per call, the machine's limit
  (a rollout call costs about one extra MuJoCo step per world: state in, state out).
The ratios batched / physics say how much of that the env's Python leaves to MuJoCo (goal:
>= 0.8 for large N). Every figure is the best of `--repeats` interleaved runs.
"""

from __future__ import annotations

import argparse
import os
import time

import common  # noqa: F401 (first: it picks MUJOCO_GL and checks EGL)
import gymnasium as gym
import mujoco
import numpy as np

from inertial_gym.controllers import make_baseline
from inertial_gym.envs import ENV_IDS
from inertial_gym.envs.physics import CTRL
from inertial_gym.envs.vector import BACKENDS
from inertial_gym.evaluation import env_ids, make_env, markdown_table

RAW_STEPS = 50
"""Env steps per call of the physics-alone figure."""


def single_rate(env_id: str, seconds: float) -> float:
    """Steps/s of one `gym.make` env flown by its baseline (step time only)."""
    env = make_env(env_id)
    policy = make_baseline(env)
    obs, _ = env.reset(seed=0)
    steps, spent = 0, 0.0
    while spent < seconds:
        action, _ = policy.predict(obs)
        start = time.perf_counter()
        obs, _, terminated, truncated, _ = env.step(action)
        spent += time.perf_counter() - start
        steps += 1
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return steps / spent


class Batched:
    """A batched env flown by the baseline, and its backend stepped alone on the same worlds."""

    def __init__(self, env_id: str, n: int, backend: str, nthread: int | None) -> None:
        self.envs = gym.make_vec(
            env_id,
            num_envs=n,
            vectorization_mode="vector_entry_point",
            backend=backend,
            nthread=nthread,
        )
        self.policy = make_baseline(self.envs)
        self.obs, _ = self.envs.reset(seed=0)
        self.n = n

    def env_rate(self, seconds: float) -> float:
        steps, spent = 0, 0.0
        while spent < seconds or steps < 3:
            actions, _ = self.policy.predict(self.obs)
            start = time.perf_counter()
            self.obs, *_ = self.envs.step(actions)
            spent += time.perf_counter() - start
            steps += 1
        return steps * self.n / spent

    def physics_rate(self, seconds: float, env_steps_per_call: int | None) -> float:
        """The backend alone, the controls held (the baseline's for the current observations;
        the torpedo's state-dependent forces are left out). `env_steps_per_call` None: the
        env's own calls (`frame_skip` MuJoCo steps per call, or one per call for a vehicle
        with per-step forces, `frame_skip` calls per env step)."""
        u = self.envs.unwrapped
        actions, _ = self.policy.predict(self.obs)
        ctrl = u.sampler._action_to_ctrl(np.asarray(actions, dtype=float))
        fs = u._frame_skip
        if env_steps_per_call is not None:
            nstep, calls_per_env_step = env_steps_per_call * fs, 1 / env_steps_per_call
        elif u.sampler._substep_controls is None:
            nstep, calls_per_env_step = fs, 1
        else:
            nstep, calls_per_env_step = 1, fs
        control = np.repeat(ctrl[:, None, :], nstep, axis=1)
        state = u._state.copy()
        calls, spent = 0, 0.0
        while spent < seconds or calls < 1:
            start = time.perf_counter()
            u.backend.step(state, control, CTRL)
            spent += time.perf_counter() - start
            calls += 1
        return calls / calls_per_env_step * self.n / spent

    def close(self) -> None:
        self.envs.close()


def benchmark(
    env_id: str, sizes: list[int], backend: str, nthread: int | None, seconds: float, repeats: int
) -> list[list[str]]:
    rows = []
    single = max(single_rate(env_id, seconds / repeats) for _ in range(repeats))
    for n in sizes:
        batched = Batched(env_id, n, backend, nthread)
        env_best = same_calls = machine = 0.0
        for _ in range(repeats):  # interleaved: a slow spell of the machine hits all three
            env_best = max(env_best, batched.env_rate(seconds / repeats))
            same_calls = max(same_calls, batched.physics_rate(seconds / repeats, None))
            machine = max(machine, batched.physics_rate(seconds / repeats, RAW_STEPS))
        batched.close()
        rows.append(
            [
                env_id.split("/")[-1],
                str(n),
                f"{single:,.0f}",
                f"{env_best:,.0f}",
                f"{same_calls:,.0f}",
                f"{machine:,.0f}",
                f"{env_best / same_calls:.2f}",
                f"{env_best / machine:.2f}",
                f"{env_best / single:.1f}",
                f"{1e6 / env_best - 1e6 / same_calls:.2f}",
            ]
        )
        print(f"{rows[-1][0]} N={n}: {env_best:,.0f} steps/s", flush=True)
    return rows


HEADERS = [
    "env",
    "N",
    "single env",
    "batched env",
    "physics, env's calls",
    "physics, 50 steps/call",
    "batched / env's calls",
    "batched / 50 steps/call",
    "batched / single",
    "env's Python (µs per world-step)",
]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--env", default="all", choices=[*ENV_IDS, "all"])
    parser.add_argument("--num-envs", type=int, nargs="+", default=[1, 16, 256, 1024])
    parser.add_argument("--backend", default="cpu", choices=BACKENDS)
    parser.add_argument(
        "--nthread", type=int, default=None, help="CPU backend threads (default: every core)"
    )
    parser.add_argument(
        "--seconds", type=float, default=3.0, help="time per figure, all repeats (default: 3)"
    )
    parser.add_argument("--repeats", type=int, default=3, help="best of (default: 3)")
    args = parser.parse_args(argv)
    if args.seconds <= 0 or args.repeats < 1 or min(args.num_envs) < 1:
        parser.error("--seconds must be positive, --repeats and --num-envs at least 1")
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    versions = f"mujoco {mujoco.__version__}, gymnasium {gym.__version__}, numpy {np.__version__}"
    print(f"backend {args.backend}; {os.cpu_count()} CPUs; {versions}")
    print(f"best of {args.repeats} interleaved runs of {args.seconds / args.repeats:.2g} s\n")
    rows = []
    for env_id in env_ids(args.env):
        rows += benchmark(
            env_id, args.num_envs, args.backend, args.nthread, args.seconds, args.repeats
        )
    print()
    print(markdown_table(HEADERS, rows))
    print(
        "\nsteps/s: env steps of all worlds together. physics: the backend alone on the same"
        "\nworlds, with the env's calls or 50 env steps per call. env's Python = 1/batched -"
        "\n1/(physics, env's calls)."
    )


if __name__ == "__main__":
    main()
