"""RL pipeline: residual wrapper, training (plain, residual, resume, the RL Zoo), evaluation,
results/.

The training runs are a few thousand steps: they prove the pipeline (files, normalisation,
metadata, loading), not the learning, which results/ documents.
"""

from __future__ import annotations

import importlib.util
import json
import pickle
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

from inertial_gym import evaluation, learning, policies, training
from inertial_gym.controllers import make_baseline
from inertial_gym.controllers.base import residual_action
from inertial_gym.envs import DEFAULT_ENV_ID, ENV_IDS
from inertial_gym.envs.sb3 import make_sb3_vec_env
from inertial_gym.envs.wrappers import ResidualAction

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
QUAD = "inertial_gym/Quadrotor-v0"
LEARN_STEPS = 400_000
"""The learnability test's budget (env steps)."""
LEARN_SEED = 0
"""The learnability test's training seed, one of those measured."""
RETURN_FACTOR = 5.0
MAX_FAILED = 0.5
"""The learnability test's margins (see its docstring)."""


def test_residual_wrapper_with_zero_correction_is_the_baseline():
    """Zero corrections: the wrapped env runs the baseline's episode as the baseline alone runs
    it (its `predict`, in the action space's dtype, as the batched wrapper and a loaded
    residual policy take it)."""
    wrapped = ResidualAction(gym.make(QUAD), scale=0.2)
    plain = gym.make(QUAD)
    baseline = make_baseline(plain)
    obs_w, _ = wrapped.reset(seed=4)
    obs, _ = plain.reset(seed=4)
    for _ in range(200):
        obs_w, r_w, *_ = wrapped.step(np.zeros(4, dtype=np.float32))
        obs, r, *_ = plain.step(baseline.predict(obs)[0])
        np.testing.assert_array_equal(obs_w, obs)
        assert r_w == r


def test_residual_correction_is_bounded_by_its_scale():
    env = ResidualAction(gym.make(QUAD), scale=0.1)
    obs, _ = env.reset(seed=0)
    sent = []
    inner_step = env.env.step
    env.env.step = lambda a: (sent.append(a), inner_step(a))[1]  # spy on what the env receives
    for correction in (np.ones(4), -np.ones(4), 50 * np.ones(4)):
        base = env.baseline.predict(obs)[0]
        obs, *_ = env.step(correction.astype(np.float32))
        assert np.all(np.abs(sent[-1] - base) <= 0.1 + 1e-12)
        assert np.all(np.abs(sent[-1]) <= 1.0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(4, np.nan))
    with pytest.raises(ValueError, match="scale"):
        ResidualAction(gym.make(QUAD), scale=0.0)


def test_residual_deadband_adds_nothing_within_it_and_is_continuous():
    """sign(c)·max(|c| − δ, 0)/(1 − δ): 0 on [−δ, δ], the full scale at ±1, no jump at ±δ; the
    wrapper with a deadband and small actions is the baseline exactly."""
    base = np.array([0.3, -0.2, 0.0, 0.95])
    c = np.array([0.1, -0.1, 0.55, 1.0])
    out = residual_action(base, c, scale=0.2, deadband=0.1)
    np.testing.assert_array_equal(out[:2], base[:2])  # |c| ≤ δ: exactly the baseline
    assert out[2] == pytest.approx(0.2 * (0.55 - 0.1) / 0.9)  # halfway: half the scale
    assert out[3] == 1.0  # the baseline plus the full scale, clipped to the action bound
    just_outside = residual_action(base, np.full(4, 0.1 + 1e-9), 0.2, 0.1)
    np.testing.assert_allclose(just_outside, base, atol=1e-9)  # continuous at the edge
    np.testing.assert_array_equal(residual_action(base, c, 0.2), residual_action(base, c, 0.2, 0))
    wrapped = ResidualAction(gym.make(QUAD), scale=0.2, deadband=0.1)
    plain = gym.make(QUAD)
    baseline = make_baseline(plain)
    obs_w, _ = wrapped.reset(seed=5)
    obs, _ = plain.reset(seed=5)
    for k in range(100):
        small = np.full(4, 0.09 if k % 2 else -0.09, dtype=np.float32)
        obs_w, r_w, *_ = wrapped.step(small)
        obs, r, *_ = plain.step(baseline.predict(obs)[0])
        np.testing.assert_array_equal(obs_w, obs)
        assert r_w == r
    with pytest.raises(ValueError, match="deadband"):
        ResidualAction(gym.make(QUAD), deadband=1.0)


