"""Write the summary of results/ into README.md and results/README.md.

    python scripts/summarize_results.py           # after learning_curves.py and evaluate.py
    python scripts/summarize_results.py --check   # exit 1 if a README's summary is out of date

The summary (`inertial_gym.learning.results_summary`) is two tables: PPO over training seeds
(results/learning/*.json, written by scripts/learning_curves.py) and the baseline, plain PPO and
residual PPO on the nominal and perturbed plants (results/metrics.json, written by
scripts/evaluate.py). Each README holds it between the markers of `learning.SUMMARY_BEGIN` and
`learning.SUMMARY_END`; the text around them is left as it is.
"""

from __future__ import annotations

import sys
from pathlib import Path

import common  # first: it picks MUJOCO_GL and checks EGL

from inertial_gym import learning

ROOT = Path(__file__).resolve().parents[1]
READMES = (ROOT / "README.md", ROOT / "results" / "README.md")


def main(argv: list[str] | None = None) -> int:
    parser = common.script_parser(__doc__)
    parser.add_argument("--results", type=Path, default=ROOT / "results")
    parser.add_argument("--check", action="store_true", help="only compare; exit 1 if stale")
    args = parser.parse_args(argv)
    summary = learning.results_summary(args.results)
    stale = []
    for path in READMES:
        text = path.read_text()
        try:
            new = learning.replace_summary(text, summary)
        except ValueError as error:
            sys.exit(f"error: {path}: {error}")
        if new != text:
            stale.append(path)
            if not args.check:
                path.write_text(new)
    if args.check:
        for path in stale:
            print(f"out of date: {path} (run python scripts/summarize_results.py)")
        return 1 if stale else 0
    print("written: " + (", ".join(str(p) for p in stale) or "nothing (up to date)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
