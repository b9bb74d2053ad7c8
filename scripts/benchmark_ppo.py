"""PPO's wall clock to reach the baseline's tracking error: the batched env against SubprocVecEnv.

    python scripts/benchmark_ppo.py                              # quadrotor, about 10 minutes
    python scripts/benchmark_ppo.py --batched-envs 64 --max-steps 600000 --out results/ppo

The target is the book's baseline on the plants PPO trains on (the YAML's randomised mass and
inertia, factors in [0.8, 1.2]): the mean final position error of the baseline over
`--eval-worlds` episodes, which it cannot bring to zero there (no integral action: it sags by
about g·|1 - k| per unit of k_p, see results/README.md). On the nominal plant no PPO run of
minutes comes near the baseline's 1e-5 m, so that target would measure nothing.

Each run trains PPO with train.py's hyperparameters (inertial_gym/hyperparams/ppo.yml) and the same
rollout size per update (n_steps × n_envs = 2048), on
- SB3's SubprocVecEnv of `--subprocess-envs` single envs (train.py's default), and
- the native batched env (`--vec-env batched`) with `--batched-envs` worlds,
and every `--eval-every` steps evaluates the policy on the same `--eval-worlds` seeded episodes
at once in a batched env (the clock is stopped meanwhile). It stops when the policy's mean final
position error is at or below the baseline's. Prints a table, writes a plot of error against
wall clock (and the figures as JSON) to `--out`.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import common  # first: it picks MUJOCO_GL and checks EGL
import gymnasium as gym
import numpy as np

from inertial_gym.controllers import make_baseline
from inertial_gym.envs import ALL_ENV_IDS, DEFAULT_ENV_ID
from inertial_gym.evaluation import markdown_table
from inertial_gym.rendering import pyplot
from inertial_gym.training import algo_kwargs, hyperparameters, make_envs, with_schedules

ROLLOUT = 2048
"""Env steps per PPO update in both runs (n_steps × n_envs)."""
EVAL_SEED = 20_000


def final_errors(env_id: str, mismatch: dict, worlds: int, act) -> tuple[float, float]:
    """Mean final position error (m) of `act(obs) -> actions` over `worlds` seeded episodes run
    at once, and the share of episodes that ended early (crash, arena, divergence)."""
    envs = gym.make_vec(
        env_id,
        num_envs=worlds,
        vectorization_mode="vector_entry_point",
        mismatch=mismatch,
        autoreset_mode=gym.vector.AutoresetMode.DISABLED,
    )
    obs, info = envs.reset(seed=EVAL_SEED)
    final = np.full(worlds, np.nan)
    early = np.zeros(worlds, dtype=bool)
    running = np.ones(worlds, dtype=bool)
    while running.any():
        obs, _, terminated, truncated, info = envs.step(act(obs))
        ended = running & (terminated | truncated)
        final[ended] = info["position_error"][ended]
        early |= running & terminated
        running &= ~ended
    envs.close()
    return float(np.mean(final)), float(np.mean(early))


def run(kind: str, n_envs: int, args: argparse.Namespace, target: float) -> dict[str, Any]:
    """One PPO run on `kind` ("subprocess" or "batched"), until the target error or max steps."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)
    config = hyperparameters(args.env, overrides={"n_envs": n_envs, "n_steps": ROLLOUT // n_envs})
    kwargs = algo_kwargs(config)
    venv = VecNormalize(make_envs(args.env, config, args.seed, n_envs, kind), gamma=kwargs["gamma"])
    model = PPO(config["policy"], venv, seed=args.seed, device="cpu", **with_schedules(kwargs))
    mismatch = config["env_kwargs"].get("mismatch")
    history: list[dict[str, float]] = []

    def policy(obs: np.ndarray) -> np.ndarray:
        return model.predict(venv.normalize_obs(obs), deterministic=True)[0]

    class Evaluate(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.clock, self.start, self.next_eval = 0.0, time.perf_counter(), args.eval_every

        def _on_step(self) -> bool:
            if self.num_timesteps < self.next_eval:
                return True
            self.clock += time.perf_counter() - self.start
            self.next_eval += args.eval_every
            error, early = final_errors(args.env, mismatch, args.eval_worlds, policy)
            history.append(
                {"steps": self.num_timesteps, "wall_s": self.clock, "error": error, "early": early}
            )
            print(
                f"  {kind:10s} {self.num_timesteps:>8,d} steps  {self.clock:6.1f} s  "
                f"error {error:.3f} m  ended early {early:.0%}",
                flush=True,
            )
            self.start = time.perf_counter()
            return error > target

    model.learn(args.max_steps, callback=Evaluate())
    venv.close()
    reached = next((h for h in history if h["error"] <= target), None)
    last = history[-1] if history else {"steps": 0, "wall_s": float("nan"), "error": float("nan")}
    return {
        "vec_env": kind,
        "n_envs": n_envs,
        "steps_per_s": last["steps"] / last["wall_s"] if history else float("nan"),
        "reached": reached,
        "history": history,
    }


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = common.script_parser(__doc__)
    common.add_env_argument(parser, ALL_ENV_IDS, DEFAULT_ENV_ID)
    parser.add_argument("--subprocess-envs", type=int, default=2)
    parser.add_argument("--batched-envs", type=int, default=32)
    parser.add_argument("--max-steps", type=int, default=500_000, help="per run")
    parser.add_argument("--eval-every", type=int, default=25_000, help="env steps")
    parser.add_argument("--eval-worlds", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--runs", nargs="+", default=["batched", "subprocess"], choices=["batched", "subprocess"]
    )
    parser.add_argument("--out", type=Path, default=Path("results/ppo_wallclock"))
    args = parser.parse_args(argv)
    for n in (args.subprocess_envs, args.batched_envs):
        if n < 1 or ROLLOUT % n:
            parser.error(f"the env counts must divide {ROLLOUT}")
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    mismatch = hyperparameters(args.env)["env_kwargs"].get("mismatch")
    baseline = make_baseline(gym.make(args.env))
    target, early = final_errors(
        args.env, mismatch, args.eval_worlds, lambda obs: baseline.predict(obs)[0]
    )
    print(f"baseline on plants {mismatch}: final error {target:.3f} m (ended early {early:.0%})")
    results = []
    for kind in args.runs:
        n = args.batched_envs if kind == "batched" else args.subprocess_envs
        results.append(run(kind, n, args, target))
    rows = []
    for r in results:
        hit = r["reached"]
        rows.append(
            [
                r["vec_env"],
                str(r["n_envs"]),
                f"{r['steps_per_s']:,.0f}",
                f"{hit['steps']:,d}" if hit else f"not in {args.max_steps:,d}",
                f"{hit['wall_s']:.0f}" if hit else "—",
                f"{r['history'][-1]['error']:.3f}" if r["history"] else "—",
            ]
        )
    headers = ["vec env", "n_envs", "PPO steps/s", "steps to target", "wall clock (s)", "error (m)"]
    print(f"\ntarget: the baseline's {target:.3f} m\n")
    print(markdown_table(headers, rows))
    args.out.mkdir(parents=True, exist_ok=True)
    summary = {"env": args.env, "mismatch": mismatch, "target_m": target, "runs": results}
    (args.out / "ppo_wallclock.json").write_text(json.dumps(summary, indent=1))
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for r in results:
        h = r["history"]
        label = f"{r['vec_env']} ({r['n_envs']} envs)"
        ax.plot([x["wall_s"] for x in h], [x["error"] for x in h], "o-", label=label)
    ax.axhline(target, color="k", ls="--", label="baseline")
    ax.set(xlabel="wall clock (s, evaluations excluded)", ylabel="mean final position error (m)")
    ax.set_yscale("log")
    ax.set_title(f"PPO on {args.env.split('/')[-1]}, randomised mass and inertia")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / "ppo_wallclock.png", dpi=120)
    print(f"\nwrote {args.out / 'ppo_wallclock.png'} and ppo_wallclock.json")


if __name__ == "__main__":
    main()
