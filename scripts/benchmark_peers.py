"""Time our quadrotor side by side, in one run, with PyFlyt's `PyFlyt/QuadX-Hover-v4` (PyBullet).

    python scripts/benchmark_peers.py                          # 10 s per env, best of 5
    python scripts/benchmark_peers.py --seconds 10 --repeats 5 --num-envs 256
    python scripts/benchmark_peers.py --install-peer           # make the peer's venv first

PyFlyt needs numpy<2, so it runs in a worker process of its own Python (a virtual environment,
`--peer-python`; default: $INERTIAL_GYM_PEER_PYTHON, else /tmp/pyflyt-venv/bin/python if it
exists). The worker is this file run with `--worker pyflyt`: it imports only gymnasium, numpy
and PyFlyt, and answers the parent's requests ("step for S seconds") in JSON lines over its
stdin and stdout, so that the parent interleaves the envs (ours, the peer's, ours, ...) and
keeps the best of `--repeats` runs of each, as scripts/benchmark.py does. Without the peer's
Python, the script says how to make it and times our envs alone.

Every env steps on uniformly random actions and resets when an episode terminates or is
truncated (reset time included, and its share reported). Simulated seconds per wall second
(the real-time factor) = steps/s × the env's agent step: ours `env.unwrapped.dt` (frame_skip ×
MuJoCo's timestep), PyFlyt's env_step_ratio × its aviary's step period. `--num-envs N` adds our
batched env (`gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`), whose steps/s
counts every world's step: N × vector steps per second.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from importlib import metadata
from pathlib import Path
from typing import IO, Any, Protocol

import gymnasium as gym
import numpy as np

OUR_ENV_ID = "inertial_gym/Quadrotor-v1"
PEER_ENV_ID = "PyFlyt/QuadX-Hover-v4"
PEER_VENV = Path("/tmp/pyflyt-venv")
PEER_PYTHON_VARIABLE = "INERTIAL_GYM_PEER_PYTHON"
ACTION_TABLE = 4096
"""Random actions drawn before timing (cycled through), so drawing them costs no step time."""


@dataclass
class Sample:
    """What one timed run did: env steps, finished episodes, seconds in reset, wall seconds."""

    steps: int
    episodes: int
    reset_seconds: float
    elapsed: float

    @property
    def rate(self) -> float:
        return self.steps / self.elapsed


class Runner(Protocol):
    """Something that steps an env for about `seconds` of wall time and says what it did."""

    def run(self, seconds: float) -> Sample: ...


def random_actions(space: gym.spaces.Box, count: int, seed: int) -> np.ndarray:
    """`count` actions drawn uniformly in the (bounded) `space`, in its dtype."""
    rng = np.random.default_rng(seed)
    return rng.uniform(space.low, space.high, (count, *space.shape)).astype(space.dtype)


class StepLoop:
    """Steps a single env on random actions, resetting on termination or truncation."""

    def __init__(self, env: gym.Env, seed: int = 0) -> None:
        self.env = env
        self.actions = random_actions(env.action_space, ACTION_TABLE, seed)
        self.env.reset(seed=seed)
        self.i = 0

    def step(self) -> tuple[bool, float]:
        """One step (and the reset it ends with, if any): whether it reset, and the reset time."""
        _, _, terminated, truncated, _ = self.env.step(self.actions[self.i % ACTION_TABLE])
        self.i += 1
        if not (terminated or truncated):
            return False, 0.0
        start = time.perf_counter()
        self.env.reset()
        return True, time.perf_counter() - start

    def run(self, seconds: float) -> Sample:
        for _ in range(10):  # warm-up: caches, lazy allocations
            self.step()
        steps = episodes = 0
        reset_seconds = 0.0
        start = time.perf_counter()
        while (elapsed := time.perf_counter() - start) < seconds:
            reset, spent = self.step()
            steps += 1
            episodes += reset
            reset_seconds += spent
        return Sample(steps, episodes, reset_seconds, elapsed)


class VectorLoop:
    """Steps a batched env (its own autoreset) on random actions; steps count every world's."""

    def __init__(self, env: gym.vector.VectorEnv, seed: int = 0) -> None:
        self.env = env
        self.actions = random_actions(env.action_space, 64, seed)
        self.env.reset(seed=seed)
        self.i = 0

    def step(self) -> int:
        """One vector step: how many worlds' episodes it ended."""
        _, _, terminated, truncated, _ = self.env.step(self.actions[self.i % len(self.actions)])
        self.i += 1
        return int(np.count_nonzero(terminated | truncated))

    def run(self, seconds: float) -> Sample:
        self.step()  # warm-up
        calls = episodes = 0
        start = time.perf_counter()
        while (elapsed := time.perf_counter() - start) < seconds:
            episodes += self.step()
            calls += 1
        return Sample(calls * self.env.num_envs, episodes, float("nan"), elapsed)


