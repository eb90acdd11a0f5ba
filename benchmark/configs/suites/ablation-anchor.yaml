description: "TPIL with anchor-buffer-random against anchor-buffer-shuffle (paper §6.2)"
algos: [tpil, tpil-shuffle]
envs: [hopper, swimmer]
noises: [none, shuffle, doubly-stochastic, normal, gaussian, combined]
seeds: 3
