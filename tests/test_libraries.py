"""sbx (JAX) next to stable-baselines3: its PPO saved as the SB3 model it equals, trained by
`inertial_gym.training.train(library="sbx")` and loaded by `load_policy`."""

from __future__ import annotations

import zipfile

import gymnasium as gym
import numpy as np
import pytest
import yaml

import inertial_gym.envs  # noqa: F401 (registers the envs)
from inertial_gym import training
from inertial_gym.libraries import algorithm_class, sb3_copy, unknown_arguments
from inertial_gym.policies import load_policy, policy_metadata_path

sbx = pytest.importorskip("sbx")  # the "sbx" extra (the test extra has it)
torch = pytest.importorskip("torch")

ENV_ID = "inertial_gym/Quadrotor-v2"
ACTION_ATOL = 1e-5  # float32 networks: the two libraries' sums round apart by ~4e-7


def _observations(n=200):
    return np.random.default_rng(0).normal(size=(n, 39)) * 3.0


@pytest.mark.parametrize(
    "policy_kwargs",
    [
        {"net_arch": [64, 64], "log_std_init": -0.5},
        {"net_arch": {"pi": [32], "vf": [16, 16]}, "activation_fn": None},
    ],
)
def test_sb3_copy_acts_and_values_as_sbx(policy_kwargs):
    """The SB3 copy of an sbx PPO (after a few updates, so no weight is at its initial value)
    gives its deterministic actions, its action means and its values, on 200 observations."""
    kwargs = dict(policy_kwargs)
    if "activation_fn" in kwargs:
        import flax.linen

        kwargs["activation_fn"] = flax.linen.relu
    model = sbx.PPO(
        "MlpPolicy", gym.make(ENV_ID), n_steps=64, batch_size=32, policy_kwargs=kwargs, seed=0
    )
    model.learn(128)
    copy = sb3_copy(model)
    obs = _observations()
    np.testing.assert_allclose(
        copy.predict(obs, deterministic=True)[0],
        model.predict(obs, deterministic=True)[0],
        rtol=0,
        atol=ACTION_ATOL,
    )
    tensor = torch.tensor(obs, dtype=torch.float32)
    mean = model.policy.actor_state.apply_fn(model.policy.actor_state.params, obs).mean()
    own_mean = copy.policy.get_distribution(tensor).distribution.mean.detach().numpy()
    np.testing.assert_allclose(own_mean, np.asarray(mean), rtol=0, atol=ACTION_ATOL)
    value = np.asarray(model.policy.vf_state.apply_fn(model.policy.vf_state.params, obs))
    own_value = copy.policy.predict_values(tensor).detach().numpy()
    scale = np.abs(value).max()
    np.testing.assert_allclose(own_value, value, rtol=0, atol=ACTION_ATOL * max(scale, 1.0))


@pytest.mark.parametrize("algo", ["SAC", "TD3"])
def test_sb3_copy_of_off_policy_acts_and_values_as_sbx(algo):
    """The SB3 copy of an sbx SAC or TD3 after 64 updates: its deterministic actions, its two
    critics' values and their targets' (SAC: also the actor's log-std and the entropy
    coefficient) on 200 observations and actions."""
    kwargs = {"net_arch": {"pi": [32, 16], "qf": [24, 24]}}
    model = getattr(sbx, algo)(
        "MlpPolicy",
        gym.make(ENV_ID),
        learning_starts=64,
        batch_size=32,
        policy_kwargs=kwargs,
        seed=0,
    )
    model.learn(128)
    copy = sb3_copy(model)
    obs = _observations()
    actions = np.random.default_rng(1).uniform(-1, 1, (len(obs), 4))
    np.testing.assert_allclose(
        copy.predict(obs, deterministic=True)[0],
        model.predict(obs, deterministic=True)[0],
        rtol=0,
        atol=ACTION_ATOL,
    )
    state = model.policy.qf_state
    tensors = (torch.tensor(obs, dtype=torch.float32), torch.tensor(actions, dtype=torch.float32))
    for params, critic in ((state.params, copy.critic), (state.target_params, copy.critic_target)):
        values = np.asarray(state.apply_fn(params, obs, actions))[..., 0]  # (2, n)
        own = np.stack([q.detach().numpy()[:, 0] for q in critic(*tensors)])
        scale = max(np.abs(values).max(), 1.0)
        np.testing.assert_allclose(own, values, rtol=0, atol=ACTION_ATOL * scale)
    if algo == "SAC":
        dist = model.policy.actor_state.apply_fn(model.policy.actor_state.params, obs)
        log_std = np.log(np.asarray(dist.distribution.stddev()))
        _, own_log_std, _ = copy.actor.get_action_dist_params(tensors[0])
        np.testing.assert_allclose(own_log_std.detach().numpy(), log_std, rtol=0, atol=1e-5)
        ent = model.ent_coef_state
        alpha = float(np.asarray(ent.apply_fn({"params": ent.params})))
        assert float(copy.log_ent_coef.detach().exp()) == pytest.approx(alpha, rel=1e-6)


