"""What a user installs: the wheel's packages, data and console command (`inertial-gym`), the
install script's EGL check, what importing the envs costs, and learning_curves.py's --no-train.

The subprocess tests are marked slow (each starts a Python that imports the envs).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import imageio.v2 as imageio
import pytest
from conftest import load_script
from packaging.requirements import Requirement

import inertial_gym.cli
from inertial_gym.envs import DEFAULT_ENV_ID

ROOT = Path(__file__).resolve().parents[1]
CONSOLE = Path(sysconfig.get_path("scripts")) / "inertial-gym"
USER_PATH = "/usr/bin:/bin"  # a non-root user's PATH: no /sbin, no /usr/sbin (ldconfig)


def check_egl(*libraries: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["bash", str(ROOT / "scripts" / "check_egl.sh"), *libraries],
        env={**os.environ, "PATH": USER_PATH},
        capture_output=True,
        text=True,
        timeout=30,
    )


def test_check_egl_finds_mesa_egl_on_a_users_path() -> None:
    """install.sh's check (scripts/check_egl.sh) finds Mesa's EGL where `ldconfig` is not on the
    PATH, as for a non-root user; it used to call `ldconfig` by name and miss it there."""
    import ctypes.util

    if ctypes.util.find_library("EGL_mesa") is None:
        pytest.skip("Mesa's EGL (libegl-mesa0) is not installed here")
    done = check_egl()
    assert done.returncode == 0, done.stderr


def test_check_egl_names_a_missing_library() -> None:
    done = check_egl("libEGL.so.1", "libno_such_library.so.7")
    assert done.returncode == 1
    assert done.stderr.strip() == "not found: libno_such_library.so.7"


def copy_sources(target: Path) -> Path:
    """What the wheel is built from, copied (a build writes build/ and *.egg-info beside it)."""
    target.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, target / name)
    for name in ("inertial_gym", "models", "controllers", "envs"):
        shutil.copytree(ROOT / name, target / name, ignore=shutil.ignore_patterns("__pycache__"))
    return target


@pytest.mark.slow
def test_the_wheel_holds_the_data_and_the_console_command(tmp_path: Path) -> None:
    """The wheel builds without setuptools' "absent from the `packages` configuration" warning
    (it printed ~40 lines on every install), holds the hyperparameter files, the MJCF and the
    CLI, and declares the `inertial-gym` command."""
    setuptools = pytest.importorskip("setuptools")
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    build = tomllib.loads((ROOT / "pyproject.toml").read_text())["build-system"]
    (required,) = (r for r in map(Requirement, build["requires"]) if r.name == "setuptools")
    if not required.specifier.contains(setuptools.__version__):
        pytest.skip(f"setuptools {setuptools.__version__} here; the build needs {required}")
    source = copy_sources(tmp_path / "src")
    done = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation"]
        + ["-w", str(tmp_path / "dist"), str(source)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "absent from the `packages`" not in done.stdout + done.stderr
    (wheel,) = (tmp_path / "dist").glob("inertial_gym-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        (entry_points,) = (n for n in names if n.endswith(".dist-info/entry_points.txt"))
        console = archive.read(entry_points).decode()
    for algo in ("ppo", "sac", "td3"):
        assert f"inertial_gym/hyperparams/{algo}.yml" in names
    assert "inertial_gym/models/quadrotor.xml" in names
    assert {f"inertial_gym/cli/{m}.py" for m, _ in inertial_gym.cli.COMMANDS.values()} <= names
    assert "inertial-gym = inertial_gym.cli:main" in console


def console(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """The installed `inertial-gym` with `args`, MUJOCO_GL=egl."""
    assert CONSOLE.is_file(), f"{CONSOLE} is missing: reinstall (pip install -e .)"
    return subprocess.run(
        [str(CONSOLE), *args],
        cwd=cwd,
        env={**os.environ, "MUJOCO_GL": "egl"},
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.mark.slow
def test_console_command_lists_its_commands_and_their_help() -> None:
    done = console("--help")
    assert done.returncode == 0, done.stderr
    for name in inertial_gym.cli.COMMANDS:
        assert f"\n    {name} " in done.stdout, done.stdout
    done = console("run", "--help")
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: inertial-gym run ")
    assert "--episodes" in done.stdout and "--video" in done.stdout


@pytest.mark.slow
def test_console_command_runs_the_baseline_and_writes_its_video(tmp_path: Path) -> None:
    video = tmp_path / "videos" / "{env}.mp4"
    done = console(
        "run", "--env", DEFAULT_ENV_ID, "--episodes", "1", "--video", str(video),
        "--video-seconds", "0.5", cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "## Summary" in done.stdout and "| yes " in done.stdout
    path = tmp_path / "videos" / "quadrotor.mp4"
    with imageio.get_reader(path) as reader:
        frames = [frame for frame in reader]
    assert len(frames) == 13  # 0.5 s at 25 fps, and the frame at t = 0
    assert not (tmp_path / "out").exists()  # nothing written where the default video goes


@pytest.mark.parametrize("name", list(inertial_gym.cli.COMMANDS))
def test_every_command_parses_its_own_arguments(
    name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """`inertial-gym NAME --help` reaches NAME's parser, which names itself after the command."""
    with pytest.raises(SystemExit) as done:
        inertial_gym.cli.main([name, "--help"])
    assert done.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: inertial-gym {name} ")


