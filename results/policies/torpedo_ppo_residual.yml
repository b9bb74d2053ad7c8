env: inertial_gym/Torpedo-v2
algo: PPO
residual_scale: 0.2
residual_deadband: 0.25
residual_baseline: {}
residual_penalty: 0.0
critic_warmup: 0
normalize: true
mismatch: &id001
  mass:
  - 0.8
  - 1.2
  inertia:
  - 0.8
  - 1.2
env_kwargs:
  mismatch: *id001
n_timesteps: 1000000
n_envs: 64
vec_env: batched
seed: 0
init_from: null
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
command: python scripts/train.py --env inertial_gym/Torpedo-v2 --residual --set residual_deadband=0.25
  --out runs/torpedo_residual_deadband --no-progress
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0
trained_timesteps: 600000
run_timesteps: 1003520
run_wall_clock_s: 456.2
