env: inertial_gym/RollingDisk-v0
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
n_timesteps: 250000
n_envs: 2
seed: 0
algo_kwargs:
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  learning_rate: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch:
    - 64
    - 64
    log_std_init: -0.5
command: python scripts/train.py --env inertial_gym/RollingDisk-v0 --timesteps 250000
  --no-subprocess --no-progress --seed 0 --out runs/rolling_disk_ppo
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0
trained_timesteps: 200000
run_timesteps: 251904
run_wall_clock_s: 343.0
