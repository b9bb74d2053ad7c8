# PPO hyperparameters of the inertial_gym envs, in the RL Zoo's per-env format: the revisions'
# defaults, the residual entries and the older versions' entries; each vehicle's own settings
# for its latest version live in its env class (`hyperparams`). `inertial_gym.hyperparams`
# joins the two into the table rl_zoo3 and `inertial_gym.training` read:
#
#   python -m rl_zoo3.train --algo ppo --env inertial_gym/Quadrotor-v2 \
#       --gym-packages inertial_gym.envs --conf-file inertial_gym.hyperparams.ppo
#   python scripts/train.py --env inertial_gym/Quadrotor-v2            # the same entry
#
# Keys, as the RL Zoo reads them: n_envs (parallel envs), n_timesteps (env steps in all, summed
# over the envs), policy, normalize (VecNormalize on observations and rewards; its statistics
# are saved with the model), env_kwargs (the env's keywords: `mismatch` draws a new plant each
# episode), policy_kwargs; every other key is a keyword of stable_baselines3.PPO.
# `residual` is not an env: scripts/train.py --residual layers it over the env's entry (the RL
# Zoo never reads it). The budgets fit a 2-core machine (results/README.md has the figures).

default: &default
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: true
  env_kwargs: {mismatch: {mass: [0.8, 1.2], inertia: [0.8, 1.2]}}
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  learning_rate: !!float 3e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: {net_arch: [64, 64], log_std_init: -0.5}

inertial_gym/Quadrotor-v0:
  <<: *default
inertial_gym/Hexarotor-v0:
  <<: *default
  n_timesteps: !!float 8e5
inertial_gym/Helicopter-v0:
  <<: *default
  n_timesteps: !!float 8e5
inertial_gym/Parallelepiped-v0:
  <<: *default
inertial_gym/RollingDisk-v0:
  <<: *default
  n_timesteps: !!float 4e5
inertial_gym/Torpedo-v0:
  <<: *default
  n_timesteps: !!float 6e5

# v1: the reward of REWARD_WEIGHTS[1] (see the envs' Version History), trained on the native
# batched env (scripts/train.py's default --vec-env batched): 64 worlds, 64 steps each per update
# (about 7,000 env steps/s on 2 cores, results/README.md)
default_v1: &default_v1
  <<: *default
  n_envs: 64
  n_steps: 64
  batch_size: 1024

inertial_gym/Quadrotor-v1:
  <<: *default_v1
  n_timesteps: !!float 3e6
inertial_gym/Hexarotor-v1:
  <<: *default_v1
  n_timesteps: !!float 8e5
inertial_gym/Helicopter-v1:
  <<: *default_v1
  n_timesteps: !!float 8e5
inertial_gym/Parallelepiped-v1:
  <<: *default_v1
inertial_gym/RollingDisk-v1:
  <<: *default_v1
  n_timesteps: !!float 4e5
inertial_gym/Torpedo-v1:
  <<: *default_v1
  n_timesteps: !!float 6e5

# v2: the reward of REWARD_WEIGHTS[2] (see the envs' Version History), on the batched env as
# v1, with the learning rate decaying linearly to 0 (the RL Zoo's lin_ schedule): at a constant
# rate the quadrotor's policies settled 0.12 m off (0 % success after 3M steps), with the decay
# 100 % after 4M (results/README.md)
default_v2: &default_v2
  <<: *default_v1
  n_timesteps: !!float 3e6
  learning_rate: lin_3e-4

# The v2 envs' entries are default_v2 with each vehicle's own settings over it (its env class's
# `hyperparams`, e.g. the rolling disk's and the torpedo's budgets): `inertial_gym.hyperparams`
# joins them, and the RL Zoo reads that table (--conf-file inertial_gym.hyperparams.ppo).

# This project's keys for a plain run (train.py and learning_curves.py read them; the RL Zoo
# reads only the env entries, whose keys all go to the SB3 class), per env: `plain_overrides`,
# which the vehicles' `hyperparams["ppo"]["plain"]` fill (the quadrotor's normalize_until).

# With --residual the policy learns a correction of at most `residual_scale` per actuator on top
# of the baseline; a small initial exploration noise keeps the first rollouts near the baseline.
# `residual_v<N>`, where there is one, replaces `residual` for the envs of version N.
residual: &residual
  residual_scale: 0.2
  n_timesteps: !!float 3e5
  policy_kwargs: {net_arch: [64, 64], log_std_init: -1.5}
# v2: 300k steps left the residual policies worse than their baseline on most envs and plants;
# the quadrotor's with 3M steps was at least as good on the nominal, heavy, light and weak plants
# (results/README.md). Corrections within ±0.1 (policy units) add nothing (`residual_deadband`),
# so that the untrained policy is the baseline exactly and a trained one can keep its precision.
residual_v2:
  <<: *residual
  n_timesteps: !!float 3e6
  residual_deadband: 0.1
# Per env, over the residual entry: `residual_overrides`, which the vehicles'
# `hyperparams["ppo"]["residual"]` fill (the parallelepiped's, the torpedo's, the rolling disk's).
