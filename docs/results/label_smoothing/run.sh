#!/bin/bash
# Label smoothing of the Bradley-Terry loss (fit-reward --set label_smoothing=EPS) on Assignment:
# one gnn_gru with fit-reward's defaults on all 10,000 labelled episodes of a rollout seed's pool
# per (pool, EPS) (EPS 0 = the plain loss), scored on every agent-level pair of 3,000 episodes of
# seed 302 with docs/results/potential_delivery/reward_stats.py's statistics; QUICK's models
# fine-tune the base policy at the main job's budget (quick.yaml's finetune settings: 300k steps,
# potential delivery, lambda 5, 500 evaluation episodes) for SEEDS, beside the continued control;
# PAPER's at paper-full's budget (configs/finetune.yaml: 2M + 10M steps, potential, lambda 5, 1,000
# evaluation episodes) through a 32 / 1 / 32 / 32 bf16 student distilled on the same pool, for
# PAPER_SEEDS. EPS was chosen on pool301 (QUICK's first four); pool303 and pool101 (paper-full's
# dataset) confirm it. Run from the repository root; each step is skipped when its output exists,
# so a stopped run continues; table.py writes finetune.csv:
#   OUT=DIR [QUICK="pool301:0 ..."] [PAPER="pool301:0 ..."] [SEEDS="1 2 3"] [PAPER_SEEDS="1 2"] \
#     bash docs/results/label_smoothing/run.sh
set -euo pipefail
: "${OUT:?}"
QUICK=${QUICK:-pool301:0 pool301:0.1 pool301:0.2 pool301:0.3 pool303:0 pool303:0.2}
PAPER=${PAPER:-pool301:0 pool301:0.2 pool303:0 pool303:0.2 pool101:0.2}
SEEDS=${SEEDS:-1 2 3}
PAPER_SEEDS=${PAPER_SEEDS:-1 2}
P=build/bin/prefmarl
mkdir -p "$OUT"
held=$OUT/held302.h5
for seed in 101 301 303; do
  [ -f "$OUT/pool$seed.h5" ] || $P rollout --policy models/base/policy.h5 --episodes 10000 --seed $seed --num-envs 250 --threads 2 --out "$OUT/pool$seed.h5"
done
[ -f "$held" ] || $P rollout --policy models/base/policy.h5 --episodes 3000 --seed 302 --out "$held"
for f in pool101 pool301 pool303 held302; do
  [ -f "$OUT/$f.assignment.jsonl" ] || $P label --episodes "$OUT/$f.h5" --evaluator assignment --out "$OUT/$f.assignment.jsonl"
done
fit() {  # out pool eps [fit-reward flags...]
  local out=$1 pool=$2 eps=$3; shift 3
  [ -f "$out/summary.json" ] || $P fit-reward --episodes "$OUT/$pool.h5" --labels "$OUT/$pool.assignment.jsonl" --model gnn_gru \
    --set label_smoothing="$eps" "$@" --out "$out"
}
score() {  # model out: the score and the reward statistics on seed 302's episodes
  [ -f "$2.score.json" ] || $P score-reward --model "$1" --episodes "$held" --labels "$OUT/held302.assignment.jsonl" --rewards --json > "$2.score.json"
  [ -f "$2.stats.txt" ] || /usr/bin/python3 docs/results/potential_delivery/reward_stats.py "$2.score.json" "$OUT/held302.assignment.jsonl" > "$2.stats.txt"
}
. docs/results/finetune_runs.sh  # quick (the main job's budget) and finetune
for run in $QUICK $PAPER; do
  pool=${run%%:*} eps=${run#*:}
  fit "$OUT/${pool}_ls$eps" "$pool" "$eps"
  score "$OUT/${pool}_ls$eps/reward_model.h5" "$OUT/${pool}_ls$eps"
done
for s in $SEEDS; do finetune "$OUT/ft/continued_s$s" "$OUT/pool301_ls0/reward_model.h5" 0 "$s" "${quick[@]}"; done
for run in $QUICK; do
  pool=${run%%:*} eps=${run#*:}
  for s in $SEEDS; do finetune "$OUT/ft/${pool}_ls${eps}_s$s" "$OUT/${pool}_ls$eps/reward_model.h5" 5 "$s" "${quick[@]}"; done
done
for run in $PAPER; do
  pool=${run%%:*} eps=${run#*:}
  student=$OUT/${pool}_ls${eps}_student
  fit "$student" "$pool" 0 --distill-from "$OUT/${pool}_ls$eps/reward_model.h5" --set node_hidden=32 --set message_layers=1 \
    --set gru_hidden=32 --set head_hidden=32 --set online_precision=bf16 --set max_epochs=20 --set patience=20 --set threads=2
  score "$student/reward_model.h5" "$student"
  for s in $PAPER_SEEDS; do
    finetune "$OUT/ftpaper/${pool}_ls${eps}_s$s" "$student/reward_model.h5" 5 "$s" --set finetune.delivery=potential
  done
done
python3 docs/results/label_smoothing/table.py "$OUT" > "$OUT/finetune.csv"
