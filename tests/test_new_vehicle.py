"""A seventh vehicle defined here, as docs/new_vehicle.md says, passes the whole conformance set.

The puck: a 2 kg sphere floating without gravity, fully actuated by three body-frame forces and
three body-frame torques (a thruster cluster). Its MJCF, parameters, model builder, baseline
(the book's positioner (5.2) and orientator (5.3) through acceleration control (5.1)), env
classes and declaration are all in this file: nothing of the project names it.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType, ModuleType
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from inertial_gym.controllers import make_baseline
from inertial_gym.controllers.base import BaselinePolicy, unpack_observation
from inertial_gym.controllers.inertial import acceleration_control, orientator_body, positioner_for
from inertial_gym.envs import ENV_IDS, VehicleSpec, register_vehicle
from inertial_gym.envs.base import InertialEnv
from inertial_gym.envs.conformance import CHECKS, check_vehicle
from inertial_gym.envs.targets import StaticTarget
from inertial_gym.envs.tracking import LATEST_VERSION
from inertial_gym.envs.vector import InertialVectorEnv
from inertial_gym.models import mjcf, so3
from inertial_gym.models.frames import RigidState
from inertial_gym.models.rigid_body import RigidBodyMixin

PUCK_XML = """
<mujoco model="puck">
  <compiler autolimits="true" angle="radian"/>
  <option timestep="0.01" integrator="RK4" gravity="0 0 0"/>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 10" dir="0 0 -1"/>
    <body name="target" mocap="true" pos="0 0 2">
      <geom type="sphere" size="0.1" contype="0" conaffinity="0" rgba="1 0.6 0.1 0.3"/>
    </body>
    <body name="vehicle" pos="0 0 2">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      <camera name="track" mode="trackcom" pos="-3 0 1" xyaxes="0 -1 0 0.3 0 1"/>
      <site name="imu" pos="0 0 0" size="0.02"/>
      <geom type="sphere" size="0.25" contype="0" conaffinity="0" rgba="0.3 0.5 0.9 1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="force_x" site="imu" gear="1 0 0 0 0 0" ctrlrange="-1 1"/>
    <motor name="force_y" site="imu" gear="0 1 0 0 0 0" ctrlrange="-1 1"/>
    <motor name="force_z" site="imu" gear="0 0 1 0 0 0" ctrlrange="-1 1"/>
    <motor name="torque_x" site="imu" gear="0 0 0 1 0 0" ctrlrange="-1 1"/>
    <motor name="torque_y" site="imu" gear="0 0 0 0 1 0" ctrlrange="-1 1"/>
    <motor name="torque_z" site="imu" gear="0 0 0 0 0 1" ctrlrange="-1 1"/>
  </actuator>
  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accelerometer" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
  </sensor>
