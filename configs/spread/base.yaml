# An IPPO policy for the spread game (docs/spread.md), trained in minutes on two cores.
#   PREFMARL_PLUGIN_PATH=build/plugins/spread prefmarl train --config configs/spread/base.yaml
name: spread_base
runs_dir: runs
seed: 1
total_env_steps: 2000000
checkpoint_interval: 500000
evaluation:
  episodes: 1000
  seed: 20260000
  evaluators: [keeps_distance]
environment:
  name: spread
  params:
    num_envs: 64
    num_threads: 0
algorithm:
  name: ippo
  params:
    actor_lr: 1.0e-3
    critic_lr: 1.0e-3
    adam_eps: 1.0e-5
    batch_size: 19200             # 64 games x 3 agents x 100 steps: 4 episodes per game
    minibatch_size: 2400
    clip: 0.2
    entropy_coef: 0.01
    value_coef: 0.5
    gae_lambda: 0.95
    gamma: 0.99
    epochs: 4
