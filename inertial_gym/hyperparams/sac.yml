# SAC hyperparameters of the inertial_gym envs, in the RL Zoo's per-env format (see
# ppo.yml for the keys):
#
#   python -m rl_zoo3.train --algo sac --env inertial_gym/Torpedo-v0 \
#       --gym-packages inertial_gym.envs --conf-file inertial_gym/hyperparams/sac.yml
#   python scripts/train.py --env inertial_gym/Torpedo-v0 --algo SAC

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
# MLP 256x256.
# Measured on the quadrotor (results/sweeps/quadrotor.json, trial I): 740 steps/s on this 2-core
# machine, against PPO's 7,000-8,400, so the 15-minute budget is 6e5 steps; at 400k steps its
# evaluation return was 740, PPO's 1,362 at the same steps (PPO, not SAC, is the chosen algorithm)
default_v2: &default_v2
  <<: *default
  n_envs: 64
  n_timesteps: !!float 6e5
  buffer_size: 1000000
  gradient_steps: 4
  policy_kwargs: {net_arch: [256, 256]}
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
  n_timesteps: !!float 4e5  # its env steps cost 20 MuJoCo steps each
inertial_gym/Torpedo-v2:
  <<: *default_v2

residual:
  residual_scale: 0.2
  n_timesteps: !!float 3e5