</mujoco>
"""
XML_PATH = Path(tempfile.mkdtemp(prefix="puck-")) / "puck.xml"
XML_PATH.write_text(PUCK_XML)
BOOK_SIGNS = (1.0, -1.0, -1.0)
"""The book's body axes are MuJoCo's x, -y, -z (`inertial_gym.models.frames`)."""


@dataclass(frozen=True)
class PuckParams(RigidBodyMixin):
    """A uniform sphere: mass (kg), radius (m), the largest force (N) and torque (N m) per axis."""

    mass: float = 2.0
    radius: float = 0.25
    gravity: float = 0.0
    force_max: float = 2.0
    torque_max: float = 0.5

    @property
    def inertia_diag(self) -> tuple[float, float, float]:
        moment = 0.4 * self.mass * self.radius**2  # a solid sphere, 2/5 m r²
        return (moment, moment, moment)


def build_model(params: PuckParams | None = None) -> mujoco.MjModel:
    """The puck's MjModel: its mass and inertia, and the motors' gears in the book's body axes
    (action i is the force or torque along book axis i, up to its largest)."""
    params = params or PuckParams()
    spec = mjcf.vehicle_spec(XML_PATH, params.mass, params.inertia_diag, params.gravity)
    for k, axis in enumerate("xyz"):
        for kind, limit, offset in (
            ("force", params.force_max, 0),
            ("torque", params.torque_max, 3),
        ):
            gear = [0.0] * 6
            gear[offset + k] = BOOK_SIGNS[k] * limit
            spec.actuator(f"{kind}_{axis}").gear = gear
    return spec.compile()


puck = ModuleType("puck")  # the vehicle's model module: the env reads XML_PATH and build_model
puck.XML_PATH, puck.build_model = XML_PATH, build_model


class PuckBaseline(BaselinePolicy):
    """The book's positioner (5.2) and orientator (5.3), gains (s + 1)² (alpha0 = 1, alpha1 = 2),
    through acceleration control (5.1); the wrench over its limits is the action."""

    params_class = PuckParams
    default_gains = MappingProxyType({"gains": (1.0, 2.0)})

    def act(self, obs: np.ndarray, integral: np.ndarray | None = None) -> np.ndarray:
        o = unpack_observation(obs)
        rigid = self.params.rigid
        dv_d = positioner_for(o, *self.gains)
        dw_d = orientator_body(
            o.att_error_body, o.omega_body, o.target_omega, o.target_domega, *self.gains
        )
        f_r, tau_r = acceleration_control(
            rigid.mass, rigid.inertia, rigid.g_world, o.R, o.v_body, o.omega_body, dv_d, dw_d
        )
        return np.concatenate(
            [f_r / self.params.force_max, tau_r / self.params.torque_max], axis=-1
        )


class PuckEnv(InertialEnv):
    """
    ## Description
    A sphere floating without gravity, pushed and turned by six body-frame thrusters, reaching
    and holding a target pose (the seventh vehicle of tests/test_new_vehicle.py).

    {{frames}}

    ## Action Space
    `Box(-1, 1, (6,), float32)`: forces along the book's body x, y, z (× 2 N), then torques
    about them (× 0.5 N m).
    {{bad_actions}}

    ## Observation Space
    {{observation_space}}

    ## Rewards
    {{reward}}

    ## Starting State
    A target uniform within 1 m of (0, 0, −2) with any attitude; the puck `start_offset_m` away
    per axis, any attitude, at rest.
    """

    model_module = puck
    params_class = PuckParams
    baseline_class = PuckBaseline
    first_revision = LATEST_VERSION  # born now: its v0 is today's task
    versions = ("v0: initial release (task revision 2: the reward and observation of v2).",)
    scenarios = ("default",)
    crash_doc = None
    max_episode_steps = 400
    default_start_offset_m = 1.0
    defaults: ClassVar[dict[str, Any]] = {"max_distance_m": 10.0}
    hyperparams: ClassVar[dict[str, dict[str, Any]]] = {"ppo": {"n_timesteps": 2e5}}

    def action_to_ctrl(self, action: np.ndarray) -> np.ndarray:
        return action  # the gears carry the limits and the book's signs

    def _sample_task(self, scenario: str) -> tuple[RigidState, Any]:
        rng = self.np_random

        def attitude() -> np.ndarray:
            return so3.euler_to_matrix(rng.uniform([-np.pi, -1.0, -np.pi], [np.pi, 1.0, np.pi]))

        target_p = np.array([0.0, 0.0, -2.0]) + rng.uniform(-1.0, 1.0, 3)
        p = target_p + rng.uniform(-self.start_offset_m, self.start_offset_m, 3)
        start = RigidState(p, attitude(), np.zeros(3), np.zeros(3))
        return start, StaticTarget(target_p, attitude())


class PuckVectorEnv(InertialVectorEnv):
    env_class = PuckEnv


VEHICLE = VehicleSpec(PuckEnv, PuckVectorEnv)
PUCK_IDS = register_vehicle(VEHICLE)


def test_the_declaration_names_and_registers_the_vehicle():
    assert PUCK_IDS == ("inertial_gym/Puck-v0",)  # one version, no older task
    assert VEHICLE.name == "puck" and VEHICLE.env_id not in ENV_IDS
    env = gym.make("inertial_gym/Puck-v0")
    assert env.unwrapped.task_revision == LATEST_VERSION and env.spec.max_episode_steps == 400
    assert env.observation_space.shape == (39,) and env.action_space.shape == (6,)
    assert isinstance(make_baseline(env), PuckBaseline)
    assert "## Rewards" in PuckEnv.__doc__ and "{{" not in PuckEnv.__doc__


def test_the_new_vehicle_trains_with_its_revisions_defaults_and_its_own():
    """No line in the hyperparameter files: its entry is the default of its task revision
    (default_v2: the batched env's 64 worlds, the decaying learning rate) with its own budget
    over it, for this project's training and for the RL Zoo's table alike."""
    from inertial_gym.hyperparams import zoo_table
    from inertial_gym.training import hyperparameters

    config = hyperparameters("inertial_gym/Puck-v0", "PPO")
    assert config["n_timesteps"] == 200_000 and config["n_envs"] == 64
    assert config["learning_rate"] == "lin_3e-4"
    assert zoo_table("ppo")["inertial_gym/Puck-v0"]["n_timesteps"] == 2e5
    assert hyperparameters("inertial_gym/Puck-v0", "SAC")["n_envs"] == 64  # SAC's default_v2


def test_the_motors_push_along_the_book_axes():
    """Action k alone accelerates the resting puck along (forces) or about (torques) book body
    axis k, at force_max/m (or torque_max/I): the gears' signs are right."""
    env = gym.make("inertial_gym/Puck-v0").unwrapped
    params = env.params
    for k in range(6):
        env.reset(seed=0)
        R0 = env.rigid_state().R
        action = np.zeros(6)
        action[k] = 1.0
        env.step(action)
        s = env.rigid_state()
        dt = env.dt
        if k < 3:
            accel = R0.T @ (s.R @ s.v_r) / dt  # the world velocity in the start's body axes
            expected = np.eye(3)[k] * params.force_max / params.mass
        else:
            accel = s.omega_r / dt
            expected = np.eye(3)[k - 3] * params.torque_max / params.inertia_diag[0]
        np.testing.assert_allclose(accel, expected, rtol=0, atol=1e-3 * np.abs(expected).max())


@pytest.mark.parametrize("check", list(CHECKS))
def test_the_new_vehicle_passes_each_conformance_check(check):
    CHECKS[check]("inertial_gym/Puck-v0")


def test_check_vehicle_runs_every_check():
    assert check_vehicle("inertial_gym/Puck-v0") == list(CHECKS)


@pytest.mark.slow  # the fast loop has these checks per env in test_envs.py and test_vector.py
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_every_vehicle_passes_the_conformance_set(env_id):
    """The six vehicles pass what a new one must (1.4-5.2 s each here)."""
    assert check_vehicle(env_id) == list(CHECKS)
