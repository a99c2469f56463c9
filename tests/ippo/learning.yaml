# A short IPPO run the tests train through the CLI on the full game: within 400K env steps the
# pursuers learn to stay out of trouble and to intercept more often, so the trained greedy
# policy's mean return clearly exceeds the random policy's on the same episodes.
name: learning
seed: 5
total_env_steps: 400000
checkpoint_interval: 0
environment:
  name: usv_pursuit
  params:
    num_envs: 50
algorithm:
  name: ippo
  params:
    batch_size: 25000
    minibatch_size: 6250
    threads: 1
evaluation:
  episodes: 200
  seed: 99
