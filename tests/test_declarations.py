"""One declaration per vehicle: what reads it agrees with it, and the docstrings it fills."""

from __future__ import annotations

import gymnasium as gym
import pytest

from inertial_gym.controllers import make_baseline
from inertial_gym.envs import VEHICLES
from inertial_gym.envs.base import COMMON_ARGUMENTS, InertialEnv
from inertial_gym.models import quadrotor as quadrotor_model

SPECS = list(VEHICLES.values())
SECTIONS = (
    "## Description",
    "## Action Space",
    "## Observation Space",
    "## Rewards",
    "## Starting State",
    "## Episode End",
    "## Arguments",
    "## Model mismatch",
    "## Version History",
)


@pytest.mark.parametrize("spec", SPECS, ids=lambda spec: spec.name)
def test_registration_follows_the_declaration(spec):
    registered = gym.spec(spec.env_id)
    assert registered.max_episode_steps == spec.max_episode_steps
    assert registered.entry_point == f"{spec.env.__module__}:{spec.env.__name__}"
    assert spec.vector_env.env_class is spec.env
    assert (
        spec.env_id == f"inertial_gym/{spec.env.__name__.removesuffix('Env')}-v{spec.env.version}"
    )
    assert spec.name == spec.env.model_module.__name__.rpartition(".")[2]
    env = gym.make(spec.env_id)
    assert isinstance(make_baseline(env), spec.baseline)
    env.close()


@pytest.mark.parametrize("spec", SPECS, ids=lambda spec: spec.name)
def test_docstring_sections_are_filled(spec):
    """Every section once, in Gymnasium's order, no marker left, and the shared text carries the
    env's own values: the reward weights, its id and defaults, its mismatch keys."""
    doc = spec.env.__doc__
    assert "{{" not in doc
    positions = [doc.index(section) for section in SECTIONS]
    assert positions == sorted(positions)
    assert all(doc.count(section) == 1 for section in SECTIONS)
    flat = " ".join(doc.split())
    for key, weight in spec.env.reward_defaults(spec.env.first_revision + spec.env.version).items():
        assert f"{key} [{weight}]" in flat
    settings = {**COMMON_ARGUMENTS, **spec.env.defaults}
    assert f'gym.make("{spec.env_id}", scenario="{settings["scenario"]}"' in flat
    assert f"frame_skip={settings['frame_skip']}" in flat
    assert f"time limit, {spec.max_episode_steps} steps" in flat
    for key in spec.env.mismatch_keys:
        assert f"`{key}` (" in flat


@pytest.mark.parametrize("spec", SPECS, ids=lambda spec: spec.name)
def test_baseline_settings_are_keywords(spec):
    """Each baseline's settings are constructor keywords with its declared defaults; an unknown
    one is refused with the list of those it has; `params` defaults to the nominal vehicle."""
    cls = spec.env.baseline_class
    space = gym.spaces.Box(-1.0, 1.0, (4,))
    assert cls.params_class is spec.env.params_class
    policy = cls(space)
    assert policy.params == cls.params_class()
    assert {name: getattr(policy, name) for name in cls.default_gains} == dict(cls.default_gains)
    name, default = next(iter(cls.default_gains.items()))
    changed = tuple(2.0 * v for v in default) if isinstance(default, tuple) else 2.0 * default
    assert getattr(cls(space, **{name: changed}), name) == changed
    with pytest.raises(TypeError, match=name):
        cls(space, no_such_gain=1.0)


def test_a_vehicle_without_a_task_is_refused():
    """A vehicle must draw its episodes: `_sample_task` or `_sample_tasks` (each defaults to
    the other), else the class statement fails, not its first reset."""
    with pytest.raises(TypeError, match="_sample_task or _sample_tasks"):

        class NoTaskEnv(InertialEnv):
            model_module = quadrotor_model
