"""Derive the state equations of the rolling disk (ex. 20) with sympy, as the book does.

    python scripts/derive_rolling_disk.py      # rewrites models/rolling_disk_equations.py

Frames of ex. 20 (= MuJoCo's): world z **up** (the centre sits at c3 = r cos(theta) above the
contact, gravity potential +m g c3), body x along the axle, the disk in the body y-z plane, and
R = R_psi R_theta R_phi, the Euler form (2.1). Steps, each numbered as in ex. 20:

1. Lagrangian (20.1): L = m/2 |c'|^2 + 1/2 w_b^T I w_b - m g r cos(theta), thin disk
   I = m r^2 diag(1/2, 1/4, 1/4), w_b = vee(R^T R').
2. Euler-Lagrange (4.4) on q = (c1, c2, phi, theta, psi): Q(q, q', q'') = tau.
3. Rolling constraints (20.3): the material point of the rim at the contact does not move,
   c' = w ^ (c - p), p the contact point; written A(q) q' = 0.
4. d'Alembert (20.4): the reaction does no work on motions allowed by (20.3), tau = A^T lambda,
   plus the generalised forces Q_u = J^T tau_world of the actuators (drive torque about the axle,
   steer torque about the world's vertical), J the Jacobian of w_world w.r.t. (phi', theta', psi').
5. State equations (20.5): the first two rows of (4.4) give lambda = m c''; with c'' from the
   time derivative of (20.3), rows 3-5 are three linear equations in (phi'', theta'', psi'').

sympy is needed by this script (and the test that re-runs it), not by the package at runtime.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from functools import cache
from pathlib import Path

import sympy as sp

OUTPUT = Path(__file__).resolve().parents[1] / "models" / "rolling_disk_equations.py"

t = sp.Symbol("t")
m, r, g = sp.symbols("m r g", positive=True)
tau_drive, tau_steer = sp.symbols("tau_drive tau_steer", real=True)
c1, c2, phi, theta, psi = (sp.Function(n)(t) for n in ("c1", "c2", "phi", "theta", "psi"))
Q_COORDS = (c1, c2, phi, theta, psi)
RATES = tuple(sp.diff(a, t) for a in (phi, theta, psi))


def _rot(axis: int, a: sp.Expr) -> sp.Matrix:
    """Elementary rotation e^{a e_axis ^} (the factors of (2.1))."""
    c, s = sp.cos(a), sp.sin(a)
    if axis == 0:
        return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == 1:
        return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rotation() -> sp.Matrix:
    """R = R_psi R_theta R_phi of (2.1): world (z up) <- body (x along the axle)."""
    return _rot(2, psi) * _rot(1, theta) * _rot(0, phi)


@cache
def omega_world() -> sp.Matrix:
    """Angular velocity in the world frame, vee(R' R^T)."""
    R = rotation()
    W = R.diff(t) * R.T
    return sp.Matrix([sp.trigsimp(sp.expand(W[i, j])) for i, j in ((2, 1), (0, 2), (1, 0))])


def centre_minus_contact() -> sp.Matrix:
    """c - p: from the contact point up the disk plane to the centre, r (R_psi R_theta e_z)."""
    return r * _rot(2, psi) * _rot(1, theta) * sp.Matrix([0, 0, 1])


@cache
def lagrangian() -> sp.Expr:
    """(20.1) L = T - V with c3 = r cos(theta)."""
    R = rotation()
    w_body = R.T * omega_world()
    inertia = sp.diag(m * r**2 / 2, m * r**2 / 4, m * r**2 / 4)
    c3 = r * sp.cos(theta)
    v2 = sp.diff(c1, t) ** 2 + sp.diff(c2, t) ** 2 + sp.diff(c3, t) ** 2
    return sp.simplify(m / 2 * v2 + (w_body.T * inertia * w_body)[0] / 2 - m * g * c3)


@cache
def rolling_velocity() -> sp.Matrix:
    """(20.3) c' = w ^ (c - p): the rim's material point at the contact is at rest. 3 rows."""
    return sp.simplify(omega_world().cross(centre_minus_contact()))


@cache
def constraint_matrix() -> sp.Matrix:
    """A(q) with (20.3) <=> A q' = 0, rows for c1, c2; columns (c1, c2, phi, theta, psi)."""
    c_dot = rolling_velocity()
    rates = [sp.diff(c1, t), sp.diff(c2, t), *RATES]
    rows = [sp.diff(c_k, t) - c_dot[k] for k, c_k in enumerate((c1, c2))]
    return sp.Matrix([[sp.expand(row).coeff(v) for v in rates] for row in rows])


@cache
def actuator_forces() -> sp.Matrix:
    """Q_u = J^T tau_world on (phi, theta, psi): drive about the axle R e_x, steer about e_z."""
    w = omega_world()
    J = sp.Matrix([[sp.expand(w[i]).coeff(v) for v in RATES] for i in range(3)])
    tau_world = tau_drive * rotation()[:, 0] + tau_steer * sp.Matrix([0, 0, 1])
    return sp.simplify(J.T * tau_world)


@cache
def state_equations() -> dict[str, sp.Expr]:
    """(20.5): c1', c2', phi'', theta'', psi'' in terms of x = (c1, c2, phi, theta, psi, rates)."""
    L = lagrangian()
    el = [sp.diff(sp.diff(L, sp.diff(q, t)), t) - sp.diff(L, q) for q in Q_COORDS]  # (4.4)
    A = constraint_matrix()
    c_dot = -A[:, 2:] * sp.Matrix(RATES)  # (20.3) solved for c'
    lam = m * c_dot.diff(t)  # rows 1-2 of (4.4) with tau = A^T lambda: lambda = m c''
    rhs = A[:, 2:].T * lam + actuator_forces()  # (20.4) + actuators on rows 3-5
    acc = sp.symbols("acc_phi acc_theta acc_psi")
    second = {sp.diff(a, t, 2): s for a, s in zip((phi, theta, psi), acc, strict=True)}
    eqs = [sp.expand((el[2 + i] - rhs[i]).subs(second)) for i in range(3)]
    sol = sp.solve(eqs, acc, dict=True)[0]
    out = {"c1_dot": c_dot[0], "c2_dot": c_dot[1]}
    for name, s in zip(("phi_ddot", "theta_ddot", "psi_ddot"), acc, strict=True):
        out[name] = sp.simplify(sp.trigsimp(sol[s]))
    return out


@cache
def energy() -> sp.Expr:
    """Total energy T + V on the rolling manifold (c1', c2' from (20.3))."""
    L = lagrangian()
    c_dot = -constraint_matrix()[:, 2:] * sp.Matrix(RATES)
    T = L + m * g * r * sp.cos(theta)
    E = T.subs({sp.diff(c1, t): c_dot[0], sp.diff(c2, t): c_dot[1]}) + m * g * r * sp.cos(theta)
    return sp.simplify(E)


_PLAIN = {
    sp.diff(phi, t): sp.Symbol("phi_dot"),
    sp.diff(theta, t): sp.Symbol("theta_dot"),
    sp.diff(psi, t): sp.Symbol("psi_dot"),
}
_UNPACK = "    c1, c2, phi, theta, psi, phi_dot, theta_dot, psi_dot = np.moveaxis(x, -1, 0)\n"


def _plain(expr: sp.Expr) -> sp.Expr:
    """Derivatives and functions of t replaced by plain symbols (for code printing)."""
    expr = expr.subs(_PLAIN)
    return expr.subs({f: sp.Symbol(f.func.__name__) for f in Q_COORDS})


def _code(expr: sp.Expr) -> str:
    return "(" + sp.pycode(_plain(expr)).replace("math.", "np.") + ")"


_CENTRE_ARGS = ("theta", "psi", "phi_dot", "theta_dot", "psi_dot", "r")
"""What (20.3)'s c' depends on: `centre_velocity`'s arguments."""


def generate_source() -> str:
    """The text of models/rolling_disk_equations.py."""
    eqs = state_equations()
    for n in ("c1_dot", "c2_dot"):  # (20.3) reads none of c1, c2, phi, m, g
        assert {str(s) for s in _plain(eqs[n]).free_symbols} <= set(_CENTRE_ARGS), n
    names = ("c1_dot", "c2_dot", "phi_dot", "theta_dot", "psi_dot")
    centre = [f"    {n} = {_code(eqs[n])}" for n in ("c1_dot", "c2_dot")]
    lines = [f"    {n} = {_code(eqs[n])}" for n in ("phi_ddot", "theta_ddot", "psi_ddot")]
    stacked = ", ".join((*names, "phi_ddot", "theta_ddot", "psi_ddot"))
    args = ", ".join(_CENTRE_ARGS)
    return f'''"""GENERATED by scripts/derive_rolling_disk.py (sympy): do not edit, re-run it.

State equations (20.5) of the rolling disk of ex. 20 and its energy, numpy, batched over
leading axes. x = (c1, c2, phi, theta, psi, phi_dot, theta_dot, psi_dot) in ex. 20's frames
(world z up, body x along the axle): m, rad, m/s, rad/s. tau_drive (N m) about the axle,
tau_steer (N m) about the world's vertical; m (kg), r (m), g (m/s^2). `centre_velocity` is
plain arithmetic, for floats, arrays and compiled code alike.
"""

import numpy as np
from numba.extending import register_jitable


@register_jitable  # numba compiles it where a compiled function calls it
def centre_velocity({args}):
    """(20.3) solved for the centre's velocity (c1', c2'): rolling without sliding."""
{chr(10).join(centre)}
    return c1_dot, c2_dot


def state_derivative(x, tau_drive, tau_steer, m, r, g):
    """dx/dt of (20.5); x (..., 8), torques broadcast against x[..., 0]."""
{_UNPACK}    c1_dot, c2_dot = centre_velocity({args})
{chr(10).join(lines)}
    return np.stack(np.broadcast_arrays({stacked}), axis=-1)


def energy(x, m, r, g):
    """Kinetic plus potential energy (J) of the rolling disk, (20.1) with (20.3)."""
{_UNPACK}    return {_code(energy())}
'''


def formatted(source: str) -> str:
    """`source` as `ruff format` (the project's formatter and settings) writes it."""
    ruff = [sys.executable, "-m", "ruff", "format", "--stdin-filename", str(OUTPUT), "-"]
    return subprocess.run(ruff, input=source, capture_output=True, text=True, check=True).stdout


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUTPUT, help="default: %(default)s")
    args = parser.parse_args(argv)
    args.out.write_text(formatted(generate_source()))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
