# Task registry, kept as data. One record per environment; no code branches on these names.
# expert_return: 100-episode mean of the shipped expert (null until `bench expert` trains one).
# random_return: 100-episode mean of a uniform-random policy on the clean env, measured with
#   datasets.expert.random_return (episode k from reset(seed=k), action space seeded 0).
# paper_expert_return: the expert return reported in the DIDA paper's Table 1 (null where absent).
# standing_pose: the hold-the-start-pose PD controller that serves as the env's standing policy
#   (observation indices of the joint angles and velocities, gains); standing_return and
#   standing_velocity are its 20-episode mean return and forward velocity (m/s), expert_velocity the
#   shipped expert's, all measured by `bench references --env NAME` (benchmark/standing.py).
hopper:
  gym_id: Hopper-v5
  description: "one-legged hopper; terminates when it falls (paper env)"
  max_episode_steps: 1000
  paper_expert_return: 1813.6
  expert_return: 3393.7
  random_return: 16.67
  standing_pose: {joint_obs: [2, 3, 4], joint_vel_obs: [8, 9, 10], kp: 5.0, kd: 0.5}
  standing_return: 999.09
  standing_velocity: -0.0009
  expert_velocity: 2.4418
swimmer:
  gym_id: Swimmer-v5
  description: "three-link swimmer in viscous fluid; never terminates (paper env)"
  max_episode_steps: 1000
  paper_expert_return: 122.8
  expert_return: 316.1
  random_return: 0.8
  standing_pose: {joint_obs: [1, 2], joint_vel_obs: [6, 7], kp: 5.0, kd: 0.5}
  standing_return: 2.08
  standing_velocity: 0.0021
  expert_velocity: 0.3167
walker2d:
  gym_id: Walker2d-v5
  description: "two-legged planar walker; terminates when it falls (beyond the paper)"
  max_episode_steps: 1000
  paper_expert_return: null
  expert_return: null
  random_return: 1.77
  standing_pose: null  # a PD hold of the start pose falls (walker2d) or flips (halfcheetah): none yet
halfcheetah:
  gym_id: HalfCheetah-v5
  description: "planar cheetah runner; never terminates (beyond the paper)"
  max_episode_steps: 1000
  paper_expert_return: null
  expert_return: null
  random_return: -282.49
  standing_pose: null  # a PD hold of the start pose falls (walker2d) or flips (halfcheetah): none yet
