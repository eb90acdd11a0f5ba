description: "GWIL on clean Hopper and Swimmer (does it move, or only stand?)"
algos: [gwil]
envs: [hopper, swimmer]
noises: [none]
seeds: 3
