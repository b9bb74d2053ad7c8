#!/usr/bin/env bash
# The training runs behind results/v0/ (the -v0 envs): plain PPO and residual PPO on every env, in two lanes of
# sequential runs (this machine has 2 cores; one process per core, DummyVecEnv with 2 envs each,
# which measured faster than SubprocVecEnv here), then the best models copied to results/v0/policies.
#     bash results/v0/train_all.sh            # about 55 minutes on a 2-core machine
set -euo pipefail
cd "$(dirname "$0")/../.."
mkdir -p runs/logs results/v0/policies
train() {  # NAME ENV TIMESTEPS [--residual]
  local name=$1 env=$2 steps=$3; shift 3
  python3 scripts/train.py --env "$env" --timesteps "$steps" --no-subprocess --no-progress \
    --seed 0 --out "runs/$name" "$@" > "runs/logs/$name.log" 2>&1
  for ext in zip vecnormalize.pkl yml; do
    cp "runs/$name/best_model.$ext" "results/v0/policies/$name.$ext"
  done
  echo "$(date +%T) done $name: $(tail -n 1 "runs/logs/$name.log")"
}
(
  train quadrotor_ppo inertial_gym/Quadrotor-v0 800000
  train helicopter_ppo inertial_gym/Helicopter-v0 600000
  train rolling_disk_ppo inertial_gym/RollingDisk-v0 250000
  train quadrotor_ppo_residual inertial_gym/Quadrotor-v0 600000 --residual
  train helicopter_ppo_residual inertial_gym/Helicopter-v0 200000 --residual
  train rolling_disk_ppo_residual inertial_gym/RollingDisk-v0 100000 --residual
) &
(
  train parallelepiped_ppo inertial_gym/Parallelepiped-v0 600000
  train hexarotor_ppo inertial_gym/Hexarotor-v0 500000
  train torpedo_ppo inertial_gym/Torpedo-v0 400000
  train parallelepiped_ppo_residual inertial_gym/Parallelepiped-v0 200000 --residual
  train hexarotor_ppo_residual inertial_gym/Hexarotor-v0 600000 --residual
  train torpedo_ppo_residual inertial_gym/Torpedo-v0 150000 --residual
) &
wait
# Seed check of the quadrotor's residual policy (results/README.md, "Seeds"): two more seeds.
mkdir -p results/v0/seeds/seed1 results/v0/seeds/seed2
for seed in 1 2; do
  python3 scripts/train.py --env inertial_gym/Quadrotor-v0 --timesteps 600000 --no-subprocess \
    --no-progress --seed "$seed" --out "runs/quadrotor_ppo_residual_seed$seed" --residual \
    > "runs/logs/quadrotor_ppo_residual_seed$seed.log" 2>&1 &
done
wait
for seed in 1 2; do
  for ext in zip vecnormalize.pkl yml; do
    cp "runs/quadrotor_ppo_residual_seed$seed/best_model.$ext" \
      "results/v0/seeds/seed$seed/quadrotor_ppo_residual.$ext"
  done
done