def test_config_layers_and_overrides():
    """The RL Zoo entry < the residual entry < overrides; env_kwargs merge key by key."""
    config = training.hyperparameters(
        "inertial_gym/Torpedo-v0",
        residual=True,
        overrides={"n_envs": 3, "learning_rate": 1e-4, "env_kwargs": {"target_speed": 1.0}},
    )
    assert config["n_envs"] == 3 and config["learning_rate"] == 1e-4
    assert config["n_timesteps"] == 300_000  # the residual entry's budget, an int
    assert config["policy_kwargs"]["log_std_init"] == -1.5  # the residual entry
    assert config["residual_scale"] == 0.2
    assert config["env_kwargs"] == {
        "mismatch": {"mass": [0.8, 1.2], "inertia": [0.8, 1.2]},  # kept from the env's entry
        "target_speed": 1.0,
    }
    assert training.algo_kwargs(config)["learning_rate"] == 1e-4
    assert "n_envs" not in training.algo_kwargs(config)
    v2 = training.hyperparameters("inertial_gym/Hexarotor-v2", residual=True)
    assert v2["n_timesteps"] == 3_000_000  # residual_v2 replaces residual for the v2 envs
    assert v2["residual_scale"] == 0.2 and v2["policy_kwargs"]["log_std_init"] == -1.5
    assert v2["learning_rate"] == "lin_3e-4"  # kept from the env's entry
    assert v2["residual_deadband"] == 0.1 and config["residual_deadband"] == 0.0
    assert "residual_deadband" not in training.algo_kwargs(v2)
    torpedo = training.hyperparameters("inertial_gym/Torpedo-v2", residual=True)  # its own layer
    assert torpedo["policy_kwargs"]["log_std_init"] == -3.0 and torpedo["n_timesteps"] == 10**6
    assert torpedo["residual_deadband"] == 0.25  # the env's own layer over residual_v2's 0.1
    box = training.hyperparameters("inertial_gym/Parallelepiped-v2", residual=True)
    assert box["residual_deadband"] == 0.1 and box["policy_kwargs"]["log_std_init"] == -3.0
    quad = training.hyperparameters("inertial_gym/Quadrotor-v2")  # plain_overrides' layer
    assert quad["normalize_until"] == 0.5 and "normalize_until" not in training.algo_kwargs(quad)
    assert v2["normalize_until"] is None  # plain_overrides are a plain run's
    fast = training.hyperparameters("inertial_gym/Quadrotor-v2", library="sbx")  # sbx_overrides
    assert (fast["learning_rate"], fast["n_epochs"], fast["n_timesteps"]) == (3e-3, 5, 10**6)
    assert fast["normalize_until"] == 0.5 and fast["n_envs"] == quad["n_envs"]
    assert quad["learning_rate"] == "lin_3e-4"  # SB3's run keeps its own
    over = training.hyperparameters(
        "inertial_gym/Quadrotor-v2", overrides={"n_epochs": 7}, library="sbx"
    )
    assert over["n_epochs"] == 7  # the run's overrides come last
    plain = training.hyperparameters("inertial_gym/Torpedo-v0")
    assert plain["residual_scale"] is None and plain["n_timesteps"] == 600_000
    assert training.parse_override("learning_rate=1e-4") == ("learning_rate", 1e-4)
    assert training.parse_override("learning_rate=lin_3e-4") == ("learning_rate", "lin_3e-4")
    assert training.parse_override("policy_kwargs={net_arch: [32, 32]}") == (
        "policy_kwargs",
        {"net_arch": [32, 32]},
    )
    assert training.parse_mismatch(["drag=0.5:2", "mass=1.1"]) == {"drag": [0.5, 2.0], "mass": 1.1}
    with pytest.raises(ValueError, match="nonsense"):
        training.hyperparameters(QUAD, overrides={"nonsense": 1})
    with pytest.raises(ValueError, match="algorithm"):
        training.hyperparameters(QUAD, algo="DQN")
    with pytest.raises(ValueError, match="n_envs"):
        training.hyperparameters(QUAD, overrides={"n_envs": 0})
    for bad in ("PPO", "x.y=1"):
        with pytest.raises(ValueError, match="KEY=VALUE"):
            training.parse_override(bad)
    with pytest.raises(ValueError, match="mismatch"):
        training.parse_mismatch(["mass"])


