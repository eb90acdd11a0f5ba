description: "DIDA under Gaussian noise of sigma 0.5 and 1.0, where GAIL's score falls (beside suite gail-gaussian-scale, same seeds)"
algos: [dida]
envs: [hopper]
noises: ["gaussian:sigma=0.5", "gaussian:sigma=1"]
seeds: 3
