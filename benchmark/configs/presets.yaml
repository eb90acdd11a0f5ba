# Named budgets. env_steps: environment steps for online methods; offline_updates: gradient updates
# for offline methods (BC); `bench run --steps N` overrides whichever one the method uses.
# eval_every is in the same unit as the budget (10 evaluations per run); eval_episodes per point on
# the learning curve; final_eval_episodes for the reported result.
smoke:
  description: "seconds per run; CI checks that every algorithm runs end to end"
  env_steps: 2048
  offline_updates: 200
  evaluations: 1
  eval_episodes: 1
  final_eval_episodes: 2
quick:
  description: "minutes per run on one core; visible learning"
  env_steps: 300000
  offline_updates: 20000
  evaluations: 12
  eval_episodes: 5
  final_eval_episodes: 20
paper:
  description: "the full budget (1M env steps)"
  env_steps: 1000000
  offline_updates: 100000
  evaluations: 20
  eval_episodes: 10
  final_eval_episodes: 50