def test_rl_zoo_linear_schedules():
    """``lin_<value>`` (the RL Zoo's syntax) becomes value × progress remaining; it pickles, as a
    saved model needs; anything else passes through."""
    import pickle

    kwargs = training.with_schedules({"learning_rate": "lin_3e-4", "gamma": 0.99})
    schedule = kwargs["learning_rate"]
    assert kwargs["gamma"] == 0.99
    assert schedule(1.0) == pytest.approx(3e-4) and schedule(0.25) == pytest.approx(7.5e-5)
    assert pickle.loads(pickle.dumps(schedule))(0.5) == pytest.approx(1.5e-4)
    with pytest.raises(ValueError, match="lin_<number>"):
        training.with_schedules({"clip_range": "lin_fast"})


@pytest.mark.parametrize("algo", training.ALGORITHMS)
def test_every_env_has_an_rl_zoo_entry(algo):
    """The RL Zoo's table (the module --conf-file names) has an entry for every version of
    every env, with the RL Zoo's required keys: the file's, or its revision's default with
    the vehicle's own `hyperparams` over it."""
    from inertial_gym.envs import ALL_ENV_IDS, VEHICLES
    from inertial_gym.hyperparams import RUN_KEYS, revision_default, zoo_table

    module = importlib.import_module(f"inertial_gym.hyperparams.{algo.lower()}")
    table = yaml.safe_load(training.hyperparams_path(algo).read_text())
    assert module.hyperparams == zoo_table(algo)
    for env_id in ALL_ENV_IDS:
        entry = module.hyperparams[env_id]
        assert {"n_timesteps", "policy"} <= set(entry), env_id
        training.hyperparameters(env_id, algo)  # every key is known
    for spec in VEHICLES.values():  # the latest versions' entries live with the vehicles
        assert spec.env_id not in table
        own = {k: v for k, v in spec.env.hyperparams.get(algo.lower(), {}).items()
               if k not in RUN_KEYS}  # fmt: skip
        expected = {**revision_default(table, spec.env.first_revision + spec.env.version), **own}
        assert module.hyperparams[spec.env_id] == expected
    torpedo = training.hyperparameters("inertial_gym/Torpedo-v2", "PPO")
    assert torpedo["n_timesteps"] == 5_000_000  # the torpedo's own (envs/torpedo.py)
    assert training.hyperparameters("inertial_gym/Torpedo-v1", "PPO")["n_timesteps"] == 600_000


@pytest.mark.slow
def test_short_training_plain_with_subprocesses(tmp_path):
    """The command line, as a user runs it: scripts/train.py in its own process."""
    out = tmp_path / "run"
    subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "train.py"), "--timesteps", "2048"]
        + ["--n-envs", "2", "--out", str(out), "--no-progress", "--set", "n_steps=512"]
        + ["--eval-freq", "1024", "--eval-episodes", "1", "--vec-env", "subprocess"],
        check=True,
        timeout=600,
    )
    for name in ("model", "best_model"):
        for ext in ("zip", "vecnormalize.pkl", "yml"):
            assert (out / f"{name}.{ext}").is_file()
    meta = yaml.safe_load((out / "model.yml").read_text())
    assert meta["trained_timesteps"] == 2048 and meta["residual_scale"] is None
    assert meta["mismatch"] == {"mass": [0.8, 1.2], "inertia": [0.8, 1.2]}  # the YAML default
    assert meta["algo_kwargs"]["n_steps"] == 512 and meta["vec_env"] == "subprocess"
    env = gym.make(DEFAULT_ENV_ID)  # train.py's default env
    policy = policies.load_policy(env, str(out / "best_model.zip"))
    assert policy.obs_rms is not None and policy.residual_scale is None
    obs, _ = env.reset(seed=0)
    normalized = policy.normalize(obs)
    assert normalized.shape == obs.shape and np.all(np.abs(normalized) <= 10.0)
    record = evaluation.run_episode(env, policy, seed=0)
    assert record["steps"] >= 1


