"""Train an env over several seeds and record its learning curves and final evaluation.

    python scripts/learning_curves.py --env inertial_gym/Quadrotor-v2 --seeds 0 1 2
    python scripts/learning_curves.py --env inertial_gym/Quadrotor-v2 --seeds 0 --timesteps 1e6
    python scripts/learning_curves.py --no-train            # only re-read the runs, redraw
    python scripts/learning_curves.py --lib sbx --seeds 0 1 2 3 4 --eval-freq 100000 \
        --out results/one_minute                            # sbx's PPO (the "sbx" extra)

Each seed is one `inertial_gym.training.train` run on the native batched env with the package's
hyperparameters (`--set` overrides them), in RUNS/<vehicle>_<algo>_seed<k>; a run that stopped
(a session ended) goes on from its newest checkpoint, a finished one is not run again. Its
evaluations during training (`--eval-episodes` episodes every `--eval-freq` steps) give the
curves. Each run's best model (the best evaluation return during training, as train.py keeps it)
is then evaluated with the baseline and random actions on the 50 seeds of
`inertial_gym.learning.EVALUATION_SEEDS` (nominal plant), which no training run uses.

A seed whose run folder is gone (RUNS is not committed) but which OUT's JSON already holds is
kept from that JSON as it is (its curve, its run's figures, its best model's evaluation) and not
trained again, so that more seeds can be added to a committed result; if it stays the best
seed, POLICIES keeps the policy it has (a warning says so where that is not its policy).

`--lib sbx` trains with sbx (JAX) and its settings (`sbx_overrides`); its runs and files are
named <vehicle>_<algo>_sbx. Writes, in OUT: <vehicle>_<algo>.json (the curves, their mean ± std
over seeds, the final evaluation), <vehicle>_<algo>.png (success rate and return against env
steps and wall clock) and README.md (one table of every env's JSON in OUT); in POLICIES
(default results/policies, where scripts/evaluate.py reads them): <vehicle>_<algo>.zip, the best
seed's model, with its VecNormalize statistics and metadata.
"""

from __future__ import annotations

import json
import shutil
import sys
import time
from pathlib import Path

import common  # first: it picks MUJOCO_GL and checks EGL
import yaml

from inertial_gym import learning, training
from inertial_gym.envs import ALL_ENV_IDS, DEFAULT_ENV_ID
from inertial_gym.libraries import LIBRARIES
from inertial_gym.plots import plot_learning_curves
from inertial_gym.policies import policy_metadata_path, policy_stem, vecnormalize_path


def run_seed(args, env_id: str, seed: int, run_dir: Path) -> None:
    """Train one seed unless its run is finished; resume it if it has a checkpoint."""
    config = training.hyperparameters(env_id, args.algo, overrides=args.overrides, library=args.lib)
    total = int(args.timesteps or config["n_timesteps"])
    done = training.latest_checkpoint(run_dir)
    if (run_dir / "model.zip").is_file() and learning.load_curve(run_dir):
        last = learning.load_curve(run_dir)[-1]["steps"]
        if last >= total - args.eval_freq:
            print(f"{run_dir}: finished ({last:,} steps)")
            return
    started = time.perf_counter()
    training.train(
        env_id,
        args.algo,
        seed=seed,
        overrides={**args.overrides, "n_timesteps": total},
        vec_env="batched",
        out=run_dir,
        resume=done is not None,
        eval_freq=args.eval_freq,
        eval_episodes=args.eval_episodes,
        checkpoint_freq=args.checkpoint_freq,
        progress=not args.no_progress,
        command=f"python scripts/learning_curves.py --env {env_id} --seeds {seed} --lib {args.lib}",
        library=args.lib,
    )
    print(f"{run_dir}: trained in {time.perf_counter() - started:.0f} s")


def _best_steps(info: dict, name: str) -> int | None:
    return info.get(name, {}).get("best_steps")


def run_info(run_dir: Path, curve: list[dict]) -> dict:
    """A run's length, its best model's steps and its first evaluation at ≥ 90 % success."""
    best = yaml.safe_load(policy_metadata_path(run_dir / "best_model.zip").read_text())
    return {
        "dir": str(run_dir),
        "steps": curve[-1]["steps"] if curve else 0,
        "wall_s": curve[-1]["wall_s"] if curve else 0.0,
        "best_steps": int(best["trained_timesteps"]),
        "first_90": learning.first_reaching(curve, 0.9),
    }


