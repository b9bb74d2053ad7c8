"""The robustness table: every policy of an env under each named condition (a plant mismatch or a
perturbation of `inertial_gym.envs.perturbations`), on the same seeded episodes, with the final
and mean errors, the success rate and the failed episodes (`scripts/robustness.py`).

A condition is a dict of env keywords (`conditions`); its magnitudes are per vehicle, declared
with it (its env class's `perturbation_magnitudes`), sized to what each vehicle meets: a 4 m/s
wind with 1 m/s gusts on the 10 kg rotorcraft (a drag of about 5 N, 5 % of the weight), a 0.2
m/s current (a fifth of the leader's speed) on the torpedo, pushes on the rolling disk and the
box; sensor noise of a good motion capture and IMU; a motor time constant of 50 ms (the
torpedo's actuators 0.2 s); one env step of action delay. "all" combines every one of them with
the heavy plant and 10 % weaker actuators.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from inertial_gym.envs import VEHICLES
from inertial_gym.evaluation import markdown_table, run_episodes_batched
from inertial_gym.policies import load_policy, policy_stem

NOISE = {"position": 0.01, "attitude": 0.005, "velocity": 0.02, "rate": 0.01}
"""σ of the "noise" condition (m, rad, m/s, rad/s): motion capture and a MEMS gyro."""


def magnitudes(vehicle: str) -> dict[str, dict[str, Any]]:
    """The "flow" and "lag" conditions of `vehicle` (its name), as its env class declares them
    (`InertialEnv.perturbation_magnitudes`)."""
    for spec in VEHICLES.values():
        if spec.name == vehicle:
            return spec.env.perturbation_magnitudes
    names = sorted(spec.name for spec in VEHICLES.values())
    raise ValueError(f"unknown vehicle {vehicle!r}; choose one of {names}")


TRAINING_STAGES = ("full", "hard")
"""`training_perturbations`' stages: the full ranges, and their harder end."""
CONDITION_NAMES = ("nominal", "heavy", "light", "weak", "flow", "noise", "lag", "delay", "all")
POLICY_LABELS = {
    "baseline": "book baseline",
    "integral": "integral baseline",
    "rl": "RL",
    "residual": "residual RL",
    "rl_robust": "RL (perturbed training)",
    "rl_robust_hard": "RL (perturbed, then its hard stage)",
    "residual_robust": "residual RL (perturbed training)",
    "residual_integral_robust": "residual RL on the integral baseline (perturbed training)",
}
POLICY_NAMES = tuple(POLICY_LABELS)
"""The table's policies, in its columns' order."""
POLICY_SUFFIXES = {
    "rl_robust": "_robust",
    "rl_robust_hard": "_robust_hard",
    "residual_robust": "_robust",
    "residual_integral_robust": "_integral_robust",
}
"""What a policy's file adds to its `policy_stem`: train.py's --perturbed and --baseline
integral run directories' names; ``_robust_hard``: a perturbed policy's second stage on the
harder end of the ranges (--perturbed hard --init-from NAME_ppo_robust.zip)."""


def conditions(vehicle: str) -> dict[str, dict[str, Any]]:
    """The env keywords of every condition of `CONDITION_NAMES` for `vehicle`."""
    own = magnitudes(vehicle)
    named = {
        "nominal": {},
        "heavy": {"mismatch": {"mass": 1.2, "inertia": 1.2}},
        "light": {"mismatch": {"mass": 0.8, "inertia": 0.8}},
        "weak": {"mismatch": {"actuator_gain": 0.8}},
        "flow": dict(own["flow"]),
        "noise": {"sensor_noise": dict(NOISE)},
        "lag": dict(own["lag"]),
        "delay": {"action_delay": 1},
    }
    named["all"] = {
        "mismatch": {"mass": 1.2, "inertia": 1.2, "actuator_gain": 0.9},
        **own["flow"],
        "sensor_noise": dict(NOISE),
        **own["lag"],
        "action_delay": 1,
    }
    return named


def training_perturbations(vehicle: str, stage: str = "full") -> dict[str, Any]:
    """The env keywords of a perturbed training run: every condition's perturbation drawn per
    episode from 0 to beyond the table's magnitude (ranges), the plant within ±25 %.

    `stage` "hard" (a curriculum's second stage, train.py --perturbed hard) keeps the harder
    end of each range: the heavy and weak side of the plant (mass and inertia ×1–1.25,
    actuators ×0.75–0.95), the upper two thirds of the flow's speed, the upper half of the
    lag, and the full action delay, each episode. Under the full ranges an episode at least
    as hard as the table's "all" in every one of them (mass and inertia ≥ 1.2, actuators
    ≤ 0.9, the flow's and the lag's magnitudes, the delay) is drawn about once in 4,000
    (0.1 · 0.1 · 0.43 · ⅓ · ⅓ · ½ for the rotorcraft)."""
    if stage not in TRAINING_STAGES:
        raise ValueError(f"unknown stage {stage!r}; choose one of {TRAINING_STAGES}")
    own = magnitudes(vehicle)
    flow_key, flow = next(iter(own["flow"].items()))
    flow = dict(flow)
    hard = stage == "hard"
    if flow_key in ("wind", "current"):
        top = 1.5 * flow["speed"]
        flow["speed"] = [top / 3 if hard else 0.0, top]
    lag = 1.5 * own["lag"]["actuator_lag"]
    plant = [1.0, 1.25] if hard else [0.75, 1.25]
    return {
        "mismatch": {
            "mass": plant,
            "inertia": list(plant),
            "actuator_gain": [0.75, 0.95] if hard else [0.75, 1.1],
        },
        flow_key: flow,
        "sensor_noise": dict(NOISE),
        "actuator_lag": [lag / 2 if hard else 0.0, lag],
        "action_delay": [1, 1] if hard else [0, 1],
    }


