"""Why each env is hard to learn: the v0 reward taken apart, with measurements (a study of the
-v0 envs, archived here beside its results; it ran as scripts/reward_analysis.py).

    python results/v0/reward_analysis/reward_analysis.py   # every -v0 env, 10 episodes each
    python results/v0/reward_analysis/reward_analysis.py --env inertial_gym/Quadrotor-v0
    python results/v0/reward_analysis/reward_analysis.py --out /tmp/analysis

The v0 reward of a step is

    alive − position·‖p_d − p‖ − attitude·‖Log(R_d Rᵀ)‖ − rate·‖ω_r‖² − action·‖a‖²

with the env's `reward_weights` (read from each env). Every policy below runs the same episodes
(seeds SEED + k, default 20000 + k: disjoint from training, whose envs are seeded 0 and 1 and
whose evaluation env, which chose the kept model, 10000; and from evaluate.py's 1000 + k). Each
step's five terms are the env's own (``info["reward_terms"]``); their sum is the env's reward
(the test checks it to 1e-9). Policies: the book's baseline, zero action, uniform random
actions, the committed plain PPO (deterministic, and sampled from its Gaussian as in
training) and residual PPO (results/v0/policies/<vehicle>_ppo.zip and _ppo_residual.zip
with their VecNormalize statistics).

Measured per env and policy:

  (a) each term's mean per step and sum per episode, the return; the same over the steps where
      the vehicle is near the target (position error < --near-m, 0.3 m), and what given errors
      cost per step against the alive bonus;
  (b) the trim: the baseline's mean action over the last 20 % of its episodes, and the effort
      penalty action·‖a_trim‖² it pays there (the penalty counts from a = 0, not from the trim);
  (c) the committed PPO's exploration std against the [-1, 1] range and the baseline's spread;
  (d) the observation scales (std per component under the baseline and under random actions)
      and the committed models' VecNormalize statistics;
  (e) episode length and how episodes end (crash, out of arena, diverged, time limit);
  (f) final errors, success rate (the env's `info["is_success"]` at the end) and the normalised
      score (R − R_random)/(R_baseline − R_random).

Written to --out (default: this folder): reward_analysis.md (tables and findings),
reward_analysis.json (the numbers) and plots/reward_components.png (mean per-step terms, stacked,
per env and policy, over all steps and near the target).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from collections import Counter
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "scripts"))  # archived: scripts/common
import common
import gymnasium as gym
import numpy as np
from tqdm import tqdm

from inertial_gym.controllers.base import (
    OBSERVATION_SIZES,
    TrackingObservation,
    unpack_observation,
)
from inertial_gym.envs import ENV_IDS, with_version
from inertial_gym.evaluation import episode_end, markdown_table
from inertial_gym.policies import RandomPolicy, ZeroPolicy, env_name, load_policy
from inertial_gym.rendering import pyplot

V0_ENV_IDS = tuple(dict.fromkeys(with_version(env_id, 0) for env_id in ENV_IDS))
"""Each env's version 0 (ENV_IDS may hold later versions): the reward analysed here."""
TERMS = ("alive", "position", "attitude", "rate", "action")
"""The v0 reward's terms, in the order of the formula; each is reported signed (alive > 0)."""
POLICIES = ("baseline", "zero", "random", "ppo", "ppo_sampled", "ppo_residual")
POLICY_LABELS = {
    "baseline": "baseline",
    "zero": "zero action",
    "random": "uniform random",
    "ppo": "PPO",
    "ppo_sampled": "PPO, sampled",
    "ppo_residual": "residual PPO",
}
TERM_COLORS = {
    "alive": "#4daf4a",
    "position": "#e41a1c",
    "attitude": "#377eb8",
    "rate": "#984ea3",
    "action": "#ff7f00",
}
FIELDS = TrackingObservation._fields
_FIELD_STARTS = np.cumsum((0, *OBSERVATION_SIZES[:-1])).tolist()
FIELD_SLICES = {
    field: slice(start, start + size)
    for field, start, size in zip(FIELDS, _FIELD_STARTS, OBSERVATION_SIZES, strict=True)
}
SETTLED_FRACTION = 0.2
"""The trim is the baseline's mean action over this last fraction of its episodes."""
FAILURES = ("crashed", "out of arena", "diverged")
DEFAULT_SEED = 20_000
DEFAULT_EPISODES = 10

# gym.make warns that each -v0 id is out of date: v0 is the reward analysed here
warnings.filterwarnings("ignore", message=".*is out of date.*")


# -- the reward's terms ---------------------------------------------------------------------------
def v0_weights(env: gym.Env) -> dict[str, float]:
    """The env's weights of the five v0 terms. Any other reward term the env's weights name
    must be off (weight 0; a `*_scale` is a term's parameter, not a term): this analysis
    recomputes the v0 formula only."""
    weights = dict(env.unwrapped.reward_weights)
    missing = [term for term in TERMS if term not in weights]
    other = {
        key: value
        for key, value in weights.items()
        if key not in TERMS and not key.endswith("_scale") and value != 0
    }
    if missing or other:
        raise ValueError(
            f"{env.spec.id}: the v0 reward has the terms {TERMS}; the env's weights "
            f"{weights} lack {missing} or turn on {sorted(other)}"
        )
    return {term: float(weights[term]) for term in TERMS}


def reward_terms(info: dict[str, Any]) -> np.ndarray:
    """The five signed v0 terms of one step's reward, as the env reports them
    (``info["reward_terms"]``, whose sum is the reward; all 0 on a diverged step)."""
    return np.array([info["reward_terms"][term] for term in TERMS])


# -- policies -------------------------------------------------------------------------------------
def make_policies(
    env: gym.Env, names: Sequence[str], policy_dir: Path
) -> tuple[dict[str, tuple[Any, bool]], list[str]]:
    """{name: (policy, deterministic)} for the `names` there are, and notes on the missing."""
    policies: dict[str, tuple[Any, bool]] = {}
    notes = []
    stem = env_name(env.spec.id)
    for name in names:
        if name == "baseline":
            policies[name] = (load_policy(env, "baseline"), True)
        elif name == "zero":
            policies[name] = (ZeroPolicy(env.action_space), True)
        elif name == "random":
            policies[name] = (RandomPolicy(env.action_space), True)
        elif name in ("ppo", "ppo_sampled", "ppo_residual"):
            path = policy_dir / f"{stem}_{'ppo_residual' if name == 'ppo_residual' else 'ppo'}.zip"
            if not path.is_file():
                notes.append(f"{POLICY_LABELS[name]}: no {path}, skipped")
                continue
            policies[name] = (load_policy(env, str(path)), name != "ppo_sampled")
        else:
            raise ValueError(f"unknown policy {name!r}; choose from {POLICIES}")
    return policies, notes


