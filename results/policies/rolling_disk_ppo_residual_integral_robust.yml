env: inertial_gym/RollingDisk-v2
algo: PPO
residual_scale: 0.2
residual_deadband: 0.1
residual_baseline:
  integral: true
residual_penalty: 0.0
critic_warmup: 300000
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
n_timesteps: 600000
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
command: python scripts/train.py --env inertial_gym/RollingDisk-v2 --residual --baseline
  integral --perturbed --no-progress --checkpoint-freq 300000
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0
trained_timesteps: 200000
run_timesteps: 602112
run_wall_clock_s: 377.6
