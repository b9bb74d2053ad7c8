env: inertial_gym/RollingDisk-v2
algo: PPO
residual_scale: null
residual_deadband: null
residual_baseline: null
residual_penalty: null
critic_warmup: 0
normalize: true
mismatch: &id001
  mass:
  - 0.75
  - 1.25
  inertia:
  - 0.75
  - 1.25
  actuator_gain:
  - 0.75
  - 1.1
env_kwargs:
  mismatch: *id001
  push:
    force: 2.0
    torque: 0.0
    rate: 0.2
    duration: 0.2
  sensor_noise:
    position: 0.01
    attitude: 0.005
    velocity: 0.02
    rate: 0.01
  actuator_lag:
  - 0.0
  - 0.07500000000000001
  action_delay:
  - 0
  - 1
n_timesteps: 1000000
n_envs: 64
vec_env: batched
seed: 0
init_from: results/policies/rolling_disk_ppo.zip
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
command: python scripts/train.py --env inertial_gym/RollingDisk-v2 --perturbed --timesteps
  1000000 --init-from results/policies/rolling_disk_ppo.zip --out runs/rolling_disk_ppo_robust
  --no-progress --checkpoint-freq 500000
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0
trained_timesteps: 200000
run_timesteps: 1003520
run_wall_clock_s: 921.5
