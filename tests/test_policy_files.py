"""Policy files are data: loading one (`load_policy`, `train(init_from=...)`) runs no code from
them, and a corrupt or mismatched file is a ValueError that names it.

The files are copies of the committed quadrotor policies in results/policies/ (an SB3 zip, its
VecNormalize statistics and train.py's .yml), damaged one way at a time.
"""

from __future__ import annotations

import base64
import io
import json
import pickle
import re
import shutil
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

from inertial_gym import policies, training

sb3 = pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")

QUAD = "inertial_gym/Quadrotor-v2"
HELI = "inertial_gym/Helicopter-v2"
COMMITTED = Path(__file__).resolve().parents[1] / "results" / "policies"
ZOO_NAME = "inertial_gym-Quadrotor-v2"
"""The RL Zoo's name of the quadrotor's env: its id with "/" as "-"."""


class Touch:
    """Unpickled, it creates `path`: what a hostile pickle could do, made harmless."""

    def __init__(self, path: Path) -> None:
        self.path = str(path)

    def __reduce__(self):
        return open, (self.path, "a")


def copy_policy(name: str, folder: Path, stem: str | None = None) -> Path:
    """The committed policy NAME's zip, statistics and .yml in `folder` as STEM.*."""
    folder.mkdir(parents=True, exist_ok=True)
    stem = stem or name
    for ext in ("zip", "vecnormalize.pkl", "yml"):
        shutil.copy(COMMITTED / f"{name}.{ext}", folder / f"{stem}.{ext}")
    return folder / f"{stem}.zip"


def rewrite_zip(path: Path, **entries: bytes | None) -> None:
    """The zip at `path` with `entries` replaced (None: removed)."""
    with zipfile.ZipFile(path) as archive:
        kept = {name: archive.read(name) for name in archive.namelist()}
    for name, content in entries.items():
        kept.pop(name, None)
        if content is not None:
            kept[name] = content
    with zipfile.ZipFile(path, "w") as archive:
        for name, content in kept.items():
            archive.writestr(name, content)


def read_data(path: Path) -> dict:
    with zipfile.ZipFile(path) as archive:
        return json.loads(archive.read("data"))


def saved_statistics(path: Path):
    """The VecNormalize statistics at `path` (SB3's own reader: the committed files are ours)."""
    with open(path, "rb") as file:
        return pickle.load(file)


def write_statistics(stats, path: Path) -> None:
    """`stats` (a VecNormalize without its env) pickled as VecNormalize.save writes it."""
    stats.venv, stats.class_attributes, stats.returns = None, {}, np.zeros(1)
    with open(path, "wb") as file:
        pickle.dump(stats, file)


SB3_ACTING = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}
"""SB3 `load`'s custom objects for acting: the committed zips' schedules unread."""


def observations(n: int = 64) -> np.ndarray:
    """Observations on the quadrotor's scale (positions in m, rates in rad/s: order 1)."""
    return np.random.default_rng(0).normal(size=(n, 39))


# -- the safe loader acts as SB3's ----------------------------------------------------------------
@pytest.mark.parametrize("name", ["quadrotor_ppo", "quadrotor_ppo_residual"])
def test_the_committed_policies_act_as_sb3s_loader_makes_them(name):
    """The network built from the env's spaces and the saved JSON hyperparameters, with the
    weights of policy.pth, gives SB3 `load`'s actions bit for bit (the same float32 network on
    the same inputs)."""
    path = COMMITTED / f"{name}.zip"
    loaded = policies.load_policy(gym.make(QUAD), str(path))
    reference = sb3.PPO.load(path, device="cpu", custom_objects=SB3_ACTING)
    x = loaded.normalize(observations())
    for deterministic in (True, False):
        torch.manual_seed(0)
        ours = loaded.model.predict(x, deterministic=deterministic)[0]
        torch.manual_seed(0)
        theirs = reference.predict(x, deterministic=deterministic)[0]
        np.testing.assert_array_equal(ours, theirs)
    np.testing.assert_array_equal(
        loaded.normalize(x),
        saved_statistics(COMMITTED / f"{name}.vecnormalize.pkl").normalize_obs(x),
    )


