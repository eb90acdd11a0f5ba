# PPO settings shared by every method on the reward-learning core, per env (`default` first, then
# the env's overrides). From the paper's hyper-parameter table: policy and value hidden (128, 128),
# Adam, batch (rollout) 2048, learning rate 3e-4 (the largest of its grid). The rest are SB3's
# defaults, which train PPO on Hopper's true reward (see `--algo ppo`, the sanity check).
# Observations are normalised by a running VecNormalize; rewards (learned or true) are scaled by
# the running std of the discounted return.
# Throughput (issue 14; measurements in docs/tuning.md, "Shared PPO setting"): 16 envs x 128 steps
# keep the paper's 2,048 transitions per rollout, and PPO's update (10 epochs of minibatches of 64,
# learning rate 3e-4) is unchanged, but the policy runs on a batch of 16 per step instead of one
# (128 forward passes per rollout instead of 2,048), and fused Adam does each of the 320 minibatch
# steps in fewer kernels. Bare PPO on Hopper: 1,070 -> 2,390 env steps/s on one core; GAIL at
# `quick` kept its score (0.93 on 3 seeds, 0.95 before); PPO on the true reward too, over 8 seeds
# per setting (0.74 +- 0.28 against 0.81 +- 0.16; the first 3 seeds had suggested 0.49 against
# 0.76). SAIL: 0.57 (0.52 before). Faster settings that learned worse are recorded there
# (minibatch 256: GAIL 0.60 and 0.07; with learning rate 1e-3: 0.88 mean; 5 epochs: 0.65). The
# previous setting (1 x 2048, plain Adam, SB3's own code) is what `bench perf --whole-run
# --baseline` times. The update itself runs through FastPPO (algorithms/core/fast_sb3.py, with
# its minibatch gradients by hand in algorithms/core/ppo_backward.py): SB3's numbers bit for bit,
# less Python; with it a whole GAIL run at `quick`'s 300k env steps is about 3x cheaper than with
# the previous setting (2.99x on the AMD EPYC VM; 3.16x on the Intel VM before the gradients by
# hand; docs/tuning.md).
# Adam's eps is PyTorch's 1e-8 (`adam_eps`, default in algorithms/core/loop.py), not SB3's 1e-5:
# since the fused-Adam change the optimizer keywords replace SB3's default (docs/tuning.md).
default:
  n_envs: 16
  n_steps: 128
  batch_size: 64
  n_epochs: 10
  learning_rate: 3.0e-4
  adam_fused: true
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
  # the Table 1 campaign's schedule (docs/tuning.md, "The learning rate's schedule"): a linear
  # decay that reaches 0 at 1M env steps whatever the budget, so a `quick` run is the first 300k
  # steps of a `paper` one (at `paper` it is the decay over the budget, and `benchmark/spec.py`
  # writes it so). On Hopper since session 29: at `quick` it lifted the cells where a seed never
  # learned with the constant rate (PPO 0.49 -> 0.79, SAIL 0.57 -> 0.98, DIDA and TPIL under
  # Gaussian noise 0.73 -> 0.99 and 0.74 -> 0.96); at `paper` the constant rate collapses (DIDA
  # combined 0.51, with the decay 0.95). On Swimmer since session 36: at `paper` DIDA
  # Swimmer/combined 0.35 -> 0.87 with it (at `quick`, which stops before Swimmer's climb, 2 of 6
  # seeds swam with it, 5 of 6 without). Not for GWIL (gwil.yaml).
  learning_rate_schedule: linear
  learning_rate_horizon: 1000000
swimmer:
  gamma: 0.9999  # as for the expert: PPO plateaus near 50 on Swimmer with gamma 0.99
