# GAIL's discriminator on (s, a): hidden (128, 128) and Adam from the paper's table; the number
# of updates per rollout and the minibatch size are ours (the paper gives 1 update per round for
# DIDA's D_p; for GAIL it is silent). Tuning record: docs/tuning.md.
default:
  hidden: [128, 128]
  learning_rate: 3.0e-4
  updates_per_round: 8
  batch_size: 256
