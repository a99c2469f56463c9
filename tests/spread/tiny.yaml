# The smallest spread training run: 8 games, 6,000 env steps; what the pipeline test trains and
# fine-tunes. `finetune` adds the finetune section from its flags.
name: tiny_spread
seed: 3
total_env_steps: 6000
checkpoint_interval: 3000
evaluation:
  episodes: 20
  seed: 5
  evaluators: [keeps_distance]
environment:
  name: spread
  params:
    num_envs: 8
algorithm:
  name: ippo
  params:
    batch_size: 2400
    minibatch_size: 600
    epochs: 2
    threads: 1
