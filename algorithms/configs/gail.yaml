# GAIL's discriminator on (s, a): hidden (128, 128) and Adam from the paper's table; the number
# of updates per rollout, the minibatch size and the gradient penalty are ours (the paper gives 1
# update per round for DIDA's D_p; for GAIL it is silent). `ppo:` overrides the shared ppo.yaml
# for GAIL alone. Tuning record (why the penalty and the decaying learning rate): docs/tuning.md.
default:
  hidden: [128, 128]
  learning_rate: 3.0e-4
  updates_per_round: 8
  batch_size: 256
  gradient_penalty: 1.0  # zero-centred, on expert-imitator interpolates (10 stood still: docs/tuning.md)
  ppo:
    learning_rate_schedule: linear  # 3e-4 down to 0 at the end of the budget (on Hopper at 1M env steps: ppo.yaml)
