# Sourced by the results scripts that fine-tune the base policy from many reward models (bash;
# P = the prefmarl binary). `quick`: the main job's fine-tuning budget (quick.yaml's finetune
# settings: 300k steps, potential delivery, 500 evaluation episodes) as overrides of
# configs/finetune.yaml, whose own budget is paper-full's.
quick=(--set total_env_steps=300000 --set checkpoint_interval=100000 --set algorithm.params.freeze_actor_steps=100000
       --set algorithm.params.batch_size=50000 --set algorithm.params.minibatch_size=2500 --set environment.params.num_envs=100
       --set evaluation.episodes=500 --set finetune.delivery=potential)
# finetune OUT MODEL LAMBDA SEED [finetune flags...]: skipped when OUT holds its evaluation, resumed
# when OUT holds a stopped run, the log appended to OUT.log.
finetune() {
  local out=$1 model=$2 lambda=$3 seed=$4; shift 4
  [ -f "$out/evaluation.json" ] && return 0
  local resume=""
  [ -d "$out" ] && resume=--resume
  mkdir -p "$(dirname "$out")"
  $P finetune --config configs/finetune.yaml --policy models/base/policy.h5 --reward-model "$model" --lambda "$lambda" \
    --set seed="$seed" "$@" --out "$out" $resume >> "$out.log" 2>&1
}
