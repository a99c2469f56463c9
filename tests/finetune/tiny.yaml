# The smallest fine-tuning run: 4 games, 4,000 env steps (a 1,000-step critic warm-up), 20
# evaluation episodes judged by every criterion. `finetune` adds the finetune section from its flags.
name: tiny_finetune
seed: 11
total_env_steps: 4000
checkpoint_interval: 2000
evaluation:
  episodes: 20
  seed: 5
  evaluators: [in_circle, crossing, assignment]   # the report shows what fine-tuning for one did to each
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
    freeze_actor_steps: 1000
