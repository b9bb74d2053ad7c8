env: inertial_gym/RollingDisk-v2
algo: PPO
residual_scale: null
normalize: true
mismatch:
  mass:
  - 0.8
  - 1.2
  inertia:
  - 0.8
  - 1.2
n_timesteps: 2000000
n_envs: 64
vec_env: batched
seed: 0
algo_kwargs:
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  learning_rate: lin_3e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch:
    - 64
    - 64
    log_std_init: -0.5
command: python scripts/learning_curves.py --env inertial_gym/RollingDisk-v2 --seeds
  0
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0
trained_timesteps: 2000000
run_timesteps: 2002944
run_wall_clock_s: 2177.8
