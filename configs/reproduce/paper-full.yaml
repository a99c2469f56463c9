# The paper's experiments (section V) at the paper's own budgets, from the committed base policy:
# Table II (GNN-GRU and LSTM at agent and team level) and Table V (label noise) on 10,000 episodes
# with the default training (12 epochs, the learning rate annealed to its end: no early stop), Table
# III (fine-tuning: 2M env steps of critic warm-up, then 10M; three seeds; 1,000 evaluation
# episodes), Table IV and the Fig. 5 lambda sweep at the full fine-tuning budget.
# It is resumable: run it again with the same --out to continue after a stop, in as many parts as
# the machine allows (docs/results/paper-full/README.md gives each part's wall time).
#   prefmarl reproduce --config configs/reproduce/paper-full.yaml --out runs/reproduce-paper-full
base_policy: models/base/policy.h5
criteria: [in_circle, crossing, assignment]
environment:
  name: usv_pursuit
  params: {num_envs: 250, num_threads: 2}
dataset:
  episodes: 10000                 # paper: "each reward model is trained using data from 10,000 episodes"
  seed: 101
reward:
  models: [gnn_gru, lstm]
  levels: [agent, team]
  noise_percent: [0, 1, 5, 10]    # Table V
  # fit-reward's defaults (max_epochs 12, patience 12): every fit runs its whole learning-rate
  # schedule, and the fine-tuning models are Table II's agent-level gnn_gru cells themselves.
  training: {}
finetune:
  config: configs/finetune.yaml   # 12M env steps, the first 2M with the actor frozen (the paper's)
  lambda: 2
  # Fig. 5 of the committed reproduction (docs/results/paper): Assignment keeps its success up to
  # lambda 10 and gains most there; InCircle loses success above lambda 2.
  criterion_lambdas: [assignment=10]
  seeds: [1, 2, 3]
sweep:
  criteria: [in_circle, assignment]  # the paper's Fig. 5 panels
  lambdas: [0, 2, 5, 10, 25]
  seeds: [1]
  set: []                         # the full fine-tuning budget, as Table III's runs
evaluation:
  episodes: 1000
  seed: 20260000
correlation:
  episodes: 1000
  seed: 20260000
  greedy: false
