"""Steps per second of the native batched envs against the physics alone and the single env.

    python scripts/benchmark_batched.py                         # every env, N = 1 16 256 1024
    python scripts/benchmark_batched.py --env inertial_gym/Quadrotor-v2 --num-envs 1024 4096
    python scripts/benchmark_batched.py --backend warp --num-envs 1024 4096 8192   # on a GPU

Per env and N: env steps per second (all worlds together) of
- the single env (`gym.make`, one world) for reference;
- the batched env (`gym.make_vec(..., vectorization_mode="vector_entry_point")`) with the
  baseline flying every world (`--policy baseline`: episodes run to the time limit, as a trained
  policy's do) or random actions (`--policy random`: episodes end every few hundred steps, as
  early in RL training, so resets weigh in); the policy's time is not counted, only `step`;
- the physics alone, on the same worlds: the env's backend with the env's own calls (one call
  of `frame_skip` steps per env step; the torpedo: one call per MuJoCo step, its forces depend
  on the state), the limit of an env that takes new actions every step; the backend with 50 env
  steps per call; and MuJoCo's `mujoco.rollout` with 50 env steps per call on the same threads,
  the machine's limit independent of this project's backend.
The ratios batched / physics say how much of that the env's Python leaves to MuJoCo (goal:
>= 0.8 for large N). Every figure is the median of `--repeats` interleaved runs.
"""

from __future__ import annotations

import argparse
import os
import time

import common  # first: it picks MUJOCO_GL and checks EGL
import gymnasium as gym
import mujoco
import numpy as np
from mujoco import rollout

from inertial_gym.controllers import make_baseline
from inertial_gym.envs import ALL_ENV_IDS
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

    def __init__(self, env_id: str, n: int, backend: str, nthread: int | None, policy: str) -> None:
        self.envs = gym.make_vec(
            env_id,
            num_envs=n,
            vectorization_mode="vector_entry_point",
            backend=backend,
            nthread=nthread,
        )
        self.policy = make_baseline(self.envs)
        self.random = policy == "random"
        self.rng = np.random.default_rng(0)
        self.obs, _ = self.envs.reset(seed=0)
        self.n = n

    def actions(self) -> np.ndarray:
        if self.random:
            return self.rng.uniform(-1.0, 1.0, self.envs.action_space.shape)
        return self.policy.predict(self.obs)[0]

    def env_rate(self, seconds: float) -> float:
        steps, spent = 0, 0.0
        while spent < seconds or steps < 3:
            actions = self.actions()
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
        ctrl = u.sampler.action_to_ctrl(np.asarray(self.actions(), dtype=float))
        fs = u.frame_skip
        if env_steps_per_call is not None:
            nstep, calls_per_env_step = env_steps_per_call * fs, 1 / env_steps_per_call
        elif u.sampler.substep_controls is None:
            nstep, calls_per_env_step = fs, 1
        else:
            nstep, calls_per_env_step = 1, fs
        control = np.repeat(ctrl[:, None, :], nstep, axis=1)
        state = u.physics_states
        calls, spent = 0, 0.0
        while spent < seconds or calls < 1:
            start = time.perf_counter()
            u.backend.step(state, control, CTRL)
            spent += time.perf_counter() - start
            calls += 1
        return calls / calls_per_env_step * self.n / spent

    def rollout_rate(self, seconds: float) -> float:
        """`mujoco.rollout` alone on the same worlds and threads, 50 env steps per call."""
        u = self.envs.unwrapped
        model = u.sampler.model
        nstep = RAW_STEPS * u.frame_skip
        ctrl = u.sampler.action_to_ctrl(np.asarray(self.actions(), dtype=float))
        control = np.ascontiguousarray(np.repeat(ctrl[:, None, :], nstep, axis=1))
        state = u.physics_states
        nthread = max(u.backend.nthread, 1)
        datas = [mujoco.MjData(model) for _ in range(nthread)]
        states = np.empty((self.n, nstep, state.shape[1]))
        sensordata = np.empty((self.n, nstep, model.nsensordata))
        calls, spent = 0, 0.0
        with rollout.Rollout(nthread=nthread if nthread > 1 else 0) as pool:
            while spent < seconds or calls < 1:
                start = time.perf_counter()
                pool.rollout(
                    [model] * self.n,
                    datas,
                    state,
                    control,
                    skip_checks=True,
                    nstep=nstep,
                    state=states,
                    sensordata=sensordata,
                    chunk_size=max(1, self.n // nthread),
                )
                spent += time.perf_counter() - start
                calls += 1
        return calls * RAW_STEPS * self.n / spent

    def close(self) -> None:
        self.envs.close()


def benchmark(
    env_id: str,
    sizes: list[int],
    backend: str,
    nthread: int | None,
    seconds: float,
    repeats: int,
    policy: str = "baseline",
) -> list[list[str]]:
    rows = []
    single = float(np.median([single_rate(env_id, seconds / repeats) for _ in range(repeats)]))
    for n in sizes:
        batched = Batched(env_id, n, backend, nthread, policy)
        rounds: dict[str, list[float]] = {"env": [], "calls": [], "50": [], "rollout": []}
        for _ in range(repeats):  # interleaved: a slow spell of the machine hits all four
            rounds["env"].append(batched.env_rate(seconds / repeats))
            rounds["calls"].append(batched.physics_rate(seconds / repeats, None))
            rounds["50"].append(batched.physics_rate(seconds / repeats, RAW_STEPS))
            if backend == "cpu":
                rounds["rollout"].append(batched.rollout_rate(seconds / repeats))
        batched.close()
        env_best, same_calls, machine = (
            float(np.median(rounds[key])) for key in ("env", "calls", "50")
        )
        rollout_rate = float(np.median(rounds["rollout"])) if rounds["rollout"] else np.nan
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
                f"{rollout_rate:,.0f}",
                f"{env_best / rollout_rate:.2f}",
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
    "mujoco.rollout, 50 steps/call",
    "batched / mujoco.rollout",
    "batched / single",
    "env's Python (µs per world-step)",
]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = common.script_parser(__doc__)
    common.add_env_argument(parser, ALL_ENV_IDS, "all", allow_all=True)
    parser.add_argument("--num-envs", type=int, nargs="+", default=[1, 16, 256, 1024])
    parser.add_argument("--backend", default="cpu", choices=BACKENDS)
    parser.add_argument(
        "--nthread", type=int, default=None, help="CPU backend threads (default: every core)"
    )
    common.add_timing_arguments(parser, 3.0, 3, "time per figure (the median run kept)")
    parser.add_argument(
        "--policy",
        default="baseline",
        choices=("baseline", "random"),
        help="what flies the worlds (default: the baseline; random: episodes end early)",
    )
    args = parser.parse_args(argv)
    if args.seconds <= 0 or args.repeats < 1 or min(args.num_envs) < 1:
        parser.error("--seconds must be positive, --repeats and --num-envs at least 1")
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    versions = f"mujoco {mujoco.__version__}, gymnasium {gym.__version__}, numpy {np.__version__}"
    print(f"backend {args.backend}; {os.cpu_count()} CPUs; {versions}")
    print(f"median of {args.repeats} interleaved runs of {args.seconds / args.repeats:.2g} s")
    print(f"policy: {args.policy}\n")
    rows = []
    for env_id in env_ids(args.env):
        rows += benchmark(
            env_id,
            args.num_envs,
            args.backend,
            args.nthread,
            args.seconds,
            args.repeats,
            args.policy,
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
