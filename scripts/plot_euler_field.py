"""Ex. 17, the Euler field: trajectories of ω_r on the energy ellipsoid ω_rᵀ I ω_r / 2 = E.

Left, ex. 17 as printed: I = diag(1, 2, 3), E0 = 10 J, ω_r(0) = (4, √2, 0) and (0.01, √10, 0),
integrated with RK4 on the torque-free Euler equation (the book's model). Right, the
parallelepiped of ex. 16.5 spinning about its intermediate axis: MuJoCo's ω_r (dots) over the
book's (line), flipping between ±y on its own ellipsoid.

    python scripts/plot_euler_field.py [--out docs/parallelepiped_ellipsoid.png] [--seconds 30]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from PIL import Image

from inertial_gym.models import parallelepiped as pp
from inertial_gym.models import verification as ag


def euler_trajectory(omega0: np.ndarray, inertia: np.ndarray, seconds: float, dt: float = 1e-3):
    """RK4 on ω_r' = -I⁻¹ (ω_r ∧ I ω_r) (ex. 16.2 / 17), samples every dt (s)."""
    out = [np.asarray(omega0, dtype=float)]
    w = out[0]
    for _ in range(round(seconds / dt)):
        k1 = pp.euler_rotation_rate(w, inertia)
        k2 = pp.euler_rotation_rate(w + dt / 2 * k1, inertia)
        k3 = pp.euler_rotation_rate(w + dt / 2 * k2, inertia)
        k4 = pp.euler_rotation_rate(w + dt * k3, inertia)
        w = w + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(w)
    return np.array(out)


def draw_ellipsoid(ax, inertia: np.ndarray, energy: float) -> None:
    """The set ω_rᵀ I ω_r / 2 = energy (ex. 17.2): semi-axes sqrt(2E / I_ii)."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 48), np.linspace(0, np.pi, 24))
    radii = np.sqrt(2 * energy / np.diag(inertia))
    x = radii[0] * np.cos(u) * np.sin(v)
    y = radii[1] * np.sin(u) * np.sin(v)
    z = radii[2] * np.cos(v)
    ax.plot_wireframe(x, y, z, color="0.75", linewidth=0.4)
    ax.set_xlabel("ω₁ (rad/s)")
    ax.set_ylabel("ω₂ (rad/s)")
    ax.set_zlabel("ω₃ (rad/s)")
    ax.set_box_aspect(radii)
    ax.locator_params(nbins=4)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("docs/parallelepiped_ellipsoid.png"))
    parser.add_argument("--seconds", type=float, default=30.0, help="simulated time (s)")
    args = parser.parse_args(argv)

    fig = plt.figure(figsize=(11, 5.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    inertia17 = np.diag([1.0, 2.0, 3.0])
    draw_ellipsoid(ax, inertia17, 10.0)
    for omega0, colour in (((4.0, np.sqrt(2.0), 0.0), "tab:blue"),
                           ((0.01, np.sqrt(10.0), 0.0), "tab:red")):  # fmt: skip
        w = euler_trajectory(np.array(omega0), inertia17, 10.0)
        ax.plot(*w.T, color=colour, label=f"ω(0) = ({omega0[0]:.2f}, {omega0[1]:.2f}, 0)")
    ax.set_title("Ex. 17: I = diag(1, 2, 3), E = 10 J")
    ax.legend(loc="upper left", fontsize=8)

    params = pp.ParallelepipedParams()
    inertia = params.rigid.inertia
    start = pp.flip_state()
    ctrls = np.zeros((round(args.seconds / 0.02), 3))
    mujoco_run = ag.simulate_mujoco(pp.build_model(params), start, ctrls, 0.02)
    book = euler_trajectory(start.omega_r, inertia, args.seconds)
    ax = fig.add_subplot(1, 2, 2, projection="3d")
    draw_ellipsoid(ax, inertia, float(pp.kinetic_energy(start.omega_r, inertia)))
    ax.plot(*book.T, color="tab:green", label="book, (4.1) RK4")
    ax.scatter(*mujoco_run.omega_r[::10].T, color="k", s=4, label="MuJoCo RK4, 0.01 s")
    ax.set_title(f"Ex. 16.5: box 0.4 × 1 × 3 m, {args.seconds:.0f} s of Dzhanibekov flips")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=80)
    with Image.open(args.out) as image:  # a palette PNG: a third of the size, same look
        image.convert("RGB").quantize(colors=64).save(args.out, optimize=True)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
