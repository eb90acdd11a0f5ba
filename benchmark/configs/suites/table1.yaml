description: "the paper's Table 1: both paper envs x six noises x every algorithm x 3 seeds"
algos: all
envs: [hopper, swimmer]
noises: [none, shuffle, doubly-stochastic, normal, gaussian, combined]
seeds: 3