@pytest.mark.slow
def test_short_training_residual_and_resume(tmp_path):
    out = tmp_path / "residual"
    options = {"residual": True, "out": out, "progress": False, "vec_env": "dummy"}
    options.update(checkpoint_freq=1024, eval_freq=100_000)
    training.train(QUAD, overrides={"n_steps": 512, "n_timesteps": 1024}, **options)
    training.train(QUAD, overrides={"n_steps": 512, "n_timesteps": 2048}, resume=True, **options)
    meta = yaml.safe_load((out / "model.yml").read_text())
    assert meta["trained_timesteps"] == 2048 and meta["residual_scale"] == 0.2
    assert meta["residual_deadband"] == 0.0  # v0's `residual` entry has none
    assert (out / "checkpoints" / "rl_model_2048_steps.zip").is_file()
    env = gym.make(QUAD)
    policy = policies.load_policy(env, str(out / "model.zip"))
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    base = make_baseline(env).act(obs)
    assert np.all(np.abs(action - base) <= 0.2 + 1e-6)  # a correction of the baseline
    with pytest.raises(ValueError, match="checkpoint"):
        training.train(QUAD, resume=True, out=tmp_path / "empty")


@pytest.mark.slow
def test_short_training_on_the_batched_env_residual(tmp_path):
    """vec_env="batched": the native batched env behind SB3 (VecResidualAction adds the
    baseline evaluated on all worlds at once); the policy loads and corrects the baseline."""
    out = tmp_path / "batched"
    training.train(
        QUAD,
        residual=True,
        overrides={"n_timesteps": 2048, "n_envs": 16, "n_steps": 64, "residual_deadband": 0.5},
        vec_env="batched",
        out=out,
        progress=False,
        eval_freq=1024,
        eval_episodes=3,
    )
    meta = yaml.safe_load((out / "model.yml").read_text())
    assert meta["trained_timesteps"] == 2048 and meta["vec_env"] == "batched"
    # the learning curve: an evaluation of 3 episodes (3 worlds at once) every 1024 steps
    curve = json.loads((out / training.CURVE_FILE).read_text())
    assert [row["steps"] for row in curve] == [1024, 2048]
    assert all(row["episodes"] == 3 and 0.0 <= row["success"] <= 1.0 for row in curve)
    assert 0.0 < curve[0]["wall_s"] < curve[1]["wall_s"]
    monitor = (out / "monitor" / "batched.monitor.csv").read_text().splitlines()
    assert len(monitor) >= 2  # the header lines; episodes are 1000 steps, longer than the run
    env = gym.make(QUAD)
    policy = policies.load_policy(env, str(out / "model.zip"))
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    base = make_baseline(env).act(obs)
    assert np.all(np.abs(action - base) <= 0.2 + 1e-6)
    # the deadband of the run is the loaded policy's: its correction of the network's output
    assert meta["residual_deadband"] == 0.5 and policy.residual_deadband == 0.5
    raw, _ = policy.model.predict(policy.normalize(obs), deterministic=True)
    expected = residual_action(base, raw, 0.2, 0.5)
    np.testing.assert_allclose(action, expected, atol=1e-6)


@pytest.mark.slow
def test_normalize_until_freezes_the_statistics_from_that_fraction_of_the_run(tmp_path):
    """normalize_until 0.5: the VecNormalize statistics saved with the final model are those of
    the run's first half (each of the 16 worlds' steps counts once; the reset adds 16), a best
    model saved before the freeze has fewer, and the fraction must lie in (0, 1]."""
    out = tmp_path / "frozen"
    training.train(
        QUAD,
        overrides={"n_timesteps": 4096, "n_envs": 16, "n_steps": 64, "normalize_until": 0.5},
        vec_env="batched",
        out=out,
        progress=False,
        eval_freq=1024,
        eval_episodes=2,
    )
    meta = yaml.safe_load((out / "model.yml").read_text())
    assert meta["normalize_until"] == 0.5 and meta["trained_timesteps"] == 4096
    with open(out / "model.vecnormalize.pkl", "rb") as file:
        final = pickle.load(file)
    assert final.obs_rms.count == pytest.approx(16 + 2048, abs=1e-3)  # frozen at 2,048 steps
    assert final.ret_rms.count == pytest.approx(2048, abs=1e-3)
    for bad in (0.0, 1.5):
        with pytest.raises(ValueError, match="normalize_until"):
            training.hyperparameters(QUAD, overrides={"normalize_until": bad})


