"""The reward and observation of each env version (`inertial_gym.envs.tracking`): v0 kept as it
was, v1's terms, v2's broad precision kernel and scaled errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from inertial_gym.controllers import make_baseline
from inertial_gym.controllers.base import OBSERVATION_DIMS
from inertial_gym.envs import ALL_ENV_IDS, ENV_IDS, with_version
from inertial_gym.envs.targets import TargetSample, pack_samples, unpack_samples
from inertial_gym.envs.tracking import (
    REWARD_TERMS,
    REWARD_WEIGHTS,
    on_target,
    precision,
    tracking,
)
from inertial_gym.models import so3


def test_every_version_is_registered_with_its_weights():
    for env_id in ALL_ENV_IDS:
        version = int(env_id.rpartition("-v")[2])
        env = gym.make(env_id).unwrapped
        assert env.task_version == version
        assert env.reward_weights == {
            **REWARD_WEIGHTS[version],
            **env.reward_overrides.get(version, {}),
        }
    with pytest.raises(ValueError, match="version"):
        gym.make("inertial_gym/Quadrotor-v1", version=7)


def test_v0_reward_is_the_linear_penalty():
    """v0: alive − 0.2 e_p − 0.1 e_a − 0.01 ‖ω‖² − 0.01 ‖a‖², recomputed from the step's info."""
    env = gym.make("inertial_gym/Quadrotor-v0")
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(20):
        action = rng.uniform(-1, 1, 4)
        obs, reward, terminated, _, info = env.step(action.astype(np.float32))
        omega = obs[15:18]
        expected = (
            1.0
            - 0.2 * info["position_error"]
            - 0.1 * info["attitude_error"]
            - 0.01 * omega @ omega
            - 0.01 * action.astype(np.float32).astype(float) @ action.astype(np.float32)
        )
        assert reward == pytest.approx(expected, abs=1e-12)
        assert not terminated


def test_precision_keeps_a_slope_near_the_target():
    """precision(e) = 1/(1 + (e/σ)²): 1 on the target, 1/2 at σ; near the target its slope is
    steeper than the far field's, the opposite of a linear penalty's constant slope."""
    sigma = 0.2
    assert precision(0.0, sigma) == 1.0 and precision(sigma, sigma) == 0.5
    e = np.array([0.05, 0.1, 1.0, 3.0])
    h = 1e-6
    slope = (precision(e + h, sigma) - precision(e - h, sigma)) / (2 * h)
    closed_form = -2 * e / sigma**2 / (1 + (e / sigma) ** 2) ** 2
    np.testing.assert_allclose(slope, closed_form, rtol=1e-6)
    assert abs(slope[1]) > 50 * abs(slope[3])  # 0.1 m matters far more than 3 m


