name: spread_base
runs_dir: /tmp/spread_runs
seed: 1
total_env_steps: 2000000
checkpoint_interval: 500000
keep_checkpoints: 3
log_level: info
evaluation:
  episodes: 1000
  seed: 20260000
  evaluators: [keeps_distance]
environment:
  name: spread
  params:
    num_agents: 3
    max_steps: 25
    agent_radius: 0.15
    cover_distance: 0.2
    collision_penalty: 1
    acceleration: 5
    damping: 0.25
    dt: 0.1
    landmark_seed: 1
    landmark_half_width: 0.8
    num_envs: 64
    num_threads: 0
algorithm:
  name: ippo
  params:
    actor_lr: 0.001
    critic_lr: 0.001
    adam_eps: 1e-05
    batch_size: 19200
    minibatch_size: 2400
    epochs: 4
    clip: 0.2
    entropy_coef: 0.01
    value_coef: 0.5
    gae_lambda: 0.95
    gamma: 0.99
    max_grad_norm: 0.5
    normalize_advantages: true
    lr_schedule: constant
    freeze_actor_steps: 0
    init_from: ""
    init_seed: 0
    threads: 2
    obs_size: 0
    num_actions: 0
    hidden_sizes: [64, 64]
    activation: tanh
