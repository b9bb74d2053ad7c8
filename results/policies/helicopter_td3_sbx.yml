env: inertial_gym/Helicopter-v2
algo: TD3
library: sbx
residual_scale: null
residual_deadband: null
residual_baseline: null
residual_penalty: null
critic_warmup: 0
normalize: true
normalize_until: null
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
  learning_rate: 0.001
  buffer_size: 200000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  train_freq: 1
  gradient_steps: 16
  policy_kwargs:
    net_arch:
    - 64
    - 64
    use_sde: false
  n_steps: 10
action_noise:
  noise_type: normal
  noise_std: 0.1
command: python scripts/learning_curves.py --env inertial_gym/Helicopter-v2 --seeds
  0 --lib sbx
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0
  sbx: 0.28.0
  jax: 0.10.2
trained_timesteps: 899712
run_timesteps: 1000000
run_wall_clock_s: 397.0