def test_normalize_takes_the_rl_zoo_mapping_of_observations_and_returns(tmp_path):
    """`normalize: {norm_obs: true, norm_reward: false}` (the RL Zoo's dict form, sac.yml's
    -v2 entries): the run's VecNormalize normalises observations and not rewards, so the
    rewards an off-policy buffer stores are the env's; false means no statistics; anything
    else is refused naming the key."""
    assert training.normalize_kwargs(True) == {"norm_obs": True, "norm_reward": True}
    assert training.normalize_kwargs(False) is None
    assert training.normalize_kwargs({"norm_reward": False}) == {
        "norm_obs": True,
        "norm_reward": False,
    }
    for bad in ({"norm_obs": "yes"}, {"clip_obs": 5.0}, {}, "dict(norm_obs=True)", 1):
        with pytest.raises(ValueError, match="normalize"):
            training.hyperparameters(QUAD, overrides={"normalize": bad})
    out = tmp_path / "obs_only"
    training.train(
        QUAD,
        overrides={
            "n_timesteps": 1024,
            "n_envs": 16,
            "n_steps": 64,
            "normalize": {"norm_obs": True, "norm_reward": False},
        },
        vec_env="batched",
        out=out,
        progress=False,
        eval_freq=100_000,
        eval_episodes=2,
    )
    statistics = policies.load_statistics(out / "model.vecnormalize.pkl")
    assert statistics.norm_obs and not statistics.norm_reward
    assert statistics.obs_rms.count == pytest.approx(16 + 1024, abs=1e-3)
    assert yaml.safe_load((out / "model.yml").read_text())["normalize"] is True
    policies.load_policy(gym.make(QUAD), str(out / "model.zip"))


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["SAC", "TD3"])
def test_short_training_off_policy(tmp_path, algo):
    out = tmp_path / algo
    training.train(
        QUAD,
        algo,
        overrides={"n_timesteps": 300, "learning_starts": 100, "noise_type": "normal"},
        vec_env="dummy",
        out=out,
        progress=False,
        eval_freq=100_000,
    )
    policy = policies.load_policy(gym.make(QUAD), str(out / "model.zip"))
    assert type(policy.model).__name__ == algo
    assert yaml.safe_load((out / "model.yml").read_text())["algo"] == algo


def test_rl_zoo_action_noise_keys():
    """noise_type / noise_std (the RL Zoo's keys) give each parallel env its own noise of that
    σ; PPO, an unknown type and a σ without a type are refused."""
    config = training.hyperparameters(
        "inertial_gym/Quadrotor-v2", "TD3", overrides={"noise_type": "normal", "noise_std": 0.2}
    )
    assert "noise_type" not in training.algo_kwargs(config)
    noise = training.action_noise(config, n_actions=4, n_envs=8)
    draws = np.array([noise() for _ in range(2000)])  # (draws, envs, actuators)
    assert draws.shape == (2000, 8, 4)
    # σ within 5 % (the standard error of a σ estimated from 16,000 draws is 0.6 %)
    assert abs(draws.std() - 0.2) < 0.01 and abs(draws.mean()) < 0.01
    assert np.abs(np.corrcoef(draws[:, 0, 0], draws[:, 1, 0])[0, 1]) < 0.1  # envs apart
    assert training.action_noise(training.hyperparameters(QUAD, "TD3"), 4, 8) is None
    for overrides, match in (
        ({"noise_type": "pink"}, "noise_type"),
        ({"noise_std": 0.1}, "noise_type"),
    ):
        with pytest.raises(ValueError, match=match):
            training.hyperparameters(QUAD, "TD3", overrides=overrides)
    with pytest.raises(ValueError, match="PPO"):
        training.hyperparameters(QUAD, "PPO", overrides={"noise_type": "normal"})