# -- episodes -------------------------------------------------------------------------------------
def run_episode(
    env: gym.Env,
    policy: Any,
    seed: int,
    weights: dict[str, float],
    *,
    deterministic: bool = True,
    near_m: float = 0.3,
    max_steps: int | None = None,
) -> dict[str, Any]:
    """One episode from `env.reset(seed=seed)` with the reward split into its terms.

    Returns the episode's numbers and, under keys starting with "_", its per-step arrays:
    `_terms` (steps, 5), `_rewards` (the env's), `_actions` (applied), `_obs` (those the policy
    saw), `_position_error`, `_attitude_error`. `max_steps` cuts the episode (end "stopped").
    """
    obs, info = env.reset(seed=seed)
    if hasattr(policy, "seed"):
        policy.seed(seed)
    if not deterministic:
        import torch

        torch.manual_seed(seed)
    initial = (float(info["position_error"]), float(info["attitude_error"]))
    seen, actions, rewards, terms, pos_err, att_err = [], [], [], [], [], []
    end, state = "", None
    while not end:
        seen.append(obs)
        action, state = policy.predict(
            obs,
            state=state,
            episode_start=np.array([not rewards]),
            deterministic=deterministic,
        )
        applied = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)  # as the env does
        obs, reward, terminated, truncated, info = env.step(action)
        actions.append(applied)
        rewards.append(float(reward))
        terms.append(reward_terms(info))
        pos_err.append(float(info["position_error"]))
        att_err.append(float(info["attitude_error"]))
        end = episode_end(info, terminated, truncated)
        if not end and max_steps is not None and len(rewards) >= max_steps:
            end = "stopped"
    terms_array, rewards_array = np.array(terms), np.array(rewards)
    pos, att = np.array(pos_err), np.array(att_err)
    near = pos < near_m
    steps = len(rewards)
    last_second = max(1, round(1.0 / env.unwrapped.dt))
    att_body = unpack_observation(obs).att_error_body
    return {
        "seed": seed,
        "steps": steps,
        "end": end,
        "return": float(rewards_array.sum()),
        "sums": dict(zip(TERMS, terms_array.sum(axis=0).tolist(), strict=True)),
        "near_steps": int(near.sum()),
        "near_sums": dict(zip(TERMS, terms_array[near].sum(axis=0).tolist(), strict=True)),
        "near_return": float(rewards_array[near].sum()),
        "negative_steps": int((rewards_array < 0).sum()),
        "first_negative_step": (
            int(np.argmax(rewards_array < 0)) + 1 if (rewards_array < 0).any() else None
        ),
        "last_second_reward": float(rewards_array[-last_second:].mean()),
        "initial_position_error_m": initial[0],
        "initial_attitude_error_rad": initial[1],
        "final_position_error_m": float(pos[-1]),
        "final_attitude_error_rad": float(att[-1]),
        "final_attitude_about_body_z_rad": float(abs(att_body[2])),
        "final_attitude_about_body_xy_rad": float(np.hypot(att_body[0], att_body[1])),
        "mean_position_error_m": float(pos.mean()),
        "mean_attitude_error_rad": float(att.mean()),
        "success": bool(info["is_success"]),
        "_terms": terms_array,
        "_rewards": rewards_array,
        "_actions": np.array(actions),
        "_obs": np.array(seen),
        "_position_error": pos,
        "_attitude_error": att,
    }


def summarize(episodes: Sequence[dict[str, Any]], max_episode_steps: int) -> dict[str, Any]:
    """One policy's numbers over its episodes: per-step means pool every step of every
    episode; per-episode sums, returns and errors are means over the episodes."""
    steps = np.array([e["steps"] for e in episodes])
    total = int(steps.sum())
    near_total = int(sum(e["near_steps"] for e in episodes))
    sums = {t: float(sum(e["sums"][t] for e in episodes)) for t in TERMS}
    near_sums = {t: float(sum(e["near_sums"][t] for e in episodes)) for t in TERMS}
    returns = np.array([e["return"] for e in episodes])
    failed = [e for e in episodes if e["end"] in FAILURES]
    negative = [e for e in episodes if e["first_negative_step"] is not None]
    n = len(episodes)

    def mean(key: str) -> float:
        return float(np.mean([e[key] for e in episodes]))

    return {
        "episodes": n,
        "steps_mean": float(steps.mean()),
        "steps_min": int(steps.min()),
        "ends": dict(Counter(e["end"] for e in episodes)),
        "return_mean": float(returns.mean()),
        "return_std": float(returns.std()),
        "reward_per_step": float(returns.sum() / total),
        "per_step": {t: sums[t] / total for t in TERMS},
        "per_episode": {t: sums[t] / n for t in TERMS},
        "near_fraction": near_total / total,
        "near_steps_per_episode": near_total / n,
        "near_per_step": {t: (near_sums[t] / near_total if near_total else None) for t in TERMS},
        "near_reward_per_step": (
            sum(e["near_return"] for e in episodes) / near_total if near_total else None
        ),
        "near_return_per_episode": float(np.mean([e["near_return"] for e in episodes])),
        "negative_step_fraction": float(sum(e["negative_steps"] for e in episodes) / total),
        "negative_episode_fraction": len(negative) / n,
        "first_negative_step_mean": (
            float(np.mean([e["first_negative_step"] for e in negative])) if negative else None
        ),
        "failed_fraction": len(failed) / n,
        "failed_steps_mean": float(np.mean([e["steps"] for e in failed])) if failed else None,
        # a failed episode: its reward per step in its last second, and what the rest of the
        # time limit would have added at that rate (> 0: the failure cost return)
        "failed_last_second_reward": (
            float(np.mean([e["last_second_reward"] for e in failed])) if failed else None
        ),
        "failed_continuation": (
            float(
                np.mean(
                    [(max_episode_steps - e["steps"]) * e["last_second_reward"] for e in failed]
                )
            )
            if failed
            else None
        ),
        "success_rate": float(np.mean([e["success"] for e in episodes])),
        "final_position_error_m": mean("final_position_error_m"),
        "final_attitude_error_rad": mean("final_attitude_error_rad"),
        "final_attitude_about_body_z_rad": mean("final_attitude_about_body_z_rad"),
        "final_attitude_about_body_xy_rad": mean("final_attitude_about_body_xy_rad"),
        "mean_position_error_m": mean("mean_position_error_m"),
        "mean_attitude_error_rad": mean("mean_attitude_error_rad"),
        "initial_position_error_m": mean("initial_position_error_m"),
        "initial_attitude_error_rad": mean("initial_attitude_error_rad"),
    }


