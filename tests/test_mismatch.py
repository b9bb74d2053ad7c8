"""Model mismatch: the `mismatch` keyword really changes the simulated plant, not the baseline.

Each check compares a measured motion with its closed form: held forces are constant over the
steps, so MuJoCo's RK4 integrates them exactly (to rounding) and the tolerances are 1e-6 relative
unless a physical time constant says otherwise.
"""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

from inertial_gym.controllers import make_baseline
from inertial_gym.envs import ENV_IDS
from inertial_gym.models.frames import RigidState, state_to_mujoco

QUAD = "inertial_gym/Quadrotor-v0"


def _place(env: gym.Env, state: RigidState) -> None:
    qpos, qvel = state_to_mujoco(state)
    env.unwrapped.set_state(qpos, qvel)


def _level_at_rest(p=(0.0, 0.0, -3.0), v=(0.0, 0.0, 0.0), w=(0.0, 0.0, 0.0)) -> RigidState:
    return RigidState(np.array(p), np.eye(3), np.array(v), np.array(w))


def _hover_fall_acceleration(mismatch: dict | None) -> float:
    """Book-frame z acceleration (down > 0) of the quadrotor at the nominal hover action."""
    env = gym.make(QUAD, mismatch=mismatch)
    env.reset(seed=0)
    _place(env, _level_at_rest())
    params = env.unwrapped.params
    action = np.full(4, 2 * params.hover_speed / params.omega_max - 1)
    steps = 25
    for _ in range(steps):
        env.step(action)
    t = steps * env.unwrapped.dt
    return 2.0 * (env.unwrapped.rigid_state().p[2] + 3.0) / t**2


@pytest.mark.parametrize(
    ("mismatch", "expected"),
    [
        (None, 0.0),
        ({"mass": 1.2}, 9.81 * (1 - 1 / 1.2)),  # the thrust carries 1/1.2 of the weight
        ({"mass": 0.8}, 9.81 * (1 - 1 / 0.8)),  # too much thrust: it climbs
        ({"actuator_gain": 0.8}, 9.81 * 0.2),  # 20 % weaker rotors
        ({"inertia": 1.5}, 0.0),  # inertia does not change the hover
    ],
)
def test_hover_thrust_changes_with_mass_and_gain(mismatch, expected):
    assert _hover_fall_acceleration(mismatch) == pytest.approx(expected, rel=1e-6, abs=1e-9)


def test_inertia_factor_scales_angular_acceleration():
    """The parallelepiped from rest under a held body torque: omega_dot = tau / (k I)."""
    rates = {}
    for k in (1.0, 0.8):
        env = gym.make("inertial_gym/Parallelepiped-v0", mismatch={"inertia": k})
        env.reset(seed=0)
        _place(env, _level_at_rest())
        env.step(np.array([1.0, 0.0, 0.0], dtype=np.float32))
        rates[k] = env.unwrapped.rigid_state().omega_r
    # from rest the gyroscopic term is second order in the step: 1e-6 relative is ample
    assert rates[0.8] == pytest.approx(rates[1.0] / 0.8, rel=1e-6, abs=1e-12)
    assert abs(rates[1.0][0]) > 1e-3


