"""The TD3 table for the RL Zoo: `--conf-file inertial_gym.hyperparams.td3` (see the package)."""

from inertial_gym.hyperparams import zoo_table

hyperparams = zoo_table("td3")
