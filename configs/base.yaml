# The paper's base policy: IPPO with the Table I settings on the USV pursuit-evasion game.
#   prefmarl train --config configs/base.yaml [--set key=value ...] [--resume]
name: base
runs_dir: runs
seed: 1
total_env_steps: 100000000        # Table I: 100M
checkpoint_interval: 5000000
evaluation:
  episodes: 1000
  seed: 20260000            # the fixed evaluation episodes of every report
  evaluators: [in_circle, crossing, assignment]
environment:
  name: usv_pursuit
  params:
    num_envs: 250                 # Table I
    num_threads: 0                # the process's share of its cores: all alone, half each on two ranks
algorithm:
  name: ippo
  params:
    actor_lr: 5.0e-4              # Table I
    critic_lr: 1.0e-3
    adam_eps: 1.0e-5
    batch_size: 250000
    minibatch_size: 6250
    clip: 0.2
    entropy_coef: 0.01
    value_coef: 0.5
    gae_lambda: 0.98
    gamma: 0.99
    epochs: 4
