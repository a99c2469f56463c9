# The paper's experiments (section V) from the committed base policy: 10,000-episode datasets,
# Table II (GNN-GRU and LSTM at agent and team level), Table V (label noise), Table III (fine-tuning,
# 2M steps of critic warm-up then 10M, three seeds), Table IV and the Fig. 5 lambda sweep.
#   prefmarl reproduce --config configs/reproduce/paper.yaml --out runs/reproduce-paper
base_policy: models/base/policy.h5
criteria: [in_circle, crossing, assignment]
environment:
  name: usv_pursuit
  params: {num_envs: 250, num_threads: 2}
dataset:
  episodes: 10000                 # paper V: each reward model from 10,000 episodes
  seed: 101
reward:
  models: [gnn_gru, lstm]
  levels: [agent, team]
  noise_percent: [0, 1, 5, 10]    # Table V
  training: {max_epochs: 6, patience: 2}
finetune:
  config: configs/finetune.yaml   # 2M warm-up + 10M (paper V)
  set: []
  lambda: 2
  seeds: [1, 2, 3]
sweep:
  criteria: [in_circle, assignment]  # the paper's Fig. 5 panels
  lambdas: [0, 1, 2, 5, 10, 25, 50]
  seeds: [1]
  set: [total_env_steps=6000000]  # 2M warm-up + 4M per point
evaluation:
  episodes: 1000
  seed: 20260000
correlation:
  episodes: 1000
  seed: 20260000
  greedy: false
