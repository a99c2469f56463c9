# The smallest IPPO run: 4 games, 50-step rollouts, a checkpoint every 5 iterations.
name: tiny
seed: 11
total_env_steps: 4000
checkpoint_interval: 1000
environment:
  name: usv_pursuit
  params:
    num_envs: 4
algorithm:
  name: ippo
  params:
    batch_size: 1000
    minibatch_size: 250
    epochs: 2
    threads: 1
