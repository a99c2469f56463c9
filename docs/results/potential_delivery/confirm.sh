#!/bin/bash
# Assignment's lambda 5 with the potential delivery, confirmed on a dataset no setting was chosen
# on: ROLLOUT_SEED's 10,000 base-policy episodes (default 301), the fine-tuning model fitted with
# fit-reward's defaults, its 32 / 1 / 32 / 32 bf16 student distilled on the same episodes, then
# paper-full's fine-tuning budget (configs/finetune.yaml: 2M + 10M steps, 1,000 evaluation
# episodes) for SEEDS (default 1-3) at each of LAMBDAS and DELIVERIES, and table3.csv. Run from
# the repository root:
#   OUT=DIR [ROLLOUT_SEED=301] [LAMBDAS="5"] [DELIVERIES="potential"] [SEEDS="1 2 3"] [MODEL_SEED=1] \
#     bash docs/results/potential_delivery/confirm.sh
# MODEL_SEED other than 1 fits the teacher and the student with that fit-reward --seed, into
# teacher_model_seed<k>/, student_model_seed<k>/ and run folders ending in _model_seed<k>.
# Each step is skipped when its output exists, so a stopped run continues.
set -euo pipefail
: "${OUT:?}"
ROLLOUT_SEED=${ROLLOUT_SEED:-301}
LAMBDAS=${LAMBDAS:-5}
DELIVERIES=${DELIVERIES:-potential}
SEEDS=${SEEDS:-1 2 3}
MODEL_SEED=${MODEL_SEED:-1}
suffix=""
[ "$MODEL_SEED" = 1 ] || suffix=_model_seed$MODEL_SEED
teacher=$OUT/teacher$suffix student=$OUT/student$suffix
P=build/bin/prefmarl
mkdir -p "$OUT"
pool=$OUT/pool$ROLLOUT_SEED.h5
[ -f "$pool" ] || $P rollout --policy models/base/policy.h5 --episodes 10000 --seed "$ROLLOUT_SEED" --num-envs 250 --threads 2 --out "$pool"
[ -f "$OUT/assignment.jsonl" ] || $P label --episodes "$pool" --evaluator assignment --out "$OUT/assignment.jsonl"
[ -f "$teacher/reward_model.h5" ] ||
  $P fit-reward --episodes "$pool" --labels "$OUT/assignment.jsonl" --model gnn_gru --seed "$MODEL_SEED" --out "$teacher"
[ -f "$student/reward_model.h5" ] ||
  $P fit-reward --episodes "$pool" --labels "$OUT/assignment.jsonl" --model gnn_gru --seed "$MODEL_SEED" \
    --distill-from "$teacher/reward_model.h5" \
    --set node_hidden=32 --set message_layers=1 --set gru_hidden=32 --set head_hidden=32 --set online_precision=bf16 \
    --set max_epochs=20 --set patience=20 --set threads=2 --out "$student"
for delivery in $DELIVERIES; do for l in $LAMBDAS; do
  for s in $SEEDS; do
    run=$OUT/${delivery}_lambda$l$suffix/assignment.seed$s
    [ -f "$run/evaluation.json" ] && continue
    mkdir -p "$(dirname "$run")"
    resume=""
    [ -d "$run" ] && resume=--resume
    $P finetune --config configs/finetune.yaml --policy models/base/policy.h5 --reward-model "$student/reward_model.h5" \
      --lambda "$l" --set seed="$s" --set finetune.delivery="$delivery" --out "$run" $resume > "$run.log" 2>&1
  done
done; done
args=()
for d in "$OUT"/*_lambda*; do args+=("$(basename "$d")=$d"); done
python3 docs/results/potential_delivery/table.py "${args[@]}" > "$OUT/table3.csv"
