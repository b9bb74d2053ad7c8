#!/usr/bin/env python
"""Print how closely MuJoCo follows the book's equations for a vehicle (see models/verification/).

    python scripts/agreement.py [--vehicle quadrotor] [--seconds 10] [--seed 0] [--hold 0.02]

--vehicle: a vehicle with an agreement case (`VehicleSpec.agreement`: quadrotor, hexarotor,
helicopter, parallelepiped), torpedo, rolling_disk, or all (every vehicle in turn). --seconds and
--hold default to each vehicle's own (10 s and 0.02 s for the case vehicles, 12 s and 0.5 s for
the torpedo, 10 s for the disk).

Tables for the case vehicles (markdown, aligned):
  (a) MuJoCo at the model's own timestep and integrator vs an accurate solution of (4.2), with
      random controls held for --hold seconds;
  (b) convergence: errors vs MuJoCo timestep for RK4, Euler, implicitfast, implicit, with the
      observed orders log2(err(dt)/err(dt/2));
  (c) the actuator wrench MuJoCo applies vs the book's (mixing matrix for the quadrotor);
  (d) drift from the hover keyframe;
  (e) dead reckoning: (3.3) integrated with the §3.3 schemes from MuJoCo's gyro/accelerometer.

Torpedo (ex. 23, models/torpedo.py; state-dependent hull and fin forces), random inputs held
--hold seconds: (a) MuJoCo vs (4.2) with the same force laws; (b) MuJoCo vs the course's model
(23.2); (c) side slip on the random inputs and in the book's left turn (fig. 5.6); (d) neutral
buoyancy drift.

Rolling disk (ex. 20, models/rolling_disk.py; rolling contact vs the Lagrangian (20.5)):
(a) ex. 20.6 MuJoCo vs (20.5); (b) contact-point speed; (c) the steady circle of 20.7 kept by both
models; (d) actuators vs (20.5)'s generalised forces.

Progress goes to stderr; about 3 s per case vehicle, 7 s (torpedo) and 4 s (disk) for the
defaults, 25 s for all.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

import numpy as np
from tqdm import tqdm

from inertial_gym.envs import VEHICLES
from inertial_gym.models import rolling_disk as rd
from inertial_gym.models import so3
from inertial_gym.models import torpedo as tp
from inertial_gym.models import verification as ag
from inertial_gym.models.verification import rolling_disk as disk_check
from inertial_gym.models.verification import torpedo as torpedo_check

CONVERGENCE_DT = (0.02, 0.01, 0.005, 0.0025)
DEAD_RECKONING_DT = (0.01, 0.005, 0.0025)
N_WRENCH_SAMPLES = 200
TORPEDO, DISK = "torpedo", "rolling_disk"
CASES = {spec.name: spec.agreement for spec in VEHICLES.values() if spec.agreement is not None}
NAMES = (*CASES, TORPEDO, DISK)
TURN_SECONDS, TURN_SETTLE_S = 30.0, 5.0
DISK_EVERY = 10  # disk samples every 10 MuJoCo steps (10 ms)


def table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A markdown table with columns padded to a common width (numbers right-aligned)."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(headers)]

    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(c.rjust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    sep = "|" + "|".join("-" * (w + 1) + ":" for w in widths) + "|"
    return "\n".join([line(headers), sep, *(line(r) for r in rows)])


def errors_table(err: ag.TrajectoryErrors) -> str:
    """The max error, scale and relative error of each quantity of a `TrajectoryErrors`."""
    rows = [
        ("position (m)", err.position, err.position_scale, err.rel_position),
        ("attitude (rad)", err.attitude, err.attitude_scale, err.rel_attitude),
        ("velocity (m/s)", err.velocity, err.velocity_scale, err.rel_velocity),
        ("ang. velocity (rad/s)", err.angular_velocity, err.angular_velocity_scale,
         err.rel_angular_velocity),
    ]  # fmt: skip
    return table(["quantity", "max error", "scale", "relative"],
                 [[name, *(e(x) for x in values)] for name, *values in rows])  # fmt: skip


def e(x: float | None) -> str:
    return "" if x is None else f"{x:.3e}"


def order(x: float | None) -> str:
    return "" if x is None else f"{x:.2f}"


class Progress:
    """A tqdm bar on stderr over a vehicle's `n` stages: `progress(what)` starts the next one."""

    def __init__(self, n: int) -> None:
        self.t0 = time.perf_counter()
        self._bar = tqdm(total=n, file=sys.stderr, unit="stage", leave=False)
        self._started = False

    def __call__(self, what: str) -> None:
        if self._started:
            self._bar.update()
        self._started = True
        self._bar.set_description(what)

    def close(self) -> None:
        self._bar.update(self._bar.total - self._bar.n)
        self._bar.close()


