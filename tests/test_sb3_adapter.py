"""The SB3 adapter of the batched env (`inertial_gym.envs.sb3.SB3VecEnv`) against SB3's own
`DummyVecEnv` of single envs with the same seeds."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import inertial_gym.envs  # noqa: F401  (registers the envs)
from inertial_gym.robustness import training_perturbations

ENV_ID = "inertial_gym/Quadrotor-v2"
STEPS = 4


def _assert_same_infos(batched: list[dict], single: list[dict]) -> None:
    """The same keys, the per-episode draws (plant, perturbation) equal, the rest to rounding."""
    assert len(batched) == len(single)
    for ours, theirs in zip(batched, single, strict=True):
        assert set(ours) == set(theirs)
        for key in ("plant", "perturbation"):
            if key in theirs:
                assert ours[key] == theirs[key], key  # the same draws of the same generator
        for key in set(theirs) - {"plant", "perturbation"}:
            # errors of about 1 m and 1 rad: 1e-12 is rounding between batched and single
            np.testing.assert_allclose(ours[key], theirs[key], rtol=0, atol=1e-12, err_msg=key)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"mismatch": {"mass": [0.8, 1.2], "inertia": [0.9, 1.1]}},
        training_perturbations("quadrotor"),
    ],
    ids=["mismatch", "perturbed"],
)
def test_reset_infos_carry_the_draws_as_dummy_vec_env_does(kwargs):
    """`reset_infos` after `reset()` and after the auto-reset that ends each episode hold the
    same keys and values as DummyVecEnv's: the plant's factors and the perturbation's draws."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import DummyVecEnv

    from inertial_gym.envs.sb3 import make_sb3_vec_env

    n = 3
    batched = make_sb3_vec_env(ENV_ID, n, max_episode_steps=STEPS, **kwargs)
    single = DummyVecEnv(
        [lambda: gym.make(ENV_ID, max_episode_steps=STEPS, **kwargs) for _ in range(n)]
    )
    batched.seed(7)
    single.seed(7)
    batched.reset()
    single.reset()
    assert "plant" in single.reset_infos[0]
    assert ("perturbation" in single.reset_infos[0]) == ("wind" in kwargs)
    _assert_same_infos(batched.reset_infos, single.reset_infos)
    first = [dict(info["plant"]) for info in batched.reset_infos]
    actions = np.zeros((n, *batched.action_space.shape), dtype=np.float32)
    for _ in range(STEPS):
        *_, dones, _ = batched.step(actions)
        *_, single_dones, _ = single.step(actions)
        np.testing.assert_array_equal(dones, single_dones)
    assert dones.all()  # the time limit: every world auto-reset in this step
    _assert_same_infos(batched.reset_infos, single.reset_infos)
    assert [info["plant"] for info in batched.reset_infos] != first  # the new episodes' draws
    batched.close()
    single.close()