# -- (b) trim, (c) noise, (d) observations --------------------------------------------------------
def trim_analysis(episodes: Sequence[dict[str, Any]], weights: dict[str, float]) -> dict[str, Any]:
    """The baseline's settled action: its mean over the last SETTLED_FRACTION of each episode."""
    settled = np.concatenate(
        [e["_actions"][int(len(e["_actions"]) * (1 - SETTLED_FRACTION)) :] for e in episodes]
    )
    every = np.concatenate([e["_actions"] for e in episodes])
    trim = settled.mean(axis=0)
    squared = float(trim @ trim)
    return {
        "action": trim.tolist(),
        "squared_norm": squared,
        "mean_squared_norm_settled": float(np.mean(np.sum(settled**2, axis=1))),
        "penalty_per_step": weights["action"] * squared,
        "penalty_as_position_error_m": weights["action"] * squared / weights["position"],
        "std_settled": settled.std(axis=0).tolist(),
        "std_all": every.std(axis=0).tolist(),
    }


def _normal_cdf(x: float) -> float:
    return 0.5 * (1.0 + math.erf(x / math.sqrt(2.0)))


def noise_analysis(
    policy: Any, trim: dict[str, Any] | None, weights: dict[str, float]
) -> dict[str, Any] | None:
    """A committed PPO's state-independent exploration std (in action units: a residual
    policy's correction std times its scale) against the [-1, 1] range, the baseline's spread and
    the trim (how often a sample about the trim is clipped)."""
    log_std = getattr(getattr(policy, "model", None), "policy", None)
    log_std = getattr(log_std, "log_std", None)
    if log_std is None:
        return None
    sigma = np.exp(log_std.detach().cpu().numpy().astype(float))
    scale = policy.residual_scale
    effective = sigma * (scale if scale is not None else 1.0)
    out: dict[str, Any] = {
        "std": sigma.tolist(),
        "residual_scale": scale,
        "std_in_action_units": effective.tolist(),
        "std_over_half_range": float(effective.mean()),  # [-1, 1]: half-width 1
        "noise_penalty_per_step": float(weights["action"] * np.sum(effective**2)),
    }
    if trim is not None:
        spread = np.array(trim["std_all"])
        out["std_over_baseline_std"] = (effective / np.maximum(spread, 1e-12)).tolist()
        out["std_over_baseline_settled_std"] = (
            effective / np.maximum(np.array(trim["std_settled"]), 1e-12)
        ).tolist()
        if scale is None:
            mu = np.array(trim["action"])
            clip = [
                _normal_cdf((-1.0 - m) / s) + 1.0 - _normal_cdf((1.0 - m) / s)
                for m, s in zip(mu, sigma, strict=True)
            ]
        else:  # the correction is clipped to [-1, 1] before scaling; about a zero correction
            clip = [2.0 * (1.0 - _normal_cdf(1.0 / s)) for s in sigma]
        out["clip_probability_at_trim"] = clip
    return out


def field_ranges(values: np.ndarray) -> dict[str, tuple[float, float]]:
    """(min, max) of a per-component array over each observation field's components."""
    return {f: (float(values[s].min()), float(values[s].max())) for f, s in FIELD_SLICES.items()}


def observation_analysis(
    episodes: dict[str, list[dict[str, Any]]], policies: dict[str, tuple[Any, bool]]
) -> dict[str, Any]:
    """Per-component std of the observations under the baseline and random actions, and the
    committed models' VecNormalize statistics (with what they make of the baseline's obs)."""
    out: dict[str, Any] = {"std": {}, "normalizers": {}}
    for name in ("baseline", "random"):
        if name in episodes:
            obs = np.concatenate([e["_obs"] for e in episodes[name]])
            out["std"][name] = obs.std(axis=0).tolist()
    baseline_obs = (
        np.concatenate([e["_obs"] for e in episodes["baseline"]])
        if "baseline" in episodes
        else None
    )
    for name in ("ppo", "ppo_residual"):
        if name not in policies:
            continue
        normalizer = getattr(policies[name][0], "normalizer", None)
        if normalizer is None or not getattr(normalizer, "norm_obs", False):
            continue
        rms = normalizer.obs_rms
        std = np.sqrt(rms.var + normalizer.epsilon)
        entry = {
            "mean": rms.mean.tolist(),
            "std": np.sqrt(rms.var).tolist(),
            "count": float(rms.count),
            "clip_obs": float(normalizer.clip_obs),
            "constant_components": int(np.sum(np.sqrt(rms.var) < 1e-3)),
            "tenth_metre_normalised": (0.1 / std[FIELD_SLICES["pos_error_body"]]).tolist(),
            "tenth_radian_normalised": (0.1 / std[FIELD_SLICES["att_error_body"]]).tolist(),
        }
        if baseline_obs is not None:
            z = (baseline_obs - rms.mean) / std
            entry["baseline_clipped_fraction"] = float(np.mean(np.abs(z) >= normalizer.clip_obs))
            entry["baseline_normalised_std"] = z.std(axis=0).tolist()
        out["normalizers"][name] = entry
    return out