def _zoo_train(
    tmp_path: Path, algo: str, settings: list[str], runner: str = "rl_zoo3.train"
) -> tuple[Path, str]:
    """`python -m runner` (rl_zoo3.train, or inertial_gym.zoo: the same with sbx's classes) of
    `algo` on the latest quadrotor from the package's table (--conf-file
    inertial_gym.hyperparams.<algo>) with `settings` over it (-n and --hyperparams); returns
    the run's saved model and its config.yml's text. Skips without rl_zoo3 (the 'zoo' extra)."""
    # not imported here: importing rl_zoo3 patches Gymnasium's TimeLimit for the whole process
    if importlib.util.find_spec("rl_zoo3") is None:
        pytest.skip("rl_zoo3 is not installed (the 'zoo' extra)")
    command = [sys.executable, "-m", runner, "--algo", algo, "--env", DEFAULT_ENV_ID]
    command += ["--gym-packages", "inertial_gym.envs"]
    command += ["--conf-file", f"inertial_gym.hyperparams.{algo}"]
    command += ["--log-folder", str(tmp_path), "--eval-freq", "-1", "--seed", "0", *settings]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    name = DEFAULT_ENV_ID.replace("/", "-")
    run = tmp_path / algo / f"{name}_1"
    assert (run / f"{name}.zip").is_file(), done.stdout[-2000:]
    return run / f"{name}.zip", (run / name / "config.yml").read_text()


@pytest.mark.slow
def test_rl_zoo_trains_with_the_hyperparameter_file(tmp_path):
    """rl_zoo3, a real client of the envs, trains PPO on the latest quadrotor from
    the package's table (--conf-file inertial_gym.hyperparams.ppo: the YAML file joined with
    the vehicles' own settings; its lin_ learning-rate schedule included)."""
    settings = ["-n", "512", "--hyperparams", "n_envs:1", "n_steps:256", "batch_size:64"]
    model, config = _zoo_train(tmp_path, "ppo", settings)
    assert "mismatch" in config and "log_std_init" in config  # the entry reached the run
    assert "lin_3e-4" in config
    env = gym.make(DEFAULT_ENV_ID)
    policy = policies.load_policy(env, str(model))  # with the RL Zoo's VecNormalize statistics
    assert "rl_zoo3" not in sys.modules  # its lin_ schedule was not unpickled (see load_policy)
    assert policy.obs_rms is not None and policy.obs_rms.count > 256
    assert evaluation.run_episode(env, policy, seed=0)["steps"] >= 1


@pytest.mark.slow
def test_rl_zoo_trains_sac_with_the_off_policy_settings(tmp_path):
    """rl_zoo3 runs SB3's SAC with sac.yml's -v2 entry as it is (10-step returns, the
    observation-only normalisation in the RL Zoo's dict form), and load_policy reads the run."""
    settings = ["-n", "400", "--hyperparams", "n_envs:2", "learning_starts:100"]
    model, config = _zoo_train(tmp_path, "sac", [*settings, "gradient_steps:1"])
    # config.yml holds an OrderedDict with Python tags: read as text
    for key, value in (("n_steps", "10"), ("buffer_size", "200000"), ("norm_reward", "false")):
        assert re.search(rf"- {key}\n\s+- {value}\n|{key}: {value}\n", config), key
    policy = policies.load_policy(gym.make(DEFAULT_ENV_ID), str(model))
    assert type(policy.model).__name__ == "SAC" and policy.obs_rms is not None


@pytest.mark.slow
def test_rl_zoo_runs_sbx_sac_through_the_package_runner(tmp_path):
    """python -m inertial_gym.zoo: the RL Zoo's own run (its files, its VecNormalize) of sbx's
    SAC with sac.yml's -v2 entry; its final and best models are SB3 zips that load_policy
    reads."""
    pytest.importorskip("sbx")
    settings = ["-n", "400", "--hyperparams", "n_envs:2", "learning_starts:100"]
    settings += ["gradient_steps:1", "--eval-freq", "100", "--eval-episodes", "1"]
    model, config = _zoo_train(tmp_path, "sac", settings, runner="inertial_gym.zoo")
    assert re.search(r"- n_steps\n\s+- 10\n|n_steps: 10\n", config)
    for path in (model, model.parent / "best_model.zip"):
        policy = policies.load_policy(gym.make(DEFAULT_ENV_ID), str(path))
        assert type(policy.model).__module__ == "stable_baselines3.sac.sac"
        assert policy.obs_rms is not None and policy.obs_rms.count > 256


def _committed(policy: str, plant: str, env_id: str = DEFAULT_ENV_ID) -> list[dict]:
    records = json.loads((RESULTS / "metrics.json").read_text())
    return [
        r
        for r in records
        if r["env"] == env_id and r["policy"] == policy and r["plant_name"] == plant
    ]


