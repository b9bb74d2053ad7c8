"""The parts of the envs' class docstrings that every env shares, written once.

An env's docstring names a shared part with a marker line, ``{{observation_space}}`` say, and
`expand` (run by `InertialEnv.__init_subclass__`) replaces it with the text below, filled with
the env's own values (its defaults, time limit, mismatch keys) and wrapped at the marker's
indentation; Episode End, Arguments, Model mismatch and Version History follow the env's own
sections (Description to Starting State) without a marker. So `help(QuadrotorEnv)` reads as one
document, and a change to the reward or the observation is written in one place.
"""

from __future__ import annotations

import inspect
import re
import textwrap
from typing import Any

from inertial_gym.controllers.base import OBSERVATION_DIMS
from inertial_gym.envs.tracking import ERROR_SCALE

WIDTH = 100
"""The line length the expanded text is wrapped to, indentation included."""

OBSERVATION_TABLE = f"""\
| Num   | Observation                                        | Unit   |
|-------|----------------------------------------------------|--------|
| 0-2   | position error in the body frame Rᵀ(p_d − p)       | m      |
| 3-11  | attitude R, row-major                              | -      |
| 12-14 | velocity in the body frame v_r                     | m/s    |
| 15-17 | angular velocity in the body frame ω_r             | rad/s  |
| 18-20 | target velocity in the body frame Rᵀṗ_d            | m/s    |
| 21-23 | target acceleration in the body frame Rᵀp̈_d        | m/s²   |
| 24-26 | attitude error Rᵀ·Log(R_d Rᵀ) (§5.3, step 3)       | rad    |
| 27-29 | target angular velocity R_dᵀω_d                    | rad/s  |
| 30-32 | target angular acceleration R_dᵀω̇_d               | rad/s² |
| 33-35 | position error scaled, e/(‖e‖ + {ERROR_SCALE}) of 0-2 (v2)   | -      |
| 36-38 | attitude error scaled, e/(‖e‖ + {ERROR_SCALE}) of 24-26 (v2) | -      |"""

REWARD_TERMS = {
    "alive": "alive [{}]",
    "position": "− position [{}]·e_p",
    "attitude": "− attitude [{}]·e_a",
    "position_precision": "+ position_precision [{}]·precision(e_p)",
    "attitude_precision": "+ attitude_precision [{}]·precision(e_a)",
    "success": "+ success [{}]·[success]",
    "rate": "− rate [{}]·‖ω_r‖²",
    "action": "− action [{}]·‖a − a_trim‖²",
}
"""The reward's terms in `tracking`'s order; `precision_scale` σ and `broad_scale` σ_b enter
precision(e)."""


def _literal(value: Any) -> str:
    """A default as Python code, strings in double quotes (as the docstrings write them)."""
    return f'"{value}"' if isinstance(value, str) else repr(value)


def _arguments(env: type, settings: dict[str, Any]) -> str:
    """The `gym.make` call with every keyword at its default: the vehicle's own first."""
    own = [
        f"{name}={_literal(parameter.default)}"
        for name, parameter in inspect.signature(env.__init__).parameters.items()
        if parameter.default is not inspect.Parameter.empty
        and not name.startswith("_")
        and name != "start_offset_m"  # its default is the class's, below
    ]
    if env.default_start_offset_m is not None:
        own.append(f"start_offset_m={env.default_start_offset_m!r}")
    flows = {"wind", "current"} - {env.medium}  # the flow keyword the vehicle does not take
    common = [
        f"{name}={_literal(v)}"
        for name, v in settings.items()
        if name != "scenario" and name not in flows
    ]
    call = ", ".join([f'"{env.env_id}"', f'scenario="{settings["scenario"]}"', *own, *common])
    return (
        f"`gym.make({call})`. `params` (`{env.params_class.__name__}`) changes the "
        "simulated "
        'plant only; the baseline keeps the nominal parameters. `camera_name="track"` follows '
        "the vehicle; None gives MuJoCo's free camera."
    )