def test_v2_precision_adds_a_broad_kernel():
    """v2: precision(e) = ½/(1 + (e/σ)²) + ½/(1 + (e/σ_b)²). With σ_b = σ it is v1's one kernel
    bit for bit (v1's weights have broad_scale = precision_scale, so v1's rewards are unchanged);
    at 0.65 m, where v1's quadrotor policies settled, its slope is 1.8 times v1's, and it still
    pulls at 3 m, where v1's kernel has gone flat."""
    v1, v2 = REWARD_WEIGHTS[1], REWARD_WEIGHTS[2]
    assert v1["broad_scale"] == v1["precision_scale"]
    e = np.linspace(0.0, 5.0, 101)
    sigma, broad = v2["precision_scale"], v2["broad_scale"]
    assert np.array_equal(precision(e, sigma, sigma), precision(e, sigma))
    expected = 0.5 / (1 + (e / sigma) ** 2) + 0.5 / (1 + (e / broad) ** 2)
    np.testing.assert_allclose(precision(e, sigma, broad), expected, rtol=1e-15)
    h = 1e-6

    def slope(x, *scales):
        return (precision(x + h, *scales) - precision(x - h, *scales)) / (2 * h)

    assert abs(slope(0.65, sigma, broad)) > 1.5 * abs(slope(0.65, sigma))
    assert abs(slope(3.0, sigma, broad)) > 5 * abs(slope(3.0, sigma))
    assert precision(0.0, sigma, broad) == 1.0  # the same bonus on the target


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_on_target_with_the_trim_earns_every_bonus(env_id):
    """A state on the target, moving with it, commanding the trim action: the reward is alive +
    both precisions (1 each) + the success bonus − the rate term, and the trim is the baseline's
    action there."""
    env = gym.make(env_id).unwrapped
    env.reset(seed=1)
    sample = env.target()  # step 0's
    batch = TargetSample(*(x[None] for x in sample))
    trim = env._trim
    np.testing.assert_array_equal(trim, env.trim_actions(env.hover_actions(batch))[0])
    s = on_target(sample)
    w = env.reward_weights
    obs, reward, e_p, e_a, terms = tracking(s, sample, trim, w, trim, (0.1, 0.1))
    assert e_p == 0.0 and e_a < 1e-12
    expected = (
        w["alive"] + w["position_precision"] + w["success"] - w["rate"] * s.omega_r @ s.omega_r
    )
    assert reward == pytest.approx(expected + w["attitude_precision"], abs=1e-9)
    baseline = make_baseline(env)
    # the baseline's command to rounding, or to the vehicle's closed form's `rest_trim_atol`
    atol = max(1e-12, env.rest_trim_atol)
    np.testing.assert_allclose(trim, np.clip(baseline.act(obs), -1, 1), rtol=0, atol=atol)
    # away from the target: less, and the success bonus is gone
    off = s._replace(p=s.p + np.array([0.15, 0.0, 0.0]))
    _, reward_off, e_off, *_ = tracking(off, sample, trim, w, trim, (0.1, 0.1))
    assert e_off == pytest.approx(0.15)
    assert reward - reward_off == pytest.approx(
        w["success"]
        + w["position"] * 0.15
        + w["position_precision"] * (1 - precision(0.15, w["precision_scale"], w["broad_scale"])),
        abs=1e-9,
    )


def test_v1_return_ranks_precision():
    """On the quadrotor's default task, the baseline (which settles on the target) earns more
    per step at the end of its episode than when it starts, and more than zero actions."""
    env = gym.make("inertial_gym/Quadrotor-v1")
    baseline = make_baseline(env)
    obs, _ = env.reset(seed=5)
    rewards, successes = [], []
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(baseline.predict(obs)[0])
        rewards.append(reward)
        successes.append(info["is_success"])
        done = terminated or truncated
    assert successes[-1] and np.mean(rewards[-100:]) > 3.5  # ~alive + 2 + success
    assert np.mean(rewards[-100:]) > np.mean(rewards[:25]) + 1.0


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_v2_observation_ends_with_the_scaled_errors(env_id):
    """v2's observation is v1's (the same task draw gives the same 33 values) followed by
    e/(‖e‖ + 0.1) of the body-frame position and attitude errors; the baseline reads the first
    33 only, so it acts the same on both."""
    v2 = gym.make(env_id)
    v1 = gym.make(with_version(env_id, 1))
    assert v2.observation_space.shape == (OBSERVATION_DIMS[1],) == (39,)
    assert v1.observation_space.shape == (OBSERVATION_DIMS[0],) == (33,)
    obs, _ = v2.reset(seed=4)
    old, _ = v1.reset(seed=4)
    np.testing.assert_array_equal(obs[:33], old)
    for error, scaled in ((obs[0:3], obs[33:36]), (obs[24:27], obs[36:39])):
        np.testing.assert_allclose(scaled, error / (np.linalg.norm(error) + 0.1), rtol=1e-12)
        assert np.linalg.norm(scaled) < 1.0
    baseline = make_baseline(v2)
    np.testing.assert_array_equal(baseline.act(obs), baseline.act(old))


