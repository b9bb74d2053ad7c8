"""The book's baselines against the same with integral action (`make_baseline(env, integral=True)`)
on the nominal plant and with ±20 % mass or 20 % weaker actuators: final errors and failures over
the same episodes, printed and written to a markdown file.

    python scripts/integral_baseline.py                      # every env, seeds 1000-1009
    python scripts/integral_baseline.py --env inertial_gym/Quadrotor-v2 --episodes 3 --out -

Each (env, plant, policy) runs its episodes at once in the env's batched env
(`inertial_gym.evaluation.run_episodes_batched`, full episodes). The hexarotor also runs the
integral baseline with `hold_compensation=True` (see `HexarotorBaseline`).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import common  # first: it picks MUJOCO_GL and checks EGL
import gymnasium as gym
import numpy as np
from tqdm import tqdm

from inertial_gym.controllers import make_baseline
from inertial_gym.envs import ENV_IDS
from inertial_gym.evaluation import env_ids, markdown_table, run_episodes_batched

PLANTS: dict[str, dict[str, float] | None] = {
    "nominal": None,
    "mass 1.2": {"mass": 1.2},
    "mass 0.8": {"mass": 0.8},
    "actuator_gain 0.8": {"actuator_gain": 0.8},
}
POLICIES: dict[str, dict[str, Any]] = {"book": {}, "integral": {"integral": True}}
EXTRA_POLICIES: dict[str, dict[str, dict[str, Any]]] = {
    "inertial_gym/Hexarotor-v2": {"integral + hold": {"integral": True, "hold_compensation": True}},
}
DEFAULT_OUT = Path(__file__).resolve().parents[1] / "results" / "integral_baseline.md"
NOTES = (
    "Where the book's law has no steady error to remove, the integral keeps its precision: the "
    "parallelepiped holding a still attitude needs no torque, and the torpedo's cruise balances "
    "the propeller's force against the hull's drag whatever its mass. "
    "tests/test_integral_baseline.py pins the integral's effect on what these plants lack: a "
    "constant disturbance torque on the parallelepiped, a steady wind on the quadrotor, and the "
    "decay of the quadrotor's vertical error at its closed loop's rate."
)


def parse_args(argv: list[str] | None = None):
    parser = common.script_parser(__doc__)
    common.add_env_argument(parser, ENV_IDS, "all", allow_all=True)
    parser.add_argument("--episodes", type=int, default=10, help="per row (default: 10)")
    parser.add_argument("--seed", type=int, default=1000, help="first seed (default: 1000)")
    parser.add_argument(
        "--out",
        default=str(DEFAULT_OUT),
        help="markdown file, or - for none (default: %(default)s)",
    )
    return parser.parse_args(argv)


def policies_for(env_id: str) -> dict[str, dict[str, Any]]:
    """The policies compared on `env_id`: name -> `make_baseline` settings."""
    return {**POLICIES, **EXTRA_POLICIES.get(env_id, {})}


def error_key(env_id: str) -> str:
    """The record's final error: the position's, the attitude's where there is no position task."""
    return "final_attitude_error_rad" if "Parallelepiped" in env_id else "final_position_error_m"


def measure(env_id: str, seeds: list[int], bar: Any) -> list[dict[str, Any]]:
    """One row per plant: each policy's final errors (mean, max) and failed episodes."""
    rows = []
    for plant, mismatch in PLANTS.items():
        row: dict[str, Any] = {"env": env_id, "plant": plant}
        for name, settings in policies_for(env_id).items():
            policy = make_baseline(gym.make(env_id), **settings)
            records = run_episodes_batched(env_id, policy, seeds, mismatch=mismatch)
            errors = np.array([r[error_key(env_id)] for r in records])
            row[name] = (
                float(errors.mean()),
                float(errors.max()),
                sum(r["failed"] for r in records),
            )
            bar.update()
        rows.append(row)
    return rows


def _size(x: float, unit: str) -> str:
    """A final error: in m (rad) from 0.1 up, else in mm (mrad), 2-3 significant digits, and
    below 0.01 mm (mrad) only as such."""
    small = "mm" if unit == "m" else "mrad"
    if x >= 0.1:
        return f"{x:.3g} {unit}"
    return f"{1e3 * x:.2g} {small}" if x >= 1e-5 else f"< 0.01 {small}"


def table(rows: list[dict[str, Any]]) -> str:
    """Markdown: per env and plant, each policy's mean (max) final error and failures."""
    names = list(dict.fromkeys(n for row in rows for n in row if n not in ("env", "plant")))
    cells = []
    for row in rows:
        unit = "rad" if error_key(row["env"]).endswith("rad") else "m"
        line = [row["env"].split("/")[-1], row["plant"]]
        for name in names:
            if name not in row:
                line.append("")
                continue
            mean, largest, failed = row[name]
            cell = f"{_size(mean, unit)} ({_size(largest, unit)})"
            line.append(cell + (f", {failed} failed" if failed else ""))
        cells.append(line)
    return markdown_table(["env", "plant", *names], cells)


def report(rows: list[dict[str, Any]], seeds: list[int]) -> str:
    """The markdown file: what was run, and `table`."""
    intro = (
        "`make_baseline(env)` (book) against `make_baseline(env, integral=True)` (integral; the "
        "hexarotor also with `hold_compensation=True`) on the same "
        f"{len(seeds)} full episodes (seeds {seeds[0]}-{seeds[-1]}) of each plant, the env's "
        "`mismatch`; the baselines keep the nominal parameters. Each cell: the final error "
        "(the position's; the parallelepiped's attitude's, it has no position task), mean "
        "(max) over the episodes, and how many failed (crashed, left the arena or diverged; "
        "a failed episode's error is the one it ended with)."
    )
    return "\n".join(
        [
            "# The book's baselines and their integral action",
            "",
            intro,
            "",
            "Generated by `python scripts/integral_baseline.py`.",
            "",
            table(rows),
            "",
            NOTES,
            "",
        ]
    )


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    seeds = list(range(args.seed, args.seed + args.episodes))
    ids = env_ids(args.env)
    total = sum(len(PLANTS) * len(policies_for(env_id)) for env_id in ids)
    rows: list[dict[str, Any]] = []
    with tqdm(total=total, desc="integral baseline", unit="run", disable=None) as bar:
        for env_id in ids:
            bar.set_postfix_str(env_id.split("/")[-1])
            rows += measure(env_id, seeds, bar)
    text = report(rows, seeds)
    print(text)
    if args.out != "-":
        Path(args.out).write_text(text)
        print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