def _tail(env: type, settings: dict[str, Any]) -> str:
    """The sections after Starting State: Episode End, Arguments, Model mismatch, Version
    History (with the vehicle's `episode_end_doc` and `arguments_doc` after the shared text)."""
    steps = env.max_episode_steps
    limit = f"the registration's time limit, {steps} steps of `frame_skip` MuJoCo steps"
    diverged = (
        '(`info["diverged"]`: MuJoCo reset a bad state, or a speed above '
        f"{env.max_speed:g}; the next reset is clean)"
    )
    if env.crash_doc is None:
        end = (
            "Nothing can crash and nothing moves the vehicle away, so episodes end by "
            f"{limit}, or on diverging physics {diverged}."
        )
    else:
        end = (
            f"Terminates when {env.crash_doc}, gets farther than `max_distance_m` "
            f'({settings["max_distance_m"]:g} m) from the target (`info["out_of_arena"]`) or '
            f"the physics diverges {diverged}. Truncated by {limit}."
        )
    info = (
        "`info` also reports `position_error` (m), `attitude_error` (rad, geodesic) and "
        "`is_success` (errors below `success_position_m` "
        f"({settings['success_position_m']:g} m) and `success_attitude_rad` "
        f"({settings['success_attitude_rad']:g} rad))."
    )
    meaning = {**env.mismatch_doc, "actuator_gain": env.actuator_gain_doc}
    keys = ", ".join(f"`{key}` ({meaning[key]})" for key in env.mismatch_keys)
    mismatch = (
        "`mismatch` perturbs the simulated plant while `params` and the baseline stay nominal: "
        'a dict of factors on the nominal values, each fixed (`{"mass": 1.2}`) or drawn '
        f'uniformly at every reset (`{{"mass": (0.8, 1.2)}}`). Keys: {keys}. The factors of '
        "the episode are in the reset info's `plant` and in `env.unwrapped.plant`."
    )
    versions = "\n".join(f"* {line}" for line in env.versions)
    if env.medium == "wind":
        flow = (
            '`wind={"speed": m/s or (low, high), "direction": rad or None, "gust": σ m/s, '
            '"gust_time": T s}`: a steady horizontal wind (towards `direction` from north; '
            "None: drawn at each reset) plus Ornstein–Uhlenbeck gusts on each axis, acting "
            f"through the drag ½ρC_DA‖w − v‖(w − v) with C_DA = {env.drag_area_m2:g} m² "
            "(the class's `drag_area_m2`; v is the vehicle's velocity, so a vehicle flying "
            "fast feels its own airspeed's drag), evaluated at the start of each env step. "
        )
    elif env.medium == "current":
        flow = (
            '`current={"speed": m/s or (low, high), "direction": rad or None, "gust": σ m/s, '
            '"gust_time": T s}`: a steady horizontal current plus Ornstein–Uhlenbeck gusts, the '
            "water's velocity in the hull model (the hull and fins see v − c). "
        )
    else:
        flow = "No wind or current applies to this vehicle. "
    perturbations = (
        "Every keyword is off by default; a number is held for every episode, a (low, high) "
        "range drawn at each reset, and the episode's draws are in the reset info's "
        "`perturbation` (`inertial_gym.envs.perturbations` has the formulas). "
        + flow
        + '`push={"force": N, "torque": N m, "rate": 1/s, "duration": s}`: random pushes at the '
        "centre of mass along uniform directions. `actuator_lag=τ` (s): a first-order lag of "
        "each action component, exact at every MuJoCo step, starting at the trim action. "
        "`action_delay=k`, `observation_delay=d` (env steps). `sensor_noise`, `sensor_bias`, "
        "`bias_walk`: {group: σ} for the groups position (m), attitude (rad), velocity (m/s) "
        "and rate (rad/s): white noise, a bias drawn per episode, a bias random walk (σ per "
        "√s) on the state the observation reads; the reward and the info read the true state. "
        "`imu=True`: the rate is MuJoCo's gyro and the accelerometer's specific force "
        "Rᵀ(p̈ − g) (3.3) is appended to the observation (3 more values), with the group "
        "acceleration (m/s²) for its noise: the inputs of the book's chapter-3 inertial unit."
    )
    return "\n\n".join(
        [
            "## Episode End\n" + " ".join(filter(None, [end, info, env.episode_end_doc])),
            "## Arguments\n"
            + " ".join(filter(None, [_arguments(env, settings), env.arguments_doc])),
            "## Model mismatch\n" + mismatch,
            "## Perturbations\n" + perturbations,
            "## Version History\n" + versions,
        ]
    )


