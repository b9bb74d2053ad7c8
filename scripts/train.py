"""Train a stable-baselines3 policy on an inertial_gym env, plain or residual on the baseline.

    python scripts/train.py --env inertial_gym/Quadrotor-v0               # PPO, YAML budget
    python scripts/train.py --env inertial_gym/Quadrotor-v0 --residual    # correct the baseline
    python scripts/train.py --env inertial_gym/Torpedo-v0 --algo SAC --timesteps 200000
    python scripts/train.py --env inertial_gym/Quadrotor-v0 --set PPO.learning_rate=1e-4 n_envs=4
    python scripts/train.py --env inertial_gym/Quadrotor-v0 --resume      # go on from a checkpoint

Hyperparameters come from scripts/hyperparams.yml (per env, overridden by --residual, then by
the command line). Parallel envs run in SB3's SubprocVecEnv (or `--vec-env dummy`, or
`--vec-env batched`: the native batched env, all worlds in one process), VecNormalize normalises
observations and rewards, EvalCallback keeps the best model, CheckpointCallback saves every
`checkpoint_freq` steps. The run directory (default runs/{env}_{algo}[_residual]) receives

    model.zip, best_model.zip     the final and the best policy (SB3 zips)
    *.vecnormalize.pkl            the VecNormalize statistics of each (loaded with it)
    *.yml                         how it was trained (read by evaluate.py and run_baseline.py)
    checkpoints/, eval/, monitor/, tensorboard/ (if tensorboard is installed)

Every policy file is loaded with `common.load_policy`, which applies its normalisation and, for
a residual policy, adds its correction to the baseline.
"""

from __future__ import annotations

import argparse
import copy
import importlib.util
import re
import sys
import time
from pathlib import Path
from typing import Any

import common  # first: it picks MUJOCO_GL and checks EGL
import yaml

from inertial_gym.envs import ENV_IDS
from inertial_gym.envs.wrappers import DEFAULT_RESIDUAL_SCALE, ResidualAction
from inertial_gym.policies import policy_metadata_path, policy_stem, vecnormalize_path

HYPERPARAMS = Path(__file__).with_name("hyperparams.yml")
ALGORITHMS = ("PPO", "SAC", "TD3")
OWN_KEYS = (
    "algo",
    "n_envs",
    "n_timesteps",
    "normalize",
    "mismatch",
    "eval_freq",
    "eval_episodes",
    "checkpoint_freq",
    "residual_scale",
)


# -- configuration --------------------------------------------------------------------------------
def merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """`base` updated by `override`, recursively for nested dicts (a copy; inputs untouched)."""
    merged = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def parse_override(text: str) -> dict[str, Any]:
    """ "PPO.learning_rate=1e-4" -> {"PPO": {"learning_rate": 0.0001}} (values parsed as YAML)."""
    if "=" not in text:
        raise ValueError(f"--set takes KEY=VALUE, got {text!r}")
    key, value = text.split("=", 1)
    parsed: Any = yaml.safe_load(value)
    if isinstance(parsed, str):  # YAML 1.1 reads 1e-4 (no dot) as a string
        try:
            parsed = float(parsed)
        except ValueError:
            pass
    for part in reversed(key.split(".")):
        if not part:
            raise ValueError(f"--set has an empty key in {text!r}")
        parsed = {part: parsed}
    return parsed


