"""This tree against another git revision's, in one run: what the benchmarks' `--against REV` do.

A benchmark script imports this module first (before anything of inertial_gym) and calls
`use_requested_site()`: in a measuring process of the other tree, that puts the other tree's
installed copy first on the path. The parent process installs REV's tree into a temporary
folder (`git worktree`, `pip install --no-deps --target`: this environment's dependencies) and
runs the script's measuring processes (`--child`) for both trees in alternation, round by
round, so that a slow spell of the machine hits both alike (`measure_rounds`). A child prints
its figures as one JSON line (`print_figures`).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SITE_VARIABLE = "INERTIAL_GYM_BENCHMARK_SITE"
"""Set in the measuring processes of the other tree: the folder it is installed in."""
THIS_TREE = "this tree"


def use_requested_site() -> None:
    """Import inertial_gym from the folder `SITE_VARIABLE` names, if set, rather than this
    checkout (its editable install's finder comes before sys.path, so it is dropped)."""
    site = os.environ.get(SITE_VARIABLE)
    if site:
        sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in repr(f).lower()]
        sys.path.insert(0, site)


def _install(rev: str, folder: Path) -> str:
    """The tree of `rev`, installed (no dependencies: this environment's) under `folder`."""
    tree, site = folder / "tree", folder / "site"
    run = {"check": True, "capture_output": True, "text": True}
    try:
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), rev], **run
        )
        pip = [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation"]
        subprocess.run([*pip, "--target", str(site), str(tree)], **run)
    except subprocess.CalledProcessError as error:
        raise SystemExit(f"error: cannot build {rev}: {error.stderr.strip()}") from None
    return str(site)


@contextmanager
def trees(against: str | None) -> Iterator[dict[str, str | None]]:
    """{name: site} of this tree (site None) and, with `against`, of that revision's tree,
    installed for the duration of the block (its worktree removed after)."""
    with tempfile.TemporaryDirectory(prefix="inertial-gym-benchmark-") as folder:
        found: dict[str, str | None] = {THIS_TREE: None}
        try:
            if against:
                found[against] = _install(against, Path(folder))
            yield found
        finally:
            if against:
                subprocess.run(
                    ["git", "-C", str(ROOT), "worktree", "remove", "--force", f"{folder}/tree"],
                    capture_output=True,
                    check=False,
                )


def print_figures(figures: Any) -> None:
    """A measuring process's last line: its figures and where it imported inertial_gym from."""
    import inertial_gym

    source = str(Path(inertial_gym.__file__).parent)
    print(json.dumps({"source": source, "figures": figures}), flush=True)


def child_figures(script: str, argv: list[str], site: str | None) -> Any:
    """Run `script --child argv` in a fresh process of the tree at `site` (None: this one) and
    return the figures it printed."""
    env = {**os.environ, SITE_VARIABLE: site or ""}
    command = [sys.executable, script, "--child", *argv]
    out = subprocess.run(command, env=env, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise SystemExit(f"error: a measuring process failed:\n{out.stderr.strip()}")
    result = json.loads(out.stdout.strip().splitlines()[-1])
    if site and not result["source"].startswith(site):
        raise SystemExit(f"error: the other tree's process imported {result['source']}")
    return result["figures"]


def measure_rounds(
    script: str, argv: list[str], sites: dict[str, str | None], rounds: int
) -> dict[str, list[Any]]:
    """{tree name: [figures of each round]}: each round measures every tree once, in turn."""
    results: dict[str, list[Any]] = {name: [] for name in sites}
    for k in range(rounds):
        for name, site in sites.items():
            results[name].append(child_figures(script, argv, site))
            print(f"round {k + 1}/{rounds}: {name} measured", file=sys.stderr, flush=True)
    return results
