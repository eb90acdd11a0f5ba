# GAIL's discriminator on (s, a): hidden (128, 128) and Adam from the paper's table; the number
# of updates per rollout, the minibatch size and the gradient penalty are ours (the paper gives 1
# update per round for DIDA's D_p; for GAIL it is silent). GAIL's learner is the shared ppo.yaml
# as it is: the linear decay of its learning rate, GAIL's own setting first (docs/tuning.md, "GAIL
# discriminator"), became the shared one (on Hopper in session 29, on Swimmer in session 36), so
# gail.yaml no longer sets it; a `ppo:` section here would override ppo.yaml for GAIL alone.
default:
  hidden: [128, 128]
  learning_rate: 3.0e-4
  updates_per_round: 8
  batch_size: 256
  gradient_penalty: 1.0  # zero-centred, on expert-imitator interpolates (10 stood still: docs/tuning.md)