def test_torpedo_buoyancy_drag_and_damping():
    """Buoyancy 1.02: it rises at the terminal speed 0.02 g tau_sway of its lateral damping;
    drag x2: twice the deceleration at 1 m/s; damping x2: the yaw rate decays twice as fast."""
    env = gym.make("inertial_gym/Torpedo-v0", mismatch={"buoyancy": 1.02})
    env.reset(seed=0)
    _place(env, _level_at_rest((0.0, 0.0, 8.0)))
    for _ in range(20):  # 1 s, 80 sway time constants
        env.step(np.zeros(4, dtype=np.float32))
    params = env.unwrapped.params
    terminal = -0.02 * params.gravity * params.sway_time_constant_s  # z down: rising is < 0
    assert env.unwrapped.rigid_state().v_r[2] == pytest.approx(terminal, rel=1e-3)

    decel, decay = {}, {}
    for k in (1.0, 2.0):
        env = gym.make("inertial_gym/Torpedo-v0", mismatch={"drag": k, "damping": k})
        env.reset(seed=0)
        _place(env, _level_at_rest((0.0, 0.0, 8.0), v=(1.0, 0.0, 0.0), w=(0.0, 0.0, 0.1)))
        dt = env.unwrapped.model.opt.timestep
        env.unwrapped._step_mujoco_simulation(np.zeros(4), 1)
        state = env.unwrapped.rigid_state()
        decel[k] = (1.0 - state.v_r[0]) / dt
        decay[k] = (0.1 - state.omega_r[2]) / (0.1 * dt)
    # the hull forces are held over a step, so one step changes v and omega by exactly the held
    # drag and damping times dt; the turn rotates v_r by 1e-3 rad, a 5e-5 relative effect on v_x
    assert decel[2.0] / decel[1.0] == pytest.approx(2.0, rel=1e-3)
    assert decay[2.0] / decay[1.0] == pytest.approx(2.0, rel=1e-6)
    assert decel[1.0] == pytest.approx(params.p2, rel=1e-3)  # v' = -p2 v|v| at v = 1 m/s


def test_ranges_are_drawn_per_episode_after_the_task():
    ranged = gym.make(QUAD, mismatch={"mass": (0.8, 1.2), "inertia": [0.9, 1.1]})
    nominal = gym.make(QUAD)
    seen = []
    for seed in range(5):
        obs, info = ranged.reset(seed=seed)
        obs_nominal, info_nominal = nominal.reset(seed=seed)
        np.testing.assert_array_equal(obs, obs_nominal)  # same seed, same task and start
        assert info_nominal["plant"] == {"mass": 1.0, "inertia": 1.0, "actuator_gain": 1.0}
        plant = info["plant"]
        assert 0.8 <= plant["mass"] <= 1.2 and 0.9 <= plant["inertia"] <= 1.1
        assert ranged.unwrapped.model.body("vehicle").mass[0] == pytest.approx(10 * plant["mass"])
        seen.append(plant["mass"])
    assert len(set(seen)) == 5
    assert ranged.reset(seed=3)[1]["plant"]["mass"] == seen[3]  # reproducible


def test_baseline_keeps_the_nominal_parameters():
    heavy = gym.make(QUAD, mismatch={"mass": 1.2, "actuator_gain": 0.9})
    nominal = gym.make(QUAD)
    obs, _ = heavy.reset(seed=0)
    np.testing.assert_array_equal(make_baseline(heavy).act(obs), make_baseline(nominal).act(obs))
    assert heavy.unwrapped.params == nominal.unwrapped.params


@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_every_env_takes_the_common_keys_and_pickles(env_id):
    mismatch = {"mass": (0.9, 1.1), "inertia": 1.1, "actuator_gain": 0.9}
    env = gym.make(env_id, mismatch=mismatch)
    _, info = env.reset(seed=0)
    assert info["plant"]["inertia"] == 1.1 and info["plant"]["actuator_gain"] == 0.9
    clone = pickle.loads(pickle.dumps(env.unwrapped))  # as SubprocVecEnv ships envs
    assert clone.reset(seed=0)[1]["plant"] == info["plant"]


@pytest.mark.parametrize(
    ("mismatch", "message"),
    [
        ({"drag": 1.2}, "unknown mismatch keys"),  # the torpedo's, not the quadrotor's
        ({"mass": 0.0}, "positive factor"),
        ({"mass": float("nan")}, "positive factor"),
        ({"mass": (1.2, 0.8)}, "low <= high"),
        ({"mass": (0.8, 1.0, 1.2)}, "positive factor"),
    ],
)
def test_bad_mismatch_is_rejected(mismatch, message):
    with pytest.raises(ValueError, match=message):
        gym.make(QUAD, mismatch=mismatch)
    with pytest.raises(TypeError, match="dict"):
        gym.make(QUAD, mismatch=1.2)