def test_partial_reward_weights_merge_over_their_version():
    """Weights set on a batched env's worlds update that version's defaults (v1 here), as the
    single env's constructor does, not the latest version's."""
    envs = gym.make_vec(
        "inertial_gym/Quadrotor-v1", num_envs=2, vectorization_mode="vector_entry_point"
    )
    envs.unwrapped.set_world_attr("reward_weights", {"success": 2.0}, [1])
    first, second = envs.unwrapped.get_world_attr("reward_weights", [0, 1])
    assert first == REWARD_WEIGHTS[1]
    assert second == {**REWARD_WEIGHTS[1], "success": 2.0}
    single = gym.make("inertial_gym/Quadrotor-v1", reward_weights={"success": 2.0}).unwrapped
    assert single.reward_weights == second


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reward_terms_in_info_sum_to_the_reward(env_id):
    """Every step's ``info["reward_terms"]`` (single env; batched: (N,) arrays) holds the
    `REWARD_TERMS` and sums to the reward; the sum runs in the reward's own order, so the
    1e-9 (rewards of order 1-5) leaves room only for a term that went missing or doubled."""
    env = gym.make(env_id)
    env.reset(seed=4)
    rng = np.random.default_rng(4)
    for _ in range(15):
        _, reward, terminated, truncated, info = env.step(env.action_space.sample() * 0.3)
        terms = info["reward_terms"]
        assert tuple(terms) == REWARD_TERMS
        assert sum(terms.values()) == pytest.approx(reward, rel=0, abs=1e-9)
        assert terms["alive"] == env.unwrapped.reward_weights["alive"]
        assert terms["position"] <= 0 and terms["rate"] <= 0 and terms["action"] <= 0
        if terminated or truncated:
            env.reset(seed=int(rng.integers(100)))
    envs = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    envs.reset(seed=4)
    for _ in range(15):
        _, rewards, *_, infos = envs.step(envs.action_space.sample() * 0.3)
        terms = infos["reward_terms"]
        stepped = infos["_reward_terms"]
        total = sum(terms[key] for key in REWARD_TERMS)
        np.testing.assert_allclose(total[stepped], rewards[stepped], rtol=0, atol=1e-9)
        assert (rewards[~stepped] == 0).all() and (total[~stepped] == 0).all()
    envs.close()


def test_reward_terms_are_zero_when_the_physics_diverges():
    """A diverged step keeps the last observation and pays nothing: reward and terms 0."""
    env = gym.make("inertial_gym/Quadrotor-v2").unwrapped
    env.reset(seed=0)
    env.data.qvel[0] = 1e9  # past max_speed: the next step counts as diverged
    _, reward, terminated, _, info = env.step(np.zeros(4, dtype=np.float32))
    assert info["diverged"] and terminated
    assert reward == 0.0 and set(info["reward_terms"].values()) == {0.0}


def _reference(s, sample, action, w, trim, limits, error_scale):
    """`tracking` written again with numpy and `so3.log`, field by field, as the docstring
    states it: the compiled kernel must agree."""
    from inertial_gym.controllers.base import TrackingObservation, pack_observation
    from inertial_gym.models import so3

    Rt = s.R.T
    att = so3.log(sample.R @ Rt)
    pos = sample.p - s.p
    fields = TrackingObservation(
        Rt @ pos,
        s.R,
        s.v_r,
        s.omega_r,
        Rt @ sample.dp,
        Rt @ sample.ddp,
        Rt @ att,
        sample.R.T @ sample.omega,
        sample.R.T @ sample.domega,
    )
    obs = pack_observation(fields)
    e_p, e_a = np.linalg.norm(pos), np.linalg.norm(att)
    if error_scale is not None:
        obs = np.r_[obs, Rt @ pos / (e_p + error_scale), Rt @ att / (e_a + error_scale)]
    scale, broad = w["precision_scale"], w["broad_scale"]
    terms = [
        w["alive"],
        -w["position"] * e_p,
        -w["attitude"] * e_a,
        w["position_precision"] * precision(e_p, scale, broad),
        w["attitude_precision"] * precision(e_a, scale, broad),
        w["success"] * float(e_p < limits[0] and e_a < limits[1]),
        -w["rate"] * s.omega_r @ s.omega_r,
        -w["action"] * (action - trim) @ (action - trim),
    ]
    return obs, terms, e_p, e_a


