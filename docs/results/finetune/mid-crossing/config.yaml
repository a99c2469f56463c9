name: finetune
runs_dir: runs
seed: 1
total_env_steps: 6000000
checkpoint_interval: 1000000
keep_checkpoints: 3
log_level: info
evaluation:
  episodes: 1000
  seed: 20260000
  evaluators: [in_circle, crossing, assignment]
environment:
  name: usv_pursuit
  params:
    area_half_width: 1700
    island_radius: 120
    dt: 1
    max_steps: 300
    num_pursuers: 5
    num_evaders: 5
    pursuer_speed_kn: 25
    evader_speed_kn: 35
    pursuer_life: 3
    evader_life: 3
    detection_range: 1500
    attack_range: 150
    pursuer_spawn_radius: 200
    evader_spawn_radius_min: 1650
    evader_spawn_radius_max: 1900
    heading_actions: [-0.19634954084936207, 0, 0.19634954084936207]
    max_turn_rate: 0.19634954084936207
    evaders_attack: false
    reward_win: 10
    reward_lose: -10
    reward_collision: -5
    reward_intercept: 1
    evader_policy: rush
    num_envs: 250
    num_threads: 2
algorithm:
  name: ippo
  params:
    actor_lr: 5e-04
    critic_lr: 0.001
    adam_eps: 1e-05
    batch_size: 250000
    minibatch_size: 6250
    epochs: 4
    clip: 0.2
    entropy_coef: 0.01
    value_coef: 0.5
    gae_lambda: 0.98
    gamma: 0.99
    max_grad_norm: 0.5
    normalize_advantages: true
    lr_schedule: constant
    freeze_actor_steps: 2000000
    init_from: ""
    init_seed: 0
    threads: 0
    obs_size: 0
    num_actions: 0
    hidden_sizes: [64, 64]
    activation: tanh
finetune:
  policy: models/base/policy.h5
  reward_model: /work/bench10k/runs/crossing_agent_gnn_gru_noise0/reward_model.h5
  lambda: 2
