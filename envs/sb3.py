"""stable-baselines3's `VecEnv` face for the native batched envs (needs the "rl" extra).

    from inertial_gym.envs.sb3 import make_sb3_vec_env
    venv = make_sb3_vec_env("inertial_gym/Quadrotor-v0", num_envs=256)
    model = stable_baselines3.PPO("MlpPolicy", venv)

SB3 resets a finished env in the same step and hands its last observation over in
``infos[i]["terminal_observation"]``, so the batched env runs with Gymnasium's SAME_STEP
auto-reset. SB3 wants one info dict per env and step: they are empty except at an episode's
end, where they hold the single env's final info, ``terminal_observation`` and
``TimeLimit.truncated`` (what SB3's own callbacks and VecMonitor read), so that building them
stays cheap for thousands of worlds.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvStepReturn,
    VecEnvWrapper,
)

from inertial_gym.controllers import make_baseline
from inertial_gym.controllers.base import correction_cost, residual_action
from inertial_gym.envs.tracking import INFO_KEYS
from inertial_gym.envs.vector import InertialVectorEnv

DRAW_KEYS = ("plant", "perturbation")
"""The reset info's per-episode draws (`InertialEnv._get_reset_info`): the plant's factors and,
with perturbations on, their values."""


def make_sb3_vec_env(env_id: str, num_envs: int, **kwargs: Any) -> SB3VecEnv:
    """`gymnasium.make_vec` of the native batched env (SAME_STEP auto-reset), as an SB3 VecEnv.
    `kwargs` go to the batched env (backend, nthread, ...) and the single env (scenario, ...)."""
    envs = gym.make_vec(
        env_id,
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.SAME_STEP,
        **kwargs,
    )
    return SB3VecEnv(envs)


class SB3VecEnv(VecEnv):
    """An `InertialVectorEnv` (with ``autoreset_mode=SAME_STEP``) as an SB3 `VecEnv`.

    Per env and per index, as SB3's `DummyVecEnv` of single envs answers (tested against it):
    `get_attr` and `set_attr` reach each world's ``plant``, ``reward_weights`` and task limits
    (`InertialVectorEnv.PER_WORLD_ATTRIBUTES`); other attributes are shared by all worlds, so
    every index answers alike and a set must name every index. `env_method` runs the single
    env's method on each world's episode (`InertialVectorEnv.call_world`). `set_options` gives
    each world its own reset options. `reset_infos` hold each world's reset info, its plant's
    factors and perturbation's draws included, after `reset` and after each auto-reset.
    Observations keep the observation space's float64. Rendering shows world 0.
    """

    def __init__(self, envs: gym.vector.VectorEnv) -> None:
        unwrapped = envs.unwrapped
        if not isinstance(unwrapped, InertialVectorEnv):
            raise TypeError(f"expected an InertialVectorEnv, got {type(unwrapped).__name__}")
        if unwrapped.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ValueError("SB3 needs autoreset_mode=AutoresetMode.SAME_STEP")
        self.envs = unwrapped
        self.render_mode = unwrapped.render_mode
        super().__init__(
            unwrapped.num_envs, unwrapped.single_observation_space, unwrapped.single_action_space
        )
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = [dict(o) if o else {} for o in self._options] or [{}] * self.num_envs
        self.reset_infos = [{} for _ in range(self.num_envs)]
        obs = None
        for group in _same_options(options):  # one batched reset per distinct options
            mask = np.zeros(self.num_envs, dtype=bool)
            mask[group] = True
            opts = {**options[group[0]], "reset_mask": mask}
            obs, info = self.envs.reset(seed=seeds, options=opts)
            for i, world_info in enumerate(_split(info, mask, self.num_envs)):
                if mask[i]:
                    self.reset_infos[i] = world_info
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, terminated, truncated, info = self.envs.step(self._actions)
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if dones.any():
            final = _split(info["final_info"], dones, self.num_envs)
            reset = _split(info, dones, self.num_envs)  # the new episodes, as DummyVecEnv's
            for i in np.flatnonzero(dones):
                self.reset_infos[i] = reset[i]
                infos[i] = final[i]
                infos[i]["terminal_observation"] = info["final_obs"][i]
                infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.envs.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [self.envs.render()] + [None] * (self.num_envs - 1)

    def render(self, mode: str | None = None) -> np.ndarray | None:
        return self.envs.render()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return self.envs.get_world_attr(attr_name, list(self._get_indices(indices)))

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self.envs.set_world_attr(attr_name, value, list(self._get_indices(indices)))

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        worlds = list(self._get_indices(indices))
        return self.envs.call_world(method_name, worlds, *method_args, **kwargs)

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        return [False] * len(self._get_indices(indices))


class VecResidualAction(VecEnvWrapper):
    """Residual RL on a batched env: the batched `ResidualAction` (the baseline's action plus
    `scale` times the policy's correction, see `controllers.base.residual_action`), the
    baseline evaluated on all worlds' observations at once. `baseline_settings` are
    `make_baseline`'s keywords (e.g. ``{"integral": True}``); a stateful baseline's state is
    kept per world and zeroed where an episode starts. `penalty` as `ResidualAction`'s."""

    def __init__(
        self,
        venv: VecEnv,
        scale: float,
        deadband: float = 0.0,
        baseline_settings: dict[str, Any] | None = None,
        penalty: float = 0.0,
    ) -> None:
        super().__init__(venv)
        self.penalty = float(penalty)
        self._cost: np.ndarray | None = None
        inner = venv
        while isinstance(inner, VecEnvWrapper):
            inner = inner.venv
        self.baseline = make_baseline(inner.envs, **(baseline_settings or {}))
        self.scale = scale
        self.deadband = deadband
        self._obs: np.ndarray | None = None
        self._state: Any = None
        self._starts = np.ones(self.num_envs, dtype=bool)

    def reset(self) -> np.ndarray:
        self._obs = self.venv.reset()
        self._state, self._starts = None, np.ones(self.num_envs, dtype=bool)
        return self._obs

    def step_async(self, actions: np.ndarray) -> None:
        base, self._state = self.baseline.predict(self._obs, self._state, self._starts)
        self._cost = correction_cost(actions, self.deadband) if self.penalty else None
        self.venv.step_async(residual_action(base, actions, self.scale, self.deadband))

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, dones, infos = self.venv.step_wait()
        self._obs, self._starts = obs, np.asarray(dones, dtype=bool)  # autoreset: new episodes
        if self._cost is not None:
            rewards = (rewards - self.penalty * self._cost).astype(rewards.dtype)
        return obs, rewards, dones, infos


def _same_options(options: list[dict[str, Any]]) -> list[list[int]]:
    """The worlds grouped by equal reset options, in order of first appearance."""
    groups: list[tuple[dict[str, Any], list[int]]] = []
    for i, opts in enumerate(options):
        for value, worlds in groups:
            if value == opts:
                worlds.append(i)
                break
        else:
            groups.append((opts, [i]))
    return [worlds for _, worlds in groups]


def _split(info: dict[str, Any], worlds: np.ndarray, n: int) -> list[dict[str, Any]]:
    """Per-world dicts of the `INFO_KEYS` and the reward terms of a batched info, and the
    `DRAW_KEYS` of the worlds it reset, for the worlds marked."""
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for i in np.flatnonzero(worlds):
        out[i] = {key: info[key][i].item() for key in INFO_KEYS if key in info}
        if "reward_terms" in info and info["_reward_terms"][i]:
            terms = info["reward_terms"].items()
            out[i]["reward_terms"] = {k: v[i].item() for k, v in terms if not k.startswith("_")}
        for key in DRAW_KEYS:
            if key in info and info[f"_{key}"][i]:
                draws = info[key].items()
                out[i][key] = {k: v[i].item() for k, v in draws if not k.startswith("_")}
    return out