# --- the worker (the peer's Python: gymnasium, numpy and PyFlyt only) ---------------------------


def serve(runner: Runner, hello: dict[str, Any], requests: IO[str], replies: IO[str]) -> None:
    """Answer JSON-line requests: {"run": seconds} with a Sample, {"quit": true} (or EOF) ends.

    `hello` is sent first: what the parent shows of the env (engine, agent step, rates).
    """

    def reply(message: dict[str, Any]) -> None:
        replies.write(json.dumps(message) + "\n")
        replies.flush()

    reply(hello)
    for line in requests:
        request = json.loads(line)
        if request.get("quit"):
            return
        reply(asdict(runner.run(float(request["run"]))))


def pyflyt_description(env: gym.Env) -> dict[str, Any]:
    """PyFlyt's engine, agent step and physics rate, read from a reset env and its Aviary."""
    unwrapped = env.unwrapped
    aviary = unwrapped.env  # PyFlyt's Aviary (a pybullet client), made by reset
    physics_steps = unwrapped.env_step_ratio * aviary.updates_per_step
    return {
        "env": env.spec.id,
        "engine": f"PyBullet {metadata.version('pybullet')} (PyFlyt {metadata.version('PyFlyt')})",
        "dt": unwrapped.env_step_ratio * aviary.step_period,
        "physics_hz": aviary.physics_hz,
        "physics_steps": physics_steps,
        "numpy": np.__version__,
    }


def pyflyt_worker(seed: int) -> None:
    """Serve PyFlyt's QuadX-Hover-v4 on this process's stdin and stdout."""
    protocol = os.fdopen(os.dup(sys.stdout.fileno()), "w")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())  # pybullet prints to fd 1: keep it clean
    import warnings

    warnings.filterwarnings("ignore")  # the env checker's warnings about PyFlyt's infos
    import PyFlyt.gym_envs  # noqa: F401 (registers the envs)

    loop = StepLoop(gym.make(PEER_ENV_ID, render_mode=None), seed)
    serve(loop, pyflyt_description(loop.env), sys.stdin, protocol)


# --- the parent ---------------------------------------------------------------------------------


class PeerError(RuntimeError):
    """The worker could not start or answer; the message ends with its stderr's last lines."""


class PeerWorker:
    """A worker process (`command`) driven over JSON lines; a Runner of the parent's loop."""

    def __init__(self, command: list[str], timeout: float = 120.0) -> None:
        self.log = tempfile.TemporaryFile(mode="w+")  # a file, not a pipe: it never fills
        self.process = subprocess.Popen(
            command,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self.log,
            text=True,
            bufsize=1,
        )
        self.timeout = timeout
        self.hello = self._read()

    def _read(self) -> dict[str, Any]:
        line = self.process.stdout.readline()
        if not line:
            self.process.wait(timeout=self.timeout)
            self.log.seek(0)
            tail = "\n".join(self.log.read().strip().splitlines()[-5:])
            raise PeerError(f"the peer worker exited with code {self.process.returncode}:\n{tail}")
        return json.loads(line)

    def run(self, seconds: float) -> Sample:
        self.process.stdin.write(json.dumps({"run": seconds}) + "\n")
        self.process.stdin.flush()
        return Sample(**self._read())

    def close(self) -> None:
        if self.process.poll() is None:
            try:
                self.process.stdin.write(json.dumps({"quit": True}) + "\n")
                self.process.stdin.close()
                self.process.wait(timeout=self.timeout)
            except (BrokenPipeError, subprocess.TimeoutExpired):
                self.process.kill()
                self.process.wait()
        self.log.close()