@pytest.mark.parametrize("algo", policies.SB3_ALGORITHMS)
def test_models_whose_policy_kwargs_sb3_pickled_load_and_act_as_saved(algo, tmp_path):
    """A class among the policy_kwargs (activation_fn, A2C's RMSprop) makes SB3 pickle them
    whole; the loader reads the readable copy it writes beside the pickle: the same actions."""
    env = gym.make(QUAD)
    kwargs = {"policy_kwargs": {"net_arch": [8, 8], "activation_fn": torch.nn.Tanh}}
    if algo in ("SAC", "TD3", "DDPG"):
        kwargs["buffer_size"] = 10
    model = getattr(sb3, algo)("MlpPolicy", env, device="cpu", seed=0, **kwargs)
    path = tmp_path / f"{algo}.zip"
    model.save(path)
    assert ":serialized:" in read_data(path)["policy_kwargs"]
    loaded = policies.load_policy(env, str(path))
    assert loaded.model.policy_kwargs["activation_fn"] is torch.nn.Tanh
    x = observations(8)
    np.testing.assert_array_equal(loaded.predict(x)[0], model.predict(x, deterministic=True)[0])


# -- no code runs ---------------------------------------------------------------------------------
def test_a_pickle_as_the_statistics_runs_no_code(tmp_path):
    path = copy_policy("quadrotor_ppo", tmp_path)
    marker = tmp_path / "touched"
    policies.vecnormalize_path(path).write_bytes(pickle.dumps(Touch(marker)))
    with pytest.raises(ValueError, match=re.escape(str(policies.vecnormalize_path(path)))):
        policies.load_policy(gym.make(QUAD), str(path))
    assert not marker.exists()


def test_a_pickle_hidden_in_the_statistics_runs_no_code(tmp_path):
    """The hostile object inside genuine statistics (as an attribute of the VecNormalize)."""
    path = copy_policy("quadrotor_ppo", tmp_path)
    marker = tmp_path / "touched"
    stats = saved_statistics(policies.vecnormalize_path(path))
    stats.payload = Touch(marker)
    write_statistics(stats, policies.vecnormalize_path(path))
    with pytest.raises(ValueError, match="not allowed"):
        policies.load_policy(gym.make(QUAD), str(path))
    assert not marker.exists()


def test_a_pickle_in_the_zips_data_runs_no_code(tmp_path):
    """SB3 cloudpickles what JSON cannot hold into the `data` entry; the loader needs none of
    it to act, so it reads the policy without unpickling the hostile item."""
    path = copy_policy("quadrotor_ppo", tmp_path)
    marker = tmp_path / "touched"
    data = read_data(path)
    payload = base64.b64encode(pickle.dumps(Touch(marker))).decode()
    data["ep_info_buffer"] = {":type:": "<class 'collections.deque'>", ":serialized:": payload}
    data["policy_kwargs"] = {
        ":type:": "<class 'dict'>",
        ":serialized:": payload,
        **data["policy_kwargs"],
    }
    rewrite_zip(path, data=json.dumps(data).encode())
    policy = policies.load_policy(gym.make(QUAD), str(path))
    assert not marker.exists()
    x = observations(4)
    reference = policies.load_policy(gym.make(QUAD), str(COMMITTED / "quadrotor_ppo.zip"))
    np.testing.assert_array_equal(policy.predict(x)[0], reference.predict(x)[0])


def test_a_pickle_as_the_weights_runs_no_code(tmp_path):
    path = copy_policy("quadrotor_ppo", tmp_path)
    marker = tmp_path / "touched"
    rewrite_zip(path, **{"policy.pth": _torch_bytes(Touch(marker))})
    with pytest.raises(ValueError, match=re.escape(str(path))):
        policies.load_policy(gym.make(QUAD), str(path))
    assert not marker.exists()


# -- statistics and their layout ------------------------------------------------------------------
@pytest.mark.parametrize("shape", [(42,), (1,)])
def test_statistics_of_another_observation_shape_are_refused(shape, tmp_path):
    """(42,): the IMU's observations, which failed at predict; (1,): broadcast over the 39
    observations, which normalised them wrongly in silence."""
    from stable_baselines3.common.running_mean_std import RunningMeanStd

    path = copy_policy("quadrotor_ppo", tmp_path)
    stats = saved_statistics(policies.vecnormalize_path(path))
    stats.obs_rms = RunningMeanStd(shape=shape)
    write_statistics(stats, policies.vecnormalize_path(path))
    with pytest.raises(ValueError, match=rf"shape \({shape[0]},\).*\(39,\)"):
        policies.load_policy(gym.make(QUAD), str(path))


def test_other_statistics_of_another_shape_are_refused(tmp_path):
    """`learning.with_statistics` (a network with another checkpoint's statistics)."""
    from stable_baselines3.common.running_mean_std import RunningMeanStd

    from inertial_gym import learning

    stats = saved_statistics(COMMITTED / "quadrotor_ppo.vecnormalize.pkl")
    stats.obs_rms = RunningMeanStd(shape=(1,))
    with pytest.raises(ValueError, match=r"shape \(1,\)"):
        learning.with_statistics(gym.make(QUAD), COMMITTED / "quadrotor_ppo.zip", stats)


