# SAIL (Liu et al. 2019). Network sizes (128, 128) and Adam as for every method here (the DIDA
# paper's table); the rest are ours, chosen small enough that SAIL's own models cost little next
# to the env (the original's pre-release code does not fix them). WGAN-GP settings follow
# Gulrajani et al. 2017 (penalty 10, Adam betas (0.5, 0.9)).
default:
  hidden: [128, 128]
  batch_size: 256
  model_learning_rate: 1.0e-3  # VAE, inverse dynamics, warm start
  vae_latent: 16
  vae_beta: 0.05
  vae_updates: 1000
  inverse_pretrain_steps: 5000  # random-action env steps before training (not in the budget)
  inverse_pretrain_updates: 500
  inverse_updates_per_round: 50
  inverse_buffer: 200000
  warm_start_updates: 500
  critic_learning_rate: 1.0e-4
  critic_updates_per_round: 5
  gradient_penalty: 10.0
  regulariser_coef: 0.05
  regulariser_epochs: 1