def run_stem(args, env_id: str) -> str:
    """How the runs and files of `env_id` are named: <vehicle>_<algo>[_sbx]."""
    stem = policy_stem(env_id, args.algo, False)
    return stem if args.lib == "sb3" else f"{stem}_{args.lib}"


def finished_runs(args, env_id: str) -> dict[str, Path]:
    """The seeds' run directories in RUNS that hold a finished model, by name (``seed k``)."""
    stem = run_stem(args, env_id)
    runs = {f"seed {seed}": args.runs / f"{stem}_seed{seed}" for seed in args.seeds}
    return {name: path for name, path in runs.items() if (path / "model.zip").is_file()}


def result_path(args, env_id: str) -> Path:
    """Where OUT keeps the JSON of `env_id`: <vehicle>_<algo>[_sbx].json."""
    return args.out / f"{run_stem(args, env_id)}.json"


def previous_result(args, env_id: str) -> dict:
    """OUT's JSON of `env_id` (empty: none)."""
    path = result_path(args, env_id)
    return json.loads(path.read_text()) if path.is_file() else {}


def kept_seeds(args, runs: dict[str, Path], previous: dict) -> list[str]:
    """The seeds of SEEDS that have no run folder in RUNS but a result in OUT's JSON
    (`previous`): their curve, run and evaluation are taken from it as they are."""
    names = (f"seed {seed}" for seed in args.seeds)
    return [name for name in names if name not in runs and name in previous.get("runs", {})]


def missing_runs_error(args, env_ids: list[str]) -> str:
    """The error line of envs with no finished run: where their runs were looked for."""
    stems = [run_stem(args, env_id) for env_id in env_ids]
    seeds = ",".join(str(seed) for seed in args.seeds)
    seeds = f"{{{seeds}}}" if len(args.seeds) > 1 else seeds
    looked = ", ".join(f"{args.runs}/{stem}_seed{seeds}/model.zip" for stem in stems)
    return f"error: no finished run of {', '.join(env_ids)} (looked for {looked}); nothing written"


def machine_notes(results: list[dict], default: str) -> str:
    """How the runs shared the machine, from each result's own sentence (`--machine` when it
    was written; `default` for a result without one): the sentence, or each env's where they
    differ."""
    envs = learning.envs_by(results, lambda result: result.get("machine", default))
    if len(envs) == 1:
        return next(iter(envs))
    return " ".join(f"{', '.join(names)}: {sentence}" for sentence, names in envs.items())


