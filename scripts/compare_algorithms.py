"""Every algorithm's learning curves on one figure per env, and one table of them all.

    python scripts/compare_algorithms.py            # results/{learning,one_minute,offpolicy}
    python scripts/compare_algorithms.py --results results/learning results/offpolicy

Reads the results `scripts/learning_curves.py` wrote in each RESULTS folder (one JSON per env
and algorithm: the curves over training seeds, their mean ± std, the best models' final
evaluation) and writes, in OUT: <vehicle>.png (success rate and return against env steps and
wall clock, one colour per algorithm: `inertial_gym.plots.plot_algorithms`) and README.md (the
table of `inertial_gym.learning.algorithms_summary`, and how each algorithm's runs shared the
machine). Trains nothing.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import common  # first: it picks MUJOCO_GL and checks EGL

from inertial_gym import learning
from inertial_gym.plots import plot_algorithms
from inertial_gym.policies import env_name

SOURCES = (Path("results/learning"), Path("results/one_minute"), Path("results/offpolicy"))


def read_results(folders: list[Path]) -> list[dict]:
    """Every result JSON of `folders`, with the folder it came from ("source")."""
    results = []
    for folder in folders:
        for path in sorted(folder.glob("*.json")):
            result = json.loads(path.read_text())
            if "mean_over_seeds" in result:  # scripts/learning_curves.py's
                results.append({**result, "source": str(folder)})
    if not results:
        raise SystemExit(f"no results of scripts/learning_curves.py in {folders}")
    return results


def main(argv: list[str] | None = None) -> None:
    parser = common.script_parser(__doc__)
    parser.add_argument("--results", type=Path, nargs="+", default=list(SOURCES))
    parser.add_argument("--out", type=Path, default=Path("results/algorithms"))
    args = parser.parse_args(argv)
    results = read_results(args.results)
    args.out.mkdir(parents=True, exist_ok=True)
    by_env = defaultdict(dict)
    for result in results:
        label = learning.algorithm_label(result)
        if label in by_env[result["env"]]:
            raise SystemExit(f"{result['env']}: two results of {label} in {args.results}")
        by_env[result["env"]][label] = result
    labels = sorted({label for shown in by_env.values() for label in shown})
    colors = {label: f"C{index}" for index, label in enumerate(labels)}
    for env_id, shown in sorted(by_env.items()):
        vehicle = env_name(env_id)
        plot_algorithms(
            f"{env_id}: evaluations during training, mean ± std over training seeds",
            dict(sorted(shown.items())),
            args.out / f"{vehicle}.png",
            colors,
        )
        print(f"{env_id}: {', '.join(sorted(shown))} -> {args.out / vehicle}.png")
    setups = learning.envs_by(
        results,
        lambda r: (
            learning.algorithm_label(r),
            Path(r["source"]).name,
            r.get("machine", "not recorded"),
        ),
    )
    labels_seen = [label for label, _, _ in setups]

    def setup_line(label: str, folder: str, machine: str) -> str:
        """One setup's sentence; its envs named where the algorithm has several setups."""
        envs = sorted(setups[label, folder, machine])
        where = f" {', '.join(envs)}:" if labels_seen.count(label) > 1 else ""
        return f"- {label}, [{folder}/](../{folder}/README.md):{where} {machine}"

    (args.out / "README.md").write_text(
        "# Every algorithm on every env\n\n"
        "Written by `python scripts/compare_algorithms.py` from the results of "
        "`scripts/learning_curves.py`; each env's figure is <vehicle>.png (success rate and "
        "return of the evaluations during training against env steps and wall clock, mean ± "
        "std over training seeds; dashed: the baseline's return). Each seed's best model on the "
        f"50 episodes {learning.EVALUATION_SEEDS[0]}–{learning.EVALUATION_SEEDS[-1]}, nominal "
        "plant, which no training run uses; score: (R − R_random)/(R_baseline − R_random); "
        "first ≥ 90 %: the first evaluation during training with at least 90 % success "
        "(20 episodes), in env steps and minutes of its run, evaluations included.\n\n"
        + learning.algorithms_summary(results)
        + "\n\nHow the runs shared the machine (minutes are comparable only between runs "
        "that shared it alike):\n\n" + "\n".join(setup_line(*key) for key in sorted(setups)) + "\n"
    )
    print(f"written: {args.out}/README.md")


if __name__ == "__main__":
    main()
