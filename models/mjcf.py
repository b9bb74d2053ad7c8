"""Loading a vehicle's MJCF with its parameters written in, shared by every vehicle module."""

from __future__ import annotations

from pathlib import Path

import mujoco


def vehicle_spec(
    xml_path: Path,
    mass: float,
    inertia_diag: tuple[float, float, float],
    gravity: float,
) -> mujoco.MjSpec:
    """The MjSpec of `xml_path` with gravity (m/s^2, MuJoCo's -z) and the free body "vehicle"'s
    mass (kg) and principal inertia (kg m^2, body axes, centre of mass at the body origin) set;
    the vehicle module then writes its actuators and compiles it."""
    spec = mujoco.MjSpec.from_file(str(xml_path))
    spec.option.gravity = [0.0, 0.0, -gravity]
    body = spec.body("vehicle")
    body.mass = mass
    body.inertia = list(inertia_diag)
    body.ipos = [0.0, 0.0, 0.0]
    return spec