def test_an_unrelated_runs_statistics_are_not_picked_up(tmp_path):
    """my_policy.zip beside a folder with a vecnormalize.pkl is not the RL Zoo's layout."""
    path = tmp_path / "my_policy.zip"
    shutil.copy(COMMITTED / "quadrotor_ppo.zip", path)
    (tmp_path / "other_run").mkdir()
    shutil.copy(
        COMMITTED / "quadrotor_ppo_residual.vecnormalize.pkl",
        tmp_path / "other_run" / "vecnormalize.pkl",
    )
    assert policies.find_vecnormalize(path) is None
    assert policies.load_policy(gym.make(QUAD), str(path)).normalizer is None


def test_the_rl_zoos_layout_gives_its_final_and_best_models_its_statistics(tmp_path):
    """logs/ppo/ENV_1/{ENV.zip, best_model.zip, ENV/vecnormalize.pkl, ENV/config.yml}: the
    layout rl_zoo3's ExperimentManager writes; its checkpoints have no statistics of their
    own, and a run folder not named after ENV is not its layout."""
    run = tmp_path / "logs" / "ppo" / f"{ZOO_NAME}_1"
    (run / ZOO_NAME).mkdir(parents=True)
    statistics = run / ZOO_NAME / "vecnormalize.pkl"
    shutil.copy(COMMITTED / "quadrotor_ppo.vecnormalize.pkl", statistics)
    (run / ZOO_NAME / "config.yml").write_text("normalize: true\n")
    for name in (f"{ZOO_NAME}.zip", "best_model.zip", "rl_model_512_steps.zip"):
        shutil.copy(COMMITTED / "quadrotor_ppo.zip", run / name)
    assert policies.find_vecnormalize(run / f"{ZOO_NAME}.zip") == statistics
    assert policies.find_vecnormalize(run / "best_model.zip") == statistics
    assert policies.find_vecnormalize(run / "rl_model_512_steps.zip") is None
    x = observations(4)
    loaded = policies.load_policy(gym.make(QUAD), str(run / "best_model.zip"))
    np.testing.assert_array_equal(
        loaded.normalize(x), saved_statistics(statistics).normalize_obs(x)
    )
    elsewhere = tmp_path / "runs" / "mine"
    shutil.copytree(run, elsewhere)
    assert policies.find_vecnormalize(elsewhere / "best_model.zip") is None


# -- every corrupt input is a ValueError naming its file ------------------------------------------
def _yml(text: str):
    return lambda path: (policies.policy_metadata_path(path).write_text(text), ".yml")[1]


def _statistics(content):
    def damage(path):
        pkl = policies.vecnormalize_path(path)
        pkl.write_bytes(content(pkl) if callable(content) else pickle.dumps(content))
        return ".vecnormalize.pkl"

    return damage


def _zip(**entries):
    def damage(path):
        rewrite_zip(path, **{k.replace("_pth", ".pth"): v for k, v in entries.items()})
        return ".zip"

    return damage


def _torch_bytes(content) -> bytes:
    buffer = io.BytesIO()
    torch.save(content, buffer)
    return buffer.getvalue()


def _policy_kwargs(**changes):
    def damage(path):
        data = read_data(path)
        data["policy_kwargs"].update(changes)
        rewrite_zip(path, data=json.dumps(data).encode())
        return ".zip"

    return damage


