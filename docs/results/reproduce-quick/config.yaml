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
  set: [total_env_steps=300000, checkpoint_interval=100000, algorithm.params.freeze_actor_steps=100000, algorithm.params.batch_size=50000, algorithm.params.minibatch_size=2500, environment.params.num_envs=100]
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
