# The paper's experiments (section V) from the committed base policy, on budgets that fit 45 minutes
# on 2 cores: Table II (GNN-GRU and LSTM at agent and team level), Table V (label noise), Table III
# (fine-tuning, three seeds, 1,000 evaluation episodes), Table IV and the Fig. 5 lambda sweep.
# Where a budget is below the paper's, the comment gives the paper's; report.md states both.
#   prefmarl reproduce --config configs/reproduce/paper.yaml --out runs/reproduce-paper
base_policy: models/base/policy.h5
criteria: [in_circle, crossing, assignment]
environment:
  name: usv_pursuit
  params: {num_envs: 250, num_threads: 2}
dataset:
  episodes: 4000                  # paper: 10,000 (bench_feedback_levels runs Tables II and V on 10,000)
  seed: 101
# The models fine-tuning uses train on the paper's 10,000 episodes: Assignment's gain follows its
# model's accuracy, which 4,000 episodes hold near 80 % (docs/results/paper/README.md).
finetune_dataset:
  episodes: 10000
  seed: 101
reward:
  models: [gnn_gru, lstm]
  levels: [agent, team]
  noise_percent: [0, 1, 5, 10]    # Table V
  # weight_average 0, trail_steps 0, gru_memory_steps 0, max_readout false and feedforward_lr_scale
  # 1: the committed reproduction (docs/results/paper) was made before fit-reward kept a moving
  # average of the weights and before gnn_gru read trails, chrono-initialised its GRU, had its max
  # readout and a faster rate for its feed-forward layers; these keep it reproducible as committed.
  # Without them (docs/results/paper-current-models): better Tables II and V, no better Table III.
  training: {max_epochs: 6, patience: 2, weight_average: 0}
  params: {gnn_gru: {trail_steps: 0, gru_memory_steps: 0, max_readout: false, feedforward_lr_scale: 1}}
  # The models fine-tuning uses (agent-level gnn_gru, noise 0) are trained apart, on
  # finetune_dataset, with more epochs: Assignment's was still improving at epoch 6 (Table II's
  # cells keep one budget for every model).
  finetune_training: {max_epochs: 12, patience: 2, weight_average: 0}
finetune:
  config: configs/finetune.yaml
  # paper: 2M steps of critic warm-up, then 10M
  set: [total_env_steps=4000000, algorithm.params.freeze_actor_steps=1000000, checkpoint_interval=1000000]
  lambda: 2
  # Fig. 5 with the 10,000-episode models: Assignment keeps its success up to lambda 10 and gains
  # most there; InCircle loses success above lambda 2
  criterion_lambdas: [assignment=10]
  seeds: [1, 2, 3]
sweep:
  criteria: [in_circle, assignment]  # the paper's Fig. 5 panels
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
