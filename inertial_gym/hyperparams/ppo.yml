# PPO hyperparameters of the inertial_gym envs, in the RL Zoo's per-env format (rl_zoo3 reads
# the entry named by --env; `inertial_gym.training` reads the same file):
#
#   python -m rl_zoo3.train --algo ppo --env inertial_gym/Quadrotor-v0 \
#       --gym-packages inertial_gym.envs --conf-file scripts/hyperparams.yml
#   python scripts/train.py --env inertial_gym/Quadrotor-v0            # the same entry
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

inertial_gym/Quadrotor-v2:
  <<: *default_v2
inertial_gym/Hexarotor-v2:
  <<: *default_v2
inertial_gym/Helicopter-v2:
  <<: *default_v2
inertial_gym/Parallelepiped-v2:
  <<: *default_v2
inertial_gym/RollingDisk-v2:
  <<: *default_v2
  n_timesteps: !!float 2e6  # an env step is 20 MuJoCo steps: 2,200 steps/s with both cores to
                            # itself (15 min), about 1,000 with one core of two. 1M steps gave
                            # 0 %; a 3M run passed 90 % at 1.8M (results/README.md)
inertial_gym/Torpedo-v2:
  <<: *default_v2
  n_timesteps: !!float 5e6  # 3M steps left seed 1 at 44 % (its curve still rising) and the
                            # seeds' score at 0.85; 5M: 100 % on all 3 seeds, score 0.97
                            # (results/README.md); about 12 min with both cores

# This project's keys for a plain run (train.py and learning_curves.py read them; the RL Zoo
# reads only the env entries above, whose keys all go to the SB3 class). normalize_until: the
# fraction of the run after which the VecNormalize statistics stay fixed. Two of the
# quadrotor's seeds declined from 100 % to 80 % (evaluations during training) between 2M and
# 3M steps: the best model's network kept its level under the statistics of later
# checkpoints but not the other way round; the statistics drift while the learning rate
# decays to 0 (results/README.md, "Late decline", results/learning/drift/).
plain_overrides:
  inertial_gym/Quadrotor-v2:
    normalize_until: 0.5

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
# Per env, over the residual entry: where the baseline needs no help on the mass and inertia it
# is trained on (the parallelepiped's error dynamics do not depend on the inertia; the torpedo's
# buoyancy follows its mass), an exploration noise below the deadband (log σ = -3: σ = 0.05)
# keeps the rollouts at the baseline. With log σ = -1.5 the first 200k steps took the
# parallelepiped's evaluations from the baseline's 100 % to 15 % and the torpedo's to 10 %
# (results/README.md).
residual_overrides:
  inertial_gym/Parallelepiped-v2: &quiet
    n_timesteps: !!float 1e6
    policy_kwargs: {net_arch: [64, 64], log_std_init: -3.0}
  # the torpedo's residual policies, with a deadband of 0.1 (with or without a 300k-step critic
  # warm-up or a penalty of 1 on the correction's mean square), put 0.16 on the fourth actuator
  # and held 0.8-2.7 cm where the baseline holds 0.1-0.3 mm; returns 5,491 against its 5,494,
  # a difference no evaluation resolves. With 0.25 it adds nothing: the baseline exactly
  inertial_gym/Torpedo-v2:
    <<: *quiet
    residual_deadband: 0.25
  # the rolling disk's residual runs moved it off its baseline (70 % success, 0.21 m, with
  # log σ = -1.5 or -3) until the critic learnt first: 300k steps with the actor frozen
  inertial_gym/RollingDisk-v2:
    n_timesteps: !!float 6e5
    policy_kwargs: {net_arch: [64, 64], log_std_init: -3.0}
    critic_warmup: !!float 3e5
