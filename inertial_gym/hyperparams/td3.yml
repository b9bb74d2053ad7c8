# TD3 hyperparameters of the inertial_gym envs, in the RL Zoo's per-env format (see
# ppo.yml for the keys):
#
#   python -m rl_zoo3.train --algo td3 --env inertial_gym/Torpedo-v2 \
#       --gym-packages inertial_gym.envs --conf-file inertial_gym.hyperparams.td3
#   python scripts/train.py --env inertial_gym/Torpedo-v2 --algo TD3
#
# noise_type / noise_std: the RL Zoo's exploration noise on TD3's deterministic action
# (normal or ornstein-uhlenbeck, σ per actuator in action units, drawn apart for each world).

default: &default
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: true
  env_kwargs: {mismatch: {mass: [0.8, 1.2], inertia: [0.8, 1.2]}}
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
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
# env (train.py's default): 64 worlds, 8 gradient steps per env step of the 64 worlds, buffer
# 1e6, learning rate 1e-3, Gaussian exploration noise of σ 0.1 per world and actuator (the RL
# Zoo's noise_type/noise_std; without them SB3's TD3 explores with none), MLP 64x64, about what
# 15 minutes of one core of this 2-core machine runs. On the quadrotor
# (results/sweeps/quadrotor_offpolicy.json, trial T2): 1,030 steps/s, return 2,218 (score
# 0.49) on the 50 fresh episodes after 0.7M steps in 11 minutes, the best off-policy result in
# the budget (SAC's best 1,896 in 15 minutes; 4 gradient steps, T1: 2,091 at 1.0M), no success:
# PPO passes 90 % in 3 minutes and stays the chosen algorithm.
default_v2: &default_v2
  <<: *default
  n_envs: 64
  n_timesteps: !!float 9e5
  buffer_size: 1000000
  gradient_steps: 8
  noise_type: normal
  noise_std: 0.1
# The v2 envs' entries: default_v2 with each vehicle's own settings over it (its env class's
# `hyperparams`; --conf-file inertial_gym.hyperparams.td3 for the RL Zoo).

residual:
  residual_scale: 0.2
  n_timesteps: !!float 3e5
