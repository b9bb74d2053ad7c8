env: inertial_gym/RollingDisk-v2
algo: PPO
residual_scale: 0.2
residual_deadband: 0.1
critic_warmup: 300000
normalize: true
mismatch:
  mass:
  - 0.8
  - 1.2
  inertia:
  - 0.8
  - 1.2
n_timesteps: 600000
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
    log_std_init: -3.0
command: 'python scripts/train.py --residual --no-progress --checkpoint-freq 500000
  --env inertial_gym/RollingDisk-v2 --timesteps 600000 --set policy_kwargs={net_arch:
  [64, 64], log_std_init: -3.0} critic_warmup=300000 --out runs/residual/rolling_disk_warmup'
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0
trained_timesteps: 200000
run_timesteps: 602112
run_wall_clock_s: 553.5
