# Fine-tuning the base policy with a learned reward (paper IV-C, eq. 6): the Table I IPPO settings,
# a critic warm-up of 2M env steps with the actor frozen, then 10M steps of fine-tuning.
#   prefmarl finetune --reward-model RM.h5 --lambda 2 --out runs/ft [--policy models/base/policy.h5]
name: finetune
runs_dir: runs
seed: 1
total_env_steps: 12000000         # 2M warm-up + 10M
checkpoint_interval: 2000000
evaluation:
  episodes: 1000
  seed: 20260000                  # the same evaluation episodes as the base policy's report
  evaluators: [in_circle, crossing, assignment]
environment:
  name: usv_pursuit
  params:
    num_envs: 250
    num_threads: 0                # the process's share of its cores: all alone, half each on two ranks
algorithm:
  name: ippo
  params:
    actor_lr: 5.0e-4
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
    freeze_actor_steps: 2000000   # critic warm-up
finetune:
  policy: models/base/policy.h5
  reward_model: ""                # --reward-model: reward_model.h5 of fit-reward
  lambda: 1.0
