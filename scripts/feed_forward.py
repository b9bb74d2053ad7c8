"""The quadrotor's book law against `make_baseline(env, feed_forward=True)` (R_d's rates along the
target's motion fed to the orientator, see `QuadrotorBaseline`), alone and with `integral=True`:
the book scenario's errors (one episode, run on to 60 s for the floor) and the default scenario's
(seeds 1000-1009), printed and written to a markdown file.

    python scripts/feed_forward.py                # writes results/feed_forward.md
    python scripts/feed_forward.py --out -        # prints only

The book scenario runs in the single env, its first 20 s being the registered episode; the
default scenario's episodes run at once in the batched env (`run_episodes_batched`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import common  # first: it picks MUJOCO_GL and checks EGL
import gymnasium as gym
import numpy as np

from inertial_gym.controllers import make_baseline
from inertial_gym.controllers.base import BaselinePolicy, unpack_observation
from inertial_gym.evaluation import episode_end, markdown_table, run_episodes_batched
from inertial_gym.models import so3

ENV_ID = "inertial_gym/Quadrotor-v2"
POLICIES: dict[str, dict[str, Any]] = {
    "book": {},
    "feed_forward": {"feed_forward": True},
    "integral": {"integral": True},
    "feed_forward + integral": {"feed_forward": True, "integral": True},
}
EPISODE_S, RUN_S, FLOOR_FROM_S = 20.0, 60.0, 40.0
DEFAULT_OUT = Path(__file__).resolve().parents[1] / "results" / "feed_forward.md"
BOOK_NOTES = (
    "The book's law: the orientator lags its reference by alpha1/alpha0 = 0.5 s times R_d's "
    "rate, |p_d'''|/g ~ 7 mrad/s at 20 s; tilted that far off, the thrust errs by ~0.03 m/s², "
    "which the positioner (alpha0 = 1 s⁻²) balances a few cm behind the platform. Feeding the "
    "rates forward removes that forcing: the floor falls to the 40-60 s column's (the 15-20 s "
    "maximum is the 20 m start's transient, still decaying at the book's (s + 1)² rate). "
    "With a first-order jerk and no snap the rate fed forward lags by dt/2 and omega_d' is "
    "missing. The integral alone cannot remove the lag (it swings with the platform's jerk: no "
    "constant to integrate); with the feed-forward, its slower (s + 2/3)³ loop is still "
    "settling at 20 s and reaches the same floor."
)


class FirstOrderJerk:
    """`feed_forward=True` told that at most one past step is known: the jerk by the first-order
    difference (a_k - a_k-1)/dt and no snap (`target_jerk_snap`), to show what each adds."""

    def __init__(self, policy: BaselinePolicy) -> None:
        self.policy = policy

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        action, state = self.policy.predict(observation, state, episode_start, deterministic)
        state[..., -1] = np.minimum(state[..., -1], 1.0)
        return action, state


def orientator_error(policy: Any, obs: np.ndarray, state: Any) -> float:
    """|Log(R_d R^T)| (rad, §5.3 step 3): how far the attitude is from the R_d that `policy`
    (a `QuadrotorBaseline`, or one wrapped in `FirstOrderJerk`) asks for with this state."""
    policy = getattr(policy, "policy", policy)
    state = policy.initial_state((), state, None)
    n = policy.integral_size if policy.integral else 0
    integral = state[:n] if policy.integral else None
    memory = state[n:] if policy.memory_size() else None
    _, R_d, _, _ = policy.attitude_reference(obs, integral, memory)
    R = unpack_observation(obs).R
    return float(np.linalg.norm(so3.log(R_d @ R.T)))


def book_run(policy: Any) -> dict[str, float]:
    """One book-scenario run of RUN_S seconds (seed 0): the errors at EPISODE_S (the end of the
    registered episode), the largest position error over its last 5 s and after
    FLOOR_FROM_S, and whether it failed."""
    env = gym.make(ENV_ID, scenario="book", max_episode_steps=10**6)
    dt = env.unwrapped.dt
    obs, _ = env.reset(seed=0)
    state, pos, att, failed = None, [], [], False
    for step in range(round(RUN_S / dt)):
        action, state = policy.predict(obs, state, np.array([step == 0]))
        obs, _, terminated, _, info = env.step(action)
        pos.append(info["position_error"])
        att.append(info["attitude_error"])
        if episode_end(info, terminated, False):
            failed = True
            break
        if step == round(EPISODE_S / dt) - 1:
            lag = orientator_error(policy, obs, state)
    end = round(EPISODE_S / dt) - 1
    return {
        "position": pos[end],
        "last_5s": max(pos[end - round(5.0 / dt) + 1 : end + 1]),
        "floor": max(pos[round(FLOOR_FROM_S / dt) :]) if not failed else float("nan"),
        "attitude": att[end],
        "orientator": lag,
        "failed": failed,
    }


def metres(x: float) -> str:
    return f"{x * 1e3:.3g} mm" if x < 1.0 else f"{x:.3g} m"


def radians(x: float) -> str:
    return f"{x * 1e3:.3g} mrad"


def book_table(env: gym.Env) -> str:
    rows = []
    variants = [(name, make_baseline(env, **kw)) for name, kw in POLICIES.items()]
    variants.insert(2, ("feed_forward, first-order jerk, no snap", FirstOrderJerk(variants[1][1])))
    for name, policy in variants:
        r = book_run(policy)
        print(name, r)
        rows.append(
            [
                name,
                metres(r["position"]),
                metres(r["last_5s"]),
                metres(r["floor"]),
                radians(r["attitude"]),
                radians(r["orientator"]),
                "yes" if r["failed"] else "no",
            ]
        )
    headers = [
        "policy",
        "final position error",
        "max over 15-20 s",
        "max over 40-60 s",
        "final attitude error",
        "final orientator error",
        "failed",
    ]
    return markdown_table(headers, rows)


def default_table(env: gym.Env, seeds: list[int]) -> str:
    rows = []
    for name, kw in POLICIES.items():
        records = run_episodes_batched(ENV_ID, make_baseline(env, **kw), seeds)
        pos = np.array([r["final_position_error_m"] for r in records])
        att = np.array([r["final_attitude_error_rad"] for r in records])
        failed = sum(r["failed"] for r in records)
        print(name, pos.mean(), pos.max(), att.mean(), att.max(), failed)
        rows.append(
            [
                name,
                f"{metres(pos.mean())} ({metres(pos.max())})",
                f"{radians(att.mean())} ({radians(att.max())})",
                f"{failed}/{len(seeds)}",
            ]
        )
    headers = ["policy", "final position error", "final attitude error", "failed"]
    return markdown_table(headers, rows)


def main(argv: list[str] | None = None) -> None:
    parser = common.script_parser(__doc__)
    parser.add_argument(
        "--out",
        default=str(DEFAULT_OUT),
        help="markdown file, or - for none (default: %(default)s)",
    )
    args = parser.parse_args(argv)
    env = gym.make(ENV_ID)
    seeds = list(range(1000, 1010))
    text = "\n".join(
        [
            "# The quadrotor's baseline with R_d's rates fed forward",
            "",
            "`make_baseline(env)` (book: the orientator (5.3) with R_d' and R_d'' neglected) "
            "against `make_baseline(env, feed_forward=True)` (R_d's rates along the target's "
            "motion fed forward, the target's jerk and snap from backward differences of its "
            "acceleration; see `QuadrotorBaseline`), alone and with `integral=True`. "
            "Generated by `python scripts/feed_forward.py`.",
            "",
            f"## Book scenario (seed 0; the episode is {EPISODE_S:.0f} s, run on to "
            f"{RUN_S:.0f} s for the floor)",
            "",
            "The attitude error is the env's, from the level target: it holds the tilt that "
            "the platform's acceleration needs (~3.5 mrad at 20 s) whatever the law. The "
            "orientator's error is |Log(R_d R^T)| (§5.3 step 3) from the R_d that the law asks "
            "for: the attitude loop's lag behind its reference. The row with a first-order jerk "
            "and no snap is feed_forward told that at most one past step is known.",
            "",
            book_table(env),
            "",
            BOOK_NOTES,
            "",
            f"## Default scenario (still targets, seeds {seeds[0]}-{seeds[-1]}, full episodes)",
            "",
            "Mean (max) over the episodes. On a still target every rate fed forward is zero: "
            "feed_forward's actions are the book's law's, bit for bit "
            "(tests/test_feed_forward.py).",
            "",
            default_table(env, seeds),
            "",
        ]
    )
    print(text)
    if args.out != "-":
        Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