# -- one env --------------------------------------------------------------------------------------
def analyse_env(
    env_id: str,
    *,
    policies: Sequence[str] = POLICIES,
    episodes: int = 5,
    seed: int = DEFAULT_SEED,
    near_m: float = 0.3,
    max_steps: int | None = None,
    policy_dir: Path = Path("results/v0/policies"),
    env_kwargs: dict[str, Any] | None = None,
    progress: Callable[[str], None] | None = None,
    keep_steps: bool = False,
) -> dict[str, Any]:
    """Every measurement of one env: each policy on seeds seed + k, k < episodes.

    Returns a JSON-ready dict; with `keep_steps` it also holds each policy's episodes, per-step
    arrays included, under "episodes" (not JSON-ready)."""
    env = gym.make(env_id, **(env_kwargs or {}))
    unwrapped = env.unwrapped
    weights = v0_weights(env)
    max_episode_steps = int(env.spec.max_episode_steps)
    loaded, notes = make_policies(env, policies, policy_dir)
    runs: dict[str, list[dict[str, Any]]] = {}
    for name, (policy, deterministic) in loaded.items():
        runs[name] = []
        for k in range(episodes):
            runs[name].append(
                run_episode(
                    env,
                    policy,
                    seed + k,
                    weights,
                    deterministic=deterministic,
                    near_m=near_m,
                    max_steps=max_steps,
                )
            )
            if progress is not None:
                progress(f"{env_name(env_id)} {name}")
    summaries = {name: summarize(eps, max_episode_steps) for name, eps in runs.items()}
    trim = trim_analysis(runs["baseline"], weights) if "baseline" in runs else None
    alive = weights["alive"]
    success_m, success_rad = unwrapped.success_position_m, unwrapped.success_attitude_rad
    costs = {
        "alive": alive,
        "success_position_m": success_m,
        "success_attitude_rad": success_rad,
        "near_m": near_m,
        "per_step_at_success_position": weights["position"] * success_m,
        "per_step_at_success_attitude": weights["attitude"] * success_rad,
        "per_step_at_0.1_m": weights["position"] * 0.1,
        "per_step_at_0.1_rad": weights["attitude"] * 0.1,
        "per_step_at_near_m": weights["position"] * near_m,
        "episode_gap_0.1_vs_0.3_m": weights["position"] * 0.2 * max_episode_steps,
        "episode_gap_0.1_vs_0.3_rad": weights["attitude"] * 0.2 * max_episode_steps,
        "largest_return": alive * max_episode_steps,
        "break_even_position_error_m": alive / weights["position"],
    }
    scores = {}
    if "baseline" in summaries and "random" in summaries:
        base, rand = summaries["baseline"]["return_mean"], summaries["random"]["return_mean"]
        scores = {
            name: (s["return_mean"] - rand) / (base - rand) if base != rand else None
            for name, s in summaries.items()
        }
    noise = {
        name: noise_analysis(loaded[name][0], trim, weights)
        for name in ("ppo", "ppo_residual")
        if name in loaded
    }
    result = {
        "env": env_id,
        "weights": weights,
        "dt": float(unwrapped.dt),
        "max_episode_steps": max_episode_steps,
        "action_dim": int(env.action_space.shape[0]),
        "seeds": [seed, seed + episodes - 1],
        "episodes_per_policy": episodes,
        "max_steps": max_steps,
        "notes": notes,
        "costs": costs,
        "policies": summaries,
        "scores": scores,
        "trim": trim,
        "noise": noise,
        "observations": observation_analysis(runs, loaded),
        "episode_records": {
            name: [{k: v for k, v in e.items() if not k.startswith("_")} for e in eps]
            for name, eps in runs.items()
        },
    }
    if keep_steps:
        result["episodes"] = runs
    env.close()
    return result


# -- tables ---------------------------------------------------------------------------------------
def fmt(x: float | None, digits: int = 3) -> str:
    if x is None:
        return "–"
    if x == 0:
        return "0"
    if abs(x) >= 100:
        return f"{x:.0f}"
    if abs(x) < 1e-3:
        return f"{x:.1e}"
    return f"{x:.{digits}g}"


def whole(x: float) -> str:
    """x rounded to an integer, without a "-0"."""
    return str(round(x))


def pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.0f}%"


def vector(values: Sequence[float], digits: int = 2) -> str:
    return "(" + ", ".join(f"{v:.{digits}f}" for v in values) + ")"


def ends_text(ends: dict[str, int]) -> str:
    return ", ".join(f"{n}× {end}" for end, n in sorted(ends.items(), key=lambda kv: -kv[1]))


def policy_table(r: dict[str, Any]) -> str:
    headers = [
        "policy",
        "steps",
        "ends",
        "return",
        "score",
        "final pos. (m)",
        "final att. (rad)",
        "att. about z / xy (rad)",
        "success",
        "r < 0 steps",
        "last-second r of failures",
        "rest at that rate",
    ]
    rows = []
    for name, s in r["policies"].items():
        rows.append(
            [
                POLICY_LABELS[name],
                f"{s['steps_mean']:.0f} (min {s['steps_min']})",
                ends_text(s["ends"]),
                f"{s['return_mean']:.1f} ± {s['return_std']:.1f}",
                fmt(r["scores"].get(name)),
                fmt(s["final_position_error_m"]),
                fmt(s["final_attitude_error_rad"]),
                f"{fmt(s['final_attitude_about_body_z_rad'])} / "
                f"{fmt(s['final_attitude_about_body_xy_rad'])}",
                pct(s["success_rate"]),
                pct(s["negative_step_fraction"]),
                fmt(s["failed_last_second_reward"]),
                fmt(s["failed_continuation"]),
            ]
        )
    return markdown_table(headers, rows)


def terms_table(r: dict[str, Any], key: str, total: str) -> str:
    headers = ["policy", *TERMS, total]
    rows = []
    for name, s in r["policies"].items():
        values = s[key]
        net = s["reward_per_step"] if key == "per_step" else s["return_mean"]
        rows.append([POLICY_LABELS[name], *(fmt(values[t]) for t in TERMS), fmt(net)])
    return markdown_table(headers, rows)


def near_table(r: dict[str, Any]) -> str:
    headers = [
        "policy",
        "near steps",
        "near steps / ep.",
        *TERMS,
        "reward / near step",
        "near-step return / ep.",
    ]
    rows = []
    for name, s in r["policies"].items():
        rows.append(
            [
                POLICY_LABELS[name],
                pct(s["near_fraction"]),
                f"{s['near_steps_per_episode']:.0f}",
                *(fmt(s["near_per_step"][t]) for t in TERMS),
                fmt(s["near_reward_per_step"]),
                fmt(s["near_return_per_episode"]),
            ]
        )
    return markdown_table(headers, rows)


def observation_table(r: dict[str, Any]) -> str:
    obs = r["observations"]
    columns = [(f"{name} std", np.array(v)) for name, v in obs["std"].items()]
    columns += [
        (f"{POLICY_LABELS[name]} VecNormalize std", np.array(n["std"]))
        for name, n in obs["normalizers"].items()
    ]
    headers = ["field", *(label for label, _ in columns)]
    rows = []
    for field in FIELDS:
        cells = []
        for _, values in columns:
            low, high = field_ranges(values)[field]
            cells.append(
                fmt(low) if math.isclose(low, high, rel_tol=0.05) else f"{fmt(low)}–{fmt(high)}"
            )
        rows.append([field, *cells])
    return markdown_table(headers, rows)


def costs_table(results: Sequence[dict[str, Any]]) -> str:
    headers = [
        "env",
        "success limits",
        "cost/step at limits",
        "0.1 m / 0.1 rad",
        "0.3 m",
        "0.1→0.3 m over an episode",
        "largest return",
        "r < 0 beyond",
    ]
    rows = []
    for r in results:
        c = r["costs"]
        rows.append(
            [
                short(r["env"]),
                f"{c['success_position_m']:g} m, {c['success_attitude_rad']:g} rad",
                f"{fmt(c['per_step_at_success_position'])} + "
                f"{fmt(c['per_step_at_success_attitude'])}",
                f"{fmt(c['per_step_at_0.1_m'])} / {fmt(c['per_step_at_0.1_rad'])}",
                fmt(c["per_step_at_near_m"]),
                f"{fmt(c['episode_gap_0.1_vs_0.3_m'])} "
                f"({pct(c['episode_gap_0.1_vs_0.3_m'] / c['largest_return'])})",
                fmt(c["largest_return"]),
                f"{fmt(c['break_even_position_error_m'])} m",
            ]
        )
    return markdown_table(headers, rows)