def best_samples(runners: dict[str, Runner], seconds: float, repeats: int) -> dict[str, Sample]:
    """The best (highest steps/s) of `repeats` runs of seconds / repeats for each runner.

    The runs are interleaved (every runner once, then again) so that a slow spell of the machine
    hits every figure alike.
    """
    best: dict[str, Sample] = {}
    for _ in range(repeats):
        for name, runner in runners.items():
            sample = runner.run(seconds / repeats)
            if name not in best or sample.rate > best[name].rate:
                best[name] = sample
    return best


def default_peer_python() -> str | None:
    """$INERTIAL_GYM_PEER_PYTHON, else the default venv's python if it exists."""
    if variable := os.environ.get(PEER_PYTHON_VARIABLE):
        return variable
    python = PEER_VENV / "bin" / "python"
    return str(python) if python.exists() else None


def install_commands(venv: Path, python: str = "python3") -> list[list[str]]:
    """Make a virtual environment at `venv` (no system packages) and install PyFlyt in it."""
    return [[python, "-m", "venv", str(venv)], [str(venv / "bin" / "pip"), "install", "PyFlyt"]]


def missing_peer_message(peer_python: str | None) -> str:
    where = f"no Python at {peer_python}" if peer_python else "no peer Python given"
    commands = "\n".join("    " + " ".join(c) for c in install_commands(PEER_VENV))
    return (
        f"PyFlyt peer skipped: {where}. Make it (about 20 s and 0.8 GB) with\n{commands}\n"
        f"or run this script with --install-peer (then --peer-python "
        f"{PEER_VENV / 'bin' / 'python'}, or {PEER_PYTHON_VARIABLE}, finds it)."
    )


def install_peer(venv: Path) -> str:
    """Run the install commands; the venv's python."""
    for command in install_commands(venv, sys.executable):
        print("+", " ".join(command), flush=True)
        subprocess.run(command, check=True)
    return str(venv / "bin" / "python")