def resolve_config(args: argparse.Namespace) -> dict[str, Any]:
    """The run's configuration: YAML default < env < residual < command line.

    Returns train.py's own keys plus `algo_kwargs` (the SB3 class's keyword arguments).
    Raises ValueError on unknown keys or algorithms.
    """
    with open(args.hyperparams) as file:
        table = yaml.safe_load(file)
    unknown = set(table) - {"default", "envs", "residual"}
    if unknown:
        raise ValueError(f"{args.hyperparams}: unknown sections {sorted(unknown)}")
    config = merge(table.get("default", {}), table.get("envs", {}).get(args.env, {}))
    if args.residual:
        config = merge(config, table.get("residual", {}))
    for text in args.set:
        config = merge(config, parse_override(text))
    if args.algo:
        config["algo"] = args.algo
    if args.timesteps is not None:
        config["n_timesteps"] = args.timesteps
    if args.n_envs is not None:
        config["n_envs"] = args.n_envs
    if args.mismatch is not None:
        config["mismatch"] = parse_mismatch(args.mismatch)
    algo = config.get("algo", "PPO")
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {ALGORITHMS}")
    unknown = set(config) - set(OWN_KEYS) - set(ALGORITHMS)
    if unknown:
        raise ValueError(f"unknown hyperparameters {sorted(unknown)}; known: {list(OWN_KEYS)}")
    own = {key: config[key] for key in OWN_KEYS if key in config}
    own["algo"] = algo
    own["residual_scale"] = (
        config.get("residual_scale", DEFAULT_RESIDUAL_SCALE) if args.residual else None
    )
    own["algo_kwargs"] = config.get(algo, {})
    for key in ("n_envs", "n_timesteps", "eval_freq", "eval_episodes", "checkpoint_freq"):
        if int(own.get(key, 1)) < 1:
            raise ValueError(f"{key} must be at least 1, got {own[key]}")
    return own


def parse_mismatch(texts: list[str]) -> dict[str, Any] | None:
    """["mass=0.8:1.2", "inertia=1.1"] -> {"mass": [0.8, 1.2], "inertia": 1.1}; ["none"] -> None."""
    if texts == ["none"]:
        return None
    mismatch: dict[str, Any] = {}
    for text in texts:
        match = re.fullmatch(r"(\w+)=([0-9.eE+-]+)(?::([0-9.eE+-]+))?", text)
        if not match:
            raise ValueError(f"--mismatch takes KEY=FACTOR or KEY=LOW:HIGH, got {text!r}")
        key, low, high = match.groups()
        mismatch[key] = float(low) if high is None else [float(low), float(high)]
    return mismatch


def env_kwargs(config: dict[str, Any]) -> dict[str, Any]:
    """The env's keyword arguments for a run (its plant randomisation)."""
    return {"mismatch": config["mismatch"]} if config.get("mismatch") else {}


# -- training -------------------------------------------------------------------------------------
VEC_ENVS = ("subprocess", "dummy", "batched")


