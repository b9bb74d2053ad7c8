"""Every Python block of README.md and docs/*.md runs as written.

Each block is saved as a script and run in a fresh interpreter, with the repository root as the
working directory and MUJOCO_GL=egl, as a reader who pastes it into a file would run it (so a
block that starts worker processes must guard them with ``if __name__ == "__main__":``). The
blocks are kept short enough to run as written in seconds: no environment variable shortens
them, so what the reader runs is what the test ran.

A block that cannot run here is marked on the line before its fence with
``<!-- not run: REASON -->`` (e.g. it needs a GPU); the test skips it with that reason. A
block runs in its own interpreter, so the test is marked slow. Bash and other blocks are not run.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```(\w*)\s*$")
NOT_RUN = re.compile(r"^<!--\s*not run:\s*(.+?)\s*-->\s*$")
TIMEOUT_S = 300  # a block runs in seconds; this only stops a hung one


class Block(NamedTuple):
    path: Path
    line: int  # of the opening fence, 1-based
    language: str
    code: str
    not_run: str | None  # the marker's reason


def blocks(path: Path) -> list[Block]:
    """The fenced blocks of a markdown file, each with the `not run` marker of the line before
    its opening fence (None: no marker)."""
    found, lines, i = [], path.read_text().splitlines(), 0
    while i < len(lines):
        opening = FENCE.match(lines[i])
        if opening is None:
            i += 1
            continue
        end = next(j for j in range(i + 1, len(lines)) if lines[j].rstrip() == "```")
        marker = NOT_RUN.match(lines[i - 1]) if i > 0 else None
        code = "\n".join(lines[i + 1 : end]) + "\n"
        found.append(Block(path, i + 1, opening[1], code, marker and marker[1]))
        i = end + 1
    return found


PYTHON = [b for path in DOCUMENTS for b in blocks(path) if b.language == "python"]


def _param(block: Block):
    return pytest.param(block, id=f"{block.path.relative_to(ROOT)}:{block.line}")


@pytest.mark.slow  # a fresh interpreter per block: 2-7 s each
@pytest.mark.parametrize("block", [_param(b) for b in PYTHON])
def test_python_block_runs_as_written(block: Block, tmp_path: Path):
    if block.not_run:
        pytest.skip(f"marked not run: {block.not_run}")
    script = tmp_path / "snippet.py"
    script.write_text(block.code)
    env = {**os.environ, "MUJOCO_GL": "egl"}
    result = subprocess.run(
        [sys.executable, str(script)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
    )
    if result.returncode != 0:
        pytest.fail(
            f"{block.path.name}, the block at line {block.line}, exits with "
            f"{result.returncode}:\n{result.stderr[-4000:]}",
            pytrace=False,
        )


def test_every_python_fence_is_found_and_every_marker_names_a_python_block():
    """The extraction misses no ```python fence, and each `not run` marker sits right before
    one (a marker left behind by a moved block would silently skip nothing)."""
    for path in DOCUMENTS:
        text = path.read_text()
        found = [b for b in blocks(path) if b.language == "python"]
        assert len(found) == len(re.findall(r"(?m)^```python\s*$", text)), path.name
        lines = text.splitlines()
        for i, line in enumerate(lines):
            if NOT_RUN.match(line):
                following = lines[i + 1] if i + 1 < len(lines) else ""
                assert following.strip() == "```python", f"{path.name}:{i + 1}: {line}"
    assert PYTHON, "no Python block found"


def test_blocks_reads_fences_and_markers(tmp_path: Path):
    """The parser on a small document: a marked block, an unmarked one, a bash block."""
    doc = tmp_path / "doc.md"
    doc.write_text(
        "text\n<!-- not run: needs a GPU -->\n```python\nx = 1\n```\n\n"
        "```bash\nls\n```\n```python\ny = 2\nz = 3\n```\n"
    )
    assert blocks(doc) == [
        Block(doc, 3, "python", "x = 1\n", "needs a GPU"),
        Block(doc, 7, "bash", "ls\n", None),
        Block(doc, 10, "python", "y = 2\nz = 3\n", None),
    ]


def test_quickstart_is_two_commands_and_ci_runs_the_test_one():
    """The README's quickstart is exactly two commands, the demo and the tests, and .ci/run
    runs the second as written (so what a new user types is what CI ran)."""
    readme = ROOT / "README.md"
    text = readme.read_text()
    quickstart = text[
        text.index("## Quickstart") : text.index("\n## ", text.index("## Quickstart"))
    ]
    bash = [b for b in blocks(readme) if b.language == "bash" and b.code.strip() in quickstart]
    commands = [line.split("#")[0].strip() for line in bash[0].code.splitlines() if line.strip()]
    assert len(commands) == 2, commands
    demo, tests = commands
    assert demo.startswith("bash scripts/install.sh -- ") and "run_baseline" in demo
    assert tests.startswith("bash scripts/install.sh --test -- ")
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert tests in [line.strip() for line in ci], f"{tests!r} is not a line of .ci/run"
