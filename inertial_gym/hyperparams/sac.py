"""The SAC table for the RL Zoo: `--conf-file inertial_gym.hyperparams.sac` (see the package)."""

from inertial_gym.hyperparams import zoo_table

hyperparams = zoo_table("sac")