def make_envs(
    env_id: str,
    config: dict[str, Any],
    seed: int,
    n_envs: int,
    vec_env: str,
    monitor_dir: Path | None = None,
):
    """SB3 VecEnv of `n_envs` Monitor-wrapped envs (ResidualAction for a residual run):
    SB3's SubprocVecEnv or DummyVecEnv of single envs, or the native batched env."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    scale = config["residual_scale"]
    if vec_env == "batched":
        from inertial_gym.envs.sb3 import VecResidualAction, make_sb3_vec_env

        venv = make_sb3_vec_env(env_id, n_envs, **env_kwargs(config))
        venv.seed(seed)
        if monitor_dir is not None:
            monitor_dir.mkdir(parents=True, exist_ok=True)
        venv = VecMonitor(venv, str(monitor_dir / "batched") if monitor_dir else None)
        return VecResidualAction(venv, scale) if scale is not None else venv
    return make_vec_env(
        # "module:id" makes gym.make import (and so register) the envs in each subprocess
        f"inertial_gym.envs:{env_id}",
        n_envs=n_envs,
        seed=seed,
        vec_env_cls=SubprocVecEnv if vec_env == "subprocess" and n_envs > 1 else DummyVecEnv,
        env_kwargs=env_kwargs(config),
        wrapper_class=ResidualAction if scale is not None else None,
        wrapper_kwargs={"scale": scale} if scale is not None else None,
        monitor_dir=str(monitor_dir) if monitor_dir is not None else None,
    )


def latest_checkpoint(run_dir: Path) -> tuple[Path, int] | None:
    """The newest `checkpoints/rl_model_<steps>_steps.zip` of a run and its step count."""
    found = []
    for path in (run_dir / "checkpoints").glob("rl_model_*_steps.zip"):
        match = re.fullmatch(r"rl_model_(\d+)_steps", path.stem)
        if match:
            found.append((int(match.group(1)), path))
    if not found:
        return None
    steps, path = max(found)
    return path, steps


def save_policy(model: Any, vec_normalize: Any, path: Path, metadata: dict[str, Any]) -> None:
    """The SB3 zip at `path` with its VecNormalize statistics and metadata next to it."""
    model.save(path)
    if vec_normalize is not None:
        vec_normalize.save(vecnormalize_path(path))
    with open(policy_metadata_path(path), "w") as file:
        yaml.safe_dump(metadata, file, sort_keys=False)


def train(args: argparse.Namespace, config: dict[str, Any]) -> Path:
    """Run the training; returns the run directory."""
    import stable_baselines3
    import torch
    from stable_baselines3.common.callbacks import (
        BaseCallback,
        CallbackList,
        CheckpointCallback,
        EvalCallback,
    )
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(args.torch_threads)
    algo = config["algo"]
    residual = config["residual_scale"] is not None
    run_dir = Path(args.out or f"runs/{policy_stem(args.env, algo, residual)}")
    checkpoint = latest_checkpoint(run_dir) if args.resume else None
    if args.resume and checkpoint is None:
        raise ValueError(f"--resume: no checkpoint in {run_dir / 'checkpoints'}")
    run_dir.mkdir(parents=True, exist_ok=True)
    n_envs = int(config["n_envs"])
    venv = make_envs(args.env, config, args.seed, n_envs, args.vec_env, run_dir / "monitor")
    # SB3 syncs the normalisation through matching wrapper stacks: evaluate on the same kind
    eval_kind = "batched" if args.vec_env == "batched" else "dummy"
    eval_env = make_envs(args.env, config, args.seed + 10_000, 1, eval_kind)
    if config.get("normalize", True):
        if checkpoint is not None:
            stats = run_dir / "checkpoints" / f"rl_model_vecnormalize_{checkpoint[1]}_steps.pkl"
            venv = VecNormalize.load(str(stats), venv)
        else:
            venv = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=_gamma(config))
        eval_env = VecNormalize(eval_env, training=False, norm_obs=True, norm_reward=False)
    vec_normalize = venv if isinstance(venv, VecNormalize) else None

    metadata = {
        "env": args.env,
        "algo": algo,
        "residual_scale": config["residual_scale"],
        "normalize": vec_normalize is not None,
        "mismatch": config.get("mismatch"),
        "n_timesteps": int(config["n_timesteps"]),
        "n_envs": n_envs,
        "vec_env": args.vec_env,
        "seed": args.seed,
        "algo_kwargs": config["algo_kwargs"],
        "command": " ".join(["python", "scripts/train.py", *sys.argv[1:]]),
        "versions": {
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__.split("+")[0],
        },
    }

    class SaveBestStatistics(BaseCallback):
        """With each new best model, its VecNormalize statistics and metadata."""

        def _on_step(self) -> bool:
            best = run_dir / "best_model.zip"
            if vec_normalize is not None:
                vec_normalize.save(vecnormalize_path(best))
            with open(policy_metadata_path(best), "w") as file:
                yaml.safe_dump(
                    {**metadata, "trained_timesteps": int(self.model.num_timesteps)},
                    file,
                    sort_keys=False,
                )
            return True

    tensorboard = importlib.util.find_spec("tensorboard") is not None
    algo_class = getattr(stable_baselines3, algo)
    if checkpoint is not None:
        model = algo_class.load(checkpoint[0], env=venv, device="cpu")
        print(f"resuming {run_dir} from {checkpoint[0].name} ({checkpoint[1]} steps)")
    else:
        model = algo_class(
            "MlpPolicy",
            venv,
            seed=args.seed,
            device="cpu",
            verbose=0,
            tensorboard_log=str(run_dir / "tensorboard") if tensorboard else None,
            **config["algo_kwargs"],
        )
    callbacks = CallbackList(
        [
            EvalCallback(
                eval_env,
                n_eval_episodes=int(config.get("eval_episodes", 5)),
                eval_freq=max(int(config.get("eval_freq", 50_000)) // n_envs, 1),
                best_model_save_path=str(run_dir),
                log_path=str(run_dir / "eval"),
                deterministic=True,
                callback_on_new_best=SaveBestStatistics(),
                verbose=0,
            ),
            CheckpointCallback(
                save_freq=max(int(config.get("checkpoint_freq", 100_000)) // n_envs, 1),
                save_path=str(run_dir / "checkpoints"),
                save_vecnormalize=True,
            ),
        ]
    )
    total = int(config["n_timesteps"])
    done = model.num_timesteps if checkpoint is not None else 0
    start = time.perf_counter()
    model.learn(
        total_timesteps=max(total - done, 0),
        callback=callbacks,
        progress_bar=not args.no_progress and _has_rich(),
        reset_num_timesteps=checkpoint is None,
    )
    wall_s = round(time.perf_counter() - start, 1)
    metadata.update(trained_timesteps=int(model.num_timesteps), wall_clock_s=wall_s)
    save_policy(model, vec_normalize, run_dir / "model.zip", metadata)
    best = run_dir / "best_model.zip"
    if not best.exists():  # no evaluation ran (a very short run): the final model is the best
        save_policy(model, vec_normalize, best, metadata)
    best_metadata = yaml.safe_load(policy_metadata_path(best).read_text())
    best_metadata.update(run_timesteps=metadata["trained_timesteps"], run_wall_clock_s=wall_s)
    with open(policy_metadata_path(best), "w") as file:
        yaml.safe_dump(best_metadata, file, sort_keys=False)
    venv.close()
    eval_env.close()
    rate = (model.num_timesteps - done) / wall_s
    print(f"trained {model.num_timesteps} steps in {wall_s:.0f} s ({rate:.0f} steps/s): {run_dir}")
    return run_dir


def _gamma(config: dict[str, Any]) -> float:
    return float(config["algo_kwargs"].get("gamma", 0.99))


def _has_rich() -> bool:
    """SB3's progress bar needs rich and tqdm."""
    return all(importlib.util.find_spec(name) is not None for name in ("rich", "tqdm"))


