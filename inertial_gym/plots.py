"""Figures of `inertial_gym.comparison`'s results: error against time, paths, and bars of the
final errors and success rates, one figure per env, on matplotlib's Agg backend (files only).
matplotlib is imported when a figure is drawn, not with this module.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from inertial_gym.rendering import pyplot

POLICY_LABELS = {"baseline": "baseline", "rl": "RL", "residual": "residual RL"}
"""The compared policies (`inertial_gym.comparison`), in the order tables and figures show them."""
COLORS = {"baseline": "tab:blue", "rl": "tab:orange", "residual": "tab:green"}


def plot_errors(env_id: str, traces: dict, plants: Sequence[str], path: Path) -> None:
    """Position and attitude error against time: median over episodes, interquartile band."""
    plt = pyplot()
    shown = [p for p in ("nominal", "heavy") if p in plants] or plants[:1]
    fig, axes = plt.subplots(2, len(shown), figsize=(6 * len(shown), 6), squeeze=False)
    for col, plant in enumerate(shown):
        for row, (key, label) in enumerate(
            (("pos_err", "position error (m)"), ("att_err", "attitude error (rad)"))
        ):
            ax = axes[row, col]
            for policy in POLICY_LABELS:
                runs = traces.get((policy, plant))
                if not runs:
                    continue
                n = max(len(r["t"]) for r in runs)
                values = np.full((len(runs), n), np.nan)
                for i, r in enumerate(runs):
                    values[i, : len(r[key])] = r[key]
                t = np.arange(1, n + 1) * (runs[0]["t"][0])
                values = np.maximum(values, 1e-9)  # log scale; the box's position error is 0
                median = np.nanmedian(values, axis=0)
                q1, q3 = np.nanpercentile(values, [25, 75], axis=0)
                ax.plot(t, median, color=COLORS[policy], label=POLICY_LABELS[policy])
                ax.fill_between(t, q1, q3, color=COLORS[policy], alpha=0.2)
            ax.set_yscale("log")
            ax.set_xlabel("time (s)")
            ax.set_ylabel(label)
            ax.grid(True, which="both", alpha=0.3)
            if row == 0:
                ax.set_title(f"{env_id}, {plant} plant")
                ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_trajectory(env_id: str, traces: dict, path: Path) -> None:
    """North-east path and altitude of each policy on the first episode of the nominal plant."""
    plt = pyplot()
    fig, (top, side) = plt.subplots(1, 2, figsize=(12, 5))
    first = None
    for policy in POLICY_LABELS:
        runs = traces.get((policy, "nominal"))
        if not runs:
            continue
        r = runs[0]
        first = first or r
        top.plot(r["p"][:, 1], r["p"][:, 0], color=COLORS[policy], label=POLICY_LABELS[policy])
        side.plot(r["t"], -r["p"][:, 2], color=COLORS[policy], label=POLICY_LABELS[policy])
    if first is not None:
        top.plot(first["p_target"][:, 1], first["p_target"][:, 0], "k--", label="target")
        side.plot(first["t"], -first["p_target"][:, 2], "k--", label="target")
        top.plot(first["p"][0, 1], first["p"][0, 0], "ko", label="start")
        top.plot(
            first["p_target"][-1, 1], first["p_target"][-1, 0], "k*", ms=12, label="target, end"
        )
    top.set_xlabel("east y (m)")
    top.set_ylabel("north x (m)")
    top.set_aspect("equal", adjustable="datalim")
    top.set_title(f"{env_id}: path from above (nominal plant, first seed)")
    side.set_xlabel("time (s)")
    side.set_ylabel("height −z (m)")
    for ax in (top, side):
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_bars(env_id: str, rows: list[dict[str, Any]], plants: Sequence[str], path: Path) -> None:
    """Final position error (mean over the episodes, log scale) and success rate, grouped by
    plant, one bar per policy."""
    plt = pyplot()
    policies = [p for p in POLICY_LABELS if any(r["policy"] == p for r in rows)]
    key, ylabel = "final_position_error_m", "final position error (m)"
    if all(r[key] == 0.0 for r in rows):  # a task of attitude only (the parallelepiped)
        key, ylabel = "final_attitude_error_rad", "final attitude error (rad)"
    fig, (err_ax, ok_ax) = plt.subplots(1, 2, figsize=(12, 4))
    width = 0.8 / len(policies)
    x = np.arange(len(plants))
    for i, policy in enumerate(policies):
        by_plant = {r["plant"]: r for r in rows if r["policy"] == policy}
        errors = [by_plant[p][key] if p in by_plant else np.nan for p in plants]
        success = [by_plant[p]["success_rate"] if p in by_plant else np.nan for p in plants]
        offset = (i - (len(policies) - 1) / 2) * width
        kwargs = {"width": width, "color": COLORS[policy], "label": POLICY_LABELS[policy]}
        err_ax.bar(x + offset, errors, **kwargs)
        ok_ax.bar(x + offset, success, **kwargs)
    for ax, label in ((err_ax, ylabel), (ok_ax, "success rate")):
        ax.set_xticks(x, plants)
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
    err_ax.set_yscale("log")
    ok_ax.set_ylim(0, 1)
    err_ax.set_title(env_id)
    ok_ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_learning_curves(
    title: str, curves: dict[str, Sequence[dict[str, Any]]], summary: dict[str, Any], path: Path
) -> None:
    """Success rate and return against env steps and against wall clock: each training run
    (`curves`: label -> its curve) thin, the mean over runs thick with a ± std band
    (`inertial_gym.learning.aggregate`)."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharey="row")
    for row, (key, label) in enumerate((("success", "success rate"), ("return", "return"))):
        column = "success" if key == "success" else "return_mean"
        for col, x_key in enumerate(("steps", "wall_s")):
            ax = axes[row, col]
            scale = 1e6 if x_key == "steps" else 60.0
            for name, curve in curves.items():
                x = [r[x_key] / scale for r in curve]
                y = [r[column] or 0.0 for r in curve]
                ax.plot(x, y, lw=0.8, alpha=0.5, label=name)
            if summary.get("steps"):
                x_mean = np.array(summary["steps"] if x_key == "steps" else summary["wall_s_mean"])
                mean, std = np.array(summary[f"{key}_mean"]), np.array(summary[f"{key}_std"])
                ax.plot(x_mean / scale, mean, color="k", lw=2, label="mean over seeds")
                ax.fill_between(x_mean / scale, mean - std, mean + std, color="k", alpha=0.15)
            ax.set_xlabel("env steps (millions)" if x_key == "steps" else "wall clock (min)")
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
            if row == 0 and col == 0:
                ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_algorithms(
    title: str,
    results: dict[str, dict[str, Any]],
    path: Path,
    colors: dict[str, str] | None = None,
) -> None:
    """Every algorithm's learning curve on one env (`results`: label -> one of
    `scripts/learning_curves.py`'s results): success rate and return against env steps and
    against wall clock (log scale), the mean over its training seeds with a ± std band, and the
    baseline's return on the final evaluation's episodes (dashed). `colors`: label -> colour,
    so that an algorithm keeps its colour from one env's figure to the next."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex="col", sharey="row")
    for index, (label, result) in enumerate(results.items()):
        color = (colors or {}).get(label, f"C{index}")
        seeds = len(result["runs"])
        name = f"{label}, {seeds} seed{'s' if seeds > 1 else ''}"
        summary = result["mean_over_seeds"]
        for row, key in enumerate(("success", "return")):
            mean, std = np.array(summary[f"{key}_mean"]), np.array(summary[f"{key}_std"])
            for col, x in enumerate(
                (np.array(summary["steps"]) / 1e6, np.array(summary["wall_s_mean"]) / 60.0)
            ):
                ax = axes[row, col]
                ax.plot(x, mean, color=color, lw=2, label=name)
                low, high = mean - std, mean + std
                if key == "success":
                    low, high = np.clip(low, 0, 1), np.clip(high, 0, 1)
                ax.fill_between(x, low, high, color=color, alpha=0.15)
    baseline = next(iter(results.values()))["evaluation"]["baseline"]["return_mean"]
    for col in range(2):
        axes[1, col].axhline(baseline, color="k", ls="--", lw=1, label="baseline")
        axes[0, col].axhline(0.9, color="0.5", ls=":", lw=1)
        axes[1, col].set_xlabel(("env steps (millions)", "wall clock (min, log scale)")[col])
        for row in range(2):
            axes[row, col].grid(True, alpha=0.3)
    axes[0, 1].set_xscale("log")  # runs of 1 and of 30 minutes on one axis
    low, high = axes[1, 1].get_xlim()
    ticks = [t for t in (0.25, 0.5, 1, 2, 5, 10, 20, 50, 100) if low <= t <= high]
    axes[1, 1].set_xticks(ticks, [f"{t:g}" for t in ticks])
    axes[1, 1].xaxis.set_minor_formatter(plt.NullFormatter())
    axes[0, 0].set_ylabel("success rate")
    axes[1, 0].set_ylabel("return")
    axes[0, 0].legend(fontsize=8)
    axes[1, 0].legend(fontsize=8, loc="lower right")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
