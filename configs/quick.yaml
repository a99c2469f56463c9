# The pipeline in minutes on a laptop: a short IPPO run on the full game (the base policy of
# configs/base.yaml trains for 100M steps; this one for 2M, enough to see it learn).
#   prefmarl train --config configs/quick.yaml
name: quick
runs_dir: runs
seed: 1
total_env_steps: 2000000
checkpoint_interval: 500000
environment:
  name: usv_pursuit
  params:
    num_envs: 250
    num_threads: 0                # the process's share of its cores: all alone, half each on two ranks
algorithm:
  name: ippo
  params:
    batch_size: 250000
    minibatch_size: 6250
    epochs: 4
evaluation:
  episodes: 500
  seed: 20260000
  evaluators: [in_circle, crossing, assignment]