@dataclass
class Row:
    """One env of the table: what the parent knows of it and how fast it stepped."""

    env: str
    engine: str
    dt: float
    physics_hz: float
    sample: Sample | None = None

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall second."""
        return self.sample.rate * self.dt

    def cells(self, peer: Row | None) -> list[str]:
        s = self.sample
        if np.isnan(s.reset_seconds):  # a batched env resets inside its steps
            reset_share = stepping = "n/a"
        else:
            reset_share = f"{s.reset_seconds / s.elapsed:.0%}"
            stepping = f"{s.steps / (s.elapsed - s.reset_seconds):,.0f}"
        episode = f"{s.steps / s.episodes:,.0f}" if s.episodes else f"> {s.steps:,}"
        if peer is None or peer is self:
            ratios = ["n/a" if peer is None else "-"] * 2
        else:
            ratios = [
                f"{s.rate / peer.sample.rate:.1f}",
                f"{self.real_time_factor / peer.real_time_factor:.1f}",
            ]
        return [
            self.env,
            self.engine,
            f"{self.dt:g}",
            f"{self.physics_hz:g}",
            f"{s.rate:,.0f}",
            f"{self.real_time_factor:,.1f}",
            episode,
            reset_share,
            stepping,
            *ratios,
        ]


HEADERS = [
    "env",
    "engine",
    "agent step (s)",
    "physics (Hz)",
    "steps/s",
    "sim s / wall s",
    "steps/episode",
    "reset share",
    "steps/s w/o resets",
    "ours/peer steps/s",
    "ours/peer sim s/s",
]


def report(args: argparse.Namespace) -> None:
    """Time our envs (and the peer's, if its Python runs) interleaved and print the table."""
    import mujoco

    from inertial_gym.evaluation import markdown_table

    env = gym.make(OUR_ENV_ID)
    dt, timestep = env.unwrapped.dt, env.unwrapped.model.opt.timestep
    engine = f"MuJoCo {mujoco.__version__}"
    rows = {"ours": Row(OUR_ENV_ID, engine, dt, 1 / timestep)}
    runners: dict[str, Runner] = {"ours": StepLoop(env, args.seed)}
    closers: list[Callable[[], None]] = [env.close]
    if args.num_envs:
        vector = gym.make_vec(
            OUR_ENV_ID, num_envs=args.num_envs, vectorization_mode="vector_entry_point"
        )
        rows["vector"] = Row(
            f"{OUR_ENV_ID} × {args.num_envs} (make_vec)",
            f"{engine} rollout, {vector.backend.nthread} threads",
            dt,
            1 / timestep,
        )
        runners["vector"] = VectorLoop(vector, args.seed)
        closers.append(vector.close)
    notes = []
    if args.peer_python and Path(args.peer_python).exists():
        command = [args.peer_python, __file__, "--worker", "pyflyt", "--seed", str(args.seed)]
        try:
            worker = PeerWorker(command)
        except PeerError as error:
            notes.append(f"PyFlyt peer skipped: {error}")
        else:
            closers.append(worker.close)
            hello = worker.hello
            rows["peer"] = Row(hello["env"], hello["engine"], hello["dt"], hello["physics_hz"])
            runners["peer"] = worker
            notes.append(
                f"peer: {hello['physics_steps']} PyBullet steps per agent step, "
                f"numpy {hello['numpy']} in {args.peer_python}"
            )
    else:
        notes.append(missing_peer_message(args.peer_python))
    try:
        samples = best_samples(runners, args.seconds, args.repeats)
    finally:
        for close in closers:
            close()
    for name, sample in samples.items():
        rows[name].sample = sample
    table = [row.cells(rows.get("peer")) for row in rows.values()]
    print(f"best of {args.repeats} interleaved runs of {args.seconds / args.repeats:.2g} s per env")
    print(f"{os.cpu_count()} CPUs; ours: numpy {np.__version__}, gymnasium {gym.__version__}\n")
    print(markdown_table(HEADERS, table))
    print(
        "\nsim s / wall s = steps/s × agent step; reset share: of the wall time; steps/s w/o"
        "\nresets: steps / (wall time - reset time). A reset's own simulation is not counted."
    )
    for note in notes:
        print(note)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(  # not common's: the worker runs without inertial_gym
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--seconds",
        type=float,
        default=10.0,
        help="time per env, all repeats together (s; default: 10)",
    )
    parser.add_argument(
        "--repeats", type=int, default=5, help="interleaved runs, best kept (default: 5)"
    )
    parser.add_argument(
        "--num-envs",
        type=int,
        default=256,
        help="worlds of our batched env's row (0: no such row; default: 256)",
    )
    parser.add_argument(
        "--peer-python",
        default=default_peer_python(),
        help=f"the Python with PyFlyt (default: ${PEER_PYTHON_VARIABLE}, else "
        f"{PEER_VENV}/bin/python if it exists)",
    )
    parser.add_argument(
        "--install-peer",
        nargs="?",
        type=Path,
        const=PEER_VENV,
        metavar="VENV",
        help=f"first make a venv with PyFlyt (default: {PEER_VENV}) and use it",
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of the random actions (default: 0)"
    )
    parser.add_argument("--worker", choices=["pyflyt"], help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.seconds <= 0 or args.repeats < 1 or args.num_envs < 0:
        parser.error("--seconds must be positive, --repeats at least 1, --num-envs at least 0")
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    if args.worker:
        pyflyt_worker(args.seed)
        return
    if args.install_peer:
        args.peer_python = install_peer(args.install_peer)
    report(args)


if __name__ == "__main__":
    main()
