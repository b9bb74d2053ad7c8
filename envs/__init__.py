"""Gymnasium environments of inertial_gym; importing this module registers them.

import gymnasium as gym
import inertial_gym.envs
env = gym.make("inertial_gym/Quadrotor-v0")
envs = gym.make_vec("inertial_gym/Quadrotor-v0", num_envs=1024,
                    vectorization_mode="vector_entry_point")  # native batched, see envs.vector
"""

from __future__ import annotations

import gymnasium as gym

from inertial_gym.envs.base import InertialEnv

ENV_IDS: dict[str, str] = {
    "inertial_gym/Quadrotor-v0": "inertial_gym.envs.quadrotor:QuadrotorEnv",
    "inertial_gym/Helicopter-v0": "inertial_gym.envs.helicopter:HelicopterEnv",
    "inertial_gym/Hexarotor-v0": "inertial_gym.envs.hexarotor:HexarotorEnv",
    "inertial_gym/Parallelepiped-v0": "inertial_gym.envs.parallelepiped:ParallelepipedEnv",
    "inertial_gym/RollingDisk-v0": "inertial_gym.envs.rolling_disk:RollingDiskEnv",
    "inertial_gym/Torpedo-v0": "inertial_gym.envs.torpedo:TorpedoEnv",
}
MAX_EPISODE_STEPS = {
    "inertial_gym/Quadrotor-v0": 1000,
    "inertial_gym/Helicopter-v0": 1000,
    "inertial_gym/Hexarotor-v0": 1000,
    "inertial_gym/Parallelepiped-v0": 1000,
    "inertial_gym/RollingDisk-v0": 1000,
    "inertial_gym/Torpedo-v0": 1200,
}

for _env_id, _entry_point in ENV_IDS.items():
    if _env_id not in gym.registry:
        gym.register(
            id=_env_id,
            entry_point=_entry_point,
            vector_entry_point=_entry_point.removesuffix("Env") + "VectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS[_env_id],
        )

__all__ = ["ENV_IDS", "InertialEnv"]
