# Fig. 5's lambda sweep as a sweep of `prefmarl finetune`: the base policy fine-tuned with two
# criteria's agent-level GNN-GRU reward models at seven lambdas and two seeds (2 x 7 x 2 = 28
# runs). The reward models are those a reproduction writes, e.g.
#   prefmarl reproduce --config configs/reproduce/quick.yaml --out runs/reproduce-quick
# then
#   mpirun -n 8 build/bin/prefmarl sweep --config configs/sweep/lambdas.yaml --out runs/sweep-lambdas
# Each run is one process with one thread; the budget is quick.yaml's (300,000 env steps).
command: finetune
base:
  config: configs/finetune.yaml
  policy: models/base/policy.h5
  set:
    total_env_steps: 300000
    checkpoint_interval: 100000
    algorithm.params.freeze_actor_steps: 100000
    algorithm.params.batch_size: 50000
    algorithm.params.minibatch_size: 2500
    algorithm.params.threads: 1
    environment.params.num_envs: 100
    environment.params.num_threads: 1
    evaluation.episodes: 200
runs:
  - {name: in_circle, reward-model: runs/reproduce-quick/reward/in_circle_agent_gnn_gru_noise0/reward_model.h5}
  - {name: assignment, reward-model: runs/reproduce-quick/reward/assignment_agent_gnn_gru_noise0/reward_model.h5}
grid:
  lambda: [0, 1, 2, 5, 10, 25, 50]
  set: {seed: [1, 2]}
