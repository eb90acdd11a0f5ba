# PPO settings for training experts with Stable-Baselines3, per environment.
# Started from the RL-Zoo PPO settings for the v3/v4 MuJoCo envs; Swimmer needs gamma 0.9999
# (with gamma 0.99 PPO plateaus near 50). Observation normalisation is on for every env and is
# stored beside the weights. Keys are PPO keyword arguments, plus: steps, n_envs, net_arch,
# log_std_init, activation (tanh|relu), normalize_reward.
hopper:
  steps: 1000000
  n_envs: 1
  n_steps: 2048
  batch_size: 64
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  normalize_reward: true
  net_arch: [64, 64]
  activation: tanh
swimmer:
  steps: 1000000
  n_envs: 4
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  learning_rate: 6.0e-4
  gamma: 0.9999
  gae_lambda: 0.98
  clip_range: 0.2
  ent_coef: 0.0
  normalize_reward: true
  net_arch: [64, 64]
  activation: tanh
walker2d:
  steps: 1000000
  n_envs: 1
  n_steps: 2048
  batch_size: 64
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  normalize_reward: true
  net_arch: [64, 64]
  activation: tanh
halfcheetah:
  steps: 1000000
  n_envs: 1
  n_steps: 512
  batch_size: 64
  n_epochs: 20
  learning_rate: 2.0633e-05
  gamma: 0.98
  gae_lambda: 0.92
  clip_range: 0.1
  ent_coef: 0.000401762
  max_grad_norm: 0.8
  vf_coef: 0.58096
  normalize_reward: true
  net_arch: [256, 256]
  activation: relu
  log_std_init: -2
