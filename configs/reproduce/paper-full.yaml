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
  # Fine-tuning's models: the same fit with label smoothing 0.2 (each training pair counted 0.8
  # sure), so that the learned reward's margins stay finite and it does not saturate on the
  # pursuers it is sure of (docs/finetuning.md, "Label smoothing: a less extreme reward").
  finetune_training: {label_smoothing: 0.2}
  # Fine-tuning's online reward: each fine-tuning model distilled into a 32 / 1 / 32 / 32 student
  # scored in bf16 where the CPU has it (docs/benchmarks.md, "A distilled online model").
  online_params: {node_hidden: 32, message_layers: 1, gru_hidden: 32, head_hidden: 32, online_precision: bf16}
  online_training: {max_epochs: 20, patience: 20}
finetune:
  config: configs/finetune.yaml   # 12M env steps, the first 2M with the actor frozen (the paper's)
  lambda: 2
  # Assignment at lambda 5: with the potential delivery, larger lambdas gain little more and cost
  # success (docs/results/potential_delivery/table3.csv).
  criterion_lambdas: [assignment=5]
  # The learned reward paid as potential-based shaping along each trajectory (docs/finetuning.md,
  # "Assignment: paying the learned reward where it is earned").
  delivery: potential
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
