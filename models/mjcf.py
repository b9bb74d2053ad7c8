"""Loading a vehicle's MJCF with its parameters written in, shared by every vehicle module."""

from __future__ import annotations

from pathlib import Path

import mujoco

from inertial_gym.models.floor import FLOOR

CONTACT_SENSOR = "contacts"
"""The sensor that counts contacts with the floor (see `vehicle_spec`)."""


def vehicle_spec(
    xml_path: Path,
    mass: float,
    inertia_diag: tuple[float, float, float],
    gravity: float,
) -> mujoco.MjSpec:
    """The MjSpec of `xml_path` with gravity (m/s^2, MuJoCo's -z) and the free body "vehicle"'s
    mass (kg) and principal inertia (kg m^2, body axes, centre of mass at the body origin) set;
    the vehicle module then writes its actuators and compiles it.

    Two things every vehicle gets here, both for batched and reproducible stepping:

    - The constraint solver's warm start is off: a step is then a function of the state and the
      controls alone (MuJoCo's rollout, the batched envs and a reset all start from a state
      vector, which does not hold the warm start). The solver still converges to its tolerance;
      only rolling contact (the rolling disk) uses it, at ~1e-15 m per step of difference.
    - A contact sensor ``contacts`` (`CONTACT_SENSOR`) counting the contacts with the geom
      ``floor``, when there is one and contacts are on: an env's crash test reads it, so a
      batched env, which sees sensor data but not MjData.ncon, makes the same test. (With
      contacts off, ``<flag contact="disable"/>``, the crash test is `floor.FloorClearance`.)
    """
    spec = mujoco.MjSpec.from_file(str(xml_path))
    spec.option.gravity = [0.0, 0.0, -gravity]
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_WARMSTART
    contacts = not spec.option.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    if contacts and any(geom.name == FLOOR for geom in spec.geoms):
        sensor = spec.add_sensor(
            name=CONTACT_SENSOR,
            type=mujoco.mjtSensor.mjSENS_CONTACT,
            objtype=mujoco.mjtObj.mjOBJ_GEOM,
            objname=FLOOR,
        )
        sensor.intprm[0] = 1 << int(mujoco.mjtConDataField.mjCONDATA_FOUND)  # data="found"
        sensor.intprm[2] = 1  # num="1": one reading, > 0 when anything touches the floor
    body = spec.body("vehicle")
    body.mass = mass
    body.inertia = list(inertia_diag)
    body.ipos = [0.0, 0.0, 0.0]
    return spec
