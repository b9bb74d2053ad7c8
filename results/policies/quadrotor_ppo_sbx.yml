env: inertial_gym/Quadrotor-v2
algo: PPO
library: sbx
residual_scale: null
residual_deadband: null
residual_baseline: null
residual_penalty: null
critic_warmup: 0
normalize: true
normalize_until: 0.5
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
  n_epochs: 5
  learning_rate: 0.003
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch:
    - 64
    - 64
    log_std_init: -0.5
action_noise: null
command: python scripts/learning_curves.py --env inertial_gym/Quadrotor-v2 --seeds
  0 --lib sbx
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0
  sbx: 0.28.0
  jax: 0.10.2
trained_timesteps: 999680
run_timesteps: 1003520
run_wall_clock_s: 77.5