def test_the_compiled_formulas_are_the_stated_ones():
    """`tracking` (numba-compiled) against the formulas written again with numpy, on random
    states and targets (attitude errors up to π, where Log takes its near-π branch), one world
    and a batch; tolerances: 1e-12 on quantities of order 1-10."""
    from inertial_gym.models import so3
    from inertial_gym.models.frames import RigidState

    rng = np.random.default_rng(7)
    w = {**REWARD_WEIGHTS[2], "success": 1.0}
    states, samples, actions, trims = [], [], [], []
    for k in range(40):
        angle = np.pi * rng.uniform() ** (1 / 3) if k % 4 else np.pi - 1e-6 * rng.uniform()
        axis = rng.normal(size=3)
        R = so3.exp(rng.normal(size=3))
        Rd = so3.exp(axis / np.linalg.norm(axis) * angle) @ R
        states.append(RigidState(rng.normal(size=3), R, rng.normal(size=3), rng.normal(size=3)))
        p_d = states[-1].p + (rng.normal(size=3) * 0.05 if k % 3 == 0 else rng.normal(size=3))
        samples.append(TargetSample(p_d, *rng.normal(size=(2, 3)), Rd, *rng.normal(size=(2, 3))))
        actions.append(rng.uniform(-1, 1, 4))
        trims.append(rng.uniform(-0.1, 0.1, 4))
    for error_scale in (None, 0.1):
        batch = tracking(
            RigidState(*map(np.stack, zip(*states, strict=True))),
            TargetSample(*map(np.stack, zip(*samples, strict=True))),
            np.stack(actions),
            w,
            np.stack(trims),
            (0.1, 0.1),
            error_scale,
        )
        for i, (s, sample, a, trim) in enumerate(zip(states, samples, actions, trims, strict=True)):
            one = tracking(s, sample, a, w, trim, (0.1, 0.1), error_scale)
            obs, terms, e_p, e_a = _reference(s, sample, a, w, trim, (0.1, 0.1), error_scale)
            np.testing.assert_allclose(one.obs, obs, rtol=0, atol=1e-12)
            np.testing.assert_allclose(list(one.terms.values()), terms, rtol=0, atol=1e-12)
            assert one.position_error == pytest.approx(e_p, rel=0, abs=1e-12)
            assert one.attitude_error == pytest.approx(e_a, rel=0, abs=1e-12)
            np.testing.assert_array_equal(batch.obs[i], one.obs)  # the same compiled function
            assert batch.reward[i] == one.reward == sum(one.terms.values())


def test_the_step_kernel_reads_mujoco_states_as_state_from_mujoco():
    """`tracking_mujoco` (the conversion from MuJoCo's qpos/qvel compiled with the rest) gives
    `tracking` of `state_from_mujoco`'s state, one world and a batch (bit for bit between the
    two), on quaternions off the unit sphere too; its sanity is `sane_state`'s rule. 1e-12 on
    quantities of order 1-10."""
    from inertial_gym.envs.tracking import tracking_mujoco, weight_table
    from inertial_gym.models.frames import state_from_mujoco

    rng = np.random.default_rng(3)
    n = 30
    qpos = np.c_[rng.normal(size=(n, 3)), rng.normal(size=(n, 4)) * rng.uniform(0.5, 2, (n, 1))]
    qvel = rng.normal(size=(n, 6)) * 3
    qvel[3, 2], qvel[4, 0], qpos[5, 1] = 2e3, np.nan, np.inf  # past max_speed, not finite
    sample = TargetSample(*rng.normal(size=(3, n, 3)), so3.exp(rng.normal(size=(n, 3))),
                          *rng.normal(size=(2, n, 3)))  # fmt: skip
    actions, trims = rng.uniform(-1, 1, (n, 4)), rng.uniform(-0.1, 0.1, (n, 4))
    w = REWARD_WEIGHTS[2]
    limits = np.full((n, 2), 0.3)
    table = np.repeat(weight_table(w)[None], n, axis=0)
    rows = pack_samples(sample)  # the targets as the tracks hold them
    batch, sane = tracking_mujoco(qpos, qvel, rows, actions, table, trims, limits, 0.1, 1e3)
    expected = (np.abs(qvel) < 1e3).all(axis=-1) & np.isfinite(qpos).all(axis=-1)
    np.testing.assert_array_equal(sane, expected)
    assert not sane[3:6].any() and sane[:3].all()
    for i in np.flatnonzero(expected):
        s = state_from_mujoco(qpos[i], qvel[i])
        one_sample = TargetSample(*(x[i] for x in sample))
        ref = tracking(s, one_sample, actions[i], w, trims[i], (0.3, 0.3), 0.1)
        one, one_sane = tracking_mujoco(
            qpos[i], qvel[i], rows[i], actions[i], table[i], trims[i], limits[i], 0.1, 1e3
        )
        assert one_sane
        np.testing.assert_allclose(one.obs, ref.obs, rtol=0, atol=1e-12)
        assert one.reward == pytest.approx(ref.reward, rel=0, abs=1e-12)
        np.testing.assert_array_equal(batch.obs[i], one.obs)
        assert batch.reward[i] == one.reward == sum(one.terms.values())


