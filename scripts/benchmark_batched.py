"""Steps per second of the native batched envs against the physics alone and the single env.

    python scripts/benchmark_batched.py                         # every env, N = 1 16 256 1024
    python scripts/benchmark_batched.py --env inertial_gym/Quadrotor-v2 --num-envs 1024 4096
    python scripts/benchmark_batched.py --backend warp --num-envs 1024 4096 8192   # on a GPU
    python scripts/benchmark_batched.py --env inertial_gym/Quadrotor-v2 --against 9058036

Per env and N: env steps per second (all worlds together) of
- the single env (`gym.make`, one world) for reference;
- the batched env (`gym.make_vec(..., vectorization_mode="vector_entry_point")`) with the
  baseline flying every world (`--policy baseline`: episodes run to the time limit, as a trained
  policy's do) or random actions (`--policy random`: episodes end every few hundred steps, as
  early in RL training, so resets weigh in); the policy's time is not counted, only `step`;
- the physics alone, on the same worlds: the env's backend with the env's own calls (one call
  of `frame_skip` steps per env step, the controls held: `step_held`; the torpedo: one call per
  MuJoCo step, its forces depend on the state), the limit of an env that takes new actions
  every step; the backend with 50 env steps per call (held: one `Batch.step` of 50·frame_skip
  mj_steps, the fastest way MuJoCo steps these worlds); and MuJoCo's `mujoco.rollout` with 50
  env steps per call on the same threads, the machine's limit independent of this project's
  backend.
The ratios batched / physics say how much of that the env's Python leaves to MuJoCo (goal:
>= 0.9 for large N). Every figure is the median of `--repeats` interleaved runs, and every ratio
the median of the rounds' own ratios (a round measures the four back to back, so a slow spell of
the machine moves both sides of a ratio together: many short rounds, e.g. `--seconds 8
--repeats 16`, make the ratios steadier than the rates). `--against REV`
measures the tree of git revision REV too, each round one run of each tree in its own process
(`trees`), and prints the two batched envs side by side.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import trees  # before inertial_gym: the other tree's process imports its own

trees.use_requested_site()
import common  # noqa: E402  (first of the project: it picks MUJOCO_GL and checks EGL)
import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from mujoco import rollout  # noqa: E402

from inertial_gym.controllers import make_baseline  # noqa: E402
from inertial_gym.envs import ALL_ENV_IDS  # noqa: E402
from inertial_gym.envs.physics import CTRL  # noqa: E402
from inertial_gym.envs.vector import BACKENDS  # noqa: E402
from inertial_gym.evaluation import env_ids, make_env, markdown_table  # noqa: E402

RAW_STEPS = 50
"""Env steps per call of the physics-alone figure."""


def single_rate(env_id: str, seconds: float) -> float:
    """Steps/s of one `gym.make` env flown by its baseline (step time only)."""
    env = make_env(env_id)
    policy = make_baseline(env)
    obs, _ = env.reset(seed=0)
    for _ in range(5):  # warm-up, as `Batched`
        obs, *_ = env.step(policy.predict(obs)[0])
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
        for _ in range(5):  # warm-up: compiled functions load (or compile) at their first call
            self.obs, *_ = self.envs.step(self.actions())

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
        state = u.physics_states
        held = u.sampler.substep_controls is None and hasattr(u.backend, "step_held")
        if held:  # held controls, as the env's calls hold them (a tree before d32097d: `step`)

            def call() -> None:
                u.backend.step_held(state, ctrl, nstep, CTRL)

        else:
            control = np.repeat(ctrl[:, None, :], nstep, axis=1)

            def call() -> None:
                u.backend.step(state, control, CTRL)

        calls, spent = 0, 0.0
        while spent < seconds or calls < 1:
            start = time.perf_counter()
            call()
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


def figures(
    env_id: str,
    sizes: list[int],
    backend: str,
    nthread: int | None,
    seconds: float,
    repeats: int,
    policy: str = "baseline",
) -> dict[str, dict[str, float]]:
    """{N: {figure: steps/s}}, medians of `repeats` interleaved runs: "single" (the single
    env), "env" (the batched env), "calls" and "50" (its backend alone, the env's calls and
    50 env steps per call), "rollout" (`mujoco.rollout`; NaN on another backend); and
    "env/calls", "env/50", "env/rollout": the median over the rounds of each round's ratio."""
    single = float(np.median([single_rate(env_id, seconds / repeats) for _ in range(repeats)]))
    found = {}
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
        medians = {key: float(np.median(v)) if v else float("nan") for key, v in rounds.items()}
        # each round's own ratios (its four figures measured back to back), then their median:
        # a slow spell that spans one round moves its figures together, not one against another
        paired = {
            f"env/{key}": float(np.median(np.divide(rounds["env"], rounds[key])))
            if rounds[key]
            else float("nan")
            for key in ("calls", "50", "rollout")
        }
        found[str(n)] = {"single": single, **medians, **paired}
        print(f"{env_id.split('/')[-1]} N={n}: {medians['env']:,.0f} steps/s", flush=True)
    return found


