"""The scripts end to end (in subprocesses, as a user runs them) and their shared helpers.

Videos are read back with imageio to check their frame count, size and content. A missing EGL is
simulated two ways: empty libEGL.so* files first on LD_LIBRARY_PATH (libegl1 not installed:
importing mujoco fails) and a libglvnd vendor list that names no driver (libegl-mesa0 not
installed: creating the context fails).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

import gymnasium as gym
import imageio.v2 as imageio
import numpy as np
import pytest

import inertial_gym.envs  # noqa: F401 (registers the envs)
from inertial_gym import evaluation, policies
from inertial_gym.envs import DEFAULT_ENV_ID

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "scripts"
ENV_ID = DEFAULT_ENV_ID
SUMMARY_LABELS = ("return", "final pos. err. (m)", "mean att. err. (rad)", "success", "steps")


def run_script(name: str, *args: str, env: dict[str, str] | None = None, check: bool = True):
    """Run scripts/`name` with MUJOCO_GL=egl (plus `env`) from the repository root."""
    environment = {**os.environ, "MUJOCO_GL": "egl", **(env or {})}
    result = subprocess.run(
        [sys.executable, str(SCRIPTS / name), *args],
        cwd=ROOT,
        env=environment,
        capture_output=True,
        text=True,
        timeout=120,
    )
    if check:
        assert result.returncode == 0, result.stderr
    return result


def read_video(path: Path) -> tuple[list[np.ndarray], dict]:
    """All frames of an mp4 and its metadata (iterated: the reader's length is unknown)."""
    assert path.is_file() and path.stat().st_size > 0
    with imageio.get_reader(path) as reader:
        frames = [frame for frame in reader]  # not list(reader): it asks for a length (inf)
        return frames, reader.get_meta_data()


@pytest.mark.slow
def test_run_baseline_prints_tables_and_writes_video(tmp_path: Path) -> None:
    video = tmp_path / "{env}.mp4"
    result = run_script(
        "run_baseline.py",
        *("--episodes", "1", "--video", str(video), "--video-seconds", "1", "--video-fps", "10"),
    )
    assert "## Episodes" in result.stdout and "## Summary" in result.stdout
    for label in SUMMARY_LABELS:
        assert label in result.stdout
    episode_rows = [line for line in result.stdout.splitlines() if line.startswith(f"| {ENV_ID}")]
    assert len(episode_rows) == 2  # one episode, one summary
    frames, meta = read_video(tmp_path / "quadrotor.mp4")
    assert len(frames) == 10 and meta["fps"] == 10
    assert all(frame.shape == (480, 640, 3) for frame in frames)
    assert frames[0].std() > 10, "the frame is blank"


@pytest.mark.slow
def test_run_baseline_runs_a_saved_sb3_model(tmp_path: Path) -> None:
    ppo = pytest.importorskip("stable_baselines3").PPO
    path = tmp_path / "ppo_tiny.zip"
    ppo("MlpPolicy", gym.make(ENV_ID), policy_kwargs={"net_arch": [8]}, device="cpu").save(path)
    result = run_script("run_baseline.py", "--episodes", "1", "--no-video", "--policy", str(path))
    assert f"policy {path}" in result.stdout and ENV_ID in result.stdout
    assert "over 1 episode per env" in result.stdout  # not "1 episodes"


@pytest.mark.slow
def test_render_video_writes_the_requested_frames(tmp_path: Path) -> None:
    out = tmp_path / "clip.mp4"
    result = run_script(
        "render_video.py", "--seconds", "1", "--width", "320", "--height", "240", "--out", str(out)
    )
    frames, meta = read_video(out)
    fps = gym.make(ENV_ID).metadata["render_fps"]
    assert len(frames) == fps and meta["fps"] == fps  # one frame a step for 1 s
    assert all(frame.shape == (240, 320, 3) for frame in frames)
    assert frames[0].std() > 10, "the frame is blank"
    assert str(out) in result.stdout and f"{fps} frames" in result.stdout


@pytest.mark.slow
@pytest.mark.parametrize(
    "args",
    [("--width", "321"), ("--camera", "no_such_camera"), ("--fps", "1000"), ("--policy", "x.zip")],
)
def test_render_video_rejects_bad_arguments(tmp_path: Path, args: tuple[str, str]) -> None:
    result = run_script("render_video.py", *args, "--out", str(tmp_path / "x.mp4"), check=False)
    assert result.returncode != 0 and "error:" in result.stderr
    assert not (tmp_path / "x.mp4").exists()


@pytest.mark.slow
def test_benchmark_prints_every_column() -> None:
    result = run_script("benchmark.py", "--seconds", "0.05", "--repeats", "1", "--batch", "8")
    header = next(line for line in result.stdout.splitlines() if line.startswith("| env "))
    for column in ("gym.make", "unwrapped", "raw mj_step", "make/raw", "overhead", "baseline"):
        assert column in header
    row = next(line for line in result.stdout.splitlines() if line.startswith(f"| {ENV_ID}"))
    assert "n/a" not in row and row.count("|") == header.count("|")


@pytest.mark.slow
def test_benchmark_overhead_prints_hopper_and_the_env() -> None:
    result = run_script(
        "benchmark_overhead.py",
        "--env",
        "inertial_gym/Parallelepiped-v2",
        "--steps",
        "50",
        "--rounds",
        "1",
    )
    assert "| Hopper-v5 " in result.stdout and "| Parallelepiped-v2 " in result.stdout
    assert "/ Hopper-v5" in result.stdout


@pytest.mark.slow  # builds the tree of HEAD with pip
def test_benchmark_overhead_against_a_revision_measures_both_trees() -> None:
    result = run_script(
        "benchmark_overhead.py",
        "--env",
        "inertial_gym/Quadrotor-v2",
        "--steps",
        "50",
        "--rounds",
        "1",
        "--against",
        "HEAD",
    )
    assert "HEAD: overhead" in result.stdout and "this tree / HEAD" in result.stdout


def test_benchmarks_against_a_revision_tabulate_both_trees() -> None:
    """`--against REV` (benchmark.py, benchmark_batched.py): the rounds' figures of both trees
    side by side, with their ratio (the rounds themselves run through scripts/trees.py, whose
    whole path the benchmark_overhead test above runs against HEAD)."""
    from conftest import load_script

    env_id = "inertial_gym/Quadrotor-v2"
    single = {"make": 8e3, "unwrapped": 9e3, "raw": 4e4, "call": 1e4}
    results = {
        "this tree": [{env_id: single}, {env_id: {**single, "make": 1e4}}],
        "REV": [{env_id: {**single, "make": 5e3}}] * 2,
    }
    headers, rows = load_script("benchmark").compared(results, [env_id])
    assert "this tree / REV" in headers and len(rows[0]) == len(headers)
    assert rows[0][1:4] == ["10,000", "5,000", "2.00"]  # the best round of each tree
    batched = {"2": {"env": 6e3, "calls": 8e3, "50": 9e3, "rollout": 9e3, "single": 3e3}}
    results = {
        "this tree": [{env_id: batched}] * 3,
        "REV": [{env_id: {"2": {**batched["2"], "env": 3e3}}}] * 3,
    }
    headers, rows = load_script("benchmark_batched").compared(results, [env_id])
    assert "this tree / REV" in headers and len(rows[0]) == len(headers)
    assert rows[0][:5] == ["Quadrotor-v2", "2", "6,000", "3,000", "2.00"]


def test_benchmark_batched_prints_its_table() -> None:
    result = run_script(
        "benchmark_batched.py",
        "--env",
        "inertial_gym/Torpedo-v0",
        "--num-envs",
        "1",
        "4",
        "--seconds",
        "0.1",
        "--repeats",
        "1",
    )
    lines = result.stdout.splitlines()
    header = next(line for line in lines if line.startswith("| env "))
    rows = [line for line in lines if line.startswith("| Torpedo-v0 ")]
    assert [row.split("|")[2].strip() for row in rows] == ["1", "4"]
    for row in rows:
        rates = [float(cell.strip().replace(",", "")) for cell in row.split("|")[3:7]]
        assert min(rates) > 0 and row.count("|") == header.count("|")


@pytest.mark.slow
def test_benchmark_resets_prints_nominal_and_drawn_plants() -> None:
    result = run_script("benchmark_resets.py", "--num-envs", "4")
    rows = [line.split("|") for line in result.stdout.splitlines() if "| Quadrotor-v1 |" in line]
    assert [row[3].strip() for row in rows] == ["nominal", "drawn"]
    for row in rows:
        assert float(row[6].strip().replace(",", "")) > 0  # µs per world reset


@pytest.mark.slow
def test_benchmark_ppo_runs_and_writes_its_figures(tmp_path: Path) -> None:
    """A tiny run (two PPO updates per env kind): the table, the JSON and the plot."""
    out = tmp_path / "ppo"
    result = run_script(
        "benchmark_ppo.py",
        "--max-steps",
        "4096",
        "--eval-every",
        "2048",
        "--eval-worlds",
        "4",
        "--batched-envs",
        "16",
        "--out",
        str(out),
    )
    assert "| batched    | 16 " in result.stdout and "| subprocess | 2 " in result.stdout
    figures = json.loads((out / "ppo_wallclock.json").read_text())
    assert figures["target_m"] > 0 and [r["vec_env"] for r in figures["runs"]] == [
        "batched",
        "subprocess",
    ]
    assert all(len(r["history"]) >= 1 for r in figures["runs"])
    assert (out / "ppo_wallclock.png").stat().st_size > 10_000


@pytest.fixture(params=["libEGL missing", "no EGL driver"])
def missing_egl(request: pytest.FixtureRequest, tmp_path: Path) -> dict[str, str]:
    """Environment variables under which this process's EGL cannot work."""
    if request.param == "libEGL missing":
        for name in ["libEGL.so", *(f"libEGL.so.{i}" for i in range(10))]:
            (tmp_path / name).touch()  # dlopen stops at the first file found, and fails on it
        return {
            "LD_LIBRARY_PATH": os.pathsep.join(
                [str(tmp_path), os.environ.get("LD_LIBRARY_PATH", "")]
            )
        }
    return {"__EGL_VENDOR_LIBRARY_FILENAMES": str(tmp_path / "none.json")}


@pytest.mark.slow
def test_missing_egl_exits_with_one_line(tmp_path: Path, missing_egl: dict[str, str]) -> None:
    out = tmp_path / "x.mp4"
    result = run_script(
        "render_video.py", "--seconds", "0.1", "--out", str(out), env=missing_egl, check=False
    )
    if result.returncode == 0:
        pytest.skip("this machine's libEGL ignores the simulation")
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: offscreen rendering needs EGL")
    assert "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri" in lines[0]
    assert not out.exists()


def test_sb3_algorithm_is_read_from_the_zip(tmp_path: Path) -> None:
    sb3 = pytest.importorskip("stable_baselines3")
    env = gym.make(ENV_ID)
    for name in policies.SB3_ALGORITHMS:
        kwargs = {"policy_kwargs": {"net_arch": [8]}, "device": "cpu"}
        if name in ("SAC", "TD3", "DDPG"):
            kwargs["buffer_size"] = 10
        path = tmp_path / f"{name}.zip"
        getattr(sb3, name)("MlpPolicy", env, **kwargs).save(path)
        assert policies.sb3_algorithm(path) == name
        policy = policies.load_policy(env, str(path))
        assert type(policy.model).__name__ == name
        action, _ = policy.predict(env.reset(seed=0)[0], deterministic=True)
        assert env.action_space.contains(action)
    (tmp_path / "bad.zip").write_text("not a zip")
    with pytest.raises(ValueError, match="not a stable-baselines3 model"):
        policies.load_policy(env, str(tmp_path / "bad.zip"))


def test_markdown_table_pads_columns() -> None:
    table = evaluation.markdown_table(["a", "long header"], [["xyz", "1"]])
    assert table.splitlines() == [
        "| a   | long header |",
        "| --- | ----------- |",
        "| xyz | 1           |",
    ]


@pytest.mark.slow
def test_zero_policy_shows_passive_dynamics() -> None:
    """--policy zero: no actuation, e.g. the parallelepiped of ex. 16.5 keeps tumbling (it never
    reaches its target attitude, unlike the baseline)."""
    common_args = ("--env", "inertial_gym/Parallelepiped-v0", "--scenario", "book",
                   "--episodes", "1", "--no-video")  # fmt: skip
    zero = run_script("run_baseline.py", *common_args, "--policy", "zero")
    baseline = run_script("run_baseline.py", *common_args)
    assert "policy zero" in zero.stdout and "| no " in zero.stdout
    assert "| yes " in baseline.stdout


# -- train.py: a bad input is one line and exit status 2, with nothing written -----------------
TRAIN_BUDGET = ("n_timesteps=64", "n_envs=2", "n_steps=32", "batch_size=32")
"""The smallest run: --set values after these replace them."""
BAD_TRAINING_VALUES = {
    "env_kwargs={imu: 1}": "imu",
    "env_kwargs={action_delay: 1000000000}": "action_delay",
    "env_kwargs={wnd: 1}": "did you mean 'wind'?",
    "env_kwargs=5": "env_kwargs",
    "learning_rate=abc": "learning_rate",
    "learning_rate=-1": "learning_rate",
    "clip_range=abc": "clip_range",
    "n_steps=-5": "n_steps",
    "batch_size=0": "batch_size",
    "n_epochs=1.5": "n_epochs",
    "n_envs=abc": "n_envs",
    "n_timesteps=2.5": "n_timesteps",
    "gamma=abc": "gamma",
    "normalize=abc": "normalize",
    "critic_warmup=abc": "critic_warmup",
    "seed=3": "seed",
    "policy=Foo": "Foo",
    "policy_kwargs=5": "policy_kwargs",
    "policy_kwargs={net_arch: abc}": "net_arch",
    "policy_kwargs={net_arch: [a]}": "net_arch",
    "policy_kwargs={net_arch: {pi: 8}}": "net_arch",
    "policy_kwargs={activation_fn: relu}": "activation_fn",
    "policy_kwargs={foo: 1}": "foo",
}


@pytest.fixture(scope="module")
def train_script():
    from conftest import load_script

    pytest.importorskip("stable_baselines3")
    return load_script("train")


def train_refuses(train_script, capsys, out: Path, *args: str) -> str:
    """train.main(args) in this process exits with status 2 and one `error:` line, and
    leaves `out` as it was (absent, or its files unchanged); returns the line."""
    before = sorted((p, p.stat().st_mtime_ns) for p in out.rglob("*")) if out.exists() else None
    capsys.readouterr()
    with pytest.raises(SystemExit) as exited:
        train_script.main([*args, "--out", str(out), "--no-progress"])
    lines = capsys.readouterr().err.strip().splitlines()
    assert exited.value.code == 2, lines
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    if before is None:
        assert not out.exists()
    else:
        assert sorted((p, p.stat().st_mtime_ns) for p in out.rglob("*")) == before
    return lines[0]


@pytest.mark.parametrize("value", list(BAD_TRAINING_VALUES))
def test_train_refuses_a_bad_set_value_in_one_line(train_script, capsys, tmp_path, value):
    line = train_refuses(train_script, capsys, tmp_path / "run", "--set", *TRAIN_BUDGET, value)
    assert BAD_TRAINING_VALUES[value] in line


def test_train_refuses_a_network_that_does_not_fit_init_from_or_resume(
    train_script, capsys, tmp_path
):
    """A net_arch other than the source's: refused before --init-from's run directory is made,
    and before --resume touches the run it would go on."""
    run = tmp_path / "run"
    budget = ["--checkpoint-freq", "32", "--eval-episodes", "1", "--set", *TRAIN_BUDGET]
    train_script.main([*budget, "--out", str(run), "--no-progress"])
    assert (run / "model.zip").is_file()
    narrow = "policy_kwargs={net_arch: [8]}"
    line = train_refuses(
        train_script,
        capsys,
        tmp_path / "staged",
        *budget,
        narrow,
        "--init-from",
        str(run / "model.zip"),
    )
    assert "init_from" in line
    line = train_refuses(train_script, capsys, run, *budget, narrow, "--resume")
    assert "resume" in line and "net_arch" in line


@pytest.mark.slow
def test_train_names_the_env_error_over_subprocesses(tmp_path):
    """A bad env keyword under --vec-env subprocess: the env's own message, not a worker's
    broken pipe."""
    out = tmp_path / "run"
    args = ("--vec-env", "subprocess", "--set", *TRAIN_BUDGET, "env_kwargs={imu: 1}")
    result = run_script("train.py", *args, "--out", str(out), check=False)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "imu" in lines[0], lines
    assert not out.exists()


@pytest.mark.parametrize(
    "script",
    [
        "train",
        "run_baseline",
        "evaluate",
        "render_video",
        "benchmark",
        "benchmark_batched",
        "benchmark_overhead",
        "benchmark_ppo",
        "integral_baseline",
        "learning_curves",
    ],
)
def test_usage_lists_the_env_ids_once(script, capsys):
    """argparse's choices would list every id in the usage line and again in --env's help."""
    from conftest import load_script

    module = load_script(script)
    parse = getattr(module, "parse_args", None) or module.main
    with pytest.raises(SystemExit):
        parse(["--help"])
    text = capsys.readouterr().out
    assert "inertial_gym/" not in text.split("\n\n")[0]  # the usage lines
    env_help = re.search(r"\n  --env ID(.*?)(\n  -|\Z)", text, re.S)[1]
    listed = re.findall(r"inertial_gym/\w+-v\d+", env_help)
    default = re.search(r"\(default: (inertial_gym/\w+-v\d+)", env_help)
    counts = Counter(listed)
    if default:
        counts[default[1]] -= 1
    assert len(counts) >= 3 and set(counts.values()) == {1}, counts  # once each in --env's help
