# PPO settings shared by every method on the reward-learning core, per env (`default` first, then
# the env's overrides). From the paper's hyper-parameter table: policy and value hidden (128, 128),
# Adam, batch (rollout) 2048, learning rate 3e-4 (the largest of its grid). The rest are SB3's
# defaults, which train PPO on Hopper's true reward (see `--algo ppo`, the sanity check).
# Observations are normalised by a running VecNormalize; rewards (learned or true) are scaled by
# the running std of the discounted return.
default:
  n_envs: 1
  n_steps: 2048
  batch_size: 64
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_hidden: [128, 128]
  value_hidden: [128, 128]
  activation: tanh
  normalize_reward: true
swimmer:
  gamma: 0.9999  # as for the expert: PPO plateaus near 50 on Swimmer with gamma 0.99
