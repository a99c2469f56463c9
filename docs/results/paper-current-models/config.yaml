base_policy: models/base/policy.h5
criteria: [in_circle, crossing, assignment]
environment:
  name: usv_pursuit
  params: {num_envs: 250, num_threads: 2}
dataset:
  episodes: 4000
  seed: 101
finetune_dataset:
  episodes: 10000
  seed: 101
reward:
  models: [gnn_gru, lstm]
  levels: [agent, team]
  noise_percent: [0, 1, 5, 10]
  training: {max_epochs: 6, patience: 2}
  finetune_training: {max_epochs: 12, patience: 12}
finetune:
  config: configs/finetune.yaml
  set: [total_env_steps=4000000, algorithm.params.freeze_actor_steps=1000000, checkpoint_interval=1000000]
  lambda: 2
  criterion_lambdas: [assignment=10]
  seeds: [1, 2, 3]
sweep:
  criteria: [in_circle, assignment]
  lambdas: [0, 2, 5, 10, 25]
  seeds: [1]
  set: [total_env_steps=1500000, algorithm.params.freeze_actor_steps=500000]
evaluation:
  episodes: 1000
  seed: 20260000
correlation:
  episodes: 1000
  seed: 20260000
  greedy: false
