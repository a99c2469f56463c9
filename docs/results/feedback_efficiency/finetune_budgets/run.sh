#!/bin/bash
# Fine-tunes the base policy on Crossing reward models of several query budgets and both levels
# (the round models of a bench_feedback_efficiency run, LEVELS) and on one fitted to a whole
# 10,000-episode labelled pool (POOL), two seeds each, plus the continued control (lambda 0); each
# policy evaluated greedily on 500 episodes. Run from the repository root:
#   LEVELS=DIR POOL=DIR OUT=DIR bash docs/results/feedback_efficiency/finetune_budgets/run.sh
set -euo pipefail
: "${LEVELS:?}" "${POOL:?}" "${OUT:?}"
P=build/bin/prefmarl
mkdir -p "$OUT"
R=$LEVELS/runs
if [ ! -f "$OUT/full/reward_model.h5" ]; then
  $P fit-reward --episodes "$POOL/pool301.h5" --labels "$POOL/pool301.crossing.jsonl" --model gnn_gru --out "$OUT/full"
fi
declare -A M=( [agent450]=$R/crossing_agent_uniform_oracle_seed1/checkpoints/step_000000000450.h5
               [agent1000]=$R/crossing_agent_uniform_oracle_seed1/checkpoints/step_000000001000.h5
               [team450]=$R/crossing_team_uniform_oracle_seed1/checkpoints/step_000000000450.h5
               [team1000]=$R/crossing_team_uniform_oracle_seed1/checkpoints/step_000000001000.h5
               [full10000]=$OUT/full/reward_model.h5
               [continued]=$OUT/full/reward_model.h5 )
for tag in full10000 agent450 agent1000 team450 team1000 continued; do
  lambda=2
  [ "$tag" = continued ] && lambda=0
  for seed in 1 2; do
    out=$OUT/$tag.s$seed
    $P finetune --reward-model "${M[$tag]}" --lambda $lambda --out "$out" \
      --set total_env_steps=1000000 --set checkpoint_interval=1000000 --set algorithm.params.freeze_actor_steps=200000 \
      --set algorithm.params.batch_size=50000 --set algorithm.params.minibatch_size=2500 --set environment.params.num_envs=100 \
      --set seed=$seed --set evaluation.episodes=10
    $P evaluate --policy "$out/policy.h5" --episodes 500 --seed 20260000 --evaluator assignment --evaluator in_circle \
      --evaluator crossing --json > "$out.eval.json"
  done
done
