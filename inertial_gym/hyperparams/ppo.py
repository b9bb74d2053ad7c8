"""The PPO table for the RL Zoo: `--conf-file inertial_gym.hyperparams.ppo` (see the package)."""

from inertial_gym.hyperparams import zoo_table

hyperparams = zoo_table("ppo")
