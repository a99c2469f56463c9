#!/bin/bash
# Fine-tunes the base policy for one criterion on reward models of two query budgets (507 and
# 2,000) at both levels (round models of bench_feedback_efficiency runs: AGENT_RUN, TEAM_RUN), on a 10,000-episode
# model (FULL) and with lambda 0 (continued), SEEDS seeds each (TAGS: which of these); every policy played greedily on 500
# episodes. Run from the repository root:
#   CRITERION=assignment LAMBDA=10 STEPS=4000000 WARMUP=1000000 AGENT_RUN=DIR TEAM_RUN=DIR FULL=M.h5 OUT=DIR bash two_budgets.sh
set -euo pipefail
: "${CRITERION:?}" "${LAMBDA:?}" "${STEPS:?}" "${WARMUP:?}" "${AGENT_RUN:?}" "${TEAM_RUN:?}" "${FULL:?}" "${OUT:?}"
SEEDS=${SEEDS:-1 2}
TAGS=${TAGS:-continued full10000 agent507 agent2000 team507 team2000}
P=build/bin/prefmarl
mkdir -p "$OUT"
ck() { printf '%s/checkpoints/step_%012d.h5' "$1" "$2"; }
declare -A M=( [agent507]=$(ck "$AGENT_RUN" 507) [agent2000]=$(ck "$AGENT_RUN" 2000)
               [team507]=$(ck "$TEAM_RUN" 507) [team2000]=$(ck "$TEAM_RUN" 2000)
               [full10000]=$FULL [continued]=$FULL )
for tag in $TAGS; do
  lambda=$LAMBDA
  [ "$tag" = continued ] && lambda=0
  for seed in $SEEDS; do
    out=$OUT/$tag.s$seed
    [ -f "$out.eval.json" ] && continue
    resume=""
    [ -d "$out" ] && resume=--resume
    $P finetune --reward-model "${M[$tag]}" --lambda $lambda --out "$out" $resume \
      --set total_env_steps=$STEPS --set checkpoint_interval=$STEPS --set algorithm.params.freeze_actor_steps=$WARMUP \
      --set algorithm.params.batch_size=50000 --set algorithm.params.minibatch_size=2500 --set environment.params.num_envs=100 \
      --set seed=$seed --set evaluation.episodes=10 >> "$out.log" 2>&1
    $P evaluate --policy "$out/policy.h5" --episodes 500 --seed 20260000 --evaluator assignment --evaluator in_circle \
      --evaluator crossing --json > "$out.eval.json"
  done
done
