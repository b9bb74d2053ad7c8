"""The checks of the envs' arguments and actions: a clear `ValueError`/`TypeError` naming the
argument and what it may be, before anything changes (the single and the batched env alike)."""

from __future__ import annotations

import math
import os
import sys
from typing import Any

import numpy as np

from inertial_gym.envs.tracking import DEFAULT_REWARD_WEIGHTS


def check_mismatch(
    mismatch: dict[str, float | tuple[float, float]] | None, keys: tuple[str, ...]
) -> dict[str, float | tuple[float, float]]:
    """Validate a `mismatch` argument: {key: factor} or {key: (low, high)}, factors > 0.

    A factor is held for every episode; a (low, high) range is drawn uniformly at each reset.
    Returns a copy with floats and float pairs.
    """
    if mismatch is None:
        return {}
    if not isinstance(mismatch, dict):
        raise TypeError(f"mismatch must be a dict of factors, got {type(mismatch).__name__}")
    unknown = set(mismatch) - set(keys)
    if unknown:
        raise ValueError(f"unknown mismatch keys {sorted(unknown)}; known: {list(keys)}")
    checked: dict[str, float | tuple[float, float]] = {}
    for key, value in mismatch.items():
        try:
            values = np.atleast_1d(np.asarray(value, dtype=float))
        except (TypeError, ValueError):
            values = np.array([np.nan])  # not numbers: the error below names the key
        if values.shape not in ((1,), (2,)) or not np.all(np.isfinite(values) & (values > 0)):
            raise ValueError(
                f"mismatch[{key!r}] must be a positive factor or a (low, high) range, got {value!r}"
            )
        if values.shape == (2,) and values[0] > values[1]:
            raise ValueError(f"mismatch[{key!r}] range must have low <= high, got {value!r}")
        checked[key] = float(values[0]) if values.shape == (1,) else (values[0], values[1])
    return checked


def check_number(name: str, value: Any, *, low: float = 0.0, inclusive: bool = False) -> float:
    """`value` as a float if it is a finite real number above `low` (or equal, `inclusive`);
    otherwise TypeError (not a real number) or ValueError naming the argument `name`."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    value = float(value)
    if not (math.isfinite(value) and (value >= low if inclusive else value > low)):
        bound = "" if low == -math.inf else f" >= {low}" if inclusive else f" > {low}"
        raise ValueError(f"{name} must be a finite number{bound}, got {value!r}")
    return value


def check_integer(name: str, value: Any, *, low: int = 1) -> int:
    """`value` as an int if it is an integer (not a bool) >= `low`; TypeError or ValueError
    naming the argument `name` otherwise."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__} {value!r}")
    if value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def check_params(params: Any, params_class: type) -> Any:
    """The vehicle's `params`: an instance of `params_class`, or None for the nominal ones."""
    if params is None:
        return params_class()
    if not isinstance(params, params_class):
        raise TypeError(
            f"params must be a {params_class.__name__} or None, got {type(params).__name__}"
        )
    return params


def check_reward_weights(
    weights: Any, defaults: dict[str, float] = DEFAULT_REWARD_WEIGHTS
) -> dict[str, float]:
    """`reward_weights` (None or {name: finite number}, names from `defaults`, the env version's
    weights) merged over `defaults`."""
    if weights is None:
        return dict(defaults)
    if not isinstance(weights, dict):
        raise TypeError(f"reward_weights must be a dict or None, got {type(weights).__name__}")
    unknown = set(weights) - set(defaults)
    if unknown:
        raise ValueError(
            f"unknown reward weights {sorted(unknown, key=str)}; known: {sorted(defaults)}"
        )
    checked = {
        key: check_number(f"reward_weights[{key!r}]", value, low=-math.inf)
        for key, value in weights.items()
    }
    for key in ("precision_scale", "broad_scale"):
        if checked.get(key, 1.0) <= 0.0:
            raise ValueError(f"reward_weights[{key!r}] must be > 0, got {checked[key]}")
    return {**defaults, **checked}


def check_actions(actions: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Actions as float64 clipped to [-1, 1], for one world (`shape` (nu,)) or n ((n, nu)).
    A wrong shape or a non-finite value is a ValueError, complex numbers, strings or objects a
    TypeError (no silent cast), naming the worlds at fault in a batch."""
    a = np.asarray(actions)
    if a.dtype.kind not in "biuf":
        raise TypeError(f"actions must hold real numbers, got dtype {a.dtype}")
    if a.shape != shape:
        raise ValueError(f"actions must have shape {shape}, got {a.shape}")
    if a.size <= 64:  # a few numbers (one world, a small batch): as Python floats (exact)
        values = a.ravel().tolist()
        if math.isfinite(sum(values)):  # one cheap test (inf - inf and NaN fail it too)
            clipped = [-1.0 if x < -1.0 else 1.0 if x > 1.0 else x for x in values]
            return np.array(clipped, dtype=np.float64).reshape(shape)
    a = a.astype(np.float64, copy=False)
    # a few numbers get here only when their sum above was not finite
    total = math.inf if a.size <= 64 else a.sum()
    if not math.isfinite(total) and not np.isfinite(a).all():
        if a.ndim == 1:
            raise ValueError(f"actions must be finite, got {a}")
        bad = np.flatnonzero(~np.isfinite(a).all(axis=-1)).tolist()
        raise ValueError(f"actions must be finite; not finite for worlds {bad[:10]}")
    return a.clip(-1.0, 1.0)  # a new array: the caller's is never changed


def check_display(render_mode: str | None) -> None:
    """A clear error instead of GLFW's abort when a window is asked for on a headless machine."""
    if render_mode != "human" or sys.platform != "linux":
        return
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise RuntimeError(
            "render_mode='human' opens a window but there is no display "
            "(DISPLAY is unset); use render_mode='rgb_array' for offscreen frames"
        )