def _truncated_weights(path):
    with zipfile.ZipFile(path) as archive:
        weights = archive.read("policy.pth")
    rewrite_zip(path, **{"policy.pth": weights[: len(weights) // 2]})
    return ".zip"


def _nan_statistics(path):
    pkl = policies.vecnormalize_path(path)
    stats = saved_statistics(pkl)
    stats.obs_rms.mean[0] = np.nan
    write_statistics(stats, pkl)
    return ".vecnormalize.pkl"


def _no_statistics(path):
    policies.vecnormalize_path(path).unlink()
    return ".yml"


CORRUPT = {
    "yml is a list": _yml("- 1\n- 2\n"),
    "yml is not YAML": _yml("env: [unclosed\n"),
    "residual_scale abc": _yml("env: inertial_gym/Quadrotor-v2\nresidual_scale: abc\n"),
    "residual_deadband 2": _yml("residual_scale: 0.2\nresidual_deadband: 2\n"),
    "residual_baseline unknown": _yml("residual_scale: 0.2\nresidual_baseline: {wnd: 1}\n"),
    "residual_baseline list": _yml("residual_scale: 0.2\nresidual_baseline: [1]\n"),
    "env a number": _yml("env: 5\n"),
    "normalized without statistics": _no_statistics,
    "statistics a dict": _statistics({"obs_rms": None}),
    "statistics not finite": _nan_statistics,
    "statistics truncated": _statistics(lambda pkl: pkl.read_bytes()[:100]),
    "statistics not a pickle": _statistics(lambda pkl: b"hello"),
    "weights truncated": _truncated_weights,
    "weights missing": _zip(policy_pth=None),
    "weights a list": lambda path: _zip(policy_pth=_torch_bytes([1, 2]))(path),
    "another net_arch": _policy_kwargs(net_arch=[32, 32]),
    "a huge net_arch": _policy_kwargs(net_arch=[10**5, 10**5]),
    "activation_fn a list": _policy_kwargs(activation_fn=[1]),
    "activation_fn unknown": _policy_kwargs(activation_fn="<class 'os.system'>"),
    "an unknown policy keyword": _policy_kwargs(features_extractor_kwargs={"n": 1}),
    "data 5": _zip(data=b"5"),
    "data not JSON": _zip(data=b"{"),
    "data missing": _zip(data=None),
    "not a zip": lambda path: (path.write_bytes(b"not a zip"), ".zip")[1],
    "zip truncated": lambda path: (path.write_bytes(path.read_bytes()[:1000]), ".zip")[1],
}


@pytest.mark.parametrize("case", CORRUPT)
def test_a_corrupt_policy_file_is_a_value_error_naming_it(case, tmp_path):
    """Loading and acting: the error comes at load, not at the first predict."""
    path = copy_policy("quadrotor_ppo_residual", tmp_path)
    bad = path.with_suffix(CORRUPT[case](path))
    env = gym.make(QUAD)
    with pytest.raises(ValueError, match=re.escape(str(bad))):
        policy = policies.load_policy(env, str(path))
        policy.predict(env.reset(seed=0)[0])


# -- train(init_from=...) -------------------------------------------------------------------------
SHORT = {
    "overrides": {"n_timesteps": 64, "n_steps": 64, "n_envs": 1, "batch_size": 64},
    "vec_env": "dummy",
    "eval_freq": 10**6,
    "progress": False,
}
"""A run that would end at once, were it started."""


@pytest.mark.parametrize(
    ("env_id", "residual", "source", "match"),
    [
        (HELI, False, "quadrotor_ppo", "Quadrotor-v2, not on inertial_gym/Helicopter"),
        (QUAD, True, "quadrotor_ppo", "plain"),
        (QUAD, False, "quadrotor_ppo_residual", "residual"),
    ],
)
def test_init_from_refuses_another_vehicle_or_kind_before_writing(
    env_id, residual, source, match, tmp_path
):
    """The helicopter has the quadrotor's spaces, and a plain and a residual policy the same
    network: only the source's .yml tells them apart. Refused before the run directory exists."""
    path = copy_policy(source, tmp_path / "source")
    out = tmp_path / "run"
    with pytest.raises(ValueError, match=match):
        training.train(env_id, residual=residual, init_from=path, out=out, **SHORT)
    assert not out.exists()


def test_init_from_refuses_another_network_and_a_source_without_its_yml(tmp_path):
    path = copy_policy("quadrotor_ppo", tmp_path / "source")
    out = tmp_path / "run"
    short = {**SHORT, "overrides": {**SHORT["overrides"], "policy_kwargs": {"net_arch": [32]}}}
    with pytest.raises(ValueError, match=r"init_from: .*net_arch"):
        training.train(QUAD, init_from=path, out=out, **short)
    policies.policy_metadata_path(path).unlink()
    with pytest.raises(ValueError, match=re.escape(str(policies.policy_metadata_path(path)))):
        training.train(QUAD, init_from=path, out=out, **SHORT)
    assert not out.exists()


def test_init_from_runs_no_code_from_the_sources_statistics(tmp_path):
    path = copy_policy("quadrotor_ppo", tmp_path / "source")
    marker = tmp_path / "touched"
    policies.vecnormalize_path(path).write_bytes(pickle.dumps(Touch(marker)))
    with pytest.raises(ValueError, match=re.escape(str(policies.vecnormalize_path(path)))):
        training.train(QUAD, init_from=path, out=tmp_path / "run", **SHORT)
    assert not marker.exists() and not (tmp_path / "run").exists()


def test_the_yml_that_train_writes_reads_back(tmp_path):
    """`read_metadata` on a committed .yml: the YAML anchors train.py's dump writes included."""
    metadata = policies.read_metadata(COMMITTED / "quadrotor_ppo_residual.zip")
    assert metadata == yaml.safe_load((COMMITTED / "quadrotor_ppo_residual.yml").read_text())
    assert policies.read_metadata(tmp_path / "none.zip") == {}
