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
# env (train.py's default): SAC's v2 settings (sac.yml: 64 worlds, 16 gradient steps per env
# step of the 64 worlds, 10-step returns from a 200k-step buffer, raw rewards, 1M steps) with
# Gaussian exploration noise of σ 0.1 per world and actuator (the RL Zoo's noise_type/noise_std;
# without them SB3's TD3 explores with none), learning rate 1e-3, MLP 64x64. With one-step
# returns TD3 stopped, as SAC did, at half the baseline's return (results/README.md, "SAC and
# TD3"). With 10-step returns sbx's TD3 (--lib sbx) learns every env, the rolling disk on each
# seed (where one SAC seed in three never stands): results/offpolicy/*_td3_sbx.json,
# results/README.md "TD3 with 10-step returns".
default_v2: &default_v2
  <<: *default
  n_envs: 64
  n_timesteps: !!float 1e6
  normalize: {norm_obs: true, norm_reward: false}
  buffer_size: 200000
  gradient_steps: 16
  n_steps: 10
  noise_type: normal
  noise_std: 0.1
# The v2 envs' entries: default_v2 with each vehicle's own settings over it (its env class's
# `hyperparams`; --conf-file inertial_gym.hyperparams.td3 for the RL Zoo).

residual:
  residual_scale: 0.2
  n_timesteps: !!float 3e5
