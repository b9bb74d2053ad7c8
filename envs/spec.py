"""`VehicleSpec`: a vehicle declared once, at the end of its env module.

Everything that exists per vehicle reads the declarations (`inertial_gym.envs.VEHICLES`): the
Gymnasium registration (single and batched entry points, time limit), `make_baseline` (through
the env class's `baseline_class`), the agreement script and tests (`agreement`), the benchmarks
and the tests parametrised over the env ids. See docs/new_vehicle.md for the recipe.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class VehicleSpec:
    """One vehicle: its single and batched env classes and its MuJoCo-vs-book check; the rest
    (id, name, baseline, time limit) is in the env class's attributes.

    `agreement`: a function returning the vehicle's `AgreementCase` (random controls against
    the book's equations, `inertial_gym.models.verification`), or None for a vehicle whose forces
    depend on the state (the torpedo, the rolling disk: their own checks).
    """

    env: type
    vector_env: type
    agreement: Callable[[], Any] | None = None

    @property
    def env_id(self) -> str:
        return self.env.env_id

    @property
    def name(self) -> str:
        """The vehicle's name, e.g. ``quadrotor``."""
        return self.env.vehicle

    @property
    def max_episode_steps(self) -> int:
        return self.env.max_episode_steps

    @property
    def baseline(self) -> type:
        return self.env.baseline_class