def trim_table(results: Sequence[dict[str, Any]]) -> str:
    headers = [
        "env",
        "trim a (last 20 % of baseline episodes)",
        "‖a_trim‖²",
        "penalty / step",
        "= position error of",
        "baseline action std (all / settled)",
    ]
    rows = []
    for r in results:
        t = r["trim"]
        if t is None:
            continue
        rows.append(
            [
                short(r["env"]),
                vector(t["action"]),
                fmt(t["squared_norm"]),
                fmt(t["penalty_per_step"]),
                f"{fmt(t['penalty_as_position_error_m'])} m",
                f"{vector(t['std_all'])} / {vector(t['std_settled'])}",
            ]
        )
    return markdown_table(headers, rows)


def noise_table(results: Sequence[dict[str, Any]]) -> str:
    headers = [
        "env",
        "policy",
        "σ (action units)",
        "σ / baseline std",
        "P(clipped) at trim",
        "noise penalty / step",
    ]
    rows = []
    for r in results:
        for name, n in r["noise"].items():
            if n is None:
                continue
            rows.append(
                [
                    short(r["env"]),
                    POLICY_LABELS[name],
                    vector(n["std_in_action_units"], 3),
                    vector(n.get("std_over_baseline_std", []), 1),
                    vector(n.get("clip_probability_at_trim", []), 2),
                    fmt(n["noise_penalty_per_step"]),
                ]
            )
    return markdown_table(headers, rows)


def scale_table(results: Sequence[dict[str, Any]]) -> str:
    headers = [
        "env",
        "baseline obs std (min–max, non-constant)",
        "random obs std (min–max)",
        "PPO VecNormalize: pos. / att. error std",
        "0.1 m / 0.1 rad normalised",
        "baseline obs clipped",
        "constant comps.",
    ]
    rows = []
    for r in results:
        obs = r["observations"]
        cells = [short(r["env"])]
        for name in ("baseline", "random"):
            std = np.array(obs["std"].get(name, [np.nan]))
            moving = std[std > 1e-9]
            cells.append(f"{fmt(moving.min())}–{fmt(moving.max())}" if moving.size else "–")
        n = obs["normalizers"].get("ppo")
        if n is None:
            cells += ["–"] * 4
        else:
            stds, tenths = [], []
            for field, key in (
                ("pos_error_body", "tenth_metre_normalised"),
                ("att_error_body", "tenth_radian_normalised"),
            ):
                std = np.array(n["std"])[FIELD_SLICES[field]]
                constant = std.max() < 1e-3
                stds.append("0" if constant else f"{fmt(std.min(), 2)}–{fmt(std.max(), 2)}")
                tenths.append("–" if constant else f"{fmt(min(n[key]), 2)}–{fmt(max(n[key]), 2)}")
            cells += [
                " / ".join(stds),
                " / ".join(tenths),
                pct(n.get("baseline_clipped_fraction")),
                str(n["constant_components"]),
            ]
        rows.append(cells)
    return markdown_table(headers, rows)


def overview_table(results: Sequence[dict[str, Any]]) -> str:
    names = [n for n in POLICIES if any(n in r["policies"] for r in results)]
    headers = ["env", *(f"{POLICY_LABELS[n]}: return / score / success" for n in names)]
    rows = []
    for r in results:
        cells = [short(r["env"])]
        for n in names:
            s = r["policies"].get(n)
            cells.append(
                "–"
                if s is None
                else f"{s['return_mean']:.0f} / {fmt(r['scores'].get(n), 2)} / "
                f"{pct(s['success_rate'])}"
            )
        rows.append(cells)
    return markdown_table(headers, rows)


def short(env_id: str) -> str:
    return env_id.split("/")[-1]


def env_section(r: dict[str, Any]) -> str:
    lines = [
        f"## {r['env']}",
        "",
        f"{r['episodes_per_policy']} episodes per policy, seeds {r['seeds'][0]}–{r['seeds'][1]}, "
        f"time limit {r['max_episode_steps']} steps of {r['dt']:g} s, success within "
        f"{r['costs']['success_position_m']:g} m and {r['costs']['success_attitude_rad']:g} rad."
        + ("".join(f" {note}." for note in r["notes"])),
        "",
        "**(e, f) Episodes.** Means over the episodes. score: (R − R_random)/(R_baseline − "
        "R_random). att. about z / xy: the final attitude error's body-z (heading) and tilt "
        "parts. r < 0 steps: steps whose reward is negative. The last two columns are for the "
        "episodes that failed (crash, out of arena, diverged): their mean reward per step over "
        "their last second, and that rate times the steps left to the time limit (what "
        "surviving at that rate would have added to the return).",
        "",
        policy_table(r),
        "",
        "**(a) Reward terms, mean per step** (over every step of every episode):",
        "",
        terms_table(r, "per_step", "reward"),
        "",
        "**(a) Reward terms, sum per episode** (mean over the episodes):",
        "",
        terms_table(r, "per_episode", "return"),
        "",
        f"**(a) Near the target** (position error < {r['costs']['near_m']:g} m): share of the "
        "steps, and each term's mean per near step:",
        "",
        near_table(r),
        "",
        "**(d) Observation scales** per field (min–max over the field's components):",
        "",
        observation_table(r),
        "",
    ]
    return "\n".join(lines)


# -- findings -------------------------------------------------------------------------------------
def _failure_sentence(p: dict[str, Any]) -> str | None:
    """Which policies fail here, and whether their failures cost or raised their return."""
    paid, cost = [], []
    for name in ("ppo", "ppo_sampled", "zero", "random"):
        s = p.get(name)
        if s is None or not s["failed_fraction"]:
            continue
        entry = (
            f"{POLICY_LABELS[name]} {fmt(s['failed_last_second_reward'], 2)}/step, "
            f"{fmt(s['failed_continuation'])} ({pct(s['failed_fraction'])} of its episodes fail, "
            f"after {s['failed_steps_mean']:.0f} steps)"
        )
        (paid if s["failed_continuation"] < 0 else cost).append(entry)
    what = (
        "(reward per step over the last second before the failure; the rest of the time limit "
        "at that rate)"
    )
    text = []
    if paid:
        text.append(
            "Failing paid: those episodes ended with a negative reward, so surviving at that "
            f"rate would have lowered the return {what}: " + "; ".join(paid) + "."
        )
    if cost:
        text.append(
            "Failures that cost return"
            + ("" if paid else f" {what}")
            + ": "
            + "; ".join(cost)
            + "."
        )
    return " ".join(text) or None


