# Hyperparameters of scripts/train.py, in the spirit of the RL Zoo's files.
#
# `default` holds what every run starts from; `envs.<id>` overrides it per env, `residual`
# overrides both when --residual is given, and the command line (--timesteps, --n-envs, --set)
# overrides everything. Under `PPO`, `SAC` and `TD3` are the keyword arguments of that
# stable-baselines3 class (policy_kwargs included); the other keys are train.py's own:
#   algo          PPO (default), SAC or TD3
#   n_envs        parallel envs (SubprocVecEnv when > 1)
#   n_timesteps   env steps in all (summed over the parallel envs)
#   normalize     VecNormalize on observations and rewards (its statistics are saved with the model)
#   mismatch      the env's `mismatch` keyword during training, e.g. {mass: [0.8, 1.2]}
#   eval_freq     env steps between evaluations (EvalCallback keeps the best model)
#   eval_episodes episodes per evaluation
#   checkpoint_freq  env steps between checkpoints (for --resume)
#
# The budgets fit a 2-core machine: each env's default run ends in about 20 minutes or less
# (see results/README.md for the figures). With more cores, raise n_envs and n_timesteps.

default:
  algo: PPO
  n_envs: 2
  n_timesteps: 1000000
  normalize: true
  mismatch: {mass: [0.8, 1.2], inertia: [0.8, 1.2]}
  eval_freq: 50000
  eval_episodes: 5
  checkpoint_freq: 100000
  PPO:
    n_steps: 1024
    batch_size: 256
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.99
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0
    policy_kwargs: {net_arch: [64, 64], log_std_init: -0.5}
  SAC:
    learning_rate: 3.0e-4
    buffer_size: 300000
    batch_size: 256
    learning_starts: 5000
    gamma: 0.99
    tau: 0.005
    train_freq: 1
    gradient_steps: 1
    policy_kwargs: {net_arch: [64, 64]}
  TD3:
    learning_rate: 1.0e-3
    buffer_size: 300000
    batch_size: 256
    learning_starts: 5000
    gamma: 0.99
    train_freq: 1
    gradient_steps: 1
    policy_kwargs: {net_arch: [64, 64]}

envs:
  inertial_gym/Quadrotor-v0:
    n_timesteps: 1000000
  inertial_gym/Hexarotor-v0:
    n_timesteps: 800000
  inertial_gym/Helicopter-v0:
    n_timesteps: 800000
  inertial_gym/Parallelepiped-v0:
    n_timesteps: 1000000
  inertial_gym/RollingDisk-v0:
    n_timesteps: 400000
  inertial_gym/Torpedo-v0:
    n_timesteps: 600000

# With --residual the policy learns a correction of at most `residual_scale` per actuator on top
# of the baseline; a small initial exploration noise keeps the first rollouts near the baseline.
residual:
  residual_scale: 0.2
  n_timesteps: 300000
  PPO:
    policy_kwargs: {net_arch: [64, 64], log_std_init: -1.5}
