description: "DIDA against GAIL and BC on Hopper with shuffle noise, paired seeds (the README's DIDA check)"
algos: [dida, gail, bc]
envs: [hopper]
noises: [shuffle]
seeds: 3
