# GWIL (Fickinger et al. 2022). From the original: state-action points, uniform marginals, square
# loss, exact GW, one expert trajectory, standardised rewards. Ours, measured (docs/tuning.md,
# GWIL): `max_points` and `expert_points`, the stride subsampling that keeps GW cheap; the
# distance scale, the imitator's unit and the reward's reference (below: the original's forms
# stood still on clean Hopper); `action_weight`, `reward_buffer` and the sigmoid they feed are
# explained in algorithms/gwil.py's docstring.
# `sac` is for the gwil-sac variant only: SB3's SAC defaults (the original used SAC with
# (256, 256) networks), learning_starts capped at a quarter of the budget so small budgets train.
default:
  expert_episode: 0
  max_points: 100  # an imitator episode is coupled on at most this many states (stride in time)
  expert_points: 50  # and the expert trajectory on this many
  action_weight: 0.3  # the action block's total std against the state block's (0: states only) [1.0]
  # session 16 (docs/tuning.md, GWIL; the first values in brackets): distances in the expert's
  # unit and the imitator's states in the expert trajectory's own unit (one unit for both sides,
  # right where the noise keeps the state's scale), the reward's zero point an expert step. With
  # them two of three seeds hop on clean Hopper (the defaults before: three of three stood)
  distance_scale: expert_max  # [episode_max, the original's: each side's distances by their own maximum]
  imitator_unit: expert  # [running: it shrinks toward a standing policy's own sway]
  reward_reference: demonstrations  # standardise by: imitator (recent imitator steps) | demonstrations (below) [imitator]
  reference_episodes: 3  # demonstrations after the imitated one whose raw rewards standardise (demonstrations)
  reward_buffer: 20480  # raw rewards of this many recent imitator steps standardise a rollout's
  # the sorted-state term (fused GW on each state's sorted coordinates, which sees the forward speed
  # GW's distances cannot; algorithms/gwil.py, "Sorted states"), ramped in over training, was the
  # default in sessions 20-21 and is off again since session 22 (docs/tuning.md, GWIL): on one CPU
  # (AMD EPYC VM) it left Hopper's seeds standing about as often on clean demonstrations (2 of 12,
  # GW alone 3) and more often under noise (10 of 15 against 7, mean 0.31 against 0.37); over both
  # VMs' clean seeds 2 of 24 against 6 (p = 0.24), the mean alike. A deviation from the original
  # has to earn its place; this one did not. Selectable: --set sorted_state_weight=0.2
  # --set sorted_state_ramp_from=0.15 --set sorted_state_ramp_to=0.4
  sorted_state_weight: 0.0  # [0.2 in sessions 20-21]
  sorted_state_ramp_from: 0.0  # [0.15]
  sorted_state_ramp_to: 0.0  # [0.4]
  ppo:
    # the constant learning rate, not ppo.yaml's decay over 1M env steps (null: back to the
    # learner's default): with the decay GWIL was lower in all three of its Hopper cells at `quick`
    # and stood more often (docs/tuning.md, "The learning rate's schedule", session 28)
    learning_rate_schedule: null
    learning_rate_horizon: null
  sac:
    hidden: [256, 256]
    activation: relu
    learning_rate: 3.0e-4
    buffer_size: 1000000
    batch_size: 256
    tau: 0.005
    gamma: 0.99
    ent_coef: auto
    learning_starts: 10000
swimmer:
  sac:
    gamma: 0.9999  # merged into the default sac section, which keeps its other keys
