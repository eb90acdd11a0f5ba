description: "BC on Hopper, clean against shuffle noise (the README's BC reproduction figures)"
algos: [bc]
envs: [hopper]
noises: [none, shuffle]
seeds: 3
