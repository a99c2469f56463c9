# The 8 runs that scale_out.sh's sweep-command-serial and sweep-command-ranks time as a
# `prefmarl sweep`: fine-tuning runs of tests/finetune/tiny.yaml (4 games, 1 thread) with the
# reward model that `scale_out.sh sweep-prepare OUT` made, at 4 lambdas x 2 seeds. The script sets
# base.reward-model and base.set.total_env_steps (SWEEP_STEPS, default 100K).
command: finetune
base:
  config: tests/finetune/tiny.yaml
  policy: models/base/policy.h5
  reward-model: ""
  set: {total_env_steps: 100000, checkpoint_interval: 20000}
grid:
  lambda: [0, 1, 2, 3]
  set: {seed: [1, 2]}
