description: "GAIL under Gaussian noise of sigma 0.1, 0.5, 1.0 (paper Proposition 4.1 figure)"
algos: [gail]
envs: [hopper]
noises: ["gaussian:sigma=0.1", "gaussian:sigma=0.5", "gaussian:sigma=1"]
seeds: 3
