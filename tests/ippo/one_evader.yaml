# A small IPPO run the tests train through the CLI: one evader, a short batch. The trained
# greedy policy must defend the island far more often than the random policy does.
name: one_evader
seed: 3
total_env_steps: 150000
checkpoint_interval: 50000
environment:
  name: usv_pursuit
  params:
    num_envs: 16
    num_evaders: 1
algorithm:
  name: ippo
  params:
    batch_size: 8000
    minibatch_size: 2000
    epochs: 4
    actor_lr: 1.0e-3
    threads: 1
