# The paper tests SAR's p "on three kinds of noise" without naming them; we take the three
# multiplicative ones, where SAR matters most.
description: "SAR with p in {1/3, 1/2, 2/3} (paper §6.2, Figure ablation-single b)"
algos: [dida-p1of3, dida-p1of2, dida]
envs: [hopper, swimmer]
noises: [shuffle, doubly-stochastic, normal]
seeds: 3
