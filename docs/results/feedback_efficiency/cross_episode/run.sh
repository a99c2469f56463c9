#!/bin/bash
# 2,000 agent-level Assignment (and Crossing) queries drawn uniformly by active-learn (one round:
# --initial 2000 --budget 2000), each fitted on every label (10 % carved per member for early
# stopping, no 20 % held-out split as fit-reward keeps) as an ensemble of gnn_gru with min_steps
# 4000, with and without the cross-episode term (cross_episode_weight 1), on two pools (rollout
# seeds 301, the tuning data, and 303, the confirmation), every model scored on every agent-level
# pair of the 3,000 held-out episodes of seed 302; beside them one gnn_gru with fit-reward's
# defaults and the cross-episode term on the whole pool of 301; then the base policy fine-tuned on
# pool 301's Assignment ensemble with the term at the main job's budget (lambda 5, seeds 1-3). Run
# from the repository root; a step whose output exists is skipped:
#   OUT=DIR bash docs/results/feedback_efficiency/cross_episode/run.sh
set -euo pipefail
: "${OUT:?}"
P=build/bin/prefmarl
mkdir -p "$OUT"
held=$OUT/held302.h5
for s in 301 303; do
  [ -f "$OUT/pool$s.h5" ] || $P rollout --policy models/base/policy.h5 --episodes 10000 --seed $s --num-envs 250 --threads 2 --out "$OUT/pool$s.h5"
done
[ -f "$held" ] || $P rollout --policy models/base/policy.h5 --episodes 3000 --seed 302 --out "$held"
for c in assignment crossing; do
  [ -f "$OUT/held302.$c.jsonl" ] || $P label --episodes "$held" --evaluator "$c" --out "$OUT/held302.$c.jsonl"
done
score() {  # run criterion
  [ -f "$OUT/$1.score.txt" ] || $P score-reward --model "$OUT/$1/reward_model.h5" --episodes "$held" --labels "$OUT/held302.$2.jsonl" > "$OUT/$1.score.txt"
}
q2000() {  # run pool criterion members [active-learn flags...]
  local run=$1 pool=$2 c=$3 k=$4; shift 4
  [ -f "$OUT/$run/summary.json" ] || $P active-learn --pool "$pool" --heldout "$held" --evaluator "$c" --selector uniform \
    --ensemble "$k" --model gnn_gru --initial 2000 --batch 1 --budget 2000 --set min_steps=4000 --set threads=2 "$@" --out "$OUT/$run"
  score "$run" "$c"
}
for s in 301 303; do
  q2000 assignment${s}_e3 "$OUT/pool$s.h5" assignment 3
  q2000 assignment${s}_e3_cross "$OUT/pool$s.h5" assignment 3 --set cross_episode_weight=1
done
q2000 assignment301_e5 "$OUT/pool301.h5" assignment 5
q2000 assignment301_single_cross1 "$OUT/pool301.h5" assignment 1 --set cross_episode_weight=1
q2000 assignment301_single_cross0.3 "$OUT/pool301.h5" assignment 1 --set cross_episode_weight=0.3
q2000 crossing301_e3 "$OUT/pool301.h5" crossing 3
q2000 crossing301_e3_cross "$OUT/pool301.h5" crossing 3 --set cross_episode_weight=1
[ -f "$OUT/pool301.assignment.jsonl" ] || $P label --episodes "$OUT/pool301.h5" --evaluator assignment --out "$OUT/pool301.assignment.jsonl"
[ -f "$OUT/assignment301_whole_cross/summary.json" ] || $P fit-reward --episodes "$OUT/pool301.h5" --labels "$OUT/pool301.assignment.jsonl" \
  --model gnn_gru --set threads=2 --set cross_episode_weight=1 --out "$OUT/assignment301_whole_cross"
score assignment301_whole_cross assignment
. docs/results/finetune_runs.sh  # quick (the main job's budget) and finetune
for s in 1 2 3; do
  finetune "$OUT/ft/assignment301_e3_cross_s$s" "$OUT/assignment301_e3_cross/reward_model.h5" 5 "$s" "${quick[@]}"
done
