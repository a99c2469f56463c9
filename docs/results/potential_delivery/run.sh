#!/bin/bash
# Fine-tunes the base policy with paper-full's own run configs (2M + 10M steps, 1,000 evaluation
# episodes) on the distilled students of paper-full's fine-tuning models, the learned reward paid
# as potential-based shaping (finetune.delivery potential), then writes table3.csv. Run from the
# repository root:
#   PAPER_FULL=runs/paper-full STUDENTS=DIR OUT=DIR [LAMBDAS="7 6 5"] bash docs/results/potential_delivery/run.sh
# STUDENTS holds <criterion>.s32x1.bf16/reward_model.h5 (docs/results/distilled_online/README.md).
# Each run with paper-full's lambda (InCircle and Crossing 2, Assignment 10); Assignment also with
# each of LAMBDAS.
set -euo pipefail
: "${PAPER_FULL:?}" "${STUDENTS:?}" "${OUT:?}"
LAMBDAS=${LAMBDAS:-7 6 5}
P=build/bin/prefmarl
run() {  # criterion seed folder [--lambda L]
  local c=$1 s=$2 out=$3; shift 3
  [ -f "$out/evaluation.json" ] && return
  local resume=""
  [ -d "$out" ] && resume=--resume
  $P finetune --config "$PAPER_FULL/finetune/${c}_seed$s/config.yaml" --reward-model "$STUDENTS/$c.s32x1.bf16/reward_model.h5" \
    --set finetune.delivery=potential "$@" --out "$out" $resume > "$out.log" 2>&1
}
for c in assignment crossing in_circle; do
  for s in 1 2 3; do run $c $s "$OUT/potential/$c.seed$s"; done
done
for l in $LAMBDAS; do
  for s in 1 2 3; do run assignment $s "$OUT/potential_lambda$l/assignment.seed$s" --lambda "$l"; done
done
args=()
for d in "$OUT"/potential*; do args+=("$(basename "$d")=$d"); done
python3 docs/results/potential_delivery/table.py "${args[@]}" > "$OUT/table3.csv"
