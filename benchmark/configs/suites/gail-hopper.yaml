description: "GAIL on clean Hopper (the README's GAIL figure, run at the paper preset)"
algos: [gail]
envs: [hopper]
noises: [none]
seeds: 3
