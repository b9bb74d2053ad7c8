"""The RL Zoo's training with sbx's algorithms (JAX): `python -m inertial_gym.zoo` takes
`python -m rl_zoo3.train`'s arguments, and runs its `train` with ``--algo ppo``, ``sac`` and
``td3`` taken from sbx (the "sbx" and "zoo" extras):

    python -m inertial_gym.zoo --algo sac --env inertial_gym/Quadrotor-v2 \\
        --gym-packages inertial_gym.envs --conf-file inertial_gym.hyperparams.sac

The RL Zoo picks its algorithm class from the table `rl_zoo3.utils.ALGOS`; this module puts
sbx's classes there (`zoo_algorithms`) and runs the RL Zoo's own command line, so its
hyperparameter files, VecNormalize, evaluations and folders are the RL Zoo's. Each class saves
itself as the stable-baselines3 model it equals (`inertial_gym.libraries.save_sb3`), as
`inertial_gym.training.train` saves an sbx run: the zips are plain SB3 ones, which
`inertial_gym.policies.load_policy`, SB3 and the RL Zoo's `enjoy` read without running code
from them. So an RL Zoo run of sbx cannot go on from its own zips (``-i``, which needs sbx's
format): the classes refuse to load, with that reason; `inertial_gym.training.train
(resume=True)` keeps sbx checkpoints for that.

sbx's PPO gets the policy `train` gives it (`inertial_gym.libraries.sbx_policy`). The RL Zoo
runs each env of ``n_envs`` as its own single env (SB3's DummyVecEnv), not the package's batched
env: the same algorithm and settings as ``inertial-gym train --lib sbx``, a slower run.
"""

from __future__ import annotations

import sys
from typing import Any

from inertial_gym import libraries


def zoo_algorithms() -> dict[str, type]:
    """The RL Zoo's names ("ppo", "sac", "td3") of sbx's exportable algorithms
    (`libraries.EXPORTABLE`), as classes that save SB3 zips and refuse to load."""
    table = {}
    for name in libraries.EXPORTABLE:
        base = libraries.algorithm_class("sbx", name)

        def __init__(self, policy: Any, env: Any, *args: Any, _base: type = base, **kwargs: Any):
            _base.__init__(self, libraries.sbx_policy(_base, policy), env, *args, **kwargs)

        def save(self, path: Any, *args: Any, **kwargs: Any) -> None:
            libraries.save_sb3(self, path)  # exclude/include apply to sbx's format only

        def load(cls, path: Any, *args: Any, **kwargs: Any) -> Any:
            raise ValueError(
                f"{path}: an RL Zoo run of sbx saves SB3 zips, which sbx cannot load; go on "
                "with inertial_gym.training.train(..., library='sbx', resume=True), or load "
                "the zip with inertial_gym.policies.load_policy (or SB3's "
                f"{cls.__name__}.load) to run it"
            )

        table[name.lower()] = type(
            name,
            (base,),
            {
                "__init__": __init__,
                "save": save,
                "load": classmethod(load),
                "__module__": __name__,
                "__doc__": f"sbx's {name} for the RL Zoo, saved as SB3's {name}.",
            },
        )
    return table


def main(argv: list[str] | None = None) -> None:
    """rl_zoo3.train's command line (`argv`, default the process's) with sbx's algorithms."""
    # imported here: importing rl_zoo3 patches Gymnasium's TimeLimit for the whole process
    try:
        import rl_zoo3.train
        import rl_zoo3.utils
    except ImportError as error:
        raise ImportError(f"pip install 'inertial-gym[zoo,sbx]' ({error})") from None
    rl_zoo3.utils.ALGOS.update(zoo_algorithms())  # the dict rl_zoo3's ExperimentManager reads
    sys.argv = ["python -m inertial_gym.zoo", *(sys.argv[1:] if argv is None else argv)]
    rl_zoo3.train.train()


if __name__ == "__main__":
    main()
