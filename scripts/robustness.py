"""The robustness table: the book's baseline, the integral baseline and the RL policies under
each condition (mismatched plants and perturbations), on the same seeded episodes.

    python scripts/robustness.py                         # every -v2 env, 10 episodes each
    python scripts/robustness.py --env inertial_gym/Quadrotor-v2 --episodes 20
    python scripts/robustness.py --conditions nominal flow all --out /tmp/robustness

Conditions (`inertial_gym.robustness.conditions`; magnitudes: each env class's
`perturbation_magnitudes`):
nominal; heavy and light (mass and inertia ×1.2, ×0.8); weak (actuators ×0.8); flow (wind with
gusts on the rotorcraft, a current on the torpedo, random pushes on the rolling disk and the
box); noise (sensor noise); lag (actuator time constant); delay (one env step of action
delay); all (every perturbation with the heavy plant and 10 % weaker actuators).

Policies: "baseline" (the book's law), "integral" (`make_baseline(env, integral=True)`), and the
SB3 zips in `--policies` that exist: NAME_ppo.zip (RL trained on the nominal plant),
NAME_ppo_residual.zip, and NAME_ppo_robust.zip, NAME_ppo_robust_hard.zip,
NAME_ppo_residual_robust.zip, NAME_ppo_residual_integral_robust.zip (trained with the
perturbations randomised, `inertial_gym.robustness.training_perturbations`; _hard: a second
stage on the harder end of the ranges, train.py --perturbed hard --init-from; the last a
residual on the integral baseline, train.py --residual --baseline integral). Written to
`--out` (default results/robustness): records.json (one record per episode), README.md (one
table per env) and ENV.png (bars of the final errors per condition and policy).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import common  # first: it picks MUJOCO_GL and checks EGL
from tqdm import tqdm

from inertial_gym import robustness
from inertial_gym.envs import VEHICLES, with_version
from inertial_gym.envs.tracking import LATEST_VERSION
from inertial_gym.policies import env_name


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = common.script_parser(__doc__)
    latest = [with_version(env_id, LATEST_VERSION) for env_id in VEHICLES]
    parser.add_argument("--env", nargs="+", default=latest, choices=latest)
    parser.add_argument("--episodes", type=int, default=10, help="per policy and condition")
    parser.add_argument("--seed", type=int, default=1000, help="first seed (default: 1000)")
    parser.add_argument(
        "--conditions",
        nargs="+",
        default=list(robustness.CONDITION_NAMES),
        choices=robustness.CONDITION_NAMES,
    )
    parser.add_argument("--policies", type=Path, default=Path("results/policies"))
    parser.add_argument("--out", type=Path, default=Path("results/robustness"))
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    return args


def main(argv: list[str] | None = None) -> list[dict]:
    args = parse_args(argv)
    command = " ".join(["python scripts/robustness.py", *(sys.argv[1:] if argv is None else argv)])
    seeds = [args.seed + i for i in range(args.episodes)]
    names = {env_id.rpartition("-v")[0]: spec.name for env_id, spec in VEHICLES.items()}
    plan = {env_id: robustness.policy_specs(env_id, args.policies) for env_id in args.env}
    total = sum(len(specs) for specs in plan.values()) * len(args.conditions)
    args.out.mkdir(parents=True, exist_ok=True)
    saved = args.out / "records.json"
    # the other envs' records of an earlier run stay: one env can be evaluated again alone
    records = [r for r in robustness.load(saved) if r["env"] not in plan] if saved.is_file() else []
    with tqdm(total=total, unit="policy×condition", disable=args.no_progress) as bar:
        for env_id, specs in plan.items():
            vehicle = names[env_id.rpartition("-v")[0]]
            bar.set_description(env_id)
            found = robustness.evaluate_env(env_id, vehicle, specs, seeds, args.conditions, bar)
            records += found
            robustness.plot(env_id, found, args.out / f"{env_name(env_id)}.png")
            print(robustness.markdown(env_id, found), flush=True)
    robustness.save(records, saved)
    write_readme(args.out, records, command)
    return records


def write_readme(out: Path, records: list[dict], command: str) -> None:
    """README.md: one table per env of `records`, in the declarations' order."""
    by_env: dict[str, list[dict]] = {}
    for r in records:
        by_env.setdefault(r["env"], []).append(r)
    order = [env_id for env_id in VEHICLES if env_id in by_env]
    tables = [robustness.markdown(env_id, by_env[env_id]) for env_id in order]
    seeds = sorted({r["seed"] for r in records})
    (out / "README.md").write_text(
        "# Robustness\n\n"
        f"Written by `python scripts/robustness.py` (its docstring says how; the last run: "
        f"`{command}`, which keeps the records of the envs it did not evaluate): mean final "
        "error (the position's; the box's attitude), success rate and failed episodes (crashed, "
        f"out of arena, diverged) over the episodes of seeds {seeds[0]}-{seeds[-1]} per policy "
        "and condition; the conditions are in `inertial_gym.robustness`, the discussion in "
        "[../README.md](../README.md).\n\n" + "\n\n".join(tables) + "\n"
    )


if __name__ == "__main__":
    main()
