description: "the paper's Table 1: both paper envs x six noises x its six methods x 3 seeds"
algos: [dida, gwil, sail, tpil, gail, bc]  # the paper's column order
envs: [hopper, swimmer]
noises: [none, shuffle, doubly-stochastic, normal, gaussian, combined]
seeds: 3
