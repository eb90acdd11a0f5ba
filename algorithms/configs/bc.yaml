# Behaviour cloning. Sizes from the paper's hyper-parameter table (hidden (128, 128), Adam); the
# learning rate is the largest of the paper's grid. Inputs are standardised with the statistics
# of the (noisy) demonstration states, the usual BC practice.
default:
  hidden: [128, 128]
  learning_rate: 3.0e-4
  batch_size: 256
  weight_decay: 0.0
