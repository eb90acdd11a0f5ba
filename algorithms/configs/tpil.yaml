# TPIL (Stadie et al. 2017) as the DIDA paper runs it: DIDA's encoder and domain confusion without
# SAR and DAS (a fixed mix: half imitator, half anchor rows in D_p's negatives), with
# anchor-buffer-random (random-policy rollouts through the same noise operator). Other settings
# as DIDA's, so the ablations change one thing at a time.
default:
  encoder_hidden: [128, 128]
  disc_hidden: [128, 128]
  learning_rate: 3.0e-4
  batch_size: 2048
  lambda0: 0.5
  noise_disc_updates: 5
  sar: false
  sar_p: 0.6666666666666666
  das: false
  fixed_alpha: 0.5
  alpha_clip: [0.01, 0.99]
  confusion_clip: [0.1, 0.9]
  anchor: random
  snapshot_rounds: [1, 10, 50, 150, 450]
swimmer:
  noise_disc_updates: 7
