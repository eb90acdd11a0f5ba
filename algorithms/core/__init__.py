"""The shared reward-learning core: one loop over unmodified SB3 PPO for every reward model."""