def pct(x: float) -> str:
    return f"{100.0 * x:.2f} %"


def print_case(name: str, seconds: float, seed: int, hold: float) -> None:
    """The tables (a)-(e) of a vehicle with an agreement case (`VehicleSpec.agreement`)."""
    progress = Progress(6)
    case = CASES[name]()
    rng = np.random.default_rng(seed)
    n_holds = round(seconds / hold)
    ctrls = case.sample_controls(rng, n_holds)
    seconds = n_holds * hold
    model = case.model
    dt0 = float(model.opt.timestep)
    integ0 = next(k for k, v in ag.INTEGRATORS.items() if v == model.opt.integrator)

    progress("reference solution of (4.2) (DOP853, rtol 1e-12, per hold)")
    ref = ag.simulate_book(case.start, case.wrench_fn, ctrls, hold, case.params)

    print(f"# MuJoCo vs the book: {case.name}, {seconds:g} s, seed {seed}")
    print(
        f"\nRandom controls held {hold:g} s; start at p = {np.round(case.start.p, 3)} m "
        f"(book frame, z down), contacts disabled. Reference: lowest altitude "
        f"{-ref.p[:, 2].max():.1f} m, max |ω_r| {np.linalg.norm(ref.omega_r, axis=-1).max():.2f} "
        "rad/s."
    )

    progress(f"(a) MuJoCo {integ0} at dt = {dt0:g} s")
    traj = ag.simulate_mujoco(model, case.start, ctrls, hold, integ0, dt0, case.body)
    err = ag.trajectory_errors(traj, ref)
    print(f"\n## (a) MuJoCo ({integ0}, dt = {dt0:g} s) vs the book over {seconds:g} s\n")
    print(
        "Max over the hold boundaries; scale = the reference's largest excursion from its start; "
        "velocity in the world frame (ṗ = R v_r).\n"
    )
    print(errors_table(err))

    progress("(b) convergence table")
    rows = ag.convergence_table(
        model, case.start, ctrls, hold, ref, CONVERGENCE_DT,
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
        model, case.start, ctrls, hold, case.params.g_world, DEAD_RECKONING_DT,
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
    progress.close()
    print(f"\n({time.perf_counter() - progress.t0:.1f} s)")


def print_torpedo(seconds: float, seed: int, hold: float) -> None:
    """The torpedo's tables: MuJoCo vs (4.2) with the same forces and vs (23.2), side slip,
    neutral buoyancy (models/torpedo.py)."""
    progress = Progress(5)
    params = tp.TorpedoParams()
    n_holds = max(1, round(seconds / hold))
    seconds = n_holds * hold
    inputs = torpedo_check.random_inputs(np.random.default_rng(seed), n_holds, params)
    start = torpedo_check.AGREEMENT_START

    progress(f"MuJoCo, {n_holds} random inputs held {hold:g} s")
    run = torpedo_check.simulate_mujoco(inputs, hold, params, start)
    print(f"# MuJoCo vs the book: torpedo (ex. 23), {seconds:g} s, seed {seed}")
    print(
        f"\nRandom inputs held {hold:g} s: u0 uniform in [0.5, 1.5], fins uniform in "
        f"±{params.fin_max_rad:g} rad; start level {start.p[2]:g} m deep at "
        f"{start.v_r[0]:g} m/s (book frame, z down), contacts off. MuJoCo: RK4 at "
        f"{run.timestep:g} s, hull and fin forces refreshed every step (held over it). "
        f"Max |ω_r| {np.linalg.norm(run.states.omega_r, axis=-1).max():.2f} rad/s."
    )

    progress("(a) reference: (4.2) with the same force laws, RK4 at 1 ms")
    err = torpedo_check.rigid_body_errors(run, inputs, hold, params, start, dt=1e-3)
    print(f"\n## (a) MuJoCo vs (4.2) with the same force laws over {seconds:g} s\n")
    print(
        "Reference: `rigid_wrench` (thrust, fin lifts, hull drag and lateral damping, −D·ω_r, "
        "buoyancy) in (4.2), RK4 at 1 ms. Max over the hold ends; scale = the reference's "
        "excursion from its first sample. First order: MuJoCo holds the state-dependent forces "
        "over each step.\n"
    )
    print(errors_table(err))

    progress("(b) the course's model (23.2)")
    ce = torpedo_check.course_errors(run, inputs, hold, params, start)
    print(f"\n## (b) MuJoCo vs the course's model (23.2) over {seconds:g} s\n")
    print(
        f"(23.2) by RK4 at {run.timestep:g} s, same inputs; max over every step. Scales: the "
        "length of (23.2)'s path; the heading lag bound τ·max‖ω_r − ω_r(0)‖ "
        f"(τ = {params.turn_time_constant_s:g} s); (23.2)'s top speed.\n"
    )
    print(
        table(
            ["quantity", "max error", "scale", "relative"],
            [
                ["position (m)", e(ce.position), e(ce.path), e(ce.rel_position)],
                [
                    "attitude (rad)",
                    e(ce.attitude),
                    e(ce.lag_bound),
                    e(ce.attitude / ce.lag_bound),
                ],
                ["speed v_x (m/s)", e(ce.speed), e(ce.top_speed), e(ce.speed / ce.top_speed)],
            ],
        )
    )

    progress(f"(c) side slip; the book's turn, {TURN_SECONDS:g} s")
    v_turn, r_turn = torpedo_check.BOOK_TURN
    turn = torpedo_check.simulate_turn(v_turn, r_turn, TURN_SECONDS, params)
    late = turn.t >= TURN_SETTLE_S
    u = torpedo_check.turn_inputs(v_turn, r_turn, params)
    print("\n## (c) Side slip: lateral / forward speed ‖(v_y, v_z)‖ / v_x\n")
    print(
        f"Book's turn (fig. 5.6): the inputs for which (23.2) turns at {v_turn:g} m/s and "
        f"{r_turn:g} rad/s, u = {np.round(u, 4)}, held open loop from level at {v_turn:g} m/s; "
        f"statistics for t ≥ {TURN_SETTLE_S:g} s. MuJoCo's turn there: speed "
        f"{turn.states.v_r[late, 0].mean():.4f} m/s, yaw rate "
        f"{turn.states.omega_r[late, 2].mean():.4f} rad/s.\n"
    )
    print(
        table(
            ["inputs", "seconds", "mean", "max"],
            [
                ["random", f"{seconds:g}", pct(np.mean(run.side_slip)), pct(np.max(run.side_slip))],
                [
                    "book's turn",
                    f"{TURN_SECONDS - TURN_SETTLE_S:g}",
                    pct(np.mean(turn.side_slip[late])),
                    pct(np.max(turn.side_slip[late])),
                ],
            ],
        )
    )

    progress("(d) neutral buoyancy")
    drift = torpedo_check.neutral_buoyancy_drift(seconds, params)
    print(f"\n## (d) Neutral buoyancy: drift from the 'rest' keyframe over {seconds:g} s\n")
    print(
        table(
            ["seconds", "position (m)", "attitude (rad)", "speed (m/s)"],
            [[f"{seconds:g}", e(drift.position), e(drift.attitude), e(drift.speed)]],
        )
    )
    progress.close()
    print(f"\n({time.perf_counter() - progress.t0:.1f} s)")


def print_rolling_disk(seconds: float) -> None:
    """The rolling disk's tables: ex. 20.6 and 20.7 in MuJoCo and (20.5), contact point,
    actuators (models/rolling_disk.py)."""
    progress = Progress(3)
    params = rd.RollingDiskParams()
    dt = params.timestep
    x0 = disk_check.START_20_6

    progress(f"(a) ex. 20.6, {seconds:g} s: MuJoCo and (20.5)")
    run = disk_check.simulate_mujoco(x0, seconds, every=DISK_EVERY, params=params)
    book = disk_check.simulate_book(x0, seconds, dt=dt, every=DISK_EVERY, params=params)
    path = float(np.sum(np.linalg.norm(np.diff(book[:, :2], axis=0), axis=1)))
    dp = np.linalg.norm(run.states[:, :2] - book[:, :2], axis=1)
    da = disk_check.angle_differences(run.states, book)
    dr = np.abs(run.states[:, 5:] - book[:, 5:])
    print(f"# MuJoCo vs the book: rolling disk (ex. 20), {seconds:g} s")
    print(
        f"\nEx. 20.6: x0 = (c1, c2, φ, θ, ψ, φ', θ', ψ') = {x0.tolist()}; MuJoCo: RK4 at {dt:g} s, "
        f"soft rolling contact (friction {params.friction:g}); (20.5): RK4 at {dt:g} s. "
        f"Samples every {DISK_EVERY * dt:g} s; (20.5)'s centre travels {path:.2f} m."
    )
    print(f"\n## (a) Ex. 20.6: MuJoCo vs (20.5) over {seconds:g} s\n")
    rows = [["centre c (m)", e(dp[-1]), e(dp.max())]]
    for k, name in enumerate(("φ", "θ", "ψ")):
        rows.append([f"{name} (rad)", e(da[-1, k]), e(da[:, k].max())])
    for k, name in enumerate(("φ'", "θ'", "ψ'")):
        rows.append([f"{name} (rad/s)", e(dr[-1, k]), e(dr[:, k].max())])
    print(table(["quantity", "final", "max over the run"], rows))

    print("\n## (b) Contact point: speed of the disk's material point at the contact (MuJoCo)\n")
    print("0 for rolling without sliding; for scale, the speed of the centre (20.3).\n")
    rolling = np.linalg.norm(rd.state_derivative(book, np.zeros(2), params)[:, :2], axis=1)
    print(
        table(
            ["samples", "max (m/s)", "mean (m/s)", "centre speed (m/s)", "min contacts"],
            [
                [
                    str(len(run.t)),
                    e(np.nanmax(run.contact_speed)),
                    e(np.nanmean(run.contact_speed)),
                    f"{rolling.min():.3f}-{rolling.max():.3f}",
                    str(int(run.contacts.min())),
                ]
            ],
        )
    )

    progress(f"(c) the steady circle of 20.7, {seconds:g} s: MuJoCo and (20.5)")
    circle = disk_check.circle_20_7(params)
    c0 = circle.state(0.0, params)
    rho = float(np.hypot(*(c0[:2] - circle.centre)))
    c_mj = disk_check.simulate_mujoco(c0, seconds, every=DISK_EVERY, params=params)
    c_book = disk_check.simulate_book(c0, seconds, dt=dt, every=DISK_EVERY, params=params)
    print(f"\n## (c) The steady circle of 20.7 over {seconds:g} s, kept by both models\n")
    print(
        f"θ = {circle.theta:g} rad, φ' = {circle.phi_dot:g} rad/s, ψ' = {circle.psi_dot:.4f} "
        f"rad/s from (20.7); the centre circles {circle.centre} m at radius {rho:.4f} m. "
        "Errors against the closed form, max over the run (position: along and across the "
        "circle).\n"
    )
    rows = []
    for label, states, t in (("(20.5)", c_book, c_mj.t), ("MuJoCo", c_mj.states, c_mj.t)):
        ce = disk_check.circle_errors(states, t, circle, params)
        rows.append([label, e(ce.radius.max()), e(ce.lean.max()), e(ce.position.max())])
    print(table(["model", "radius (m)", "lean θ (rad)", "position (m)"], rows))

    progress("(d) actuators, 1 s")
    check = disk_check.actuator_check(1.0, params=params)
    mj = check.mujoco.states[-1]
    u = disk_check.ACTUATOR_TORQUES
    print("\n## (d) Actuators vs (20.5)'s generalised forces J^T τ, after 1 s\n")
    print(
        f"Constant (τ_drive, τ_steer) = {u.tolist()} N m from "
        f"x0 = {disk_check.ACTUATOR_START.tolist()}. "
        "Effect: how far the torques move (20.5)'s rates from the free rolling.\n"
    )
    print(
        table(
            ["rates (rad/s)", "centre (m)", "effect on the rates (rad/s)"],
            [
                [
                    e(np.max(np.abs(mj[5:] - check.book[5:]))),
                    e(np.linalg.norm(mj[:2] - check.book[:2])),
                    e(np.linalg.norm(check.book[5:] - check.free[5:])),
                ]
            ],
        )
    )
    progress.close()
    print(f"\n({time.perf_counter() - progress.t0:.1f} s)")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--vehicle", default="quadrotor", choices=sorted(CASES) + [DISK, TORPEDO, "all"]
    )
    parser.add_argument(
        "--seconds", type=float, default=None, help="length of the runs (s; default per vehicle)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the random controls")
    parser.add_argument(
        "--hold", type=float, default=None, help="control hold time (s; default per vehicle)"
    )
    args = parser.parse_args(argv)

    names = NAMES if args.vehicle == "all" else (args.vehicle,)
    for i, name in enumerate(names):
        if i:
            print("\n")
        if len(names) > 1:
            print(f"[{name}]", file=sys.stderr, flush=True)
        if name == TORPEDO:
            seconds = args.seconds if args.seconds is not None else torpedo_check.AGREEMENT_SECONDS
            print_torpedo(seconds, args.seed, args.hold or torpedo_check.AGREEMENT_HOLD_S)
        elif name == DISK:
            print_rolling_disk(args.seconds if args.seconds is not None else 10.0)
        else:
            seconds = args.seconds if args.seconds is not None else 10.0
            print_case(name, seconds, args.seed, args.hold or 0.02)
    return 0


if __name__ == "__main__":
    sys.exit(main())