@pytest.mark.slow
@pytest.mark.parametrize(("policy", "plant"), [("rl", "nominal"), ("residual", "heavy")])
def test_committed_policies_reproduce_the_committed_metrics(policy, plant):
    """The latest quadrotor's committed zips, on the committed seeds: the same episodes. MuJoCo
    and the MLP are deterministic on one machine; 1e-6 relative absorbs a BLAS that sums
    differently."""
    from inertial_gym import comparison

    committed = _committed(policy, plant)[:2]
    assert committed, "results/metrics.json has no such records"
    env = evaluation.make_env(DEFAULT_ENV_ID, mismatch=comparison.PLANTS[plant] or None)
    suffix = "_residual" if policy == "residual" else ""
    spec = str(RESULTS / "policies" / f"quadrotor_ppo{suffix}.zip")
    loaded = policies.load_policy(env, spec)
    for record in committed:
        again = evaluation.evaluate_episode(env, loaded, record["seed"])["record"]
        assert again["steps"] == record["steps"] and again["end"] == record["end"]
        for key in ("return", "mean_position_error_m", "final_position_error_m", "effort"):
            assert again[key] == pytest.approx(record[key], rel=1e-6, abs=1e-9), key


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_results_cover_every_env_and_policy(env_id):
    """A vehicle's latest version with committed results has them for the baseline, plain RL
    and residual RL on every plant; so has its version 0 in results/v0/, whose policies it
    keeps. A vehicle without any (one just added) is skipped, not failed."""
    from inertial_gym.comparison import PLANTS
    from inertial_gym.envs import with_version

    for folder, version in ((RESULTS, None), (RESULTS / "v0", 0)):
        records = json.loads((folder / "metrics.json").read_text())
        for name in ("evaluation.md", "README.md"):
            assert (folder / name).is_file(), folder / name
        wanted = with_version(env_id, version) if version is not None else env_id
        cases = {(r["policy"], r["plant_name"]) for r in records if r["env"] == wanted}
        if not cases:
            pytest.skip(f"{wanted} has no committed results in {folder.relative_to(ROOT)}")
        assert cases == {(p, q) for p in ("baseline", "rl", "residual") for q in PLANTS}


@pytest.mark.slow
def test_evaluate_writes_tables_plots_and_a_side_by_side_video(tmp_path):
    """The comparison of the package (`comparison.compare`), then the command line over it
    (scripts/evaluate.py in its own process, as a user runs it) on one of the same episodes."""
    import imageio.v2 as imageio

    from inertial_gym import comparison

    env_id = "inertial_gym/Parallelepiped-v2"  # the version of results/policies
    result = comparison.compare(
        [env_id],
        [1000],
        ["nominal", "weak"],
        RESULTS / "policies",
        tmp_path,
        command="test",
        video=True,
        video_seconds=1.0,
        progress=False,
    )
    records = result.records
    assert {(r["policy"], r["plant_name"]) for r in records} == {
        (p, plant) for p in ("baseline", "rl", "residual") for plant in ("nominal", "weak")
    }
    assert json.loads((tmp_path / "metrics.json").read_text()) == records
    report = (tmp_path / "evaluation.md").read_text()
    assert report == result.report
    assert "## Overview" in report and "| residual RL | weak" in report
    assert comparison.env_table(comparison.summarize(records)) in report
    for kind in ("errors", "trajectory", "bars"):
        assert (tmp_path / "plots" / f"parallelepiped_{kind}.png").stat().st_size > 10_000
    with imageio.get_reader(tmp_path / "videos" / "parallelepiped_side_by_side.mp4") as reader:
        frames = [frame for frame in reader]
    assert frames[0].shape == (240, 3 * 320, 3)  # the three policies side by side
    assert len(frames) == 26  # 1 s at 25 fps, and the frame at t = 0

    cli = tmp_path / "cli"  # no zips there: the baseline alone, on the nominal plant
    printed = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "evaluate.py"), "--env", env_id]
        + ["--episodes", "1", "--plants", "nominal", "--policies", str(cli), "--out", str(cli)]
        + ["--no-plots"],
        check=True,
        capture_output=True,
        text=True,
        timeout=300,
    ).stdout
    assert "RL skipped" in printed and f"written: {cli / 'evaluation.md'}" in printed
    baseline = [r for r in records if r["policy"] == "baseline" and r["plant_name"] == "nominal"]
    assert json.loads((cli / "metrics.json").read_text()) == baseline


