"""The closed-form floor clearance (models/floor.py) against MuJoCo's own narrowphase and
contact pipeline: the distances, flight with contacts off, and the step a crash ends."""

from __future__ import annotations

import copy

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from inertial_gym.controllers import make_baseline
from inertial_gym.envs import VEHICLES
from inertial_gym.models.floor import FLOOR, FloorClearance, contacts_disabled, floor_clearance


def _flies(model):
    return floor_clearance(model, model.body("vehicle").id) is not None


FLYING = [env_id for env_id, spec in VEHICLES.items() if _flies(spec.env().model)]
DISTANCE_ATOL = 1e-9  # metres; the closed forms and MuJoCo's agree to ~1e-14 on ~1 m


def test_the_flying_vehicles_fly_without_contacts():
    """Every vehicle but the rolling disk (it rolls on the floor) and the parallelepiped (no
    floor to touch) has contacts off and the floor test."""
    names = {VEHICLES[env_id].name for env_id in FLYING}
    assert names == {"quadrotor", "hexarotor", "helicopter", "torpedo"}


def _mujoco_clearance(model, data, clearance):
    floor = model.geom(FLOOR).id
    return min(
        mujoco.mj_geomDistance(model, data, floor, int(g), 50.0, None) for g in clearance.geoms
    )


def _random_poses(model, rng, n):
    floor_height = model.geom_pos[model.geom(FLOOR).id][2]
    qpos = np.zeros((n, model.nq))
    qpos[:, :2] = rng.uniform(-3.0, 3.0, (n, 2))
    qpos[:, 2] = floor_height + rng.uniform(-1.0, 3.0, n)  # in the floor and above it
    quat = rng.normal(size=(n, 4))
    qpos[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    return qpos


def _check_against_mujoco(model, body, seed):
    clearance = FloorClearance(model, body)
    data = mujoco.MjData(model)
    qpos = _random_poses(model, np.random.default_rng(seed), 200)
    batch = clearance(qpos)
    for row, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        expected = _mujoco_clearance(model, data, clearance)
        assert clearance(q) == batch[row]  # the batch is the one-world call, bit for bit
        assert clearance.touches(q) == (batch[row] <= 0.0)
        np.testing.assert_allclose(batch[row], expected, rtol=0, atol=DISTANCE_ATOL)
    assert (batch < 0).any() and (batch > 0).any()  # both sides of the floor were tried
    # `touches` is the clearance's sign; it skips the geoms only where `reach` proves them
    # clear: no geom is ever farther below the origin's height than `reach`
    np.testing.assert_array_equal(clearance.touches(qpos), batch <= 0.0)
    height = qpos[:, :3] @ clearance.normal - clearance.offset
    assert (batch >= height - clearance.reach).all()
    assert (height <= clearance.reach).any()  # some of these poses take the geoms' branch
    lifted = qpos.copy()
    lifted[:, :3] += (clearance.reach + 0.01 - height)[:, None] * clearance.normal  # early
    assert not clearance.touches(lifted).any() and (clearance(lifted) > 0).all()


@pytest.mark.parametrize("env_id", FLYING)
def test_clearance_is_mujocos_distance(env_id):
    """The clearance of the vehicle's collision geoms equals `mj_geomDistance`'s least distance
    to the floor on random poses in and above it."""
    model = VEHICLES[env_id].env().model
    _check_against_mujoco(model, model.body("vehicle").id, seed=1)


def test_every_supported_geom_type():
    """Boxes, cylinders, capsules, spheres and ellipsoids, offset and turned in the body."""
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name=FLOOR, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1])
    body = spec.worldbody.add_body(name="vehicle")
    body.add_freejoint()
    shapes = [
        (mujoco.mjtGeom.mjGEOM_BOX, [0.3, 0.2, 0.1]),
        (mujoco.mjtGeom.mjGEOM_CYLINDER, [0.2, 0.4, 0]),
        (mujoco.mjtGeom.mjGEOM_CAPSULE, [0.1, 0.3, 0]),
        (mujoco.mjtGeom.mjGEOM_SPHERE, [0.15, 0, 0]),
        (mujoco.mjtGeom.mjGEOM_ELLIPSOID, [0.3, 0.2, 0.1]),
    ]
    rng = np.random.default_rng(0)
    for kind, size in shapes:
        quat = rng.normal(size=4)
        body.add_geom(
            type=kind, size=size, pos=rng.uniform(-0.5, 0.5, 3), quat=quat / np.linalg.norm(quat)
        )
    model = spec.compile()
    assert sorted(FloorClearance(model, 1).types) == sorted(int(kind) for kind, _ in shapes)
    _check_against_mujoco(model, 1, seed=2)


