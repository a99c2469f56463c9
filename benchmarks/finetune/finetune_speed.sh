#!/bin/bash
# Fine-tuning steps/s against plain training (the same config without the learned reward), side by
# side: rounds of (plain, then each model), 2M env steps each, no evaluation.
#   MODELS="name=RUN_DIR ..." [OUT=DIR] [ROUNDS=3] benchmarks/finetune/finetune_speed.sh
# where each RUN_DIR is a fit-reward run folder (its reward_model.h5 is used).
cd "$(dirname "$0")/../.."
B=./build/bin/prefmarl
common="--set total_env_steps=2000000 --set checkpoint_interval=0 --set evaluation.episodes=0 --set algorithm.params.freeze_actor_steps=0"
out=${OUT:-bench_finetune_speed}; rm -rf $out; mkdir -p $out
for round in $(seq 1 ${ROUNDS:-3}); do
  $B train --config configs/base.yaml --set runs_dir=$out --set name=plain$round --set algorithm.params.init_from=models/base/policy.h5 $common > $out/plain$round.log 2>&1 || echo "plain failed"
  for m in ${MODELS:?name=fit-reward run folder, space-separated}; do
    name=${m%%=*}; dir=${m#*=}
    $B finetune --reward-model $dir/reward_model.h5 --lambda 2 --out $out/$name$round $common > $out/$name$round.log 2>&1 || echo "$name failed"
  done
done
for f in $out/*/evaluation.json; do [ -f $f ] && python3 -c "
import json; d=json.load(open('$f')); ps=d['phase_seconds']; import os; print(os.path.basename(os.path.dirname('$f')), round(d['env_steps']/d['train_seconds']), {k: round(v,1) for k,v in ps.items()})"; done
