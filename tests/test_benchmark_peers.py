"""scripts/benchmark_peers.py: the parent without the peer, and the worker protocol without PyFlyt.

The protocol is tested on a fake runner in process (`serve`) and over real pipes: a worker
process serving Pendulum (gymnasium's own, no PyFlyt) driven by the parent's `PeerWorker`.
"""

from __future__ import annotations

import importlib.util
import io
import json
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "benchmark_peers.py"


@pytest.fixture(scope="module")
def script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("benchmark_peers", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    yield module
    del sys.modules[spec.name]


def test_without_peer_prints_our_rows_and_how_to_make_the_peer() -> None:
    result = subprocess.run(
        [sys.executable, str(SCRIPT), "--seconds", "0.2", "--repeats", "1", "--num-envs", "4"]
        + ["--peer-python", "/nonexistent"],
        cwd=ROOT,
        env={**os.environ, "MUJOCO_GL": "egl"},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    out = result.stdout
    rows = [line for line in out.splitlines() if line.startswith("| inertial_gym/Quadrotor-v1")]
    assert len(rows) == 2 and "× 4 (make_vec)" in rows[1]
    cells = [c.strip() for c in rows[0].strip("|").split("|")]
    assert cells[2] == "0.02" and cells[3] == "100"  # agent step (s), physics (Hz)
    steps_per_second, real_time_factor = (float(c.replace(",", "")) for c in cells[4:6])
    assert steps_per_second > 0 and real_time_factor == pytest.approx(
        0.02 * steps_per_second, rel=1e-2, abs=0.1
    )
    assert cells[-2:] == ["n/a", "n/a"]  # no peer, no ratios
    assert "PyFlyt/QuadX-Hover-v4" not in out
    assert "PyFlyt peer skipped: no Python at /nonexistent" in out
    assert "python3 -m venv /tmp/pyflyt-venv" in out
    assert "/tmp/pyflyt-venv/bin/pip install PyFlyt" in out


class FakeRunner:
    """Answers every request with 7 steps, 1 episode and 0.5 s of resets, in `seconds`."""

    def __init__(self, sample_class: type) -> None:
        self.sample_class = sample_class
        self.requests: list[float] = []

    def run(self, seconds: float) -> Any:
        self.requests.append(seconds)
        return self.sample_class(steps=7, episodes=1, reset_seconds=0.5, elapsed=seconds)


def test_serve_answers_hello_then_each_request_until_quit(script: ModuleType) -> None:
    runner = FakeRunner(script.Sample)
    requests = io.StringIO('{"run": 0.25}\n{"run": 2}\n{"quit": true}\n{"run": 9}\n')
    replies = io.StringIO()
    script.serve(runner, {"env": "fake", "dt": 0.5}, requests, replies)
    messages = [json.loads(line) for line in replies.getvalue().splitlines()]
    assert messages[0] == {"env": "fake", "dt": 0.5}
    assert messages[1:] == [
        {"steps": 7, "episodes": 1, "reset_seconds": 0.5, "elapsed": 0.25},
        {"steps": 7, "episodes": 1, "reset_seconds": 0.5, "elapsed": 2.0},
    ]
    assert runner.requests == [0.25, 2.0]  # nothing after quit


class ThreeStepEnv(gym.Env):
    """Terminates on every third step."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,))
    action_space = gym.spaces.Box(-1.0, 1.0, (2,))

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple:
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action: np.ndarray) -> tuple:
        assert self.action_space.contains(action)
        self.t += 1
        return np.zeros(1, dtype=np.float32), 0.0, self.t == 3, False, {}


def test_step_loop_counts_steps_and_episodes(script: ModuleType) -> None:
    sample = script.StepLoop(ThreeStepEnv(), seed=1).run(0.05)
    assert sample.steps > 30 and sample.elapsed >= 0.05
    assert abs(sample.episodes - sample.steps / 3) <= 1
    assert 0 < sample.reset_seconds < sample.elapsed


def test_peer_worker_over_pipes(script: ModuleType) -> None:
    """The parent's PeerWorker drives a real worker process (Pendulum) over stdin and stdout."""
    code = (
        f"import sys; sys.path.insert(0, {str(SCRIPT.parent)!r}); import benchmark_peers as b; "
        "import gymnasium as gym; print('noise on stderr', file=sys.stderr); "
        "b.serve(b.StepLoop(gym.make('Pendulum-v1')), {'env': 'Pendulum-v1', 'dt': 0.02}, "
        "sys.stdin, sys.stdout)"
    )
    worker = script.PeerWorker([sys.executable, "-c", code])
    try:
        assert worker.hello == {"env": "Pendulum-v1", "dt": 0.02}
        samples = [worker.run(0.1) for _ in range(2)]
    finally:
        worker.close()
    assert worker.process.returncode == 0
    for sample in samples:
        assert sample.steps > 200 and sample.elapsed >= 0.1  # truncated every 200 steps
        assert sample.episodes == pytest.approx(sample.steps / 200, abs=1)


def test_peer_worker_that_fails_says_why(script: ModuleType) -> None:
    code = "import sys; print('No module named PyFlyt', file=sys.stderr); sys.exit(3)"
    with pytest.raises(script.PeerError, match=r"code 3:\nNo module named PyFlyt"):
        script.PeerWorker([sys.executable, "-c", code])
