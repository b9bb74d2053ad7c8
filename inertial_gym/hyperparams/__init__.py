"""The training settings of every env, as the RL Zoo reads them: `zoo_table(algo)`.

The files here (`ppo.yml`, `sac.yml`, `td3.yml`) hold what is shared: each task revision's
default entry (``default`` for revision 0, ``default_v<N>`` from revision N on), the residual
entries, and the entries of the older env versions as they were trained. A vehicle's own
settings for its latest version live with it (the env class's `hyperparams`). `zoo_table`
joins the two: every declared env id gets an entry, so a new vehicle trains with no line in
these files. The RL Zoo reads the same table from the modules beside this one:

    python -m rl_zoo3.train --algo ppo --env inertial_gym/Quadrotor-v2 \\
        --gym-packages inertial_gym.envs --conf-file inertial_gym.hyperparams.ppo
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml

HYPERPARAMS_DIR = Path(__file__).parent
RUN_KEYS = ("plain", "residual", "sbx")
"""The keys of a vehicle's `hyperparams` entry that are not the RL Zoo's: the project's keys
of a plain run and of a residual run, and what differs for the sbx library's algorithm
(`plain_overrides`, `residual_overrides`, `sbx_overrides` in the table)."""


def hyperparams_path(algo: str) -> Path:
    """The package's hyperparameter file of `algo` (PPO, SAC, TD3)."""
    return HYPERPARAMS_DIR / f"{algo.lower()}.yml"


def revision_default(table: dict[str, Any], revision: int) -> dict[str, Any]:
    """The table's default entry for task revision `revision`: ``default_v<N>`` for the
    largest N <= revision the table has, else ``default`` (empty if it has neither)."""
    for n in range(revision, 0, -1):
        if f"default_v{n}" in table:
            return table[f"default_v{n}"]
    return table.get("default", {})


def zoo_table(algo: str, path: Path | str | None = None) -> dict[str, Any]:
    """The hyperparameter table of `algo`: the file's (`path`, default `hyperparams_path`),
    with an entry for every registered env version it lacks (`register_vehicle`): its task
    revision's default, and for a vehicle's latest version the env class's `hyperparams` over
    it; the class's ``plain``/``residual``/``sbx`` keys go to `plain_overrides`/
    `residual_overrides`/`sbx_overrides`.
    What the file writes for an env id stays as written."""
    from inertial_gym.envs import registered_vehicles, with_version

    with open(path if path is not None else hyperparams_path(algo)) as file:
        table = yaml.safe_load(file) or {}
    for spec in registered_vehicles():
        env = spec.env
        own = copy.deepcopy(env.hyperparams.get(algo.lower(), {}))
        runs = {key: own.pop(key) for key in RUN_KEYS if key in own}
        for version in range(env.version + 1):
            env_id = with_version(spec.env_id, version)
            if env_id in table:
                continue
            entry = copy.deepcopy(revision_default(table, env.first_revision + version))
            if version == env.version:
                entry.update(own)
            table[env_id] = entry
        for key, value in runs.items():
            table.setdefault(f"{key}_overrides", {}).setdefault(spec.env_id, value)
    return table