def policy_specs(env_id: str, policies_dir: Path, algo: str = "ppo") -> dict[str, str]:
    """{name: spec} for the baselines and the policies in `policies_dir` (`policy_stem`, then
    the perturbed-training ones' `POLICY_SUFFIXES`) that exist."""
    specs = {"baseline": "baseline", "integral": "integral"}
    for name in POLICY_NAMES[2:]:
        stem = policy_stem(env_id, algo, name.startswith("residual"))
        path = Path(policies_dir) / f"{stem}{POLICY_SUFFIXES.get(name, '')}.zip"
        if path.is_file():
            specs[name] = str(path)
    return specs


def evaluate_env(
    env_id: str,
    vehicle: str,
    specs: dict[str, str],
    seeds: Sequence[int],
    names: Sequence[str] = CONDITION_NAMES,
    progress: Any = None,
) -> list[dict[str, Any]]:
    """Every policy of `specs` on every condition of `names`, the episodes of `seeds` at once
    (`run_episodes_batched`): one record per episode with "policy" and "condition"."""
    records = []
    for name in names:
        kwargs = conditions(vehicle)[name]
        env = gym.make(env_id, **kwargs)
        for key, spec in specs.items():
            policy = load_policy(env, spec)
            for record in run_episodes_batched(env_id, policy, seeds, **kwargs):
                records.append({"policy": key, "condition": name, **record})
            if progress is not None:
                progress.update()
        env.close()
    return records


def _final_key(records: Sequence[dict[str, Any]]) -> str:
    """The error the task is about: the position's, or the attitude's where there is no
    position task (the box)."""
    if all(r["final_position_error_m"] == 0.0 for r in records):
        return "final_attitude_error_rad"
    return "final_position_error_m"


def summary(records: Sequence[dict[str, Any]]) -> dict[tuple[str, str], dict[str, float]]:
    """Per (condition, policy): the mean final and mean errors of the task's kind, the success
    rate and the number of failed episodes (crashed, out of arena, diverged)."""
    key = _final_key(records)
    mean_key = key.replace("final_", "mean_")
    table: dict[tuple[str, str], dict[str, float]] = {}
    for r in records:
        table.setdefault((r["condition"], r["policy"]), []).append(r)  # type: ignore[arg-type]
    out = {}
    for cell, runs in table.items():
        out[cell] = {
            "final_error": float(np.mean([r[key] for r in runs])),
            "mean_error": float(np.mean([r[mean_key] for r in runs])),
            "success": float(np.mean([r["success"] for r in runs])),
            "failed": int(sum(r["failed"] for r in runs)),
            "episodes": len(runs),
        }
    return out


def _error(value: float) -> str:
    return f"{value * 100:.3g} cm" if value < 1.0 else f"{value:.3g} m"


def markdown(env_id: str, records: Sequence[dict[str, Any]]) -> str:
    """One table per env: a row per condition, a column per policy: final error (m or rad),
    success rate and failed episodes."""
    cells = summary(records)
    unit_rad = _final_key(records) == "final_attitude_error_rad"
    policies = [p for p in POLICY_NAMES if any(c[1] == p for c in cells)]
    names = [n for n in CONDITION_NAMES if any(c[0] == n for c in cells)]
    rows = []
    for name in names:
        row = [name]
        for policy in policies:
            cell = cells.get((name, policy))
            if cell is None:
                row.append("")
                continue
            error = f"{cell['final_error']:.3g} rad" if unit_rad else _error(cell["final_error"])
            failed = f", {cell['failed']} failed" if cell["failed"] else ""
            row.append(f"{error}, {cell['success'] * 100:.0f} %{failed}")
        rows.append(row)
    headers = ["condition", *(POLICY_LABELS[p] for p in policies)]
    return f"### {env_id}\n\n" + markdown_table(headers, rows)


def plot(env_id: str, records: Sequence[dict[str, Any]], path: Path) -> None:
    """Bars of the mean final error (log scale) per condition and policy, failures marked."""
    from inertial_gym.rendering import pyplot

    plt = pyplot()
    cells = summary(records)
    policies = [p for p in POLICY_NAMES if any(c[1] == p for c in cells)]
    names = [n for n in CONDITION_NAMES if any(c[0] == n for c in cells)]
    width = 0.8 / len(policies)
    fig, ax = plt.subplots(figsize=(1.3 * len(names) + 2, 4.5))
    for j, policy in enumerate(policies):
        x = np.arange(len(names)) + (j - (len(policies) - 1) / 2) * width
        values = [cells.get((n, policy), {}).get("final_error", np.nan) for n in names]
        ax.bar(x, np.maximum(values, 1e-6), width, label=POLICY_LABELS[policy])
        for xi, n in zip(x, names, strict=True):
            failed = cells.get((n, policy), {}).get("failed", 0)
            if failed:
                ax.text(xi, 1e-6, f"{failed}✕", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(np.arange(len(names)), names)
    ax.set_yscale("log")
    unit = "rad" if _final_key(records) == "final_attitude_error_rad" else "m"
    ax.set_ylabel(f"mean final error ({unit})")
    ax.set_title(f"{env_id}: robustness (✕: failed episodes)")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def save(records: Sequence[dict[str, Any]], path: Path) -> None:
    path.write_text(json.dumps(list(records), indent=1) + "\n")


def load(path: Path) -> list[dict[str, Any]]:
    return json.loads(Path(path).read_text())