def findings(r: dict[str, Any]) -> list[str]:
    """Sentences about one env, each from its numbers and each only where the numbers hold it."""
    c, w, p = r["costs"], r["weights"], r["policies"]
    base, ppo, zero, rand = (p.get(n) for n in ("baseline", "ppo", "zero", "random"))
    if base is None or ppo is None:
        return []
    largest = c["largest_return"]
    has_position = base["mean_position_error_m"] > 0 or ppo["mean_position_error_m"] > 0
    out = [
        f"PPO: {pct(ppo['success_rate'])} success (baseline {pct(base['success_rate'])}), return "
        f"{whole(ppo['return_mean'])} against {whole(base['return_mean'])} (score "
        f"{fmt(r['scores'].get('ppo'), 2)}), final errors {fmt(ppo['final_position_error_m'], 2)} m"
        f" and {fmt(ppo['final_attitude_error_rad'], 2)} rad (limits "
        f"{c['success_position_m']:g} m, {c['success_attitude_rad']:g} rad)."
    ]
    start_cost = w["position"] * base["initial_position_error_m"]
    if start_cost > 0.5 * c["alive"]:
        out.append(
            f"Episodes start {fmt(base['initial_position_error_m'], 2)} m from the target on "
            f"average, where the position term alone takes {fmt(start_cost, 2)} of the "
            f"{fmt(c['alive'])} alive bonus."
        )
    if (
        base["near_reward_per_step"] is not None
        and ppo["near_reward_per_step"] is not None
        and ppo["near_steps_per_episode"] >= 0.5 * base["near_steps_per_episode"]
    ):
        lacking = (base["near_reward_per_step"] - ppo["near_reward_per_step"]) * ppo[
            "near_steps_per_episode"
        ]
        where = f"within {c['near_m']:g} m" if has_position else "(no position task: every step)"
        out.append(
            f"PPO is near the target {where} on {pct(ppo['near_fraction'])} of its steps, where "
            f"the reward is {fmt(ppo['near_reward_per_step'])}/step against the baseline's "
            f"{fmt(base['near_reward_per_step'])}: all the precision PPO lacks is worth "
            f"{fmt(lacking, 2)} per episode, {pct(lacking / largest)} of the largest return."
        )
    if ppo["final_attitude_error_rad"] > c["success_attitude_rad"]:
        heading = ppo["final_attitude_about_body_z_rad"] > ppo["final_attitude_about_body_xy_rad"]
        att_cost = w["attitude"] * ppo["final_attitude_error_rad"]
        only = "only " if att_cost < 0.1 * c["alive"] else ""
        out.append(
            f"Its final attitude error is mostly {'heading' if heading else 'tilt'} "
            f"({fmt(ppo['final_attitude_about_body_z_rad'], 2)} rad about body z, "
            f"{fmt(ppo['final_attitude_about_body_xy_rad'], 2)} tilt) and costs {only}"
            f"{fmt(att_cost, 2)}/step ({pct(att_cost / c['alive'])} of the alive bonus; "
            f"{fmt(c['per_step_at_success_attitude'], 2)} at the limit)."
        )
    if zero is not None and zero["return_mean"] > 0.5 * base["return_mean"]:
        out.append(
            f"Zero action already returns {whole(zero['return_mean'])}, "
            f"{pct(zero['return_mean'] / base['return_mean'])} of the baseline's, with "
            f"{pct(zero['success_rate'])} success."
        )
    if (
        zero is not None
        and rand is not None
        and rand["return_mean"] - zero["return_mean"] > 0.1 * largest
        and rand["steps_mean"] < zero["steps_mean"]
    ):
        out.append(
            f"Uniform random actions end their episodes sooner than zero action "
            f"({rand['steps_mean']:.0f} steps, {ends_text(rand['ends'])}, against "
            f"{zero['steps_mean']:.0f}, {ends_text(zero['ends'])}) and so return more "
            f"({whole(rand['return_mean'])} against {whole(zero['return_mean'])})."
        )
    rate = -base["per_step"]["rate"]
    tracking_terms = -base["per_step"]["position"] - base["per_step"]["attitude"]
    if rate > 0.01 * c["alive"] and rate > tracking_terms:
        out.append(
            f"The rate term is the baseline's largest penalty, {fmt(rate, 2)}/step "
            f"({fmt(-base['per_episode']['rate'], 2)} per episode) against {fmt(tracking_terms, 2)}"
            f" for position and attitude together: it penalises the motion the task needs, and "
            f"tracking better does not remove it."
        )
    trim = r["trim"]
    if trim is not None:
        at_limits = c["per_step_at_success_attitude"] + (
            c["per_step_at_success_position"] if has_position else 0.0
        )
        ratio = trim["penalty_per_step"] / at_limits
        if ratio >= 0.01:
            out.append(
                f"The effort term counts from a = 0: at the baseline's settled action "
                f"(‖a_trim‖² = {fmt(trim['squared_norm'], 2)}) it costs "
                f"{fmt(trim['penalty_per_step'], 2)}/step, as much as "
                f"{fmt(trim['penalty_as_position_error_m'], 2)} m of position error, "
                f"{pct(ratio)} of the cost at the success limits"
                + (": a small pull away from the trim." if ratio < 0.5 else ".")
            )
    if ppo["first_negative_step_mean"] is not None and ppo["negative_step_fraction"] > 0.05:
        out.append(
            f"{pct(ppo['negative_step_fraction'])} of PPO's steps have a negative reward; in "
            f"{pct(ppo['negative_episode_fraction'])} of its episodes the reward turns negative"
            f", after {ppo['first_negative_step_mean']:.0f} steps on average (episodes last "
            f"{ppo['steps_mean']:.0f})."
        )
    failure = _failure_sentence(p)
    if failure:
        out.append(failure)
    noise = r["noise"].get("ppo")
    if noise is not None and "std_over_baseline_std" in noise:
        sigma = np.array(noise["std_in_action_units"])
        over = np.array(noise["std_over_baseline_std"])
        clip = np.array(noise["clip_probability_at_trim"])
        text = (
            f"PPO's exploration σ is {fmt(sigma.min(), 2)}–{fmt(sigma.max(), 2)} in [-1, 1] "
            f"units, {fmt(over.min(), 2)}–{fmt(over.max(), 2)}× the spread of the baseline's "
            f"actions ({pct(clip.max())} of samples about the trim clipped on the worst "
            f"actuator)"
        )
        sampled = p.get("ppo_sampled")
        if sampled is not None:
            text += (
                f"; sampled, PPO returns {whole(sampled['return_mean'])} "
                f"({pct(sampled['success_rate'])} success)"
            )
        out.append(text + ".")
    n = r["observations"]["normalizers"].get("ppo")
    if n is not None:
        parts = []
        for field, unit, key in (
            ("pos_error_body", "m", "tenth_metre_normalised"),
            ("att_error_body", "rad", "tenth_radian_normalised"),
        ):
            std = np.array(n["std"])[FIELD_SLICES[field]]
            tenth = np.array(n[key])
            if std.min() > 1e-3:
                parts.append(
                    f"{fmt(std.min(), 2)}–{fmt(std.max(), 2)} {unit} (0.1 {unit} → "
                    f"{fmt(tenth.min(), 2)}–{fmt(tenth.max(), 2)})"
                )
        if parts:
            out.append(
                f"PPO's VecNormalize scales the errors by their std in its training data: "
                f"{' and '.join(parts)}."
            )
    return out


