# SAC hyperparameters of the inertial_gym envs, in the RL Zoo's per-env format (see
# ppo.yml for the keys):
#
#   python -m rl_zoo3.train --algo sac --env inertial_gym/Torpedo-v2 \
#       --gym-packages inertial_gym.envs --conf-file inertial_gym.hyperparams.sac
#   python scripts/train.py --env inertial_gym/Torpedo-v2 --algo SAC

default: &default
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: true
  env_kwargs: {mismatch: {mass: [0.8, 1.2], inertia: [0.8, 1.2]}}
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: {net_arch: [64, 64]}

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

# v1: the reward of REWARD_WEIGHTS[1] (see the envs' Version History)
inertial_gym/Quadrotor-v1:
  <<: *default
inertial_gym/Hexarotor-v1:
  <<: *default
  n_timesteps: !!float 8e5
inertial_gym/Helicopter-v1:
  <<: *default
  n_timesteps: !!float 8e5
inertial_gym/Parallelepiped-v1:
  <<: *default
inertial_gym/RollingDisk-v1:
  <<: *default
  n_timesteps: !!float 4e5
inertial_gym/Torpedo-v1:
  <<: *default
  n_timesteps: !!float 6e5

# v2: the reward of REWARD_WEIGHTS[2] (see the envs' Version History), on the native batched
# env (train.py's default): 64 worlds, 4 gradient steps per env step of the 64 worlds, buffer 1e6,
# MLP 64x64, a 15-minute budget on one core of this 2-core machine. The sweep on the quadrotor
# (results/sweeps/quadrotor_sac.json): with 256x256 (trial I) 740 steps/s, 0.6M steps in the
# budget, return 740 at 0.4M; with 64x64 (S1) 2,030 steps/s, 1.8M steps, return 1,896 on the 50
# fresh episodes; with 64x64 and 16 gradient steps (S2) 590 steps/s, return 1,375 at 0.4M steps
# but 0.5M in the budget (1,515). None succeeds in an episode within 15 minutes, where PPO passes
# 90 % in 3 (PPO, not SAC, is the chosen algorithm).
default_v2: &default_v2
  <<: *default
  n_envs: 64
  n_timesteps: !!float 1.8e6
  buffer_size: 1000000
  gradient_steps: 4
  policy_kwargs: {net_arch: [64, 64]}
# The v2 envs' entries: default_v2 with each vehicle's own settings over it (its env class's
# `hyperparams`; --conf-file inertial_gym.hyperparams.sac for the RL Zoo).

residual:
  residual_scale: 0.2
  n_timesteps: !!float 3e5
