env: inertial_gym/Quadrotor-v2
algo: PPO
residual_scale: null
residual_deadband: null
residual_baseline: null
residual_penalty: null
critic_warmup: 0
normalize: true
mismatch: &id001
  mass:
  - 1.0
  - 1.25
  inertia:
  - 1.0
  - 1.25
  actuator_gain:
  - 0.75
  - 0.95
env_kwargs:
  mismatch: *id001
  wind:
    speed:
    - 2.0
    - 6.0
    gust: 1.0
    gust_time: 2.0
  sensor_noise:
    position: 0.01
    attitude: 0.005
    velocity: 0.02
    rate: 0.01
  actuator_lag:
  - 0.0375
  - 0.075
  action_delay:
  - 1
  - 1
n_timesteps: 2000000
n_envs: 64
vec_env: batched
seed: 0
init_from: results/policies/quadrotor_ppo_robust.zip
algo_kwargs:
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  learning_rate: lin_1e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch:
    - 64
    - 64
    log_std_init: -0.5
command: 'python scripts/train.py --env inertial_gym/Quadrotor-v2 --init-from results/policies/quadrotor_ppo_robust.zip
  --timesteps 2000000 --set learning_rate=lin_1e-4 env_kwargs={"mismatch": {"mass":
  [1.0, 1.25], "inertia": [1.0, 1.25], "actuator_gain": [0.75, 0.95]}, "wind": {"speed":
  [2.0, 6.0], "gust": 1.0, "gust_time": 2.0}, "sensor_noise": {"position": 0.01, "attitude":
  0.005, "velocity": 0.02, "rate": 0.01}, "actuator_lag": [0.0375, 0.075], "action_delay":
  [1, 1]} --out runs/quadrotor_ppo_robust_hard --no-progress --checkpoint-freq 500000'
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0
trained_timesteps: 1800000
run_timesteps: 2002944
run_wall_clock_s: 647.8