def overall_findings(results: Sequence[dict[str, Any]]) -> list[str]:
    """Sentences across the envs, each from the numbers."""
    with_ppo = [r for r in results if "ppo" in r["policies"] and "baseline" in r["policies"]]
    out = []
    if not with_ppo:
        return out
    c0 = with_ppo[0]["costs"]
    out.append(
        f"Plain PPO succeeds in {pct(max(r['policies']['ppo']['success_rate'] for r in with_ppo))}"
        f" of the episodes at best over the {len(with_ppo)} envs, the baseline in "
        f"{pct(min(r['policies']['baseline']['success_rate'] for r in with_ppo))} at worst."
    )
    alive_share = [
        r["policies"]["baseline"]["per_episode"]["alive"] / r["policies"]["baseline"]["return_mean"]
        for r in with_ppo
    ]
    high = [
        f"{short(r['env'])} {fmt(r['scores']['ppo'], 2)} with "
        f"{pct(r['policies']['ppo']['success_rate'])} success"
        for r in with_ppo
        if r["scores"].get("ppo") is not None
        and r["scores"]["ppo"] > 0.8
        and r["policies"]["ppo"]["success_rate"] <= 0.1
    ]
    text = (
        f"The alive bonus is most of every return: the baseline's penalties take only "
        f"{pct(1 - 1 / min(alive_share))}–{pct(1 - 1 / max(alive_share))} off its alive bonus."
    )
    if high:
        text += (
            " Where PPO survives, the normalised score ranks it close to the baseline although "
            "it (almost) never succeeds: " + ", ".join(high) + "."
        )
    out.append(text)
    gaps = [r["costs"]["episode_gap_0.1_vs_0.3_m"] / r["costs"]["largest_return"] for r in results]
    spread = [r["policies"]["baseline"]["return_std"] for r in with_ppo]
    out.append(
        f"The penalties are linear in the errors, with the same slope at 0.05 m as at 5 m: "
        f"0.1 m costs {fmt(c0['per_step_at_0.1_m'])} per step and 0.1 rad "
        f"{fmt(c0['per_step_at_0.1_rad'])}, against an alive bonus of {fmt(c0['alive'])}; "
        f"holding 0.3 m instead of 0.1 m for a whole episode costs {pct(min(gaps))} of the "
        f"largest return ({fmt(c0['episode_gap_0.1_vs_0.3_m'])} of {fmt(c0['largest_return'])}),"
        f" while the baseline's return alone varies by ±{min(spread):.0f}–{max(spread):.0f} "
        f"between episodes (the start). Nothing in the v0 reward marks the success limits."
    )
    negative = [
        f"{short(r['env'])} {pct(r['policies']['ppo']['negative_step_fraction'])}"
        for r in with_ppo
        if r["policies"]["ppo"]["negative_step_fraction"] > 0.05
    ]
    if negative:
        out.append(
            f"Beyond {fmt(c0['break_even_position_error_m'])} m of position error the reward per"
            f" step is negative, so a policy that falls that far behind a moving target scores "
            f"higher by ending the episode (crash, leaving the arena) than by staying alive. "
            f"Share of PPO's steps with a negative reward: " + ", ".join(negative) + "."
        )
    trims = [
        (short(r["env"]), r["trim"]["penalty_per_step"], r["trim"]["penalty_as_position_error_m"])
        for r in results
        if r["trim"] is not None
    ]
    if trims:
        worst = max(trims, key=lambda t: t[1])
        out.append(
            f"The effort term, counted from a = 0, costs at most {fmt(worst[1], 2)} per step at "
            f"the baseline's settled action ({worst[0]}, as much as {fmt(worst[2], 2)} m of "
            f"position error): measured, its pull away from the trim is small."
        )
    noises = [r["noise"]["ppo"] for r in with_ppo if r["noise"].get("ppo") is not None]
    if noises:
        sigmas = [np.array(n["std_in_action_units"]) for n in noises]
        over = [
            np.array(n["std_over_baseline_std"]) for n in noises if "std_over_baseline_std" in n
        ]
        text = (
            f"After training, PPO's exploration σ is still {fmt(min(s.min() for s in sigmas), 2)}"
            f"–{fmt(max(s.max() for s in sigmas), 2)} in action units"
        )
        if over:
            text += (
                f", {fmt(min(o.min() for o in over), 2)}–{fmt(max(o.max() for o in over), 2)}× "
                f"the spread of the baseline's actions"
            )
        out.append(
            text + f", and the noise adds at most "
            f"{fmt(max(n['noise_penalty_per_step'] for n in noises), 2)} per step to the effort "
            f"term."
        )
    return out


