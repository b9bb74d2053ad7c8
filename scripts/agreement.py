#!/usr/bin/env python
"""Print how closely MuJoCo follows the book's equations for a vehicle (see models/agreement.py).

    python scripts/agreement.py [--vehicle quadrotor] [--seconds 10] [--seed 0] [--hold 0.02]

Tables (markdown, aligned):
  (a) MuJoCo at the model's own timestep and integrator vs an accurate solution of (4.2), with
      random controls held for --hold seconds;
  (b) convergence: errors vs MuJoCo timestep for RK4, Euler, implicitfast, implicit, with the
      observed orders log2(err(dt)/err(dt/2));
  (c) the actuator wrench MuJoCo applies vs the book's (mixing matrix for the quadrotor);
  (d) drift from the hover keyframe;
  (e) dead reckoning: (3.3) integrated with the §3.3 schemes from MuJoCo's gyro/accelerometer.
Progress goes to stderr; about 5 s for the defaults.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

import numpy as np

from inertial_gym.models import agreement as ag
from inertial_gym.models import so3

CONVERGENCE_DT = (0.02, 0.01, 0.005, 0.0025)
DEAD_RECKONING_DT = (0.01, 0.005, 0.0025)
N_WRENCH_SAMPLES = 200


def table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A markdown table with columns padded to a common width (numbers right-aligned)."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(headers)]

    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(c.rjust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    sep = "|" + "|".join("-" * (w + 1) + ":" for w in widths) + "|"
    return "\n".join([line(headers), sep, *(line(r) for r in rows)])


def e(x: float | None) -> str:
    return "" if x is None else f"{x:.3e}"


def order(x: float | None) -> str:
    return "" if x is None else f"{x:.2f}"


class Progress:
    """Numbered stage messages with elapsed time, on stderr."""

    def __init__(self, n: int) -> None:
        self.n, self.k, self.t0 = n, 0, time.perf_counter()

    def __call__(self, what: str) -> None:
        self.k += 1
        dt = time.perf_counter() - self.t0
        print(f"[{self.k}/{self.n}] {what} ... ({dt:.1f} s)", file=sys.stderr, flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--vehicle", default="quadrotor", choices=sorted(ag.CASES))
    parser.add_argument("--seconds", type=float, default=10.0, help="length of the runs (s)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random controls")
    parser.add_argument("--hold", type=float, default=0.02, help="control hold time (s)")
    args = parser.parse_args(argv)

    progress = Progress(6)
    case = ag.CASES[args.vehicle]()
    rng = np.random.default_rng(args.seed)
    n_holds = round(args.seconds / args.hold)
    ctrls = case.sample_controls(rng, n_holds)
    seconds = n_holds * args.hold
    model = case.model
    dt0 = float(model.opt.timestep)
    integ0 = next(k for k, v in ag.INTEGRATORS.items() if v == model.opt.integrator)

    progress("reference solution of (4.2) (DOP853, rtol 1e-12, per hold)")
    ref = ag.simulate_book(case.start, case.wrench_fn, ctrls, args.hold, case.params)

    print(f"# MuJoCo vs the book: {case.name}, {seconds:g} s, seed {args.seed}")
    print(
        f"\nRandom controls held {args.hold:g} s; start at p = {np.round(case.start.p, 3)} m "
        f"(book frame, z down), contacts disabled. Reference: lowest altitude "
        f"{-ref.p[:, 2].max():.1f} m, max |ω_r| {np.linalg.norm(ref.omega_r, axis=-1).max():.2f} "
        "rad/s."
    )

    progress(f"(a) MuJoCo {integ0} at dt = {dt0:g} s")
    traj = ag.simulate_mujoco(model, case.start, ctrls, args.hold, integ0, dt0, case.body)
    err = ag.trajectory_errors(traj, ref)
    print(f"\n## (a) MuJoCo ({integ0}, dt = {dt0:g} s) vs the book over {seconds:g} s\n")
    print(
        "Max over the hold boundaries; scale = the reference's largest excursion from its start; "
        "velocity in the world frame (ṗ = R v_r).\n"
    )
    print(
        table(
            ["quantity", "max error", "scale", "relative"],
            [
                ["position (m)", e(err.position), e(err.position_scale), e(err.rel_position)],
                ["attitude (rad)", e(err.attitude), e(err.attitude_scale), e(err.rel_attitude)],
                ["velocity (m/s)", e(err.velocity), e(err.velocity_scale), e(err.rel_velocity)],
                [
                    "ang. velocity (rad/s)",
                    e(err.angular_velocity),
                    e(err.angular_velocity_scale),
                    e(err.rel_angular_velocity),
                ],
            ],
        )
    )

    progress("(b) convergence table")
    rows = ag.convergence_table(
        model, case.start, ctrls, args.hold, ref, CONVERGENCE_DT,
        ("RK4", "Euler", "implicitfast", "implicit"), case.body,
    )  # fmt: skip
    print("\n## (b) Convergence: errors vs MuJoCo timestep\n")
    print("order = log2(err(2 dt)/err(dt)), from the row above.\n")
    print(
        table(
            [
                "integrator",
                "dt (s)",
                "pos (m)",
                "att (rad)",
                "vel (m/s)",
                "rel pos",
                "order pos",
                "order att",
            ],
            [
                [
                    r.integrator,
                    f"{r.timestep:g}",
                    e(r.errors.position),
                    e(r.errors.attitude),
                    e(r.errors.velocity),
                    e(r.errors.rel_position),
                    order(r.order_position),
                    order(r.order_attitude),
                ]
                for r in rows
            ],
        )
    )

    progress("(c) actuator wrench")
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    wrench_ctrl = rng.uniform(lo, hi, size=(N_WRENCH_SAMPLES, model.nu))
    attitudes = so3.exp(rng.uniform(-np.pi, np.pi, size=(N_WRENCH_SAMPLES, 3)))
    check = ag.actuator_wrench_check(model, wrench_ctrl, case.wrench_fn, attitudes, case.body)
    print("\n## (c) Actuator wrench: MuJoCo's qfrc_actuator vs the book (body frame)\n")
    print(
        f"{N_WRENCH_SAMPLES} random controls uniform in ctrlrange (rotor speeds 0..ω_max for the "
        "quadrotor), random attitudes.\n"
    )
    print(
        table(
            ["samples", "max abs error (N, N m)", "max abs wrench (N, N m)", "relative"],
            [
                [
                    str(N_WRENCH_SAMPLES),
                    e(check.max_abs_error),
                    e(check.max_abs_error / check.max_rel_error),
                    e(check.max_rel_error),
                ]
            ],
        )
    )

    print(f"\n## (d) Hover keyframe drift ({dt0:g} s, {integ0}, model as is)\n")
    if case.hover_key is None:
        print("(no hover keyframe)")
    else:
        progress("(d) hover drift")
        drift = ag.hover_drift(model, seconds, case.hover_key, case.body)
        print(
            table(
                ["seconds", "position (m)", "attitude (rad)", "speed (m/s)"],
                [[f"{seconds:g}", e(drift.position), e(drift.attitude), e(drift.speed)]],
            )
        )

    progress("(e) dead reckoning")
    dr = ag.dead_reckoning(
        model, case.start, ctrls, args.hold, case.params.g_world, DEAD_RECKONING_DT,
        site=case.imu_site, gyro=case.gyro, accelerometer=case.accelerometer, body=case.body,
    )  # fmt: skip
    print(
        f"\n## (e) Dead reckoning from MuJoCo's IMU vs MuJoCo's trajectory, after {seconds:g} s\n"
    )
    print(
        "Inputs sampled once per MuJoCo step (at its start, where mj_step evaluates the sensors). "
        "'mid' inputs: diagnostic, the midpoint stage uses the sample at t + dt/2 (MuJoCo run at "
        "dt/2).\n"
    )
    print(
        table(
            [
                "scheme",
                "inputs",
                "dt (s)",
                "pos (m)",
                "att (rad)",
                "vel (m/s)",
                "order pos",
                "order att",
            ],
            [
                [
                    r.scheme,
                    "mid" if r.input_timing == "midpoint" else "start",
                    f"{r.timestep:g}",
                    e(r.final_position),
                    e(r.final_attitude),
                    e(r.final_velocity),
                    order(r.order_position),
                    order(r.order_attitude),
                ]
                for r in dr
            ],
        )
    )
    print(f"\n({time.perf_counter() - progress.t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
