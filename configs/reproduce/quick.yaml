# The paper's pipeline on small budgets: every stage, table and figure of paper.yaml in about five
# minutes on 2 cores. The budgets are chosen so that the agent-level gnn_gru models are well above
# chance (2,000 episodes, 6 epochs; the team-level fits, which score two episodes per pair, 2) and
# fine-tuning raises every criterion above the base policy and the continued control in 300k steps:
# the learned reward is paid as potential-based shaping (finetune.delivery), since Assignment's
# choice of target is made early in an episode and a reward paid only at the end does not reach it
# in so few steps (docs/finetuning.md, "Assignment on short fine-tuning budgets"). 500 evaluation
# episodes keep the 95 % interval of a satisfaction near +-2 points. The report's first section
# says what was shown.
#   prefmarl reproduce --config configs/reproduce/quick.yaml --out runs/reproduce-quick
base_policy: models/base/policy.h5
criteria: [in_circle, crossing, assignment]
environment:
  name: usv_pursuit
  params: {num_envs: 100, num_threads: 2}
dataset:
  episodes: 2000
  seed: 101
reward:
  models: [gnn_gru, lstm]
  levels: [agent, team]
  noise_percent: [0, 10]
  training: {max_epochs: 6, patience: 6}
  team_training: {max_epochs: 2, patience: 2}
finetune:
  config: configs/finetune.yaml
  set: [total_env_steps=300000, checkpoint_interval=100000, algorithm.params.freeze_actor_steps=100000,
        algorithm.params.batch_size=50000, algorithm.params.minibatch_size=2500, environment.params.num_envs=100]
  lambda: 2
  criterion_lambdas: [assignment=5]
  delivery: potential
  seeds: [1, 2]
sweep:
  criteria: [in_circle, assignment]
  lambdas: [0, 2, 5, 10]
  seeds: [1]
  set: []
evaluation:
  episodes: 500
  seed: 20260000
correlation:
  episodes: 200
  seed: 20260000
  greedy: false
