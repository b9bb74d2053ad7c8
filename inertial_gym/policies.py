"""Policies for any inertial_gym env, with stable-baselines3's `predict` face.

`load_policy(env, spec)` gives the book's baseline ("baseline"), zero actions ("zero", the
passive dynamics) or a trained SB3 model from its zip, with the VecNormalize statistics and
the metadata that `scripts/train.py` saved beside it (a residual policy adds its correction to
the env's baseline). Loading a zip needs the "rl" extra (stable-baselines3).
"""

from __future__ import annotations

import json
import pickle
import zipfile
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from inertial_gym.controllers import make_baseline
from inertial_gym.controllers.base import residual_action

SB3_ALGORITHMS = ("PPO", "SAC", "TD3", "A2C", "DDPG")


class Policy(Protocol):
    """What the scripts need of a policy: stable-baselines3's `predict`."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...


def env_name(env_id: str) -> str:
    """Short lower-case name for file names: "inertial_gym/Quadrotor-v0" -> "quadrotor"."""
    return env_id.split("/")[-1].rsplit("-v", 1)[0].lower()


def sb3_algorithm(path: Path) -> str:
    """Which stable-baselines3 algorithm saved the model zip at `path`.

    The zip names only the policy class (shared by PPO and A2C, and by TD3 and DDPG), so this
    reads the hyperparameters saved next to it in the zip's `data` entry.
    """
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError) as error:
        raise ValueError(f"{path} is not a stable-baselines3 model zip ({error})") from None
    if "clip_range" in data:
        return "PPO"
    if "gae_lambda" in data:
        return "A2C"
    if "target_entropy" in data:
        return "SAC"
    if "policy_delay" in data:  # DDPG is TD3 without its delay and target-smoothing tricks
        return "DDPG" if data["policy_delay"] == 1 and data["target_noise_clip"] == 0 else "TD3"
    raise ValueError(f"cannot tell which of {', '.join(SB3_ALGORITHMS)} saved {path}")


class ZeroPolicy:
    """Zero actions (SB3's predict face): what the vehicle does with its actuators at 0."""

    def __init__(self, action_space: gym.spaces.Box) -> None:
        self.action_space = action_space

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        shape = np.shape(observation)[:-1] + self.action_space.shape
        return np.zeros(shape, dtype=self.action_space.dtype), state


def _zero(_progress_remaining: float) -> float:
    return 0.0


ACTING_ONLY = {"learning_rate": 0.0, "lr_schedule": _zero, "clip_range": _zero}
"""SB3 `load`'s custom objects for acting: the training schedules are not needed, and not
unpickling them lets a policy that rl_zoo3 trained with its lin_ schedules load without rl_zoo3
(whose import would patch Gymnasium's TimeLimit for the whole process)."""


class RandomPolicy:
    """Uniform random actions in the action space (SB3's predict face; a batch of observations
    gets a batch of actions), from a generator that `seed` restarts."""

    def __init__(self, action_space: gym.spaces.Box, seed: int = 0) -> None:
        self.action_space = action_space
        self.rng = np.random.default_rng(seed)

    def seed(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        low, high = self.action_space.low, self.action_space.high
        shape = np.shape(observation)[:-1] + self.action_space.shape
        return self.rng.uniform(low, high, shape).astype(self.action_space.dtype), state


def policy_stem(env_id: str, algo: str, residual: bool) -> str:
    """How train.py's run directories and results/policies name a trained policy:
    ENV_ALGO[_residual], e.g. "quadrotor_ppo_residual"."""
    return f"{env_name(env_id)}_{algo.lower()}{'_residual' if residual else ''}"


def vecnormalize_path(policy: Path) -> Path:
    """Where the VecNormalize statistics of the SB3 zip `policy` are kept: NAME.vecnormalize.pkl."""
    return Path(policy).with_suffix(".vecnormalize.pkl")


def find_vecnormalize(policy: Path) -> Path | None:
    """The VecNormalize statistics of the SB3 zip `policy`: train.py's NAME.vecnormalize.pkl,
    else the RL Zoo's layout (RUN/ENV.zip and RUN/best_model.zip beside RUN/ENV/vecnormalize.pkl),
    else None."""
    policy = Path(policy)
    candidates = [vecnormalize_path(policy), policy.with_suffix("") / "vecnormalize.pkl"]
    found = [path for path in candidates if path.is_file()]
    if not found:  # the RL Zoo's best_model.zip: its run's one ENV/vecnormalize.pkl
        found = sorted(policy.parent.glob("*/vecnormalize.pkl"))[:2]
        found = found if len(found) == 1 else []
    return found[0] if found else None


def load_statistics(path: Path) -> Any:
    """The VecNormalize statistics saved at `path` (SB3's VecNormalize, pickled without its
    envs: its `normalize_obs` works, stepping does not)."""
    with open(path, "rb") as file:
        return pickle.load(file)


def policy_metadata_path(policy: Path) -> Path:
    """Where train.py writes how the SB3 zip `policy` was trained: NAME.yml."""
    return Path(policy).with_suffix(".yml")


class TrainedPolicy:
    """A stable-baselines3 model with the observation normalisation it was trained with and, for
    a residual policy, the baseline its action corrects (SB3's predict face, raw observations).

    metadata: what train.py saved next to the zip (algo, residual_scale, ...; may be empty).
    """

    def __init__(
        self,
        model: Any,
        normalizer: Any = None,
        baseline: Policy | None = None,
        metadata: dict[str, Any] | None = None,
    ) -> None:
        self.model, self.normalizer, self.baseline = model, normalizer, baseline
        self.metadata = metadata or {}
        self.residual_scale = self.metadata.get("residual_scale")
        self.residual_deadband = float(self.metadata.get("residual_deadband") or 0.0)
        if self.residual_scale is not None and baseline is None:
            raise ValueError("a residual policy needs the baseline it corrects")
        self._baseline_state = self.residual_scale is not None and (
            getattr(baseline, "state_size", int)() > 0
        )
        """Whether `predict`'s state is the corrected baseline's (integral action)."""

    @property
    def obs_rms(self) -> Any:
        """The saved observation statistics (SB3's RunningMeanStd), or None."""
        return None if self.normalizer is None else self.normalizer.obs_rms

    def normalize(self, observation: np.ndarray) -> np.ndarray:
        """VecNormalize's observation transform with the saved statistics."""
        if self.normalizer is None:
            return observation
        return self.normalizer.normalize_obs(observation)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """SB3's predict on raw observations. For a residual policy on a stateful baseline
        (`residual_baseline` settings such as integral action) the state is the baseline's
        (the MLP policy has none), zeroed where `episode_start` is true."""
        observation = np.asarray(observation, dtype=np.float64)
        stateful = self._baseline_state
        action, model_state = self.model.predict(
            self.normalize(observation), None if stateful else state, episode_start, deterministic
        )
        if self.residual_scale is None:
            return action, model_state
        base, base_state = self.baseline.predict(observation, state, episode_start)
        action = residual_action(base, action, self.residual_scale, self.residual_deadband)
        return action.astype(np.float32), base_state if stateful else model_state


def check_spaces(model: Any, env: Any, path: Path, env_id: str) -> None:
    """ValueError unless the SB3 `model` saved at `path` has the observation and action spaces'
    shapes of `env` (a gym env or an SB3 VecEnv of `env_id`)."""
    for name in ("observation_space", "action_space"):
        trained, wanted = getattr(model, name).shape, getattr(env, name).shape
        if trained != wanted:
            raise ValueError(
                f"{path} ({type(model).__name__}) was trained with an {name} of shape "
                f"{trained}, but {env_id} has {wanted}"
            )


def load_policy(env: gym.Env, spec: str) -> Policy:
    """The env's baseline for spec "baseline" (the book's law; "integral": with integral action,
    `make_baseline(env, integral=True)`), zero actions for "zero" (the passive dynamics,
    e.g. the parallelepiped's flips), uniform random actions for "random" (`RandomPolicy`, the
    floor of the normalised score), else the stable-baselines3 model saved at `spec`, with
    the VecNormalize statistics and the metadata that train.py saved next to it (a residual
    policy then adds its correction to the env's baseline), or that rl_zoo3 saved in its log
    folder (`find_vecnormalize`).

    Raises ValueError if the file is missing, is not an SB3 zip, or was trained on other spaces,
    and ImportError if stable-baselines3 is not installed (`pip install inertial-gym[rl]`).
    """
    if spec == "baseline":
        return make_baseline(env)
    if spec == "integral":
        return make_baseline(env, integral=True)
    if spec == "zero":
        return ZeroPolicy(env.action_space)
    if spec == "random":
        return RandomPolicy(env.action_space)
    path = Path(spec)
    if not path.is_file():
        raise ValueError(
            f"no policy file {path}: give 'baseline', 'zero', 'random' or a stable-baselines3 .zip"
        )
    algorithm = sb3_algorithm(path)
    try:
        import stable_baselines3  # here: the baseline needs neither SB3 nor torch
    except ImportError as error:
        raise ImportError(f"loading {path} needs stable-baselines3: {error}") from None

    model = getattr(stable_baselines3, algorithm).load(
        path, device="cpu", custom_objects=ACTING_ONLY
    )
    check_spaces(model, env, path, env.spec.id)
    metadata: dict[str, Any] = {}
    if policy_metadata_path(path).is_file():
        import yaml

        metadata = yaml.safe_load(policy_metadata_path(path).read_text()) or {}
        trained_on = metadata.get("env")
        from inertial_gym.envs import with_version

        if trained_on and with_version(trained_on, 0) != with_version(env.spec.id, 0):
            # another version of the same env has the same spaces: its policy runs there
            raise ValueError(f"{path} was trained on {trained_on}, not on {env.spec.id}")
    statistics = find_vecnormalize(path)
    return TrainedPolicy(
        model,
        normalizer=None if statistics is None else load_statistics(statistics),
        baseline=(
            make_baseline(env, **(metadata.get("residual_baseline") or {}))
            if metadata.get("residual_scale") is not None
            else None
        ),
        metadata=metadata,
    )


def policy_label(spec: str) -> str:
    """Short name of a policy spec for file names: "baseline" or the zip's stem."""
    return spec if spec in ("baseline", "zero") else Path(spec).stem
