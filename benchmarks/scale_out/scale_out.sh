#!/bin/bash
# The measurements of docs/scale-out.md, one side per call, so that any timer can alternate them
# (e.g. `/usr/bin/time -v bash benchmarks/scale_out/scale_out.sh train-ranks OUT`):
#   train-threads OUT   one process, 2 threads: configs/quick.yaml for STEPS (default 500K) env steps
#   train-ranks OUT     the same under `mpirun -n 2`, 1 thread per rank
#   sweep-prepare OUT   a reproduction folder whose dataset and reward model are done (run once;
#                       SWEEP_STEPS, default 100K, env steps of each of the 8 runs)
#   sweep-serial OUT    its 8 runs (reference, 3 fine-tuning seeds, 4 sweep lambdas), one after another
#   sweep-ranks OUT     the same 8 runs under `mpirun -n 2`
#   sweep-command-serial OUT  8 fine-tuning runs as a `prefmarl sweep` (benchmarks/scale_out/sweep.yaml,
#                       with sweep-prepare's reward model; SWEEP_STEPS env steps each), one after another
#   sweep-command-ranks OUT   the same sweep under `mpirun -n 2`
#   figures OUT         env steps/s and the time split of each train run's evaluation.json
# OUT is a scratch folder; every call but figures starts its run anew.
set -euo pipefail
cd "$(dirname "$0")/../.."
B=$PWD/build/bin/prefmarl
mode=${1:?mode}; out=${2:?scratch folder}
mkdir -p "$out"
# mpirun as root (CI, this VM) needs Open MPI's consent.
mpirun=(env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun -n 2)
train=(train --config configs/quick.yaml --set total_env_steps=${STEPS:-500000} --set checkpoint_interval=0
       --set evaluation.episodes=0 --set runs_dir="$out")
sweep=(reproduce --config tests/reproduce/tiny.yaml --set base_policy=models/base/policy.h5
       --set finetune.config=tests/finetune/tiny.yaml --set "criteria=[in_circle]" --set "sweep.criteria=[in_circle]"
       --set "reward.levels=[agent]" --set "reward.noise_percent=[0]" --set "finetune.seeds=[1,2,3]"
       --set "sweep.lambdas=[0,1,2,3]" --set "finetune.set=[total_env_steps=${SWEEP_STEPS:-100000},checkpoint_interval=20000]"
       --set "sweep.set=[total_env_steps=${SWEEP_STEPS:-100000}]")
runs=(reference finetune/in_circle_seed1 finetune/in_circle_seed2 finetune/in_circle_seed3
      sweep/in_circle_lambda0_seed1 sweep/in_circle_lambda1_seed1 sweep/in_circle_lambda2_seed1
      sweep/in_circle_lambda3_seed1)
reward_model=$out/prepared/reward/in_circle_agent_lstm_noise0/reward_model.h5
sweep_command=(sweep --config benchmarks/scale_out/sweep.yaml --set "base.reward-model=$reward_model"
               --set "base.set.total_env_steps=${SWEEP_STEPS:-100000}" --out "$out/sweep-command")
# A copy of the prepared folder without the 8 runs, their stage records and the report.
fresh_sweep() {
  rm -rf "$out/sweep"
  cp -r "$out/prepared" "$out/sweep"
  for r in "${runs[@]}"; do rm -rf "$out/sweep/$r" "$out/sweep/stages/${r//\//.}.json"; done
}
case $mode in
  train-threads)
    rm -rf "$out/threads"
    $B "${train[@]}" --set name=threads --set algorithm.params.threads=2 --set environment.params.num_threads=2 ;;
  train-ranks)
    rm -rf "$out/ranks"
    "${mpirun[@]}" $B "${train[@]}" --set name=ranks --set algorithm.params.threads=1 --set environment.params.num_threads=1 ;;
  sweep-prepare)
    rm -rf "$out/prepared"
    $B "${sweep[@]}" --out "$out/prepared" ;;
  sweep-serial)
    fresh_sweep
    $B "${sweep[@]}" --out "$out/sweep" ;;
  sweep-ranks)
    fresh_sweep
    "${mpirun[@]}" $B "${sweep[@]}" --out "$out/sweep" ;;
  sweep-command-serial|sweep-command-ranks)
    [ -f "$reward_model" ] || { echo "scale_out.sh: no $reward_model; run 'scale_out.sh sweep-prepare $out' first" >&2; exit 1; }
    rm -rf "$out/sweep-command"
    if [ "$mode" = sweep-command-ranks ]; then "${mpirun[@]}" $B "${sweep_command[@]}"; else $B "${sweep_command[@]}"; fi ;;
  figures)
    for f in "$out"/threads/evaluation.json "$out"/ranks/evaluation.json; do
      [ -f "$f" ] && python3 -c "
import json, sys
d = json.load(open(sys.argv[1])); ps = d['phase_seconds']
print(sys.argv[1], round(d['env_steps'] / d['train_seconds']), 'env steps/s;', {k: round(v, 2) for k, v in ps.items()})" "$f"
    done ;;
  *) echo "scale_out.sh: unknown mode '$mode'" >&2; exit 64 ;;
esac
