"""Policies for any inertial_gym env, with stable-baselines3's `predict` face.

`load_policy(env, spec)` gives the book's baseline ("baseline"), zero actions ("zero", the
passive dynamics) or a trained SB3 model from its zip, with the VecNormalize statistics and
the metadata that `scripts/train.py` saved beside it (a residual policy adds its correction to
the env's baseline). Loading a zip needs the "rl" extra (stable-baselines3).
"""

from __future__ import annotations

import io
import itertools
import json
import pickle
import re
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
    """The vehicle's name, for file names: "inertial_gym/Quadrotor-v0" -> "quadrotor",
    "inertial_gym/RollingDisk-v2" -> "rolling_disk" (the class name in snake case, as the
    vehicle's model module is named)."""
    name = env_id.split("/")[-1].rsplit("-v", 1)[0]
    return re.sub(r"(?<!^)(?=[A-Z])", "_", name).lower()


def model_data(path: Path) -> dict[str, Any]:
    """The `data` entry of the SB3 model zip at `path`: its hyperparameters as JSON. What JSON
    cannot hold SB3 stores as a dict of a cloudpickle (":serialized:") and a readable copy of
    its first-level fields; this reads the JSON only and never unpickles."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except Exception as error:  # zipfile, zlib and json each raise their own on a corrupt zip
        raise ValueError(f"{path} is not a stable-baselines3 model zip ({error!r})") from None
    if not isinstance(data, dict):
        kind = type(data).__name__
        raise ValueError(f"{path} is not a stable-baselines3 model zip (its data is a {kind})")
    return data


def sb3_algorithm(path: Path) -> str:
    """Which stable-baselines3 algorithm saved the model zip at `path`.

    The zip names only the policy class (shared by PPO and A2C, and by TD3 and DDPG), so this
    reads the hyperparameters saved next to it in the zip's `data` entry.
    """
    return _algorithm(model_data(path), path)


def _algorithm(data: dict[str, Any], path: Path) -> str:
    if "clip_range" in data:
        return "PPO"
    if "gae_lambda" in data:
        return "A2C"
    if "target_entropy" in data:
        return "SAC"
    if "policy_delay" in data:  # DDPG is TD3 without its delay and target-smoothing tricks
        ddpg = data["policy_delay"] == 1 and data.get("target_noise_clip") == 0
        return "DDPG" if ddpg else "TD3"
    raise ValueError(f"cannot tell which of {', '.join(SB3_ALGORITHMS)} saved {path}")


class ZeroPolicy:
    """Zero actions (SB3's predict face): what the vehicle does with its actuators at 0."""

    def __init__(self, action_space: gym.spaces.Box) -> None:
        self.action_space = action_space

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        shape = np.shape(observation)[:-1] + self.action_space.shape
        return np.zeros(shape, dtype=self.action_space.dtype), state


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
    else, in the RL Zoo's layout, its run's (`zoo_statistics`), else None."""
    path = vecnormalize_path(policy)
    return path if path.is_file() else zoo_statistics(policy)


def zoo_statistics(policy: Path) -> Path | None:
    """The statistics rl_zoo3 saved for `policy` if it is an RL Zoo run's final or best model:
    LOG/ALGO/ENV_N[_UUID]/ENV.zip or best_model.zip, beside ENV/vecnormalize.pkl and the
    ENV/config.yml the run begins with (rl_zoo3's ExperimentManager; ENV is the env id with
    "/" as "-"). Its checkpoints (rl_model_*_steps.zip) have no statistics of their own."""
    policy = Path(policy)
    match = re.fullmatch(r"(.+)_\d+(_[0-9a-f-]{36})?", policy.parent.name)
    if not match or policy.name not in (f"{match.group(1)}.zip", "best_model.zip"):
        return None
    params = policy.parent / match.group(1)
    found = (params / "config.yml").is_file() and (params / "vecnormalize.pkl").is_file()
    return params / "vecnormalize.pkl" if found else None


STATISTICS_GLOBALS = {
    "stable_baselines3.common.vec_env.vec_normalize": {"VecNormalize"},
    "stable_baselines3.common.running_mean_std": {"RunningMeanStd"},
    "gymnasium.spaces.box": {"Box"},
    "numpy": {"dtype", "ndarray"},
    "numpy._core.multiarray": {"_reconstruct", "scalar"},
    "numpy.core.multiarray": {"_reconstruct", "scalar"},  # the name before numpy 2
    "numpy.random._pickle": {"__generator_ctor", "__bit_generator_ctor"},
    "numpy.random._pcg64": {"PCG64"},
    "numpy.random.bit_generator": {"SeedSequence", "__pyx_unpickle_SeedSequence"},
}
"""What a pickle of VecNormalize statistics may name: the class and its running mean and
variance, the saved observation and action spaces (Gymnasium's Box with its random generator)
and numpy's arrays. Unpickling calls only these; anything else is refused unread."""


class _StatisticsUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        if name not in STATISTICS_GLOBALS.get(module, ()):
            raise pickle.UnpicklingError(f"{module}.{name} is not allowed in statistics")
        return super().find_class(module, name)


def load_statistics(path: Path, observation_shape: tuple[int, ...] | None = None) -> Any:
    """The VecNormalize statistics saved at `path` (SB3's VecNormalize, pickled without its
    envs: its `normalize_obs` works, stepping does not), read by an unpickler that constructs
    only numpy arrays, Gymnasium boxes and SB3's VecNormalize and RunningMeanStd
    (`STATISTICS_GLOBALS`). ValueError naming the file if it holds anything else, or
    statistics of another shape than `observation_shape` (when given)."""
    from stable_baselines3.common.running_mean_std import RunningMeanStd
    from stable_baselines3.common.vec_env import VecNormalize

    try:
        with open(path, "rb") as file:
            statistics = _StatisticsUnpickler(file).load()
    except OSError:
        raise
    except Exception as error:  # a corrupt pickle raises whatever its opcodes lead to
        raise ValueError(f"{path}: not VecNormalize statistics ({error!r})") from None
    fields = getattr(statistics, "__dict__", {})
    running = [fields.get("obs_rms"), fields.get("ret_rms")]
    if not (
        isinstance(statistics, VecNormalize)
        and all(isinstance(rms, RunningMeanStd) for rms in running)
        and all(_float_array(getattr(rms, key, None)) for rms in running for key in ("mean", "var"))
        and isinstance(running[0].mean, np.ndarray)
        and running[0].mean.shape == running[0].var.shape
        and np.all(np.isfinite(running[0].mean))
        and np.all((running[0].var >= 0) & np.isfinite(running[0].var))
        and _number(fields.get("epsilon"))
        and _number(fields.get("clip_obs"))
        and isinstance(fields.get("norm_obs"), bool)
    ):
        raise ValueError(
            f"{path}: not VecNormalize statistics of a Box observation (finite means and "
            "variances, epsilon, clip_obs, norm_obs)"
        )
    shape = running[0].mean.shape
    if observation_shape is not None and shape != tuple(observation_shape):
        raise ValueError(
            f"{path}: statistics of observations of shape {shape}, but the env's have "
            f"{tuple(observation_shape)}"
        )
    return statistics


def _float_array(value: Any) -> bool:
    """A float array or scalar (a return's RunningMeanStd holds numpy scalars)."""
    return isinstance(value, (np.ndarray, np.floating)) and value.dtype.kind == "f"


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not _bool(value) and bool(np.isfinite(value))


def _bool(value: Any) -> bool:
    return isinstance(value, (bool, np.bool_))


def policy_metadata_path(policy: Path) -> Path:
    """Where train.py writes how the SB3 zip `policy` was trained: NAME.yml."""
    return Path(policy).with_suffix(".yml")


METADATA_TYPES = {
    "env": (str, "an env id"),
    "algo": (str, "an algorithm's name"),
    "normalize": (bool, "true or false"),
    "residual_scale": ((int, float), "a number"),
    "residual_deadband": ((int, float), "a number"),
    "residual_baseline": (dict, "a mapping of make_baseline's settings"),
}
"""The keys of train.py's .yml that loading reads, and their types (each may be null)."""


def read_metadata(policy: Path) -> dict[str, Any]:
    """What train.py saved beside the SB3 zip `policy` (its .yml; {} if there is none).
    ValueError naming the file unless it is a YAML mapping whose keys that loading reads have
    their types (`METADATA_TYPES`), with a residual scale above 0 and a deadband in [0, 1)."""
    import yaml

    path = policy_metadata_path(policy)
    if not path.is_file():
        return {}
    try:
        metadata = yaml.safe_load(path.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as error:
        raise ValueError(f"{path}: not YAML ({error})") from None
    metadata = {} if metadata is None else metadata
    if not isinstance(metadata, dict):
        raise ValueError(f"{path}: a policy's metadata is a mapping, not {type(metadata).__name__}")
    for key, (kind, name) in METADATA_TYPES.items():
        value = metadata.get(key)
        if value is not None and not (isinstance(value, kind) and _bool(value) == (kind is bool)):
            raise ValueError(f"{path}: {key} is {value!r}, not {name}")
    scale, deadband = metadata.get("residual_scale"), metadata.get("residual_deadband")
    if scale is not None and not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"{path}: residual_scale is {scale!r}, not a number above 0")
    if deadband is not None and not 0 <= deadband < 1:
        raise ValueError(f"{path}: residual_deadband is {deadband!r}, not in [0, 1)")
    return metadata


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


OFF_POLICY = ("SAC", "TD3", "DDPG")


class _Spaces(gym.Env):
    """An env of the given spaces that is never reset nor stepped: what SB3 builds a model on."""

    def __init__(self, observation_space: gym.Space, action_space: gym.Space) -> None:
        self.observation_space, self.action_space = observation_space, action_space


def build_model(
    algorithm: str,
    observation_space: gym.Space,
    action_space: gym.Space,
    policy_kwargs: dict[str, Any],
    use_sde: bool = False,
    policy: str = "MlpPolicy",
) -> Any:
    """An SB3 model of `algorithm` for acting on these spaces (on the CPU, with no replay buffer
    to speak of, its initial weights not orthogonalised): what saved weights are loaded into."""
    import stable_baselines3

    kwargs: dict[str, Any] = {"learning_rate": 0.0, "device": "cpu", "verbose": 0}
    if algorithm in OFF_POLICY:
        kwargs["buffer_size"] = 1
    if use_sde:
        kwargs["use_sde"] = True
    policy_kwargs = dict(policy_kwargs)
    if algorithm not in OFF_POLICY:  # loaded weights replace the initial ones: skip their QRs
        policy_kwargs["ortho_init"] = False
    env = _Spaces(observation_space, action_space)
    return getattr(stable_baselines3, algorithm)(policy, env, policy_kwargs=policy_kwargs, **kwargs)


def _class_names(*classes: type) -> dict[str, type]:
    return {str(cls): cls for cls in classes}


PLAIN_POLICY_KWARGS = (
    "net_arch",
    "log_std_init",
    "ortho_init",
    "use_expln",
    "full_std",
    "squash_output",
    "share_features_extractor",
    "normalize_images",
    "n_critics",
    "clip_mean",
)
"""The policy_kwargs of SB3's MlpPolicies that a saved model may set with plain values."""
TRAINING_POLICY_KWARGS = ("device", "optimizer_class", "optimizer_kwargs", "use_sde")
"""The saved policy_kwargs that acting does not need (`use_sde`: the algorithm's, in `data`)."""


def saved_policy_kwargs(data: dict[str, Any], state: dict[str, Any], path: Path) -> dict[str, Any]:
    """The policy_kwargs of a model's `data` (`model_data`) that shape its network, from their
    JSON. Where SB3 pickled them (a class among them: `activation_fn`, A2C's optimiser) this
    reads the copy it writes beside the pickle, with the class's name for the class: torch's
    activations and SB3's FlattenExtractor are known by name. The optimiser's settings only
    train, and are left out. ValueError for any other key or class, and for layers that the
    weights `state` (`read_weights`) do not have: the network built is never larger than the
    file's."""
    import torch
    from stable_baselines3.common.torch_layers import FlattenExtractor

    nn = torch.nn
    classes = {
        "activation_fn": _class_names(
            nn.ReLU, nn.Tanh, nn.ELU, nn.LeakyReLU, nn.GELU, nn.SiLU, nn.Sigmoid, nn.Softplus
        ),
        "features_extractor_class": _class_names(FlattenExtractor),
    }
    saved = data.get("policy_kwargs") or {}
    if not isinstance(saved, dict):
        raise ValueError(f"{path}: policy_kwargs is {saved!r}, not a mapping")
    kwargs = {
        key: value
        for key, value in saved.items()
        if not key.startswith(":") and key not in TRAINING_POLICY_KWARGS
    }
    for key, value in kwargs.items():
        if key in classes and isinstance(value, str) and value in classes[key]:
            kwargs[key] = classes[key][value]
        elif key in classes or key not in PLAIN_POLICY_KWARGS:
            raise ValueError(f"{path}: policy_kwargs {key}={value!r} is not one loading knows")
    if isinstance(kwargs.get("net_arch"), list) and kwargs["net_arch"]:
        if isinstance(kwargs["net_arch"][0], dict):  # SB3 < 1.8's form, as SB3's load reads it
            kwargs["net_arch"] = kwargs["net_arch"][0]
    _check_layers(kwargs, state, path)
    return kwargs


def _check_layers(kwargs: dict[str, Any], state: dict[str, Any], path: Path) -> None:
    """ValueError unless each layer of `net_arch` has its biases among the weights `state`,
    each hidden layer its weight matrix, and `n_critics` is at most the number of tensors."""
    shapes = {tuple(tensor.shape) for tensor in state.values()}
    arch = kwargs.get("net_arch")
    for layers in arch.values() if isinstance(arch, dict) else [arch or []]:
        if not (isinstance(layers, list) and all(isinstance(n, int) for n in layers)):
            raise ValueError(f"{path}: net_arch {arch!r} is not lists of layer widths")
        pairs = itertools.pairwise(layers)
        if any((n,) not in shapes for n in layers) or any((b, a) not in shapes for a, b in pairs):
            raise ValueError(f"{path}: net_arch {arch!r} has layers its policy.pth has not")
    critics = kwargs.get("n_critics", 1)
    if not (isinstance(critics, int) and 1 <= critics <= len(state)):
        raise ValueError(f"{path}: n_critics {critics!r} is not one its policy.pth has")


def read_weights(path: Path) -> dict[str, Any]:
    """The network weights of the SB3 model zip at `path` (its policy.pth, a state dict),
    through torch's weights-only loader, which constructs tensors and nothing else."""
    import torch

    try:
        with zipfile.ZipFile(path) as archive:
            weights = archive.read("policy.pth")
        state = torch.load(io.BytesIO(weights), map_location="cpu", weights_only=True)
    except Exception as error:  # torch's unpickler refuses all but tensors, in its own ways
        raise ValueError(f"{path}: no readable policy.pth weights ({error!r})") from None
    if not (isinstance(state, dict) and all(torch.is_tensor(v) for v in state.values())):
        raise ValueError(f"{path}: its policy.pth is not a state dict of tensors")
    if not all(bool(torch.isfinite(v).all()) for v in state.values() if v.is_floating_point()):
        raise ValueError(f"{path}: its policy.pth holds weights that are not finite")
    return state


def saved_shape(data: dict[str, Any], name: str, path: Path) -> tuple[int, ...]:
    """The shape of the `name` space ("observation_space", "action_space") a model was
    trained on, from the readable fields SB3 writes beside the pickled space."""
    space = data.get(name)
    shape = space.get("_shape") if isinstance(space, dict) else None
    if not (isinstance(shape, list) and all(isinstance(n, int) for n in shape)):
        raise ValueError(f"{path}: its data has no {name} shape")
    return tuple(shape)


def load_weights(model: Any, state: Any, path: Path) -> None:
    """`model.policy` with the weights `state`; ValueError naming `path` if they do not fit."""
    try:
        model.policy.load_state_dict(state)
    except (RuntimeError, TypeError, AttributeError, KeyError) as error:
        raise ValueError(
            f"{path}: its weights do not fit a {type(model).__name__} MlpPolicy with policy_kwargs "
            f"{model.policy_kwargs}: {error}"
        ) from None


def load_model(
    path: Path,
    observation_space: gym.Space,
    action_space: gym.Space,
    env_id: str,
    algorithm: str | None = None,
) -> Any:
    """The SB3 model saved at `path`, for acting on these spaces of `env_id`, without running
    code from the file: the model is built from the spaces and the JSON of the zip's `data`
    entry (`saved_policy_kwargs`, `use_sde`), then gets the weights of its `policy.pth` through
    torch's weights-only loader. What SB3 pickled into `data` (schedules, spaces, buffers) is
    not read: it only trains. ValueError naming the file if it is not an SB3 zip of
    `algorithm` (default: whichever saved it) with an MlpPolicy, was trained on other shapes,
    or its weights do not fit."""
    path = Path(path)
    data = model_data(path)
    saved = _algorithm(data, path)
    if algorithm is not None and saved != algorithm:
        raise ValueError(f"{path} is {saved}'s, not {algorithm}'s")
    for name, space in (("observation_space", observation_space), ("action_space", action_space)):
        trained = saved_shape(data, name, path)
        if trained != space.shape:
            raise ValueError(
                f"{path} ({saved}) was trained with an {name} of shape {trained}, but {env_id} "
                f"has {space.shape}"
            )
    import stable_baselines3

    mlp = getattr(stable_baselines3, saved).policy_aliases["MlpPolicy"]
    policy_class = data.get("policy_class")
    module = policy_class.get("__module__") if isinstance(policy_class, dict) else None
    if module not in (None, mlp.__module__):
        raise ValueError(f"{path}: its policy class is from {module}, not SB3's MlpPolicy")
    state = read_weights(path)
    use_sde = data.get("use_sde") is True
    kwargs = saved_policy_kwargs(data, state, path)
    try:
        model = build_model(saved, observation_space, action_space, kwargs, use_sde)
    except (TypeError, ValueError, AssertionError, KeyError) as error:
        raise ValueError(
            f"{path}: its policy_kwargs build no {saved} MlpPolicy ({error!r})"
        ) from None
    load_weights(model, state, path)
    if use_sde:
        model.policy.reset_noise()
    return model


def load_policy(env: gym.Env, spec: str) -> Policy:
    """The env's baseline for spec "baseline" (the book's law; "integral": with integral action,
    `make_baseline(env, integral=True)`), zero actions for "zero" (the passive dynamics,
    e.g. the parallelepiped's flips), uniform random actions for "random" (`RandomPolicy`, the
    floor of the normalised score), else the stable-baselines3 model saved at `spec`, with
    the VecNormalize statistics and the metadata that train.py saved next to it (a residual
    policy then adds its correction to the env's baseline), or that rl_zoo3 saved in its log
    folder (`find_vecnormalize`).

    Loading runs no code from the files (`load_model`, `load_statistics`): the README's "What
    loading a policy trusts". Raises ValueError naming the file if it is missing, is not an SB3
    zip or its statistics or .yml are corrupt, or it was trained on another env or other spaces,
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
    try:
        import stable_baselines3  # noqa: F401  (here: the baseline needs neither SB3 nor torch)
    except ImportError as error:
        raise ImportError(f"loading {path} needs stable-baselines3: {error}") from None

    metadata = read_metadata(path)
    trained_on = metadata.get("env")
    from inertial_gym.envs import with_version

    if trained_on and with_version(trained_on, 0) != with_version(env.spec.id, 0):
        # another version of the same env has the same spaces: its policy runs there
        raise ValueError(f"{path} was trained on {trained_on}, not on {env.spec.id}")
    model = load_model(path, env.observation_space, env.action_space, env.spec.id)
    statistics = find_vecnormalize(path)
    if statistics is None and metadata.get("normalize"):
        raise ValueError(
            f"{policy_metadata_path(path)} says it was trained on normalised observations, but "
            f"{vecnormalize_path(path)} is missing"
        )
    baseline = None
    if metadata.get("residual_scale") is not None:
        settings = metadata.get("residual_baseline") or {}
        try:
            baseline = make_baseline(env, **settings)
        except (TypeError, ValueError) as error:
            raise ValueError(
                f"{policy_metadata_path(path)}: residual_baseline {settings} ({error})"
            ) from None
    return TrainedPolicy(
        model,
        normalizer=(
            None if statistics is None else load_statistics(statistics, env.observation_space.shape)
        ),
        baseline=baseline,
        metadata=metadata,
    )


def policy_label(spec: str) -> str:
    """Short name of a policy spec for file names: "baseline" or the zip's stem."""
    return spec if spec in ("baseline", "zero") else Path(spec).stem