def test_libraries_refuse_what_they_cannot_do():
    with pytest.raises(ValueError, match="unknown library"):
        algorithm_class("tf", "PPO")
    with pytest.raises(ValueError, match="TQC cannot be saved"):
        algorithm_class("sbx", "TQC")
    assert unknown_arguments(sbx.PPO, {"n_steps": 8, "stats_window_size": 10}) == [
        "stats_window_size"
    ]
    config = training.hyperparameters(ENV_ID, "PPO", False, {"stats_window_size": 10})
    with pytest.raises(ValueError, match=r"sbx's PPO takes no hyperparameters \['stats_window"):
        training.check_run(ENV_ID, "PPO", config, "batched", library="sbx")


def test_train_with_sbx_saves_sb3_policies(tmp_path):
    """A short sbx run on the batched env: its final and best policies are SB3 zips (a
    policy.pth of weights) that load_policy loads, and the metadata names the library and its
    versions."""
    run = training.train(
        ENV_ID,
        "PPO",
        overrides={"n_envs": 4, "n_steps": 32, "batch_size": 64, "n_epochs": 2, "n_timesteps": 256},
        vec_env="batched",
        out=tmp_path / "run",
        eval_freq=128,
        eval_episodes=2,
        checkpoint_freq=10_000,
        progress=False,
        library="sbx",
    )
    env = gym.make(ENV_ID)
    for name in ("model.zip", "best_model.zip"):
        path = run / name
        with zipfile.ZipFile(path) as archive:
            assert "policy.pth" in archive.namelist()
        metadata = yaml.safe_load(policy_metadata_path(path).read_text())
        assert metadata["library"] == "sbx"
        assert set(metadata["versions"]) >= {"sbx", "jax", "stable_baselines3"}
        policy = load_policy(env, str(path))
        obs, _ = env.reset(seed=0)
        assert env.action_space.contains(policy.predict(obs, deterministic=True)[0])
    curve = (run / training.CURVE_FILE).read_text()
    assert '"success"' in curve


def test_pooled_noise_keys_are_fresh_and_seeded():
    """The pooled policy's noise keys (`sbx_policies`): a new key at every step, none repeated
    over two pools, the same sequence for the same seed; train gives it to sbx's PPO."""
    from inertial_gym.libraries import sbx_policy
    from inertial_gym.sbx_policies import NOISE_POOL, PooledNoisePPOPolicy

    assert sbx_policy(sbx.PPO, "MlpPolicy") is PooledNoisePPOPolicy
    assert sbx_policy(sbx.SAC, "MlpPolicy") == "MlpPolicy"

    def keys(seed):
        model = sbx.PPO(PooledNoisePPOPolicy, gym.make(ENV_ID), n_steps=8, batch_size=8, seed=seed)
        drawn = []
        for _ in range(NOISE_POOL + 10):
            model.policy.reset_noise()
            drawn.append(tuple(np.asarray(model.policy.noise_key).tolist()))
        return drawn

    first = keys(0)
    assert len(set(first)) == len(first)
    assert keys(0) == first and keys(1) != first


@pytest.mark.parametrize("algo", ["sac", "ppo"])
def test_zoo_classes_save_sb3_zips_that_act_as_the_sbx_model(tmp_path, algo):
    """inertial_gym.zoo's classes (what the RL Zoo runs for sbx) are sbx's algorithms that
    save the SB3 model they equal: an SB3 zip of weights, SB3's class when loaded, the same
    deterministic actions; loading one of them back as sbx refuses with the way to go on."""
    from inertial_gym.zoo import zoo_algorithms

    cls = zoo_algorithms()[algo]
    assert issubclass(cls, getattr(sbx, algo.upper()))
    kwargs = {"learning_starts": 64, "batch_size": 32} if algo == "sac" else {"n_steps": 64}
    model = cls("MlpPolicy", gym.make(ENV_ID), policy_kwargs={"net_arch": [16]}, seed=0, **kwargs)
    if algo == "ppo":  # the policy train gives sbx's PPO
        from inertial_gym.sbx_policies import PooledNoisePPOPolicy

        assert isinstance(model.policy, PooledNoisePPOPolicy)
    model.learn(128)
    model.save(tmp_path / "model")
    with zipfile.ZipFile(tmp_path / "model.zip") as archive:
        assert "policy.pth" in archive.namelist()
    loaded = load_policy(gym.make(ENV_ID), str(tmp_path / "model.zip"))
    assert type(loaded.model).__module__.startswith("stable_baselines3.")
    obs = _observations()
    np.testing.assert_allclose(
        loaded.model.predict(obs, deterministic=True)[0],
        model.predict(obs, deterministic=True)[0],
        rtol=0,
        atol=ACTION_ATOL,
    )
    with pytest.raises(ValueError, match="resume=True"):
        cls.load(tmp_path / "model.zip")
