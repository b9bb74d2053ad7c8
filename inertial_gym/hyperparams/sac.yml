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
# env (train.py's default): 64 worlds, 16 gradient steps per env step of the 64 worlds,
# 10-step returns from a 200k-step buffer, raw rewards (observations normalised only), MLP
# 64x64. One-step returns stop every SAC and TD3 run on the quadrotor at about half the
# baseline's return, hovering where they start: the action reaches the position through four
# integrations (torque, rate, tilt, velocity), about 25 steps of 0.02 s, too far for one-step
# bootstrapping from a critic that errs by about 0.9 per step. With 10-step returns sbx's SAC
# (--lib sbx) passes 90 % success in training after 0.3-0.9M steps, 2.5-12 minutes of one
# core; its best models: the quadrotor 99 % +- 2 % over 5 seeds, the hexarotor, box, helicopter
# and torpedo 92-100 % on each of 3, the rolling disk 100 %, 0 % and 96 % (one seed never
# stands; results/offpolicy/, results/README.md "SAC on every env"). SB3's SAC runs the same
# entries (and rl_zoo3 --algo sac; python -m inertial_gym.zoo --algo sac runs sbx's).
default_v2: &default_v2
  <<: *default
  n_envs: 64
  n_timesteps: !!float 1e6
  normalize: {norm_obs: true, norm_reward: false}
  buffer_size: 200000
  gradient_steps: 16
  n_steps: 10
  policy_kwargs: {net_arch: [64, 64]}
# The v2 envs' entries: default_v2 with each vehicle's own settings over it (its env class's
# `hyperparams`; --conf-file inertial_gym.hyperparams.sac for the RL Zoo).

residual:
  residual_scale: 0.2
  n_timesteps: !!float 3e5
