"""What per-world plants cost in the batched env: memory and reset time, nominal against drawn.

    python3 scripts/benchmark_resets.py --env inertial_gym/Quadrotor-v1 --num-envs 256 4096

Each row is measured in a fresh process: the growth of its resident memory (VmRSS) from before
`gym.make_vec` to after two full resets and one step, and the time of the second full reset per
world. "drawn" is ``mismatch={"mass": (0.8, 1.2), "inertia": (0.8, 1.2), "actuator_gain":
(0.8, 1.2)}``, a plant per world as in RL training with randomised plants.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

DRAWN = {"mass": (0.8, 1.2), "inertia": (0.8, 1.2), "actuator_gain": (0.8, 1.2)}

_MEASURE = """
import json, sys, time
import gymnasium as gym
import numpy as np
import inertial_gym.envs

def rss_mb():
    with open("/proc/self/status") as status:
        return int(next(l for l in status if l.startswith("VmRSS")).split()[1]) / 1024

env_id, n, mismatch = sys.argv[1], int(sys.argv[2]), json.loads(sys.argv[3])
before = rss_mb()
envs = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                    mismatch=mismatch)
envs.reset(seed=0)
start = time.perf_counter()
envs.reset(seed=n)
reset_s = time.perf_counter() - start
envs.step(np.zeros(envs.action_space.shape))
print(json.dumps({"mb": rss_mb() - before, "reset_us": reset_s / n * 1e6}))
"""


def measure(env_id: str, num_envs: int, mismatch: dict | None) -> dict[str, float]:
    """One fresh process's figures (see the module docstring)."""
    out = subprocess.run(
        [sys.executable, "-c", _MEASURE, env_id, str(num_envs), json.dumps(mismatch)],
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="inertial_gym/Quadrotor-v1")
    parser.add_argument("--num-envs", type=int, nargs="+", default=[256])
    args = parser.parse_args(argv)
    print("| env | N | plants | memory growth (MB) | per world (KB) | reset per world (µs) |")
    print("|---|---|---|---|---|---|")
    for n in args.num_envs:
        for label, mismatch in (("nominal", None), ("drawn", DRAWN)):
            row = measure(args.env, n, mismatch)
            print(
                f"| {args.env.split('/')[-1]} | {n} | {label} | {row['mb']:,.0f} | "
                f"{row['mb'] * 1024 / n:,.1f} | {row['reset_us']:,.0f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
