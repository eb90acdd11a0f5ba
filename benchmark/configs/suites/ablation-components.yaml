description: "DIDA against DIDA without SAR and without DAS (paper §6.2, Figure ablation-single a)"
algos: [dida, dida-no-sar, dida-no-das]
envs: [hopper, swimmer]
noises: [none, shuffle, doubly-stochastic, normal, gaussian, combined]
seeds: 3
