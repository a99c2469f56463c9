# Table V's noise study as a sweep of `prefmarl fit-reward`: the GNN-GRU reward model of one
# criterion at four label-noise levels and three seeds (12 runs), on a labelled dataset made with
#   prefmarl rollout --policy models/base/policy.h5 --episodes 10000 --seed 101 --out runs/data/episodes.h5
#   prefmarl label --episodes runs/data/episodes.h5 --evaluator in_circle --out runs/data/in_circle.jsonl
# then
#   mpirun -n 4 build/bin/prefmarl sweep --config configs/sweep/noise.yaml --out runs/sweep-noise
# (another criterion: --set base.labels=runs/data/crossing.jsonl --out runs/sweep-noise-crossing).
command: fit-reward
base:
  episodes: runs/data/episodes.h5
  labels: runs/data/in_circle.jsonl
  model: gnn_gru
  level: agent
  set: {threads: 1}
grid:
  noise: [0, 0.01, 0.05, 0.1]
  seed: [1, 2, 3]