def test_geoms_without_a_closed_form_are_refused():
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name=FLOOR, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1])
    mesh = spec.add_mesh(name="tetra")
    mesh.uservert = [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]
    body = spec.worldbody.add_body(name="vehicle")
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="tetra")
    with pytest.raises(ValueError, match="MESH"):
        FloorClearance(spec.compile(), 1)


def _with_contacts(model):
    on = copy.copy(model)  # mj_copyModel
    on.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return on


def _replay(env, model_on, start, controls, steps):
    """MuJoCo with contacts on from the env's start state, the env's controls replayed: the
    states after each env step and whether the collision pipeline found a contact there."""
    data = mujoco.MjData(model_on)
    mujoco.mj_setState(model_on, data, start, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    states, touching = [], []
    for ctrl in controls[:steps]:
        for _ in range(env.frame_skip):
            data.ctrl[:] = ctrl
            mujoco.mj_step(model_on, data)
        states.append(data.qpos.copy())
        mujoco.mj_forward(model_on, data)
        touching.append(data.ncon > 0)
    return np.array(states), np.array(touching)


@pytest.mark.parametrize("env_id", FLYING)
def test_crash_ends_where_mujoco_finds_the_first_contact(env_id):
    """A vehicle falling with its actuators at their lowest: until the episode ends, MuJoCo with
    contacts on steps it to the same states bit for bit and finds no contact; at the step it
    ends (crashed), MuJoCo finds one."""
    env = gym.make(env_id).unwrapped
    if env.task_revision < 2 and env.vehicle == "torpedo":
        pytest.skip("the torpedo crashes from v2 on")
    env.reset(seed=0)
    if env.substep_controls is not None:
        pytest.skip("its controls change within a step: only its distances are tested (above)")
    state = np.empty(mujoco.mj_stateSize(env.model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(env.model, env.data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    low = -np.ones(env.action_space.shape)
    qpos, controls, info = [], [], {}
    for _ in range(2000):
        _, _, terminated, truncated, info = env.step(low)
        qpos.append(env.data.qpos.copy())
        controls.append(env.data.ctrl.copy())
        if terminated or truncated:
            break
    assert info["crashed"], "the vehicle should fall to the floor"
    replayed, touching = _replay(env, _with_contacts(env.model), state, controls, len(qpos))
    np.testing.assert_array_equal(replayed[:-1], np.array(qpos)[:-1])
    assert not touching[:-1].any() and touching[-1]


@pytest.mark.parametrize("env_id", FLYING)
def test_flight_is_the_same_with_contacts_on(env_id):
    """The baseline's episode, 200 steps: turning MuJoCo's contacts on changes no state (no
    contact in flight), bit for bit."""
    runs = []
    for contacts in (False, True):
        env = gym.make(env_id)
        if contacts:
            env.unwrapped.model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        policy = make_baseline(env)
        obs, _ = env.reset(seed=3)
        states = []
        for _ in range(200):
            obs, _, terminated, truncated, _ = env.step(policy.predict(obs, deterministic=True)[0])
            states.append(env.unwrapped.data.qpos.copy())
            assert not (terminated or truncated)
        runs.append(np.array(states))
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.mark.parametrize("version", [0, 1])
def test_torpedo_v0_v1_keep_the_seabed_contact(version):
    """Torpedo-v0 and -v1 never crash and slide along the seabed, as they did: their model has
    MuJoCo's contacts on (from v2 on, touching the seabed ends the episode)."""
    env = gym.make(f"inertial_gym/Torpedo-v{version}").unwrapped
    assert not contacts_disabled(env.model)
    assert contacts_disabled(gym.make("inertial_gym/Torpedo-v2").unwrapped.model)
