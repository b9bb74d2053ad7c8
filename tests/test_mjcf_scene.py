"""models/scene.xml, the scene the vehicles above ground include: their files include it, it adds
the floor and nothing else physical, the names the code reads are there, and the scene renders."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from inertial_gym.envs import VEHICLES
from inertial_gym.models.floor import contacts_disabled
from inertial_gym.models.mjcf import CONTACT_SENSOR

SPECS = {spec.name: spec for spec in VEHICLES.values()}
MODELS_DIR = next(iter(SPECS.values())).env.model_module.XML_PATH.parent
SCENE = "scene.xml"
OWN_WORLD = {
    "parallelepiped": "a night sky and a dark floor without contacts",
    "torpedo": "under water: a sea sky, the sand seabed, the water surface",
}
"""Vehicles with a world of their own: MJCF cannot override an included texture (the sky, the
floor's checker) nor leave out an included element."""
SCENE_VEHICLES = sorted(set(SPECS) - set(OWN_WORLD))

# The floor each vehicle had in its own file before models/scene.xml, less its material: the one
# physical element the scene adds.
FLOOR = {
    "quadrotor": '<geom name="floor" type="plane" size="60 60 0.1"/>',
    "hexarotor": '<geom name="floor" type="plane" size="60 60 0.1"/>',
    "helicopter": '<geom name="floor" type="plane" size="200 200 0.1"/>',
    "rolling_disk": '<geom name="floor" type="plane" size="80 80 0.1" condim="3" '
    'friction="1.5 0 0" solref="0.002 1" solimp="0.99 0.999 0.001"/>',
}
NEW_FLOOR = '<geom name="floor" class="scene" type="plane"/>'
"""A vehicle added since: the scene's floor with the vehicle's class, the rest of the scene off."""

# MjModel's fields for drawing and naming only; every other array, count, `opt` and `stat`
# field is compared.
RENDER_PREFIXES = ("light_", "mat_", "tex_", "name_", "names")
RENDER_FIELDS = {"geom_matid", "nlight", "nmat", "ntex", "ntexdata", "nnames", "nnames_map"}
RENDER_FIELDS |= {"nbuffer", "signature"}  # the buffer's size and the signature change with them
PHYSICS_FIELDS = {
    *("body_mass", "body_inertia", "body_pos", "body_quat", "body_ipos", "body_iquat"),
    *("body_gravcomp", "geom_size", "geom_type", "geom_pos", "geom_quat", "geom_friction"),
    *("geom_solref", "geom_solimp", "geom_condim", "geom_contype", "geom_conaffinity"),
    *("geom_bodyid", "actuator_gear", "actuator_gainprm", "actuator_biasprm"),
    *("actuator_ctrlrange", "jnt_type", "jnt_pos", "jnt_axis", "dof_damping", "sensor_type"),
    *("sensor_objid", "key_qpos", "key_ctrl", "nbody", "ngeom", "nsensor"),
}
"""Fields that the comparison must hold among others (the exclusions above must not drop them)."""


def _compared_fields(model: mujoco.MjModel) -> list[str]:
    names = []
    for name in dir(model):
        if name.startswith("_") or name.startswith(RENDER_PREFIXES) or name in RENDER_FIELDS:
            continue
        value = getattr(model, name)
        if isinstance(value, np.ndarray) or type(value) is int:
            names.append(name)
    return names


def _struct_fields(struct) -> dict[str, object]:
    return {
        name: getattr(struct, name)
        for name in dir(struct)
        if not name.startswith("_") and not callable(getattr(struct, name))
    }


def _assert_same_physics(model: mujoco.MjModel, reference: mujoco.MjModel) -> None:
    fields = _compared_fields(model)
    assert PHYSICS_FIELDS <= set(fields), PHYSICS_FIELDS - set(fields)
    for name in fields:
        a, b = getattr(model, name), getattr(reference, name)
        assert np.shape(a) == np.shape(b), name
        assert np.array_equal(a, b), name
    for struct in ("opt", "stat"):
        theirs = _struct_fields(getattr(reference, struct))
        for name, value in _struct_fields(getattr(model, struct)).items():
            assert np.array_equal(value, theirs[name]), f"{struct}.{name}"


def test_vehicle_files_include_the_scene(tmp_path, monkeypatch):
    """Every vehicle but those with a world of their own includes scene.xml once, at its top
    level, and opens on its own from any working directory."""
    files = {path.stem for path in MODELS_DIR.glob("*.xml")} - {"scene"}
    assert files == set(SPECS)  # one MJCF per vehicle, nothing else
    monkeypatch.chdir(tmp_path)  # includes resolve next to the file, not in the cwd
    including = set()
    for name, spec in SPECS.items():
        path = spec.env.model_module.XML_PATH
        root = ET.parse(path).getroot()
        includes = [child.get("file") for child in root if child.tag == "include"]
        own_sky = root.find("asset/texture[@type='skybox']") is not None
        model = mujoco.MjModel.from_xml_path(str(path))  # raises if an include does not resolve
        if name in OWN_WORLD:
            assert includes == [] and own_sky, f"{name}: {OWN_WORLD[name]}"
        else:
            assert includes == [SCENE] and not own_sky, name  # the sky is the scene's
            assert model.geom("floor").id == 0, name  # the scene's floor, found next to the file
            including.add(name)
    assert including == set(SCENE_VEHICLES)


@pytest.mark.parametrize("name", SCENE_VEHICLES)
def test_scene_adds_only_the_floor(name, tmp_path):
    """A vehicle's physics with the scene is its physics with the include replaced by the floor
    it had in its own file before (no sky, sun, materials): every MjModel array, count, `opt` and
    `stat` field bar those for drawing and naming is bit-identical, built from the parameters
    (`build_model`) and from the file alone."""
    module = SPECS[name].env.model_module
    text = module.XML_PATH.read_text()
    include = f'<include file="{SCENE}"/>'
    assert text.count(include) == 1
    reference = tmp_path / module.XML_PATH.name
    floor = FLOOR.get(name, NEW_FLOOR)
    reference.write_text(text.replace(include, f"<worldbody>{floor}</worldbody>"))
    params = SPECS[name].env.params_class()
    built, built_reference = module.build_model(params), module.build_model(params, reference)
    assert built_reference.nlight == built_reference.ntex == 0  # the reference has no scene
    _assert_same_physics(built, built_reference)
    _assert_same_physics(
        mujoco.MjModel.from_xml_path(str(module.XML_PATH)),
        mujoco.MjModel.from_xml_path(str(reference)),
    )


@pytest.mark.parametrize("name", sorted(SPECS))
def test_shared_names(name):
    """The names the code reads are in the compiled model (once: MuJoCo's compiler refuses two
    objects of a kind with one name), in their places; the scene's come first (the floor is
    geom 0, the sun light 0, as when each file had its own), and the crash test's contact sensor
    watches the floor where contacts are on."""
    model = SPECS[name].env.model_module.build_model(SPECS[name].env.params_class())
    shared = {
        mujoco.mjtObj.mjOBJ_BODY: ["vehicle", "target"],
        mujoco.mjtObj.mjOBJ_CAMERA: ["track"],
        mujoco.mjtObj.mjOBJ_SITE: ["imu"],
        mujoco.mjtObj.mjOBJ_LIGHT: ["sun"],
        mujoco.mjtObj.mjOBJ_GEOM: [] if name == "torpedo" else ["floor"],  # its ground: seabed
    }
    if name in SCENE_VEHICLES:
        shared[mujoco.mjtObj.mjOBJ_TEXTURE] = ["sky", "grid"]
        shared[mujoco.mjtObj.mjOBJ_MATERIAL] = ["grid"]
    for kind, names in shared.items():
        for shared_name in names:
            assert mujoco.mj_name2id(model, kind, shared_name) >= 0, (kind, shared_name)
    vehicle = model.body("vehicle").id
    assert model.body("target").mocapid[0] >= 0
    assert model.cam_bodyid[model.camera("track").id] == vehicle
    assert model.site_bodyid[model.site("imu").id] == vehicle
    if name in SCENE_VEHICLES:
        floor = model.geom("floor")
        assert floor.id == 0 and floor.bodyid[0] == 0
        assert floor.type[0] == mujoco.mjtGeom.mjGEOM_PLANE
        assert model.light("sun").id == 0 and model.light("sun").bodyid[0] == 0
        assert model.mat_texid[model.material("grid").id, 1] == model.texture("grid").id
        assert model.texture("sky").type[0] == mujoco.mjtTexture.mjTEXTURE_SKYBOX
        assert model.body_mocapid[1] == 0 and vehicle == 2  # world, target, vehicle as before
        if contacts_disabled(model):  # the crash test is the floor's clearance, no sensor
            assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, CONTACT_SENSOR) < 0
        else:
            assert model.sensor(CONTACT_SENSOR).objid[0] == floor.id


@pytest.mark.parametrize("name", sorted(SPECS))
def test_render_shows_the_scene(name):
    """One offscreen frame of the tracking camera is not blank; the sky is at its top and, with
    the floor hidden, the frame changes (the floor is drawn)."""
    env = gym.make(SPECS[name].env_id, render_mode="rgb_array", width=64, height=48)
    try:
        env.reset(seed=0)
        frame = env.render()
        assert frame.shape == (48, 64, 3)
        assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 32  # blank: one colour
        top = frame[0].astype(float).mean(axis=0)
        assert top[2] > top[0]  # the sky's blue above the horizon
        model = env.unwrapped.model
        floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        if floor >= 0:
            model.geom_group[floor] = 5  # a group the renderer does not draw
            assert not np.array_equal(env.render(), frame)
    finally:
        env.close()