def rows(env_id: str, found: dict[str, dict[str, float]]) -> list[list[str]]:
    """The table's rows (`HEADERS`) of one env's `figures`."""
    out = []
    for n, f in found.items():
        env, calls, machine, roll, single = (
            f[k] for k in ("env", "calls", "50", "rollout", "single")
        )
        ratios = [f[f"env/{k}"] for k in ("calls", "50", "rollout")]
        out.append(
            [
                env_id.split("/")[-1],
                n,
                f"{single:,.0f}",
                f"{env:,.0f}",
                f"{calls:,.0f}",
                f"{machine:,.0f}",
                f"{ratios[0]:.2f}",
                f"{ratios[1]:.2f}",
                f"{roll:,.0f}",
                f"{ratios[2]:.2f}",
                f"{env / single:.1f}",
                f"{1e6 / env - 1e6 / calls:.2f}",
            ]
        )
    return out


def compared(results: dict[str, list[dict]], ids: list[str]) -> tuple[list[str], list[list[str]]]:
    """The two trees' batched env side by side (`--against`): medians over the rounds of the
    rates, and of each round's own ratios (a round runs both trees, one after the other)."""
    (this, that), table = list(results), []

    def median(tree: str, env_id: str, n: str, key: str) -> float:
        return float(np.median([r[env_id][n][key] for r in results[tree]]))

    def ratio(tree: str, key: str, other: str, other_key: str, env_id: str, n: str) -> float:
        pairs = zip(results[tree], results[other], strict=True)
        return float(np.median([a[env_id][n][key] / b[env_id][n][other_key] for a, b in pairs]))

    for env_id in ids:
        for n in results[this][0][env_id]:
            a, b = (median(t, env_id, n, "env") for t in (this, that))
            own = [
                ratio(t, "env", t, k, env_id, n) for k in ("calls", "single") for t in (this, that)
            ]
            table.append(
                [env_id.split("/")[-1], n, f"{a:,.0f}", f"{b:,.0f}",
                 f"{ratio(this, 'env', that, 'env', env_id, n):.2f}", *(f"{x:.2f}" for x in own)]
            )  # fmt: skip
    headers = ["env", "N", f"{this}: batched", f"{that}: batched", f"{this} / {that}"]
    headers += [f"{t}: batched / env's calls" for t in (this, that)]
    headers += [f"{t}: batched / single" for t in (this, that)]
    return headers, table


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
    parser.add_argument(
        "--against", metavar="REV", help="also measure git revision REV, round by round"
    )
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.seconds <= 0 or args.repeats < 1 or min(args.num_envs) < 1:
        parser.error("--seconds must be positive, --repeats and --num-envs at least 1")
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    ids = env_ids(args.env)

    def measure(seconds: float, repeats: int) -> dict[str, dict]:
        return {
            env_id: figures(
                env_id, args.num_envs, args.backend, args.nthread, seconds, repeats, args.policy
            )
            for env_id in ids
        }

    if args.child:
        trees.print_figures(measure(args.seconds, args.repeats))
        return
    versions = f"mujoco {mujoco.__version__}, gymnasium {gym.__version__}, numpy {np.__version__}"
    print(f"backend {args.backend}; {os.cpu_count()} CPUs; {versions}")
    print(f"median of {args.repeats} interleaved runs of {args.seconds / args.repeats:.2g} s")
    print(f"policy: {args.policy}\n")
    if args.against:  # each round one run of each tree, in its own process
        child = ["--env", args.env, "--num-envs", *map(str, args.num_envs)]
        child += ["--backend", args.backend, "--policy", args.policy, "--repeats", "1"]
        child += ["--seconds", str(args.seconds / args.repeats)]
        child += [] if args.nthread is None else ["--nthread", str(args.nthread)]
        with trees.trees(args.against) as sites:
            results = trees.measure_rounds(__file__, child, sites, args.repeats)
        print()
        print(markdown_table(*compared(results, ids)))
        print("\nsteps/s of the batched env, all worlds together; each tree's ratios to its own")
        print("backend's calls and single env in the same processes.")
        return
    found = measure(args.seconds, args.repeats)
    print()
    print(markdown_table(HEADERS, [row for env_id in ids for row in rows(env_id, found[env_id])]))
    print(
        "\nsteps/s: env steps of all worlds together. physics: the backend alone on the same"
        "\nworlds, with the env's calls or 50 env steps per call. env's Python = 1/batched -"
        "\n1/(physics, env's calls)."
    )


if __name__ == "__main__":
    main()
