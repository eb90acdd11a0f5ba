# DIDA (paper Appendix "Hyper-parameters"): encoder and discriminators hidden (128, 128), Adam,
# batch 2048, learning rate 3e-4 (largest of the paper's grid), lambda0 0.5 (of {0.2, 0.5}),
# D_n updated 5 times per round on Hopper and 7 on Swimmer, G_f and D_p once; alpha clipped to
# [0.01, 0.99], DAS confusion probabilities to [0.1, 0.9], embedding size 10 (Hopper) and 7
# (Swimmer). Choices the paper leaves open: docs/dida.md.
default:
  embedding_dim: 10  # z's size: 10 on Hopper (and Walker2d, HalfCheetah), 7 on Swimmer
  encoder_hidden: [128, 128]
  disc_hidden: [128, 128]
  learning_rate: 3.0e-4
  batch_size: 2048
  lambda0: 0.5
  # zero-centred gradient penalty on D_p, as GAIL has (0: none). Measured at 1.0 on Hopper/shuffle
  # at `quick`: a 5-10x larger reward, and 2 of 3 seeds standing against 1 (docs/dida.md); off
  policy_disc_gradient_penalty: 0.0
  noise_disc_updates: 20  # 4 x the paper's 5 (Swimmer: 4 x 7), with 4 x the G_f + D_p steps below [5]
  # added after the first runs (docs/dida.md, "Alignment settings"; the first runs' values in
  # brackets). Input transform: one mean and one std over all entries of the noisy expert's
  # states, for every domain (per_buffer: the imitator by its own running statistics) [fixed]
  input_scaling: global
  # G_f + D_p minibatch steps per round and their size [1 x 2048]
  policy_updates_per_round: 32  # [1; then 8]
  policy_minibatch_size: 256
  # D_n learns every k-th round (noise_disc_updates steps each time) [1]
  noise_disc_every: 1
  # p_acc on the round's fresh embeddings, before D_n's update [after_update]
  p_acc_timing: before_update
  # the D_n that G_f's reversed gradient is computed against this round [updated]
  adversarial_noise_disc: previous
  sar: true
  sar_p: 0.6666666666666666
  das: true
  fixed_alpha: 0.5
  alpha_clip: [0.01, 0.99]
  confusion_clip: [0.1, 0.9]
  anchor: shuffle
  snapshot_rounds: [1, 10, 50, 150, 450]
swimmer:
  embedding_dim: 7
  noise_disc_updates: 28
