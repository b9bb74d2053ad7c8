#!/usr/bin/env bash
# The training runs behind results/ (the latest envs): plain PPO with 3 seeds per env and
# residual PPO with one, each with the package's hyperparameters (inertial_gym/hyperparams/ppo.yml:
# 3M steps, 2M for the rolling disk, 5M for the torpedo; `residual_v2` for the residual runs),
# the perturbed training, then the evaluation, the robustness table and the
# READMEs' summary. Two lanes of sequential runs, one per core of a 2-core machine; a run
# that a stop interrupted goes on from its newest checkpoint when this is run again, and a
# finished one is not run again.
#     bash results/train_all.sh         # about 4 hours on a 2-core machine
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL="${MUJOCO_GL:-egl}"
mkdir -p runs/logs results/policies
ENVS=(Quadrotor Hexarotor Helicopter Parallelepiped Torpedo RollingDisk)
plain() {  # ENV SEED: one seed's run and its evaluation (its own output folder: lanes in parallel)
  python3 scripts/learning_curves.py --env "inertial_gym/$1-v2" --seeds "$2" --no-progress \
    --out "runs/learning/out_$1_$2" --policies "runs/learning/out_$1_$2/policies" \
    > "runs/logs/$1_ppo_seed$2.log" 2>&1
  echo "$(date +%T) done $1 seed $2"
}
residual() {  # ENV [ARGS]: the residual run; its best model to results/policies
  local env=$1 name
  shift
  name="$(echo "$env" | tr '[:upper:]' '[:lower:]')_ppo_residual"
  local resume=()
  [[ -d "runs/residual/$name/checkpoints" ]] && resume=(--resume)
  if [[ ! -f "runs/residual/$name/model.zip" ]]; then
    python3 scripts/train.py --env "inertial_gym/$env-v2" --residual --no-progress \
      --checkpoint-freq 500000 --out "runs/residual/$name" "${resume[@]}" "$@" \
      > "runs/logs/$name.log" 2>&1
  fi
  for ext in zip vecnormalize.pkl yml; do
    cp "runs/residual/$name/best_model.$ext" "results/policies/$name.$ext"
  done
  echo "$(date +%T) done $name"
}
(
  for env in "${ENVS[@]}"; do plain "$env" 0; done
  plain RollingDisk 2
  for env in Hexarotor Parallelepiped; do residual "$env"; done
) &
(
  for env in "${ENVS[@]}"; do plain "$env" 1; done
  for env in Quadrotor Hexarotor Helicopter Parallelepiped Torpedo; do plain "$env" 2; done
  for env in Helicopter Torpedo; do residual "$env"; done
  residual RollingDisk
  residual Quadrotor
) &
wait
# trained with every perturbation randomised (train.py --perturbed), for the robustness table:
# results/policies/<vehicle>_ppo[_residual[_integral]]_robust. The multirotors from scratch;
# the helicopter, the torpedo, the box and the disk staged from their nominal policy
# (--init-from: from scratch the helicopter learnt nothing in 3M steps); the quadrotor's
# second stage on the harder end of the ranges (--perturbed hard)
robust() {  # NAME ARGS: a run into runs/NAME (unless done) and its best model to results/policies
  local name=$1
  shift
  if [[ ! -f "runs/$name/model.zip" ]]; then
    python3 scripts/train.py --no-progress --checkpoint-freq 500000 --out "runs/$name" "$@" \
      > "runs/logs/$name.log" 2>&1
  fi
  for ext in zip vecnormalize.pkl yml; do
    cp "runs/$name/best_model.$ext" "results/policies/$name.$ext"
  done
  echo "$(date +%T) done $name"
}
(
  # (normalize_until=null: these two were trained before ppo.yml's plain_overrides froze the
  # quadrotor's statistics at half the run; with it they would not be the committed runs)
  robust quadrotor_ppo_robust --env inertial_gym/Quadrotor-v2 --perturbed --set normalize_until=null
  robust quadrotor_ppo_robust_hard --env inertial_gym/Quadrotor-v2 --perturbed hard \
    --init-from results/policies/quadrotor_ppo_robust.zip --timesteps 2000000 \
    --set learning_rate=lin_1e-4 normalize_until=null
  robust hexarotor_ppo_robust --env inertial_gym/Hexarotor-v2 --perturbed
  robust quadrotor_ppo_residual_robust --env inertial_gym/Quadrotor-v2 --residual --perturbed
  robust parallelepiped_ppo_robust --env inertial_gym/Parallelepiped-v2 --perturbed \
    --init-from results/policies/parallelepiped_ppo.zip --timesteps 2000000
  for env in Torpedo Parallelepiped; do
    robust "$(echo "$env" | tr '[:upper:]' '[:lower:]')_ppo_residual_integral_robust" \
      --env "inertial_gym/$env-v2" --residual --baseline integral --perturbed
  done
  robust helicopter_ppo_residual_integral_robust --env inertial_gym/Helicopter-v2 --residual \
    --baseline integral --perturbed --timesteps 1500000
) &
(
  robust helicopter_ppo_robust --env inertial_gym/Helicopter-v2 --perturbed \
    --init-from results/policies/helicopter_ppo.zip
  robust torpedo_ppo_robust --env inertial_gym/Torpedo-v2 --perturbed \
    --init-from results/policies/torpedo_ppo.zip --timesteps 2000000
  robust quadrotor_ppo_residual_integral_robust --env inertial_gym/Quadrotor-v2 --residual \
    --baseline integral --perturbed
  robust hexarotor_ppo_residual_integral_robust --env inertial_gym/Hexarotor-v2 --residual \
    --baseline integral --perturbed --timesteps 2000000
  robust rolling_disk_ppo_robust --env inertial_gym/RollingDisk-v2 --perturbed \
    --init-from results/policies/rolling_disk_ppo.zip --timesteps 1000000
  robust rolling_disk_ppo_residual_integral_robust --env inertial_gym/RollingDisk-v2 --residual \
    --baseline integral --perturbed
) &
wait
# every env's seeds together: the curves, the table, the best seed's policy into results/policies
python3 scripts/learning_curves.py --env $(printf 'inertial_gym/%s-v2 ' "${ENVS[@]}") --no-train
python3 scripts/evaluate.py --episodes 10
python3 scripts/robustness.py --episodes 10 --no-progress
python3 scripts/summarize_results.py