def _sections(env: type, settings: dict[str, Any]) -> dict[str, str]:
    """The shared texts for `env`, with `settings` its constructor defaults."""
    weights = env.reward_defaults(env.first_revision + env.version)
    terms = [REWARD_TERMS[key].format(weights[key]) for key in REWARD_TERMS]
    scale, broad = weights["precision_scale"], weights["broad_scale"]
    return {
        "arguments": _arguments(env, settings),
        "frames": "All observations are in the book's frames: world x north, y east, z **down**; "
        "body x forward, y right, z down (MuJoCo's world is z up; `inertial_gym.models.frames` "
        "is the map).",
        "bad_actions": "Values outside [-1, 1] are clipped; NaN/inf, complex values or a wrong "
        "shape raise `ValueError`/`TypeError` and leave the state as it was.",
        "observation_space": f"`Box(-inf, inf, ({OBSERVATION_DIMS[-1]},), float64)`, the "
        "pose-tracking layout shared by every inertial_gym env "
        "(`inertial_gym.controllers.base.TrackingObservation`, then the scaled errors of "
        "`inertial_gym.envs.tracking.tracking`, which give a learner the centimetres that "
        "its input normalisation hides in the raw errors); R is the world ← body rotation. v0 "
        f"and v1 end at 32 (`Box(-inf, inf, ({OBSERVATION_DIMS[0]},), float64)`).\n\n"
        + OBSERVATION_TABLE,
        "reward": "Per step, with the `reward_weights` (the latest version's defaults in "
        "brackets), e_p = ‖p_d − p‖ (m) and e_a = ‖Log(R_d Rᵀ)‖ (rad): `"
        + " ".join(terms)
        + "`, where precision(e) = ½/(1 + (e/σ)²) + ½/(1 + (e/σ_b)²) with σ = precision_scale "
        f"[{scale}] and σ_b = broad_scale [{broad}], "
        "[success] is 1 while both errors are below the success thresholds, and a_trim is what "
        "the baseline commands on the target, moving with it (`inertial_gym.envs.tracking`). "
        "Every term but the penalties is positive, so crashing early is a bad bargain. v0's "
        "weights (`REWARD_WEIGHTS[0]`) are linear penalties only and count the effort from 0; "
        "v1's have σ_b = σ (one kernel). Every step's `info[\"reward_terms\"]` holds the "
        "signed terms by name, summing to the reward (0 on a diverged step).",
        "tail": _tail(env, settings),
    }


_MARKER = re.compile(r"^([ \t]*)\{\{(\w+)\}\}[ \t]*$", re.MULTILINE)


def expand(doc: str, env: type, settings: dict[str, Any]) -> str:
    """`doc` with each marker line ``{{name}}`` replaced by the shared text `name`, and the
    sections after Starting State (`_tail`) appended."""
    sections = _sections(env, settings)
    indent = re.match(r"\s*", doc.lstrip("\n")).group(0)
    doc = doc.rstrip() + f"\n\n{indent}{{{{tail}}}}\n{indent[:-4]}"

    def fill(match: re.Match) -> str:
        indent, name = match.groups()
        paragraphs = sections[name].split("\n\n")
        out = []
        for paragraph in paragraphs:
            heading = ""
            if paragraph.startswith("## "):  # a heading, then its paragraph
                heading, _, paragraph = paragraph.partition("\n")
                heading = indent + heading + "\n"
            if paragraph.startswith(("|", "* ")):  # tables and lists: as they are
                out.append(heading + textwrap.indent(paragraph, indent))
            else:
                out.append(
                    heading
                    + textwrap.fill(
                        paragraph,
                        WIDTH,
                        initial_indent=indent,
                        subsequent_indent=indent,
                        break_on_hyphens=False,
                    )
                )
        return "\n\n".join(out)

    return _MARKER.sub(fill, doc)
