description: "SAIL and GWIL on clean Hopper (the README's figures beside the paper's: SAIL -18.4, GWIL 694.4)"
algos: [sail, gwil]
envs: [hopper]
noises: [none]
seeds: 3
