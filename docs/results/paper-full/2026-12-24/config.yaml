base_policy: models/base/policy.h5
criteria: [in_circle, crossing, assignment]
environment:
  name: usv_pursuit
  params: {num_envs: 250, num_threads: 2}
dataset:
  episodes: 10000
  seed: 101
reward:
  models: [gnn_gru, lstm]
  levels: [agent, team]
  noise_percent: [0, 1, 5, 10]
  training: {}
finetune:
  config: configs/finetune.yaml
  lambda: 2
  criterion_lambdas: [assignment=10]
  seeds: [1, 2, 3]
sweep:
  criteria: [in_circle, assignment]
  lambdas: [0, 2, 5, 10, 25]
  seeds: [1]
  set: []
evaluation:
  episodes: 1000
  seed: 20260000
correlation:
  episodes: 1000
  seed: 20260000
  greedy: false
