"""The robustness table's conditions build on every env, the perturbed training's keywords too,
and a short table run gives the numbers its records say."""

from __future__ import annotations

import gymnasium as gym
import pytest

import inertial_gym.envs  # noqa: F401  (registers the envs)
from inertial_gym import robustness
from inertial_gym.envs import VEHICLES


@pytest.mark.parametrize("env_id", list(VEHICLES))
def test_every_condition_and_the_training_perturbations_make_the_env(env_id):
    vehicle = VEHICLES[env_id].name
    for name, kwargs in robustness.conditions(vehicle).items():
        env = gym.make(env_id, **kwargs)
        _, info = env.reset(seed=0)
        if name in ("flow", "noise", "lag", "delay", "all"):
            assert env.unwrapped.perturbations is not None, name
        env.close()
    env = gym.make(env_id, **robustness.training_perturbations(vehicle))
    _, info = env.reset(seed=0)
    assert 0.0 <= info["perturbation"]["actuator_lag"]
    assert info["perturbation"]["action_delay"] in (0, 1)
    env.close()


@pytest.mark.parametrize("vehicle", ["quadrotor", "torpedo", "rolling_disk"])
def test_the_hard_stage_keeps_the_harder_end_of_each_training_range(vehicle):
    """Each range of the "hard" stage lies inside the full stage's, at its harder end (heavier,
    weaker, faster flow, longer lag, the delay always), and its episodes draw within it."""
    full = robustness.training_perturbations(vehicle)
    hard = robustness.training_perturbations(vehicle, "hard")
    for key in ("mass", "inertia"):
        assert full["mismatch"][key][0] < hard["mismatch"][key][0] == 1.0
        assert hard["mismatch"][key][1] == full["mismatch"][key][1]
    gain = hard["mismatch"]["actuator_gain"]
    assert gain[0] == full["mismatch"]["actuator_gain"][0] and gain[1] < 1.0
    assert hard["actuator_lag"] == pytest.approx(
        [full["actuator_lag"][1] / 2, full["actuator_lag"][1]]
    )
    assert hard["action_delay"] == [1, 1]
    flow = next(k for k in ("wind", "current") if k in full) if vehicle != "rolling_disk" else None
    if flow:
        top = full[flow]["speed"][1]
        assert hard[flow]["speed"] == pytest.approx([top / 3, top])
    env_id = next(e for e, v in VEHICLES.items() if v.name == vehicle)
    env = gym.make(env_id, **hard)
    for seed in range(5):
        _, info = env.reset(seed=seed)
        assert info["plant"]["mass"] >= 1.0 and info["plant"]["actuator_gain"] <= 0.95
        assert info["perturbation"]["action_delay"] == 1
        assert hard["actuator_lag"][0] <= info["perturbation"]["actuator_lag"]
    with pytest.raises(ValueError, match="stage"):
        robustness.training_perturbations(vehicle, "easy")


@pytest.mark.slow
def test_a_short_table_reports_its_records(tmp_path):
    env_id = "inertial_gym/Hexarotor-v2"
    records = robustness.evaluate_env(
        env_id, "hexarotor", {"baseline": "baseline"}, [1000, 1001], ("nominal", "weak")
    )
    assert len(records) == 4
    cells = robustness.summary(records)
    weak = [r for r in records if r["condition"] == "weak"]
    expected = sum(r["final_position_error_m"] for r in weak) / 2
    assert cells["weak", "baseline"]["final_error"] == pytest.approx(expected, rel=1e-12)
    # the book's baseline sags under weak actuators (no integral action) and not on the nominal
    assert (
        cells["weak", "baseline"]["final_error"] > 10 * cells["nominal", "baseline"]["final_error"]
    )
    table = robustness.markdown(env_id, records)
    assert "| nominal" in table and "| weak" in table and "book baseline" in table
    robustness.plot(env_id, records, tmp_path / "bars.png")
    assert (tmp_path / "bars.png").stat().st_size > 1000


def test_a_perturbed_training_run_keeps_its_perturbations(tmp_path):
    """train.py --perturbed's keywords reach the batched training env and the policy's
    metadata; the robustness table finds the policy under its ``_robust`` name."""
    import shutil

    import yaml

    from inertial_gym import training

    out = tmp_path / "run"
    kwargs = robustness.training_perturbations("quadrotor")
    training.train(
        "inertial_gym/Quadrotor-v2",
        overrides={"n_timesteps": 1024, "n_envs": 16, "n_steps": 64, "env_kwargs": kwargs},
        vec_env="batched",
        out=out,
        progress=False,
        eval_freq=100_000,
    )
    meta = yaml.safe_load((out / "model.yml").read_text())
    assert meta["env_kwargs"]["wind"]["speed"] == [0.0, 6.0]
    assert meta["env_kwargs"]["action_delay"] == [0, 1]
    policies = tmp_path / "policies"
    policies.mkdir()
    for ext in ("zip", "vecnormalize.pkl", "yml"):
        shutil.copy(out / f"model.{ext}", policies / f"quadrotor_ppo_robust.{ext}")
    specs = robustness.policy_specs("inertial_gym/Quadrotor-v2", policies)
    assert set(specs) == {"baseline", "integral", "rl_robust"}
