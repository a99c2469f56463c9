#!/bin/bash
# 2,000 agent-level queries against the whole 10,000-episode pool, per criterion: an ensemble of 3
# gnn_gru fitted on the first 2,000 labelled episodes of the pool (a uniform draw: rollout episodes
# are independent; min_steps 4000 for Crossing and Assignment, InCircle with the default schedule),
# against one gnn_gru with fit-reward's defaults on all 10,000; both scored on every agent-level
# pair of the held-out episodes, then the base policy fine-tuned on each at the main job's budget
# (quick.yaml's finetune settings: 300k steps, potential delivery, lambda 2 / 2 / 5, 500
# evaluation episodes) for SEEDS, beside the continued control;
# Assignment also at paper-full's budget (configs/finetune.yaml, potential, lambda 5) through a
# 32 / 1 / 32 / 32 bf16 student distilled on the whole pool. CONFIRM=1 fits the 2,000-query
# ensembles the other way round (on the held-out file's first 2,000 episodes, scored on the pool);
# ABLATION=1 adds an ensemble of 3 on the whole pool to the Assignment runs of both budgets;
# Q500=1 adds one gnn_gru (min_steps 1500) of the first 500 episodes at the main job's budget.
# Run from the repository root; each step is skipped when its output exists, so a stopped run
# continues:
#   OUT=DIR [SEEDS="1 2 3"] [PAPER_SEEDS="1 2"] [CONFIRM=1] [ABLATION=1] [Q500=1] bash docs/results/feedback_efficiency/queries2000/run.sh
set -euo pipefail
: "${OUT:?}"
SEEDS=${SEEDS:-1 2 3}
PAPER_SEEDS=${PAPER_SEEDS:-1 2}
P=build/bin/prefmarl
criteria="in_circle crossing assignment"
declare -A LAMBDA=([in_circle]=2 [crossing]=2 [assignment]=5) MIN_STEPS=([in_circle]=0 [crossing]=4000 [assignment]=4000)
mkdir -p "$OUT"
pool=$OUT/pool301.h5 held=$OUT/held302.h5
[ -f "$pool" ] || $P rollout --policy models/base/policy.h5 --episodes 10000 --seed 301 --num-envs 250 --threads 2 --out "$pool"
[ -f "$held" ] || $P rollout --policy models/base/policy.h5 --episodes 3000 --seed 302 --out "$held"
for c in $criteria; do
  for f in pool301 held302; do
    [ -f "$OUT/$f.$c.jsonl" ] || $P label --episodes "$OUT/$f.h5" --evaluator "$c" --out "$OUT/$f.$c.jsonl"
    head -n 2000 "$OUT/$f.$c.jsonl" > "$OUT/$f.$c.first2000.jsonl"
  done
done
fit() {  # out episodes labels [fit-reward flags...]
  local out=$1 episodes=$2 labels=$3; shift 3
  [ -f "$out/summary.json" ] || $P fit-reward --episodes "$episodes" --labels "$labels" --model gnn_gru --set threads=2 "$@" --out "$out"
}
score() {  # model episodes labels out
  [ -f "$4" ] || $P score-reward --model "$1" --episodes "$2" --labels "$3" --json > "$4"
}
for c in $criteria; do
  fit "$OUT/${c}_q2000" "$pool" "$OUT/pool301.$c.first2000.jsonl" --ensemble 3 --set min_steps="${MIN_STEPS[$c]}"
  fit "$OUT/${c}_full" "$pool" "$OUT/pool301.$c.jsonl"
  for m in q2000 full; do score "$OUT/${c}_$m/reward_model.h5" "$held" "$OUT/held302.$c.jsonl" "$OUT/${c}_$m.score.json"; done
done
. docs/results/finetune_runs.sh  # quick (the main job's budget) and finetune
for s in $SEEDS; do finetune "$OUT/ft/continued_s$s" "$OUT/assignment_full/reward_model.h5" 0 "$s" "${quick[@]}"; done
for c in $criteria; do for m in full q2000; do for s in $SEEDS; do
  finetune "$OUT/ft/${c}_${m}_s$s" "$OUT/${c}_$m/reward_model.h5" "${LAMBDA[$c]}" "$s" "${quick[@]}"
done; done; done
if [ "${Q500:-0}" = 1 ]; then
  for c in $criteria; do
    head -n 500 "$OUT/pool301.$c.jsonl" > "$OUT/pool301.$c.first500.jsonl"
    fit "$OUT/${c}_q500" "$pool" "$OUT/pool301.$c.first500.jsonl" --set min_steps=1500
    score "$OUT/${c}_q500/reward_model.h5" "$held" "$OUT/held302.$c.jsonl" "$OUT/${c}_q500.score.json"
    for s in $SEEDS; do finetune "$OUT/ft/${c}_q500_s$s" "$OUT/${c}_q500/reward_model.h5" "${LAMBDA[$c]}" "$s" "${quick[@]}"; done
  done
fi
paper_models="full q2000"
if [ "${ABLATION:-0}" = 1 ]; then
  fit "$OUT/assignment_full_e3" "$pool" "$OUT/pool301.assignment.jsonl" --ensemble 3
  score "$OUT/assignment_full_e3/reward_model.h5" "$held" "$OUT/held302.assignment.jsonl" "$OUT/assignment_full_e3.score.json"
  for s in $SEEDS; do finetune "$OUT/ft/assignment_full_e3_s$s" "$OUT/assignment_full_e3/reward_model.h5" 5 "$s" "${quick[@]}"; done
  paper_models="$paper_models full_e3"
fi
for m in $paper_models; do
  fit "$OUT/assignment_${m}_student" "$pool" "$OUT/pool301.assignment.jsonl" --distill-from "$OUT/assignment_$m/reward_model.h5" \
    --set node_hidden=32 --set message_layers=1 --set gru_hidden=32 --set head_hidden=32 --set online_precision=bf16 \
    --set max_epochs=20 --set patience=20
  score "$OUT/assignment_${m}_student/reward_model.h5" "$held" "$OUT/held302.assignment.jsonl" "$OUT/assignment_${m}_student.score.json"
  for s in $PAPER_SEEDS; do
    finetune "$OUT/ftpaper/assignment_${m}_s$s" "$OUT/assignment_${m}_student/reward_model.h5" 5 "$s" --set finetune.delivery=potential
  done
done
if [ "${CONFIRM:-0}" = 1 ]; then
  for c in crossing assignment; do
    fit "$OUT/${c}_q2000_held302" "$held" "$OUT/held302.$c.first2000.jsonl" --ensemble 3 --set min_steps="${MIN_STEPS[$c]}"
    score "$OUT/${c}_q2000_held302/reward_model.h5" "$pool" "$OUT/pool301.$c.jsonl" "$OUT/${c}_q2000_held302.score.json"
  done
fi
python3 docs/results/feedback_efficiency/queries2000/table.py "$OUT" > "$OUT/finetune.csv"