def main(argv: list[str] | None = None) -> None:
    parser = common.script_parser(__doc__)
    common.add_env_argument(parser, ALL_ENV_IDS, [DEFAULT_ENV_ID], nargs="+", what="the envs")
    parser.add_argument("--algo", default="PPO", choices=training.ALGORITHMS)
    parser.add_argument("--lib", default="sb3", choices=LIBRARIES, help="sb3 or sbx (JAX)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--timesteps", type=float, help="env steps per run (default: the YAML's)")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--eval-freq", type=int, default=200_000)
    parser.add_argument("--eval-episodes", type=int, default=20)
    parser.add_argument("--checkpoint-freq", type=int, default=500_000)
    parser.add_argument("--runs", type=Path, default=Path("runs/learning"))
    parser.add_argument("--out", type=Path, default=Path("results/learning"))
    parser.add_argument("--policies", type=Path, default=Path("results/policies"))
    parser.add_argument("--no-train", action="store_true", help="only read the runs there are")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument(
        "--machine",
        default="Each run had one core of the 2-core machine, another run on the other.",
        help="how the runs shared the machine (OUT/README.md says it)",
    )
    args = parser.parse_args(argv)
    args.overrides = dict(training.parse_override(text) for text in args.set)
    if args.no_train:
        missing = [
            env_id
            for env_id in args.env
            if not finished_runs(args, env_id)
            and not kept_seeds(args, {}, previous_result(args, env_id))
        ]
        if missing:
            sys.exit(missing_runs_error(args, missing))
    args.out.mkdir(parents=True, exist_ok=True)
    args.policies.mkdir(parents=True, exist_ok=True)

    for env_id in args.env:
        stem = run_stem(args, env_id)
        json_path = result_path(args, env_id)
        previous = previous_result(args, env_id)
        if not args.no_train:
            kept = kept_seeds(args, finished_runs(args, env_id), previous)
            for seed in args.seeds:
                run_dir = args.runs / f"{stem}_seed{seed}"
                if f"seed {seed}" not in kept or run_dir.exists():  # a started run goes on
                    run_seed(args, env_id, seed, run_dir)
        runs = finished_runs(args, env_id)
        kept = kept_seeds(args, runs, previous)
        if kept:
            print(f"{env_id}: {', '.join(kept)} kept from {json_path} (no run folder)")
        names = sorted({*runs, *kept}, key=lambda name: int(name.split()[-1]))
        curves = {
            name: learning.load_curve(runs[name]) if name in runs else previous["curves"][name]
            for name in names
        }
        summary = learning.aggregate(list(curves.values()))
        info = {
            name: run_info(runs[name], curves[name]) if name in runs else previous["runs"][name]
            for name in names
        }
        known = {  # an unchanged best model keeps its evaluation (the same seeds)
            name: summary
            for name, summary in previous.get("evaluation", {}).items()
            if name in learning.REFERENCES
            or previous["runs"].get(name, {}).get("best_steps")
            == info.get(name, {}).get("best_steps")
        }
        print(f"{env_id}: evaluating {len(set(runs) - set(known))} best models on fresh seeds")
        specs = {  # a kept seed's evaluation is known: its spec is not loaded
            name: str(runs[name] / "best_model.zip") if name in runs else str(json_path)
            for name in names
        }
        evaluation = learning.evaluate(env_id, specs, known=known)
        best = max(names, key=lambda n: (evaluation[n]["success"], evaluation[n]["return_mean"]))
        result = {
            "env": env_id,
            "algo": args.algo,
            "library": args.lib,
            "evaluation_seeds": [learning.EVALUATION_SEEDS[0], learning.EVALUATION_SEEDS[-1]],
            "runs": info,
            "best": best,
            "curves": curves,
            "mean_over_seeds": summary,
            "evaluation": evaluation,
            "machine": args.machine,
        }
        json_path.write_text(json.dumps(result, indent=1))
        label = "" if args.lib == "sb3" else f" ({args.lib})"
        plot_learning_curves(
            f"{env_id}, {args.algo}{label}: evaluations during training "
            f"({args.eval_episodes} episodes)",
            curves,
            summary,
            args.out / f"{stem}.png",
        )
        target = args.policies / f"{stem}.zip"
        if best in runs:
            source = runs[best] / "best_model.zip"
            shutil.copy(source, target)
            shutil.copy(vecnormalize_path(source), vecnormalize_path(target))
            shutil.copy(policy_metadata_path(source), policy_metadata_path(target))
        elif previous.get("best") != best or not target.is_file():
            print(f"  warning: {target} is not {best}'s policy: its run folder is gone")
        for name in (*names, "baseline"):
            s = evaluation[name]
            print(
                f"  {name:9s} success {100 * s['success']:5.1f} %  score {s['score']:.2f}  "
                f"final pos {s['final_position_median_m']:.3f} m  "
                f"att {s['final_attitude_median_rad']:.3f} rad  failed {s['failed']}"
            )
    results = [json.loads(p.read_text()) for p in sorted(args.out.glob("*.json"))]
    table = learning.summary_table(results)
    (args.out / "README.md").write_text(
        "# Learning curves\n\nWritten by `python scripts/learning_curves.py` (its docstring says "
        "how); each env's figure is <vehicle>_<algo>.png. Each seed's best model (the best "
        "evaluation return during training, as train.py keeps it) on the nominal plant, "
        f"episodes with seeds {learning.EVALUATION_SEEDS[0]}–{learning.EVALUATION_SEEDS[-1]} "
        "(no training run uses them). best model at: its env steps; first ≥ 90 %: the first "
        "evaluation during training with at least 90 % success, in env steps and minutes of "
        "its run (evaluations included); score: (R − R_random)/(R_baseline − R_random); failed: "
        "episodes that crashed, left the arena or diverged, of 50. "
        f"{machine_notes(results, args.machine)}\n\n" + table + "\n"
    )
    print(f"written: {args.out}")


if __name__ == "__main__":
    main()