# -- command line ---------------------------------------------------------------------------------
def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = common.script_parser(__doc__)
    parser.add_argument("--env", default="inertial_gym/Quadrotor-v0", choices=list(ENV_IDS))
    parser.add_argument("--algo", choices=ALGORITHMS, help="default: the YAML's (PPO)")
    parser.add_argument(
        "--residual", action="store_true", help="learn a bounded correction to the baseline"
    )
    parser.add_argument("--timesteps", type=int, help="total env steps (default: the YAML's)")
    parser.add_argument("--n-envs", type=int, help="parallel envs (default: the YAML's)")
    parser.add_argument("--seed", type=int, default=0, help="default: 0")
    parser.add_argument(
        "--mismatch",
        nargs="+",
        metavar="KEY=LOW:HIGH",
        help="plant randomisation while training, e.g. mass=0.8:1.2 inertia=0.9:1.1, or none "
        "(default: the YAML's)",
    )
    parser.add_argument(
        "--set", nargs="*", default=[], metavar="KEY=VALUE", help="e.g. PPO.learning_rate=1e-4"
    )
    parser.add_argument("--hyperparams", type=Path, default=HYPERPARAMS)
    parser.add_argument(
        "--out", type=Path, help="run directory (default: runs/ENV_ALGO[_residual])"
    )
    parser.add_argument("--resume", action="store_true", help="go on from the newest checkpoint")
    parser.add_argument(
        "--vec-env",
        choices=VEC_ENVS,
        default="subprocess",
        help="SB3's SubprocVecEnv (default) or DummyVecEnv of single envs, or the native "
        "batched env (inertial_gym.envs.vector; best with many envs)",
    )
    parser.add_argument("--no-subprocess", action="store_true", help="the same as --vec-env dummy")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--torch-threads", type=int, default=1, help="torch threads in the learner (default: 1)"
    )
    args = parser.parse_args(argv)
    if args.no_subprocess:
        args.vec_env = "dummy"
    return args


def main(argv: list[str] | None = None) -> Path:
    args = parse_args(argv)
    try:
        config = resolve_config(args)
        return train(args, config)
    except (ValueError, OSError, yaml.YAMLError) as error:
        sys.exit(f"error: {error}")


if __name__ == "__main__":
    main()