@pytest.mark.slow
def test_importing_the_envs_does_not_import_scipy_integrate() -> None:
    """scipy.integrate (most of what importing the envs cost) serves the agreement checks'
    reference solution only: the env modules must not pull it in."""
    code = "import sys, inertial_gym.envs; print(sorted(m for m in sys.modules if 'scipy' in m))"
    done = subprocess.run(
        [sys.executable, "-c", code],
        env={**os.environ, "MUJOCO_GL": "egl"},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert "scipy.integrate" not in done.stdout, done.stdout


def test_learning_curves_without_runs_says_so_and_writes_nothing(tmp_path: Path) -> None:
    """--no-train with no finished run: one error line naming what was looked for, no files
    (it used to print "written" over an empty README)."""
    learning_curves = load_script("learning_curves")
    out, policies = tmp_path / "out", tmp_path / "policies"
    with pytest.raises(SystemExit) as done:
        learning_curves.main(
            ["--no-train", "--seeds", "0", "1", "--runs", str(tmp_path / "runs")]
            + ["--out", str(out), "--policies", str(policies)]
        )
    message = str(done.value.code)
    assert message.startswith(f"error: no finished run of {DEFAULT_ENV_ID}")
    assert f"{tmp_path / 'runs'}/quadrotor_ppo_seed{{0,1}}/model.zip" in message
    assert not out.exists() and not policies.exists()


def test_evaluate_command_writes_how_it_was_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`inertial-gym evaluate` (no policies there: the baseline alone) says in its report that
    it wrote it, with its arguments, so that the report can be reproduced."""
    args = ["--env", "inertial_gym/Parallelepiped-v2", "--episodes", "1", "--plants", "nominal"]
    args += ["--policies", str(tmp_path), "--out", str(tmp_path), "--no-plots"]
    inertial_gym.cli.main(["evaluate", *args])
    assert f"written: {tmp_path / 'evaluation.md'}" in capsys.readouterr().out
    report = (tmp_path / "evaluation.md").read_text()
    assert f"Written by `inertial-gym evaluate {' '.join(args)}`" in report


@pytest.mark.slow
def test_train_command_writes_how_it_was_run(tmp_path: Path) -> None:
    """The smallest `inertial-gym train` run: its metadata names the command that made it, not
    scripts/train.py with the subcommand as its first argument."""
    pytest.importorskip("stable_baselines3")
    import yaml

    args = ["--set", "n_timesteps=64", "n_envs=2", "n_steps=32", "batch_size=32"]
    args += ["--eval-episodes", "1", "--out", str(tmp_path / "run"), "--no-progress"]
    inertial_gym.cli.main(["train", *args])
    metadata = yaml.safe_load((tmp_path / "run" / "model.yml").read_text())
    assert metadata["command"] == f"inertial-gym train {' '.join(args)}"


PRIVATE_READS_ALLOWED = {
    # a copy of its own class's instance, set up as the class's constructor would
    ("envs/perturbations.py", "one._index"),
    # the base class's own hooks, compared with a subclass's to refuse a vehicle without a task
    ("envs/base.py", "base._sample_task"),
    ("envs/base.py", "base._sample_tasks"),
    # Warp's flag for a batched model field, set as mujoco_warp.put_model sets it
    ("envs/physics_warp.py", "array._is_batched"),
}
"""The package's reads of another object's private names, each justified (issue 24: at most
5); namedtuples' `_replace` is their public API and not counted."""


def test_no_module_reads_another_objects_private_names() -> None:
    """Attributes named `_x` read on anything but self, cls or super(), and names `_x`
    imported from another module, across the package's sources (envs, models, controllers,
    inertial_gym), against `PRIVATE_READS_ALLOWED`: a new reach-in (a module's private
    function, another object's state) fails here."""
    import ast

    found = set()
    for folder in ("envs", "models", "controllers", "inertial_gym"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.ImportFrom) and node.module != "__future__":
                    for alias in node.names:
                        if alias.name.startswith("_") and not alias.name.startswith("__"):
                            found.add((path.relative_to(ROOT).as_posix(), alias.name))
                if not isinstance(node, ast.Attribute) or not node.attr.startswith("_"):
                    continue
                if node.attr.startswith("__") or node.attr == "_replace":
                    continue
                owner = node.value
                if isinstance(owner, ast.Name) and owner.id in ("self", "cls"):
                    continue
                if isinstance(owner, ast.Call) and getattr(owner.func, "id", None) == "super":
                    continue
                found.add((path.relative_to(ROOT).as_posix(), ast.unparse(node)))
    assert found == PRIVATE_READS_ALLOWED
    assert len(PRIVATE_READS_ALLOWED) <= 5
