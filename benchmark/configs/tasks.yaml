# Task registry, kept as data. One record per environment; no code branches on these names.
# expert_return: 100-episode mean of the shipped expert (null until `bench expert` trains one).
# random_return: 100-episode mean of a uniform-random policy on the clean env, measured with
#   datasets.expert.random_return (episode k from reset(seed=k), action space seeded 0).
# paper_expert_return: the expert return reported in the DIDA paper's Table 1 (null where absent).
hopper:
  gym_id: Hopper-v5
  description: "one-legged hopper; terminates when it falls (paper env)"
  max_episode_steps: 1000
  embedding_dim: 10
  paper_expert_return: 1813.6
  expert_return: 3393.7
  random_return: 16.67
swimmer:
  gym_id: Swimmer-v5
  description: "three-link swimmer in viscous fluid; never terminates (paper env)"
  max_episode_steps: 1000
  embedding_dim: 7
  paper_expert_return: 122.8
  expert_return: 316.1
  random_return: 0.8
walker2d:
  gym_id: Walker2d-v5
  description: "two-legged planar walker; terminates when it falls (beyond the paper)"
  max_episode_steps: 1000
  embedding_dim: 10
  paper_expert_return: null
  expert_return: null
  random_return: 1.77
halfcheetah:
  gym_id: HalfCheetah-v5
  description: "planar cheetah runner; never terminates (beyond the paper)"
  max_episode_steps: 1000
  embedding_dim: 10
  paper_expert_return: null
  expert_return: null
  random_return: -282.49