def test_reward_weights_are_checked_when_assigned_and_read_only():
    """Assigning the weights checks them as the constructor does (and the next step's reward
    reads them); the mapping itself cannot be changed in place (the kernel reads a table)."""
    env = gym.make("inertial_gym/Quadrotor-v2").unwrapped
    env.reset(seed=0)
    with pytest.raises(TypeError):
        env.reward_weights["alive"] = 2.0
    with pytest.raises(ValueError, match="unknown reward weights"):
        env.reward_weights = {"alive_": 2.0}
    env.reward_weights = {"alive": 3.0}
    assert env.reward_weights["alive"] == 3.0 and env.reward_weights["rate"] == 0.01
    _, reward, _, _, info = env.step(np.zeros(4, dtype=np.float32))
    assert info["reward_terms"]["alive"] == 3.0
    assert reward == pytest.approx(sum(info["reward_terms"].values()), rel=0, abs=1e-12)


def test_a_closed_form_trim_is_the_baselines_command():
    """Where a vehicle gives its hover action in closed form (`rest_trim`), it is what the
    baseline commands on those targets (`baseline_hover_actions`) to the vehicle's
    `rest_trim_atol` (rounding, 1e-12, unless it says why not: the rolling disk's zero torque
    is exact where the baseline's is its stencils' 1e-6), on both scenarios' first targets,
    mixed in one batch; the other rows keep the baseline's own values. At least one vehicle
    has one (the quadrotor)."""
    claimed = 0
    for env_id in ENV_IDS:
        env = gym.make(env_id).unwrapped
        rows = []
        for scenario in ("default", "book"):
            for seed in range(10):
                env.reset(seed=seed, options={"scenario": scenario})
                rows.append(pack_samples(TargetSample(*(x[None] for x in env.target()))))
        samples = unpack_samples(np.concatenate(rows))
        hover, baseline = env.hover_actions(samples), env.baseline_hover_actions(samples)
        for i in range(0, len(baseline), 3):  # one world alone (its one-world branches): its row
            alone = env.baseline_hover_actions(TargetSample(*(x[i : i + 1] for x in samples)))
            np.testing.assert_array_equal(alone, baseline[i : i + 1])
        rest = env.rest_trim(samples)
        if rest is None:
            np.testing.assert_array_equal(hover, baseline)
            continue
        at_rest, action = rest
        claimed += int(at_rest.sum())
        atol = env.rest_trim_atol
        assert atol <= 1e-5
        np.testing.assert_allclose(hover[at_rest], baseline[at_rest], rtol=0, atol=atol)
        np.testing.assert_array_equal(hover[at_rest], np.broadcast_to(action, hover[at_rest].shape))
        np.testing.assert_array_equal(hover[~at_rest], baseline[~at_rest])
    assert claimed >= 10
