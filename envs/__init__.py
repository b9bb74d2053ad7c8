"""Gymnasium environments of inertial_gym; importing this module registers them.

import gymnasium as gym
import inertial_gym.envs
env = gym.make("inertial_gym/Quadrotor-v2")
envs = gym.make_vec("inertial_gym/Quadrotor-v2", num_envs=1024,
                    vectorization_mode="vector_entry_point")  # native batched, see envs.vector

`VEHICLES` holds each vehicle's declaration (`inertial_gym.envs.spec.VehicleSpec`), by env id:
the registration below, `make_baseline`, the agreement checks, the scripts and the tests read it.
"""

from __future__ import annotations

import gymnasium as gym

from inertial_gym.envs import (
    helicopter,
    hexarotor,
    parallelepiped,
    quadrotor,
    rolling_disk,
    torpedo,
)
from inertial_gym.envs.base import InertialEnv
from inertial_gym.envs.spec import VehicleSpec

VEHICLES: dict[str, VehicleSpec] = {
    module.VEHICLE.env_id: module.VEHICLE
    for module in (quadrotor, helicopter, hexarotor, parallelepiped, rolling_disk, torpedo)
}
ENV_IDS: tuple[str, ...] = tuple(VEHICLES)
"""The latest version of each env."""


def with_version(env_id: str, version: int) -> str:
    """The id of `version` of the env `env_id` (of any version): "NAME-v1", 0 -> "NAME-v0"."""
    return f"{env_id.rpartition('-v')[0]}-v{version}"


ALL_ENV_IDS: tuple[str, ...] = tuple(
    with_version(spec.env_id, version)
    for spec in VEHICLES.values()
    for version in range(spec.env.version + 1)
)
"""Every registered id: each env's versions (an older one keeps its task and reward, so that its
results and policies stay reproducible)."""


_REGISTERED: dict[str, VehicleSpec] = {}


def registered_vehicles() -> tuple[VehicleSpec, ...]:
    """Every vehicle `register_vehicle` registered: the six of `VEHICLES`, then one's own."""
    return tuple(_REGISTERED.values())


def register_vehicle(spec: VehicleSpec) -> tuple[str, ...]:
    """Register every version of the vehicle `spec` declares with Gymnasium (single and batched
    entry points, its time limit) and return their ids; the six vehicles here are registered
    at import. A vehicle of one's own (docs/new_vehicle.md) calls it once."""
    ids = []
    for version in range(spec.env.version + 1):
        env_id = with_version(spec.env_id, version)
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point=f"{spec.env.__module__}:{spec.env.__name__}",
                vector_entry_point=f"{spec.vector_env.__module__}:{spec.vector_env.__name__}",
                max_episode_steps=spec.max_episode_steps,
                kwargs={"version": version},
            )
        ids.append(env_id)
    _REGISTERED[spec.env_id] = spec
    return tuple(ids)


for _spec in VEHICLES.values():
    register_vehicle(_spec)


def latest(env_id: str) -> str:
    """The latest version's id of an env id of any version."""
    return next(i for i in ENV_IDS if with_version(i, 0) == with_version(env_id, 0))


DEFAULT_ENV_ID: str = latest("inertial_gym/Quadrotor-v0")
"""The scripts' default env: the quadrotor's latest version."""


__all__ = [
    "ALL_ENV_IDS",
    "DEFAULT_ENV_ID",
    "ENV_IDS",
    "VEHICLES",
    "InertialEnv",
    "VehicleSpec",
    "latest",
    "register_vehicle",
    "registered_vehicles",
    "with_version",
]
