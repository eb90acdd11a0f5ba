description: "DIDA, TPIL, GAIL and BC on Hopper and Swimmer with shuffle noise, paired seeds (issue 13's check)"
algos: [dida, tpil, gail, bc]
envs: [hopper, swimmer]
noises: [shuffle]
seeds: 3