@pytest.mark.slow
def test_ppo_learns_the_quadrotor_in_a_short_batched_run(tmp_path):
    """CI's guard of learnability (`learning.learnability_guard`; scripts/learnability_guard.py
    measures it): PPO on 64 batched worlds of the latest quadrotor for LEARN_STEPS (401,408
    steps, 98 updates, constant learning rate 3e-4), training seed LEARN_SEED, scored on 32 fresh
    episodes (seeds 30000-30031) against the untrained policy (the same network before training,
    with the trained normalisation). A change that makes the env unlearnable (a broken reward,
    scales, terminations) fails here. Margins: the trained return above RETURN_FACTOR = 5 times
    the untrained one's, and at most MAX_FAILED = 0.65 of the trained episodes failed (crash,
    out of the arena, divergence), where the untrained network fails in all, within ~160 steps.

    One short PPO run is chaotic in its floating point (another machine, CPU, library build or
    thread count is another run), so the margins come from the distribution of 10 runs, training
    seeds 0-7 with torch threads 1 and seeds 0-1 with 2
    (results/learning/guard/learnability_guard.json; min / median / max): return ratio 10.3 / 11.3 /
    13.0, failed fraction 0 / 0.17 / 0.34; this test's run (seed 0, one thread) 11.7 and 0. A policy
    that learnt nothing scores about 1 on the ratio (the untrained networks of seeds 0-3 against
    each run's own: 0.93-1.14) and fails every episode. Each margin lies about halfway between the
    worst run and no learning: (10.3 + 1) / 2 ≈ 5.7 > 5, (0.34 + 1) / 2 ≈ 0.67 > 0.65. Learning at
    half the speed fails it: after 200k steps the ratio is 1.3-5.5, below 5 in nine runs of ten.

    The mean position error over the episode, the former measure, is none here: the untrained
    episodes end in a crash within ~160 steps and the trained ones fly up to 1000, so their means
    are over different horizons (the 100k-step checkpoints, which crash sooner, score lower than
    the 300k ones); its ratio over the same runs was 0.42 / 0.65 / 0.91, above the former 0.8 in
    two of the ten."""
    result = learning.learnability_guard(tmp_path / "learn", LEARN_STEPS, seed=LEARN_SEED)
    trained, untrained = result["trained"], result["untrained"]
    print(f"learnability: trained {trained}, untrained {untrained}")
    assert trained["return_mean"] > RETURN_FACTOR * untrained["return_mean"], result
    assert trained["failed"] <= MAX_FAILED < untrained["failed"], result


@pytest.mark.slow
def test_critic_warmup_trains_the_value_function_alone_until_its_steps():
    """During the warm-up PPO's updates leave the actor (policy net, action head, log σ) exactly
    as it was and train the critic; after it both train. SAC and TD3 have no such split."""
    import torch
    from stable_baselines3 import PPO

    def run(warmup: int) -> tuple[bool, bool]:
        venv = make_sb3_vec_env(DEFAULT_ENV_ID, 4)
        venv.seed(0)
        model = PPO("MlpPolicy", venv, n_steps=128, batch_size=256, n_epochs=2, seed=0)
        policy = model.policy
        actor = lambda: [  # noqa: E731
            *policy.mlp_extractor.policy_net.parameters(),
            *policy.action_net.parameters(),
            policy.log_std,
        ]
        critic = lambda: [*policy.mlp_extractor.value_net.parameters()]  # noqa: E731
        before = [p.detach().clone() for p in actor()], [p.detach().clone() for p in critic()]
        model.learn(1024, callback=training.critic_warmup_callback(warmup))
        same = [
            all(torch.equal(a, b) for a, b in zip(old, new(), strict=True))
            for old, new in zip(before, (actor, critic), strict=True)
        ]
        venv.close()
        return same[0], same[1]

    assert run(10**9) == (True, False)  # the actor kept, the critic trained
    assert run(512) == (False, False)  # after 512 of 1024 steps, both train
    config = training.hyperparameters(QUAD, overrides={"critic_warmup": 2e5})
    assert config["critic_warmup"] == 200_000
    assert "critic_warmup" not in training.algo_kwargs(config)
    with pytest.raises(ValueError, match="critic_warmup"):
        training.hyperparameters(QUAD, "SAC", overrides={"critic_warmup": 1000})