def markdown(results: Sequence[dict[str, Any]], command: str, seconds: float) -> str:
    r0 = results[0]
    weights = ", ".join(f"{k} {v:g}" for k, v in r0["weights"].items())
    lines = [
        "# Why the envs are hard to learn: the v0 reward, measured",
        "",
        f"Written by `{command}` in {seconds / 60:.1f} min (2-core CPU). "
        f"{r0['episodes_per_policy']} episodes per policy and env, seeds "
        f"{r0['seeds'][0]}–{r0['seeds'][1]} (disjoint from training: its envs are seeded 0 and 1,"
        " its evaluation env 10000; and from evaluate.py's 1000–1009), nominal plants, default "
        f"tasks. v0 weights: {weights}. Policies: the book's baseline, zero action, uniform "
        "random actions, the committed plain PPO (deterministic, and *sampled* from its Gaussian "
        "as in training) and the committed residual PPO. Each step's reward is split into its "
        "signed terms (alive > 0, the penalties < 0), which sum to the env's reward; "
        "`reward_analysis.json` holds every number, `plots/reward_components.png` the per-step "
        "terms.",
        "",
        "![reward components](plots/reward_components.png)",
        "",
        "## Overview",
        "",
        overview_table(results),
        "",
        "## Findings",
        "",
        *(f"- {line}" for line in overall_findings(results)),
        "",
    ]
    for r in results:
        lines += [f"**{short(r['env'])}.** " + " ".join(findings(r)), ""]
    lines += [
        "## Across the envs",
        "",
        "**(a) What errors cost per step** (v0 weights; alive bonus per step in the largest "
        "return). r < 0 beyond: the position error at which the position term alone cancels the "
        "alive bonus.",
        "",
        costs_table(results),
        "",
        "**(b) The trim**: the baseline's mean action over the last 20 % of its episodes, and the "
        "effort penalty action·‖a‖² there (it counts from a = 0, not from the trim).",
        "",
        trim_table(results),
        "",
        "**(c) Exploration noise** of the committed models (SB3's state-independent "
        "σ = exp(log_std); a residual model's σ is scaled by its residual_scale). P(clipped): "
        "the share of samples about the trim outside [-1, 1] per actuator (residual: of the "
        "correction outside its [-1, 1]); noise penalty: action·Σσ², what the sampled noise adds "
        "to the effort term.",
        "",
        noise_table(results),
        "",
        "**(d) Observation scales** (what VecNormalize has to equalise): per-component std of "
        "the observations under the baseline and random actions, the plain PPO's VecNormalize "
        "std of the position error, what 0.1 m becomes after it, the share of the baseline's "
        "observation entries it clips (±clip_obs), and its components with zero variance.",
        "",
        scale_table(results),
        "",
    ]
    lines += [env_section(r) for r in results]
    return "\n".join(lines)


# -- figure ---------------------------------------------------------------------------------------
def plot_components(results: Sequence[dict[str, Any]], path: Path) -> None:
    """Per env, each policy's mean per-step terms stacked: over all steps (top: alive up,
    penalties down, the net reward as a dot) and over the steps near the target (bottom: the
    penalties only, on their own scale; the alive bonus there is the same for every policy)."""
    plt = pyplot()
    fig, axes = plt.subplots(2, len(results), figsize=(3.3 * len(results), 7.5), squeeze=False)
    for col, r in enumerate(results):
        names = list(r["policies"])
        x = np.arange(len(names))
        near_m = r["costs"]["near_m"]
        for row, key in enumerate(("per_step", "near_per_step")):
            ax = axes[row, col]
            bottom = np.zeros(len(names))
            for term in TERMS:
                values = np.array([r["policies"][n][key][term] or 0.0 for n in names])
                if term == "alive":
                    if row == 0:
                        ax.bar(x, values, color=TERM_COLORS[term], label=term)
                    continue
                ax.bar(x, values, bottom=bottom, color=TERM_COLORS[term], label=term)
                bottom += values
            if row == 0:
                nets = [r["policies"][n]["reward_per_step"] for n in names]
                ax.plot(x, nets, "ko", label="reward")
                ax.set_title(f"{short(r['env'])}: all steps", fontsize=9)
            else:
                for i, n in enumerate(names):
                    if r["policies"][n]["near_reward_per_step"] is None:
                        ax.text(i, 0, "never\nnear", ha="center", va="top", fontsize=7)
                ax.set_title(f"{short(r['env'])}: penalties near (< {near_m:g} m)", fontsize=9)
            ax.axhline(0, color="black", linewidth=0.6)
            ax.set_xticks(x, [POLICY_LABELS[n] for n in names], rotation=60, ha="right")
            ax.grid(True, axis="y", alpha=0.3)
            if col == 0:
                ax.set_ylabel("mean reward term per step")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)


# -- main -----------------------------------------------------------------------------------------
def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = common.script_parser(__doc__)
    common.add_env_argument(parser, V0_ENV_IDS, "all", allow_all=True)
    parser.add_argument(
        "--episodes",
        type=int,
        default=DEFAULT_EPISODES,
        help=f"per policy and env (default: {DEFAULT_EPISODES})",
    )
    parser.add_argument(
        "--seed", type=int, default=DEFAULT_SEED, help=f"first seed (default: {DEFAULT_SEED})"
    )
    parser.add_argument(
        "--near-m", type=float, default=0.3, help="'near the target' below this (default: 0.3)"
    )
    parser.add_argument(
        "--policies", nargs="+", default=list(POLICIES), choices=list(POLICIES), help="default: all"
    )
    parser.add_argument("--policy-dir", type=Path, default=Path("results/v0/policies"))
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    if "baseline" not in args.policies or "random" not in args.policies:
        parser.error("--policies needs baseline and random (the score, the trim, the scales)")
    return args


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    args = parse_args(argv)
    command = " ".join(
        [
            "python results/v0/reward_analysis/reward_analysis.py",
            *(sys.argv[1:] if argv is None else argv),
        ]
    )
    try:
        import torch

        torch.set_num_threads(1)  # tiny MLPs: one thread is fastest, and leaves a core free
    except ImportError:
        pass
    ids = list(V0_ENV_IDS) if args.env == "all" else [args.env]
    start = time.perf_counter()
    results = []
    total = len(ids) * len(args.policies) * args.episodes
    with tqdm(total=total, desc="episodes", unit="ep", disable=None) as bar:

        def progress(what: str) -> None:
            bar.set_postfix_str(what)
            bar.update()

        for env_id in ids:
            try:
                r = analyse_env(
                    env_id,
                    policies=args.policies,
                    episodes=args.episodes,
                    seed=args.seed,
                    near_m=args.near_m,
                    policy_dir=args.policy_dir,
                    progress=progress,
                )
            except (ValueError, ImportError) as error:
                sys.exit(f"error: {error}")
            results.append(r)
            tqdm.write(env_section(r))
            tqdm.write("Findings: " + " ".join(findings(r)) + "\n")
    seconds = time.perf_counter() - start
    args.out.mkdir(parents=True, exist_ok=True)
    md = args.out / "reward_analysis.md"
    md.write_text(markdown(results, command, seconds) + "\n")
    data = {"command": command, "seconds": seconds, "envs": results}
    (args.out / "reward_analysis.json").write_text(json.dumps(data, indent=1) + "\n")
    figure = args.out / "plots" / "reward_components.png"
    plot_components(results, figure)
    print(costs_table(results), trim_table(results), noise_table(results), sep="\n\n")
    print(scale_table(results), overview_table(results), sep="\n\n")
    print(f"written: {md}, {args.out / 'reward_analysis.json'}, {figure} ({seconds:.0f} s)")
    return results


if __name__ == "__main__":
    main()
