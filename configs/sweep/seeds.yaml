# Base policies of configs/quick.yaml from five seeds (5 runs of `prefmarl train`), one thread
# each, so that K ranks on a node use K cores:
#   mpirun -n 5 build/bin/prefmarl sweep --config configs/sweep/seeds.yaml --out runs/sweep-seeds
# Runs: runs/sweep-seeds/runs/seed1 ... seed5; the table: runs/sweep-seeds/summary.md.
command: train
base:
  config: configs/quick.yaml
  set:
    algorithm.params.threads: 1
    environment.params.num_threads: 1
grid:
  set: {seed: [1, 2, 3, 4, 5]}
