# PPO on the env's true reward through the reward-learning loop (no settings of its own).
default: {}
