# DIDA (paper Appendix "Hyper-parameters"): encoder and discriminators hidden (128, 128), Adam,
# batch 2048, learning rate 3e-4 (largest of the paper's grid), lambda0 0.5 (of {0.2, 0.5}),
# D_n updated 5 times per round on Hopper and 7 on Swimmer, G_f and D_p once; alpha clipped to
# [0.01, 0.99], DAS confusion probabilities to [0.1, 0.9]. Embedding size comes from the task
# registry (10 Hopper, 7 Swimmer). Choices the paper leaves open: docs/dida.md.
default:
  encoder_hidden: [128, 128]
  disc_hidden: [128, 128]
  learning_rate: 3.0e-4
  batch_size: 2048
  lambda0: 0.5
  noise_disc_updates: 5
  sar: true
  sar_p: 0.6666666666666666
  das: true
  fixed_alpha: 0.5
  alpha_clip: [0.01, 0.99]
  confusion_clip: [0.1, 0.9]
  anchor: shuffle
  snapshot_rounds: [1, 10, 50, 150, 450]
swimmer:
  noise_disc_updates: 7
