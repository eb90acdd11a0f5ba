description: "the paper's Table 1: both paper envs x six noises x its methods (those implemented) x 3 seeds"
# SAIL and GWIL join when they are implemented (issue 7); until then the suite runs the four
# methods the harness has.
algos: [dida, tpil, gail, bc]
envs: [hopper, swimmer]
noises: [none, shuffle, doubly-stochastic, normal, gaussian, combined]
seeds: 3
