"""The RL libraries `inertial_gym.training` trains with: stable-baselines3 ("sb3", PyTorch) and
sbx ("sbx", its JAX twin: the same algorithms and API, jit-compiled updates).

An sbx model is saved as the stable-baselines3 model it is equal to (`sb3_copy`): the same MLP,
its weights moved over, so that a policy trained with sbx is an ordinary SB3 zip that
`inertial_gym.policies.load_policy`, SB3 and the RL Zoo load, without running code from it
(sbx's own zips pickle the whole policy). Only sbx's checkpoints, for ``--resume``, keep its
format. PPO, SAC and TD3 are moved over (the actor, the critics and their targets); sbx's
other algorithms (CrossQ, TQC, DroQ) have no SB3 twin and refuse clearly.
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
EXPORTABLE = ("PPO", "SAC", "TD3")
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
    """`cls` is one of sbx's (JAX) algorithms, or a subclass of one (`inertial_gym.zoo`'s)."""
    return any(base.__module__.split(".")[0] == "sbx" for base in cls.__mro__)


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


def _linear_layers(prefix: str, layers: list[tuple[np.ndarray, np.ndarray]]) -> dict[str, Any]:
    """flax Dense (kernel (in, out), bias) layers as torch's nn.Sequential of Linear layers with
    an activation between each two (Linear at 0, 2, 4, ...; weights (out, in))."""
    state = {}
    for k, (kernel, bias) in enumerate(layers):
        state[f"{prefix}.{2 * k}.weight"], state[f"{prefix}.{2 * k}.bias"] = kernel.T, bias
    return state


def _critics(prefix: str, params: dict[str, Any]) -> dict[str, Any]:
    """sbx's VectorCritic (one Dense stack, vmapped: a leading axis of n critics) as SB3's
    ContinuousCritic qf0, qf1, ... under `prefix`."""
    stack = _dense_layers(params["VmapContinuousCritic_0"])
    state = {}
    for i in range(stack[0][0].shape[0]):
        layers = [(kernel[i], bias[i]) for kernel, bias in stack]
        state.update(_linear_layers(f"{prefix}.qf{i}", layers))
    return state


def sb3_state_dict(model: Any) -> dict[str, Any]:
    """The state dict of the SB3 MlpPolicy equal to sbx `model` (PPO, SAC or TD3): flax's Dense
    kernels (in, out) are torch's Linear weights (out, in) transposed, a hidden Dense stack is
    SB3's (Linear, activation) Sequential. PPO: the policy and value nets, the action and value
    heads, log_std. SAC: the actor's trunk (latent_pi), its mean (mu) and log-std heads, the
    critics and their targets. TD3: the actor (mu: its tanh is SB3's too), its target, the
    critics and their targets."""
    import torch

    name = type(model).__name__
    policy = model.policy
    actor = policy.actor_state.params["params"]
    state: dict[str, Any] = {}
    if name == "PPO":
        state["log_std"] = np.asarray(actor["log_std"])
        critic = policy.vf_state.params["params"]
        nets = (("policy_net", actor, "action_net"), ("value_net", critic, "value_net"))
        for net, params, head in nets:
            *hidden, last = _dense_layers(params)
            state.update(_linear_layers(f"mlp_extractor.{net}", hidden))
            state[f"{head}.weight"], state[f"{head}.bias"] = last[0].T, last[1]
    elif name == "SAC":
        *hidden, mean, log_std = _dense_layers(actor)
        state.update(_linear_layers("actor.latent_pi", hidden))
        state["actor.mu.weight"], state["actor.mu.bias"] = mean[0].T, mean[1]
        state["actor.log_std.weight"], state["actor.log_std.bias"] = log_std[0].T, log_std[1]
    elif name == "TD3":
        state.update(_linear_layers("actor.mu", _dense_layers(actor)))
        target = policy.actor_state.target_params["params"]
        state.update(_linear_layers("actor_target.mu", _dense_layers(target)))
    else:
        raise ValueError(f"no SB3 copy of sbx's {name} (only {EXPORTABLE})")
    if name in ("SAC", "TD3"):
        state.update(_critics("critic", policy.qf_state.params["params"]))
        state.update(_critics("critic_target", policy.qf_state.target_params["params"]))
    return {key: torch.tensor(np.ascontiguousarray(value)) for key, value in state.items()}


def save_sb3(model: Any, path: Any) -> None:
    """`model` saved as an SB3 zip at `path`: an sbx model as the SB3 model it equals
    (`sb3_copy`), an SB3 model as it is."""
    (sb3_copy(model) if is_sbx(model) else model).save(path)


TORCH_ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "gelu": "GELU", "silu": "SiLU"}
"""sbx's activations (jax functions, by name) and torch's modules of the same function."""


def sb3_copy(model: Any) -> Any:
    """The stable-baselines3 model equal to sbx `model` (PPO, SAC or TD3: its spaces and
    network, its weights, SAC's entropy coefficient, the step count): what `train` saves for an
    sbx run (the hyperparameters it trained with are in the policy's .yml). Predictions agree
    to float32 rounding (tests/test_libraries.py)."""
    import torch

    from inertial_gym.policies import build_model

    name = type(model).__name__
    if name not in EXPORTABLE:
        raise ValueError(f"no SB3 copy of sbx's {name} (only {EXPORTABLE})")
    kwargs = dict(model.policy_kwargs or {})
    custom = {"layer_norm", "dropout_rate", "actor_class", "vector_critic_class"}
    unknown = sorted(set(kwargs) & custom)
    if unknown:
        raise ValueError(f"SB3's MlpPolicy has no {unknown}: no SB3 copy of this sbx model")
    if kwargs.pop("use_sde", False):  # sbx's off-policy classes write it in (False)
        raise ValueError("no SB3 copy of an sbx model with gSDE")
    activation = kwargs.pop("activation_fn", None)
    if activation is not None:
        function = getattr(activation, "__name__", repr(activation))
        if function not in TORCH_ACTIVATIONS:
            raise ValueError(f"no torch activation for sbx's {function}")
        kwargs["activation_fn"] = getattr(torch.nn, TORCH_ACTIVATIONS[function])
    copy = build_model(name, model.observation_space, model.action_space, kwargs)
    copy.policy.load_state_dict(sb3_state_dict(model))
    if name == "SAC":
        coef = model.ent_coef_state  # sbx's alpha, learned or constant: SB3's log(alpha)
        alpha = float(np.asarray(coef.apply_fn({"params": coef.params})))
        copy.log_ent_coef = torch.tensor([np.log(alpha)], requires_grad=True)
    copy.num_timesteps = model.num_timesteps
    return copy
