# The smallest pipeline: 200 episodes, two criteria, tiny LSTM reward models, 40,000-step
# fine-tuning runs (8,000 in the sweep). The test sets base_policy and finetune.config to absolute paths.
criteria: [in_circle, crossing]
environment:
  name: usv_pursuit
  params: {num_envs: 20, num_threads: 1}
dataset: {episodes: 200, seed: 7}
reward:
  models: [lstm]
  levels: [agent, team]
  noise_percent: [0, 10]
  training: {max_epochs: 1, patience: 1, threads: 1, validation_fraction: 0.3}
  finetune_training: {max_epochs: 2}   # the fine-tuning models apart from Table II's
  team_training: {max_epochs: 3, patience: 3}   # the team-level models'
  params:
    lstm: {hidden: 8, head_hidden: 8}
finetune:
  set: [total_env_steps=40000, checkpoint_interval=2000]   # long enough to be killed part-way
  lambda: 2
  seeds: [1, 2]
sweep:
  criteria: [in_circle]
  lambdas: [0, 3]
  seeds: [1]
  set: [total_env_steps=8000]
evaluation: {episodes: 10, seed: 3}
correlation: {episodes: 20, seed: 4, greedy: false}
