"""sbx's policies as `inertial_gym.training` trains them (imports sbx: the "sbx" extra)."""

from __future__ import annotations

from typing import Any

import jax
import numpy as np
from sbx.ppo.policies import PPOPolicy

NOISE_POOL = 1024
"""The noise keys `PooledNoisePPOPolicy` splits at once."""


class PooledNoisePPOPolicy(PPOPolicy):
    """sbx's PPO MlpPolicy with its per-step noise keys taken from a pool split `NOISE_POOL` at
    a time. sbx splits its key at every env step to sample the actions, one JAX dispatch of
    ~0.2 ms (measured: 222 us a call), as long as the physics of a 64-world step; from a pool
    it is a list pop. The actions are as random (other keys of the same generator); the
    network, its sampling and its updates are sbx's."""

    _pool: list[Any]

    def reset_noise(self, batch_size: int = 1) -> None:
        pool = getattr(self, "_pool", None)
        if not pool:
            self.key, key = jax.random.split(self.key)
            self._pool = pool = list(np.asarray(jax.random.split(key, NOISE_POOL)))
        self.noise_key = pool.pop()
