"""The RL libraries `inertial_gym.training` trains with: stable-baselines3 ("sb3", PyTorch) and
sbx ("sbx", its JAX twin: the same algorithms and API, jit-compiled updates).

An sbx model is saved as the stable-baselines3 model it is equal to (`sb3_copy`): the same MLP,
its weights moved over, so that a policy trained with sbx is an ordinary SB3 zip that
`inertial_gym.policies.load_policy`, SB3 and the RL Zoo load, without running code from it
(sbx's own zips pickle the whole policy). Only sbx's checkpoints, for ``--resume``, keep its
format. PPO is the algorithm moved over so far; the others refuse clearly.
"""

from __future__ import annotations

import importlib
import inspect
import os
from pathlib import Path
from typing import Any

import numpy as np

LIBRARIES = ("sb3", "sbx")
"""The libraries `algorithm_class` knows: stable_baselines3, sbx (the "sbx" extra)."""
EXPORTABLE = ("PPO",)
"""The sbx algorithms `sb3_copy` moves to SB3's classes (so `train` saves them)."""


def algorithm_class(library: str, algo: str) -> type:
    """The class of algorithm `algo` ("PPO", "SAC", ...) in `library` (one of LIBRARIES);
    ValueError for an unknown library or algorithm, ImportError naming the extra to install
    for a library that is not installed."""
    if library not in LIBRARIES:
        raise ValueError(f"unknown library {library!r}; choose one of {LIBRARIES}")
    module_name = "stable_baselines3" if library == "sb3" else "sbx"
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        extra = "rl" if library == "sb3" else "sbx"
        raise ImportError(
            f"library {library!r} needs {module_name}: pip install 'inertial-gym[{extra}]' "
            f"({error})"
        ) from None
    if library == "sbx":
        use_compilation_cache()
    cls = getattr(module, algo, None)
    if not isinstance(cls, type):
        raise ValueError(f"{module_name} has no algorithm {algo!r}")
    if library == "sbx" and algo not in EXPORTABLE:
        raise ValueError(
            f"sbx's {algo} cannot be saved as an SB3 policy yet (only {EXPORTABLE}); "
            "train it with library='sb3'"
        )
    return cls


def compilation_cache_dir() -> Path:
    """Where JAX keeps the sbx runs' compiled functions between processes: $XDG_CACHE_HOME (or
    ~/.cache)/inertial_gym/jax."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "inertial_gym" / "jax"


def use_compilation_cache() -> None:
    """JAX's persistent compilation cache for sbx: an sbx PPO run jit-compiles about 60
    functions, 5-6 s of a one-minute run, which a later run then loads. A cache the user
    chose (JAX_COMPILATION_CACHE_DIR, or jax's config) is kept."""
    import jax

    if os.environ.get("JAX_COMPILATION_CACHE_DIR") or jax.config.jax_compilation_cache_dir:
        return
    jax.config.update("jax_compilation_cache_dir", str(compilation_cache_dir()))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)  # the small ones too


def sbx_policy(algo_class: type, policy: Any) -> Any:
    """The policy `train` gives `algo_class`: for sbx's PPO and its MlpPolicy,
    `sbx_policies.PooledNoisePPOPolicy`; any other as given."""
    sbx_ppo = algo_class.__name__ == "PPO" and is_sbx_class(algo_class)
    if policy != "MlpPolicy" or not sbx_ppo:
        return policy
    from inertial_gym.sbx_policies import PooledNoisePPOPolicy

    return PooledNoisePPOPolicy


def unknown_arguments(cls: type, kwargs: dict[str, Any]) -> list[str]:
    """The keys of `kwargs` that the constructor of `cls` does not take (sbx's classes take
    fewer than SB3's)."""
    accepted = inspect.signature(cls.__init__).parameters
    return sorted(key for key in kwargs if key not in accepted)


def library_versions(library: str) -> dict[str, str]:
    """The versions a run's metadata records for `library` beyond SB3's and torch's."""
    if library != "sbx":
        return {}
    import jax
    import sbx

    return {"sbx": sbx.__version__, "jax": jax.__version__}


def is_sbx_class(cls: type) -> bool:
    """`cls` is one of sbx's (JAX) algorithms."""
    return cls.__module__.split(".")[0] == "sbx"


def is_sbx(model: Any) -> bool:
    """`model` is one of sbx's (JAX) algorithms."""
    return is_sbx_class(type(model))


def _dense_layers(params: dict[str, Any]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(kernel, bias) of flax's Dense_0, Dense_1, ... in order."""
    layers = []
    while f"Dense_{len(layers)}" in params:
        dense = params[f"Dense_{len(layers)}"]
        layers.append((np.asarray(dense["kernel"]), np.asarray(dense["bias"])))
    return layers


def sb3_state_dict(model: Any) -> dict[str, Any]:
    """The state dict of SB3's PPO MlpPolicy equal to sbx PPO `model`'s actor and critic:
    flax's Dense kernels (in, out) are torch's Linear weights (out, in) transposed; the hidden
    layers of each are SB3's mlp_extractor's (Linear, activation) pairs, the last the action and
    value heads; log_std is log_std."""
    import torch

    actor = model.policy.actor_state.params["params"]
    critic = model.policy.vf_state.params["params"]
    state: dict[str, Any] = {"log_std": np.asarray(actor["log_std"])}
    nets = (("policy_net", actor, "action_net"), ("value_net", critic, "value_net"))
    for name, params, head in nets:
        *hidden, last = _dense_layers(params)
        for k, (kernel, bias) in enumerate(hidden):  # Linear at 0, 2, ...: activations between
            state[f"mlp_extractor.{name}.{2 * k}.weight"] = kernel.T
            state[f"mlp_extractor.{name}.{2 * k}.bias"] = bias
        state[f"{head}.weight"], state[f"{head}.bias"] = last[0].T, last[1]
    return {key: torch.tensor(np.ascontiguousarray(value)) for key, value in state.items()}


def save_sb3(model: Any, path: Any) -> None:
    """`model` saved as an SB3 zip at `path`: an sbx model as the SB3 model it equals
    (`sb3_copy`), an SB3 model as it is."""
    (sb3_copy(model) if is_sbx(model) else model).save(path)


TORCH_ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "gelu": "GELU", "silu": "SiLU"}
"""sbx's activations (jax functions, by name) and torch's modules of the same function."""


def sb3_copy(model: Any) -> Any:
    """The stable-baselines3 PPO equal to sbx PPO `model` (its spaces and network, its weights
    and step count): what `train` saves for an sbx run (the hyperparameters it trained with are
    in the policy's .yml). Predictions agree to float32 rounding (tests/test_libraries.py)."""
    import torch

    from inertial_gym.policies import build_model

    if type(model).__name__ not in EXPORTABLE:
        raise ValueError(f"no SB3 copy of sbx's {type(model).__name__} (only {EXPORTABLE})")
    kwargs = dict(model.policy_kwargs or {})
    activation = kwargs.pop("activation_fn", None)
    if activation is not None:
        name = getattr(activation, "__name__", repr(activation))
        if name not in TORCH_ACTIVATIONS:
            raise ValueError(f"no torch activation for sbx's {name}")
        kwargs["activation_fn"] = getattr(torch.nn, TORCH_ACTIVATIONS[name])
    copy = build_model("PPO", model.observation_space, model.action_space, kwargs)
    copy.policy.load_state_dict(sb3_state_dict(model))
    copy.num_timesteps = model.num_timesteps
    return copy
