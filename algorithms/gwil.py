"""GWIL (Fickinger et al. 2022, Gromov-Wasserstein imitation learning) on the shared core.

Per imitator episode, the Gromov-Wasserstein coupling T between the episode's state-action
points (s_t, a_t) and one expert episode's (noisy states, clean actions): Euclidean distance
matrices, uniform marginals, square loss (POT's exact `ot.gromov.gromov_wasserstein`). GW only
compares distances *within* each domain, so it never needs the two state spaces to match: a
permutation of the state's coordinates (shuffle noise) leaves it exactly unchanged, a general
matrix does not. Every setting below was chosen by training it; docs/tuning.md, GWIL, has each
variant's runs and figures, and the configs' brackets the values before.

Points. (s / sigma_s, w a / sigma_a): the state block over a scalar state unit, the action block
over the expert actions' total std (sqrt of the summed variances, which a permutation keeps),
weighted by `action_weight` w (1: the blocks at equal total std). The expert side's unit is its own
trajectory's; the imitator's (`imitator_unit`) is by default the same (`expert`: right where the
noise keeps the state's scale, as none and shuffle do), so a policy that barely moves is seen as
barely moving. `running` (all imitator states so far) shrinks toward a standing policy's own sway
and blows it up to the expert's size; `first_rollout` (a random policy's states) makes the expert's
motion look 2.2x too large and pays a half-size gait (tests/test_gwil.py).

Scale (`distance_scale`). `episode_max`, the original's, divides each side's distances by their
own maximum, which makes GW blind to size (the expert's motion at a tenth of its size has exactly
the expert's GW distance, tested); `expert_max`, the default, divides both by the expert
trajectory's largest distance, so how far a policy moves counts.

Reward. The step's share of the GW distance, c_i = sum_j T_ij sum_kl (Da_ik - De_jl)^2 T_kl, as
g_i = -n c_i (the paper's Eq. 5 times n: an episode's mean raw reward is minus its GW distance,
whatever its length), then r_i = sigmoid((g_i - m) / s). m and s are the mean and std of the raw
rewards of further demonstrations coupled against the imitated one (`reward_reference:
demonstrations`: the zero point is an expert step, so surviving as the imitator's own average
earns nothing; `reference_choice: nearest` picks them by GW distance), or of the last
`reward_buffer` imitator steps (`imitator`, the original's). Why standardise: raw rewards are
small and close together (an expert episode's mean about -0.02, a standing one's -0.07), so a
constant that keeps them positive drowns them (1 + g paid an expert episode 990.8, standing ones
977.5-982.5, and PPO stood). Why the sigmoid: on Hopper, which ends when the agent falls, a reward
negative for half the steps teaches falling (`reward_map: identity`, the original's z, fell within
13-51 steps in 6 of 6 runs); bounded, with no survival constant to tune. `absorbing_reward` adds to
a terminating step the absorbing state's reward over the rest of the discounted horizon (DAC's
treatment of termination, for a reward that can be negative).

Optional terms, each off by default because trained it did not beat GW alone:
- Integral (`integral_weight`): a third block, the episode's running sum of states, which sees a
  constant forward velocity (distance travelled) that GW's distances cannot; Hopper's observation
  has no position, so GW alone pays a hop in place as much as the expert's gait.
- Start anchor (`start_anchor_mass`): the reset state prepended to both sides with this much of
  the marginal, so every step pays for its distance from the start.
- Sorted states (`sorted_state_weight`, ramped by `sorted_state_ramp_from` / `_to`): fused GW with
  a cost between each side's states sorted coordinate-wise (kept by shuffle; each rank standardised
  by the expert's), which sees levels; the default in sessions 20-21.

Episodes are coupled whole. An episode cut by the end of a rollout is carried to the next rollout
per env (`env_ids`, `dones`): each piece gets the rewards of coupling the episode *so far* against
the whole expert trajectory; PPO trains on those and they are never revised (biased low: a
demonstration's first 256 steps score -0.024 per step, its whole 1,000 -0.017, standing -0.07). In
the rollout where it ends, its piece gets, row for row, the rewards of the complete episode, the
ones it would get were it inside one rollout (tests/test_gwil.py).

Where this follows the original (facebookresearch/gwil, `replay_buffer.py`) and deviates, and why:
- follows: state-action points (`gw_include_actions_*`: true), uniform marginals, exact GW (the
  README's runs: `gw_entropic=false`), one expert trajectory (episode `expert_episode` of the
  noisy demonstrations), reward from each step's share of the GW cost, rewards standardised
  (`gw_normalize=true`; by what: above), complete episodes coupled (the original couples an
  episode when it ends), GW alone (the sorted term did not earn its place).
- deviates: the state and action blocks are scaled ("Points"); the original concatenates raw
  values, where on Hopper the actions (total std 1.0 against the states' 6.7) would weigh ~2%, and
  a noise that scales the states would change that share.
- deviates: the raw reward is -n c_i, not -c_i (with -c_i a short episode's steps would look worse
  than a long one's for its length alone).
- deviates (defaults since session 16): distances and the imitator's states in the expert's unit,
  not each side's own maximum and a running unit; standardised by the demonstrations, not the
  imitator (the original's, selectable: over the last `reward_buffer` steps, once, when the
  rollout, with SAC the episode, is relabelled, where the original re-standardises its whole
  buffer at every sample); mapped through a sigmoid. Trained with the original's forms, PPO stood
  still on clean Hopper in 3 of 3 seeds; with these, in about a quarter of the seeds, since GW
  cannot see a constant forward velocity.
- deviates: the learner is the core's PPO, not SAC, so every method shares one learner and one
  budget; `gwil-sac` follows the original with SB3 SAC. With PPO an episode's first pieces are
  trained on before it ends (above); with SAC every episode is coupled complete.
- cost: episodes longer than `max_points` (100) and the expert trajectory beyond `expert_points`
  (50) are subsampled at a fixed stride in time; each step gets its stride representative's
  reward. One GW solve per episode piece in a rollout: the finished episodes plus at most one open
  episode per env (recoupled whole so far, so at most `max_points` points).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Annotated, Literal

import numpy as np
from scipy.spatial.distance import cdist
from scipy.special import expit
from stable_baselines3.common.running_mean_std import RunningMeanStd

from algorithms.base import Algorithm
from algorithms.context import RunContext
from algorithms.core.loop import LearnerSettings, train_with_reward_model
from algorithms.core.reward_model import Batch
from datasets.settings import Count, Discount, NonNegativeFloat, PositiveFloat, PositiveInt, Range, Widths


def normalised_distances(points: np.ndarray, scale: float | None = None) -> np.ndarray:
    """Euclidean distances within one domain, divided by `scale`, or by their own maximum (all-zero
    stays zero)."""
    d = cdist(points, points)
    top = d.max() if scale is None else scale
    return d / top if top > 0 else d


def gw_coupling(da: np.ndarray, de: np.ndarray, p: np.ndarray | None = None,
                q: np.ndarray | None = None, feature_costs: np.ndarray | None = None,
                feature_share: float = 0.0) -> np.ndarray:
    """The GW coupling between two sets of points given their distance matrices and marginals
    (None: uniform); with `feature_costs` M and a share w > 0, the fused GW coupling, minimising
    w <M, T> + (1 - w) GW(T) (POT's alpha is 1 - w)."""
    import ot  # here, not at the top: POT pulls in scikit-learn (~1.7 s), which every other command would pay
    p = ot.unif(len(da)) if p is None else p
    q = ot.unif(len(de)) if q is None else q
    if feature_share:
        return ot.gromov.fused_gromov_wasserstein(feature_costs, da, de, p, q, loss_fun="square_loss",
                                                  alpha=1.0 - feature_share)
    return ot.gromov.gromov_wasserstein(da, de, p, q, loss_fun="square_loss")


def sorted_states(points: np.ndarray, state_dim: int) -> np.ndarray:
    """Each point's state block sorted: a description of a state that a permutation of its
    coordinates leaves unchanged, and that, unlike distances, sees each value's level ("Sorted
    states" in the docstring)."""
    return np.sort(points[:, :state_dim], axis=1)


def with_start_anchor(points: np.ndarray, mass: float) -> tuple[np.ndarray, np.ndarray | None]:
    """The points with their first (the episode's start) repeated in front as an anchor that holds
    `mass` of the marginal, the rest uniform; unchanged with uniform marginals (None) at mass 0
    ("Start anchor" in the docstring)."""
    if not mass:
        return points, None
    return np.vstack([points[:1], points]), np.r_[mass, np.full(len(points), (1 - mass) / len(points))]


def gw_step_costs(da: np.ndarray, de: np.ndarray, coupling: np.ndarray, feature_costs: np.ndarray | None = None,
                  feature_share: float = 0.0) -> np.ndarray:
    """c_i = sum_j T_ij sum_kl (da_ik - de_jl)^2 T_kl: each agent point's share (sums to GW); with a
    feature share w, w sum_j T_ij M_ij + (1 - w) times that (sums to the fused objective)."""
    p, q = coupling.sum(1), coupling.sum(0)
    pair_cost = (da ** 2 @ p)[:, None] + (de ** 2 @ q)[None, :] - 2 * da @ coupling @ de.T
    if feature_share:
        pair_cost = feature_share * feature_costs + (1.0 - feature_share) * pair_cost
    return (coupling * pair_cost).sum(1)


def stride_for(n: int, max_points: int) -> int:
    return int(np.ceil(n / max_points))


def total_std(x: np.ndarray) -> float:
    """sqrt of the summed per-coordinate variances (unchanged by a permutation of coordinates)."""
    return float(np.sqrt(np.var(x, axis=0).sum()))


def state_action_points(states: np.ndarray, actions: np.ndarray, state_scale: float,
                        action_scale: float, action_weight: float,
                        integral_weight: float = 0.0, horizon: int = 1) -> np.ndarray:
    """(s / state_scale, action_weight * a / action_scale) per step; states only at weight 0; with
    `integral_weight`, a third block: the episode's running sum of states so far divided by
    `horizon` steps, in the same unit ("Integral" in the docstring)."""
    blocks = [states / (state_scale or 1.0)]
    if action_weight:
        blocks.append(action_weight * actions / (action_scale or 1.0))
    if integral_weight:
        blocks.append(integral_weight * np.cumsum(states, axis=0) / (horizon * (state_scale or 1.0)))
    return np.hstack(blocks)


@dataclass(frozen=True)
class Coupled:
    """One episode's points coupled with the expert's: what `gw_rewards` is computed from."""

    stride: int  # the points kept are every stride-th
    marginal: np.ndarray | None  # the kept points' (with the start anchor first), None: uniform
    distances: np.ndarray  # among the kept points
    coupling: np.ndarray
    costs: np.ndarray  # each kept point's share c_i of the GW distance


@dataclass(frozen=True)
class SortedStateTerm:
    """The fused term on sorted states: each rank (the k-th smallest coordinate) standardised by
    the expert trajectory's mean and std of that rank, so a rank that barely varies in the
    expert's states (as the forward velocity's, among the joints' large angular velocities)
    weighs as much as one that varies a lot; a cost is the mean squared difference over ranks."""

    expert_features: np.ndarray  # the expert's kept points (with the start anchor, if any), standardised per rank
    share: float  # w, of the fused objective
    state_dim: int
    rank_mean: np.ndarray
    rank_std: np.ndarray

    @classmethod
    def from_expert(cls, expert_points: np.ndarray, state_dim: int, share: float) -> "SortedStateTerm":
        ranks = sorted_states(expert_points, state_dim)
        mean, std = ranks.mean(0), ranks.std(0) + 1e-8
        return cls((ranks - mean) / std, share, state_dim, mean, std)

    def costs(self, kept: np.ndarray) -> np.ndarray:
        features = (sorted_states(kept, self.state_dim) - self.rank_mean) / self.rank_std
        return cdist(features, self.expert_features, "sqeuclidean") / self.state_dim


def share_of(term: SortedStateTerm | None) -> float:
    """The sorted-state term's weight in the fused objective (0: no term)."""
    return 0.0 if term is None else term.share


def couple(points: np.ndarray, expert_distances: np.ndarray, max_points: int, scale: float | None = None,
           anchor_mass: float = 0.0, expert_marginal: np.ndarray | None = None,
           sorted_term: SortedStateTerm | None = None) -> Coupled:
    """The episode's points at a stride in time (at most `max_points`), with the start anchor at
    `anchor_mass`, their distances divided by `scale` (None: their own maximum), coupled with the
    expert's (`expert_marginal`: its marginal, None: uniform; its distances then include its own
    anchor), fused with `sorted_term` when given."""
    stride = stride_for(len(points), max_points)
    kept, marginal = with_start_anchor(points[::stride], anchor_mass)
    distances = normalised_distances(kept, scale)
    features, share = (None, 0.0) if sorted_term is None else (sorted_term.costs(kept), sorted_term.share)
    coupling = gw_coupling(distances, expert_distances, marginal, expert_marginal, features, share)
    return Coupled(stride, marginal, distances, coupling,
                   gw_step_costs(distances, expert_distances, coupling, features, share))


def gw_rewards(points: np.ndarray, expert_distances: np.ndarray, max_points: int,
               scale: float | None = None, anchor_mass: float = 0.0,
               expert_marginal: np.ndarray | None = None,
               sorted_term: SortedStateTerm | None = None) -> tuple[np.ndarray, float]:
    """Raw rewards -n c_i of one episode's points against the expert's, and the GW distance (the
    arguments: `couple`'s); with the start anchor a point's raw reward is minus its cost per unit
    of its mass, -c_i / p_i, which is -n c_i for uniform marginals."""
    c = couple(points, expert_distances, max_points, scale, anchor_mass, expert_marginal, sorted_term)
    per_step = -len(c.costs) * c.costs if c.marginal is None else -(c.costs / c.marginal)[1:]
    return np.repeat(per_step, c.stride)[:len(points)], float(c.costs.sum())


RewardMap = Literal["sigmoid", "softplus", "identity"]
REWARD_MAPS = {"sigmoid": expit, "softplus": lambda z: np.logaddexp(0.0, z), "identity": lambda z: z}


class RewardStandardiser:
    """map((g - mean) / std) with the mean and std of the last `size` raw rewards pushed, or,
    given `reference` raw rewards (the demonstrations' own), with theirs, fixed; `map` sigmoid
    (bounded in (0, 1)), softplus (the adversarial methods' form, unbounded above) or identity (z
    itself, the original's: sign-neutral, its mean over the reference 0)."""

    def __init__(self, size: int, reference: np.ndarray | None = None, reward_map: RewardMap = "sigmoid",
                 temperature: float = 1.0):
        if reward_map not in REWARD_MAPS:
            raise ValueError(f"unknown reward_map {reward_map!r}; valid: {', '.join(REWARD_MAPS)}")
        self.size = size
        self.recent = np.empty(0)
        self.reference = reference
        self.map = REWARD_MAPS[reward_map]
        self.temperature = temperature  # z's unit: this many of the reference's stds

    def __call__(self, raw: np.ndarray) -> np.ndarray:
        reference = self.reference if self.reference is not None else self.recent if len(self.recent) else raw
        return self.map((raw - reference.mean()) / (self.temperature * (reference.std() + 1e-8)))

    def push(self, raw: np.ndarray) -> None:
        self.recent = np.concatenate([self.recent, raw])[-self.size:]


@dataclass(frozen=True)
class SacSettings:
    """The `sac:` section of gwil.yaml (`gwil-sac`, algorithms/gwil_sac.py)."""

    hidden: Widths
    activation: Literal["tanh", "relu"]
    learning_rate: PositiveFloat
    buffer_size: PositiveInt
    batch_size: PositiveInt
    tau: Annotated[float, Range(0, 1, low_open=True)]  # the target network's soft-update share
    gamma: Discount
    ent_coef: Literal["auto"] | PositiveFloat
    learning_starts: Count


@dataclass(frozen=True)
class GwilSettings:
    """`algorithms/configs/gwil.yaml`."""

    expert_episode: Count
    max_points: Annotated[int, Range(low=2)]  # GW needs two points for a distance
    expert_points: Annotated[int, Range(low=2)]
    action_weight: NonNegativeFloat
    reward_reference: Literal["imitator", "demonstrations"]
    reference_episodes: PositiveInt
    reward_buffer: PositiveInt
    sac: SacSettings
    ppo: LearnerSettings
    distance_scale: Literal["episode_max", "expert_max"] = "episode_max"  # its own maximum or the expert trajectory's
    reward_map: RewardMap = "sigmoid"  # what the standardised reward z passes through (docstring, "Reward")
    # z's unit in the reference's stds: above 1 the sigmoid's slope reaches further from the
    # reference, so a step far from the expert's still earns by how far it is (docs/tuning.md, GWIL)
    reward_temperature: PositiveFloat = 1.0
    # the standardised reward z of the absorbing state after a termination (DAC's treatment, paid
    # for the rest of PPO's discounted horizon on the terminating step); None: nothing after it
    absorbing_reward: float | None = None
    # the imitator's state unit: the expert trajectory's own (right where the noise keeps the
    # state's scale; gwil.yaml's default), the running total std of its states so far (drifts), or
    # fixed at its first rollout's (pays a half-size gait on Hopper); docstring, "Points"
    imitator_unit: Literal["running", "first_rollout", "expert"] = "running"
    # the weight of the points' third block, the running sum of the states (docstring, "Integral");
    # 0: no such block, the original's points
    integral_weight: NonNegativeFloat = 0.0
    # what the running sum is divided by: the expert trajectory's length (a short episode's sum
    # stays short) or the episode's own so far (its sum ends at its mean state, as the expert's)
    integral_horizon: Literal["expert", "episode"] = "expert"
    # which demonstrations standardise (`reward_reference: demonstrations`): the next ones after the
    # imitated one, or the `reference_episodes` of all with the smallest GW distance to it (under
    # combined noise the next ones may carry another operator; docs/tuning.md, GWIL)
    reference_choice: Literal["next", "nearest"] = "next"
    # the share of each side's marginal held by its episode's first point, repeated as an anchor
    # (docstring, "Start anchor"); 0: uniform marginals, the original's
    start_anchor_mass: Annotated[float, Range(0, 1, high_open=True)] = 0.0
    # the share of the fused GW objective held by the sorted states' costs (docstring, "Sorted
    # states"); 0: GW alone, the original's
    sorted_state_weight: Annotated[float, Range(0, 1, high_open=True)] = 0.0
    # the sorted term ramped in over training: off until this share of the budget, then linearly
    # up to `sorted_state_weight` at `sorted_state_ramp_to` (both 0: the full weight from the start)
    sorted_state_ramp_from: Annotated[float, Range(0, 1)] = 0.0
    sorted_state_ramp_to: Annotated[float, Range(0, 1)] = 0.0


class GwilRewardModel:
    """No learned parameters: a rollout's raw rewards are a function of its episodes (with their
    parts from earlier rollouts) and the imitator's state scale; the standardiser and the scale
    move with `update`, the rollout's rewards use them as they stood before it."""

    def __init__(self, expert_states: np.ndarray, expert_actions: np.ndarray, cfg: dict,
                 other_episodes: list[tuple[np.ndarray, np.ndarray]] = (), gamma: float | None = None):
        """expert_states s_0..s_{T-1} (noisy) and the actions a_0..a_{T-1} taken in them;
        `other_episodes` (states, actions) of other demonstrations, for `reward_reference:
        demonstrations`; `gamma`, the learner's discount, for `absorbing_reward`."""
        self.max_points, self.action_weight = cfg["max_points"], cfg["action_weight"]
        self.action_scale = total_std(expert_actions)
        self.integral_weight, self.horizon = cfg.get("integral_weight", 0.0), len(expert_states)
        self.integral_horizon = cfg.get("integral_horizon", "expert")
        expert_unit = total_std(expert_states)
        points = self.points(expert_states, expert_actions, expert_unit)
        expert_points = points[::stride_for(len(points), cfg["expert_points"])]
        self.anchor_mass = cfg.get("start_anchor_mass", 0.0)
        anchored, self.expert_marginal = with_start_anchor(expert_points, self.anchor_mass)
        self.expert_distances = normalised_distances(anchored)  # the anchor repeats a point: same maximum
        # expert_max: the imitator's distances in the expert's unit (its largest distance), not each
        # episode's own: a policy that barely moves is seen as barely moving (docstring, "Scale")
        self.imitator_scale = (float(cdist(expert_points, expert_points).max())
                               if cfg.get("distance_scale", "episode_max") == "expert_max" else None)
        share = cfg.get("sorted_state_weight", 0.0)
        self.full_sorted_term = SortedStateTerm.from_expert(anchored, expert_states.shape[1], share) if share else None
        self.sorted_ramp = (cfg.get("sorted_state_ramp_from", 0.0), cfg.get("sorted_state_ramp_to", 0.0))
        if self.sorted_ramp[0] > self.sorted_ramp[1]:
            raise ValueError(f"sorted_state_ramp_from ({self.sorted_ramp[0]}) is after sorted_state_ramp_to "
                             f"({self.sorted_ramp[1]}); valid: from <= to, both in [0, 1]")
        self.sorted_term = self.sorted_term_at(0.0)
        self.reference_points: list[np.ndarray] | None = None
        if cfg.get("reward_reference", "imitator") == "demonstrations":
            if not other_episodes:
                raise ValueError("reward_reference: demonstrations needs demonstrations besides the imitated one")
            self.reference_points = [self.points(s, a, expert_unit) for s, a in other_episodes]
        self.reference_choice = cfg.get("reference_choice", "next")
        self.reference_episodes = cfg.get("reference_episodes")
        self.standardiser = RewardStandardiser(cfg["reward_buffer"], self.reference(),
                                               cfg.get("reward_map", "sigmoid"), cfg.get("reward_temperature", 1.0))
        # what the absorbing state's reward, forever after a termination, is worth on the terminating step
        absorbing = cfg.get("absorbing_reward")
        if absorbing is not None and gamma is None:
            raise ValueError("absorbing_reward needs the learner's discount (gamma)")
        self.after_termination = (None if absorbing is None
                                  else gamma / (1 - gamma) * float(self.standardiser.map(np.float64(absorbing))))
        self.unit = cfg.get("imitator_unit", "running")
        self.fixed_unit = expert_unit if self.unit == "expert" else None
        self.state_stats: RunningMeanStd | None = None
        self.carry: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # env id -> (states, actions) so far
        self._pending: dict = {}

    def points(self, states: np.ndarray, actions: np.ndarray, state_scale: float) -> np.ndarray:
        """One episode's (so far) points, from its first step."""
        horizon = len(states) if self.integral_horizon == "episode" else self.horizon
        return state_action_points(states, actions, state_scale, self.action_scale, self.action_weight,
                                   self.integral_weight, horizon)

    def episode_rewards(self, points: np.ndarray) -> tuple[np.ndarray, float]:
        """`gw_rewards` of one episode's points against the expert trajectory, with this model's settings."""
        return gw_rewards(points, *self.coupling_settings())

    def reference(self) -> np.ndarray | None:
        """The demonstrations' raw rewards that standardise (`reward_reference: demonstrations`)
        under the current coupling settings; None: standardised by the imitator's own."""
        if self.reference_points is None:
            return None
        scored = [self.episode_rewards(points) for points in self.reference_points]
        if self.reference_choice == "nearest":  # the candidates nearest the imitated one
            scored = sorted(scored, key=lambda rewards_gw: rewards_gw[1])[:self.reference_episodes]
        return np.concatenate([rewards for rewards, _ in scored])

    def sorted_term_at(self, progress: float) -> SortedStateTerm | None:
        """The sorted-state term at this share of the budget (its weight ramped, "Sorted states")."""
        start, end = self.sorted_ramp
        if self.full_sorted_term is None or end == 0.0:
            return self.full_sorted_term
        ramp = 1.0 if progress >= end else max(0.0, (progress - start) / (end - start))
        return replace(self.full_sorted_term, share=self.full_sorted_term.share * ramp) if ramp > 0 else None

    def coupling_settings(self) -> tuple:
        """What `couple` and `gw_rewards` take after the points, as this model sets them."""
        return (self.expert_distances, self.max_points, self.imitator_scale, self.anchor_mass, self.expert_marginal,
                self.sorted_term)

    def state_scale(self, batch: Batch) -> float:
        if self.fixed_unit is not None:
            return self.fixed_unit
        if self.state_stats is None:
            return total_std(batch["observations"])
        return float(np.sqrt(self.state_stats.var.sum()))

    def raw_rewards(self, batch: Batch) -> tuple[np.ndarray, list[float], dict]:
        """Each row's raw GW reward, each piece's GW distance, and the episodes left open per env."""
        n = len(batch["actions"])
        env_ids = np.asarray(batch.get("env_ids", np.zeros(n, dtype=np.int64))).reshape(n)
        scale = self.state_scale(batch)
        first_row = {int(e): int(np.argmax(env_ids == e)) for e in np.unique(env_ids)}
        raw, gws, still_open = np.empty(n), [], {}
        for segment in np.unique(batch["segment_ids"]):
            rows = np.flatnonzero(batch["segment_ids"] == segment)  # in time order
            env = int(env_ids[rows[0]])
            states, actions = batch["observations"][rows], batch["actions"][rows]
            earlier = self.carry.get(env) if rows[0] == first_row[env] else None
            if earlier is not None:
                states, actions = np.vstack([earlier[0], states]), np.vstack([earlier[1], actions])
            points = self.points(states, actions, scale)
            rewards, gw = self.episode_rewards(points)
            raw[rows] = rewards[len(states) - len(rows):]
            gws.append(gw)
            if not batch["dones"][rows[-1]]:
                still_open[env] = (states, actions)
        return raw, gws, still_open

    def rewards(self, batch: Batch) -> np.ndarray:
        raw, gws, still_open = self.raw_rewards(batch)
        self._pending = {"raw": raw, "gw": gws, "open": still_open}
        rewards = self.standardiser(raw)
        if self.after_termination is not None:
            rewards = rewards + self.after_termination * (batch["dones"] & ~batch["truncated"]).reshape(-1)
        return rewards

    def update(self, batch: Batch, progress: float) -> dict[str, float]:
        pending = self._pending
        self.standardiser.push(pending["raw"])
        self.carry = pending["open"]
        term = self.sorted_term_at(progress)
        if share_of(term) != share_of(self.sorted_term):  # the ramp moved: the demonstrations' reference with it
            self.sorted_term = term
            self.standardiser.reference = self.reference()
        if self.unit == "first_rollout" and self.fixed_unit is None:
            self.fixed_unit = total_std(batch["observations"])
        if self.unit == "running":  # the fixed units never read these statistics
            if self.state_stats is None:
                self.state_stats = RunningMeanStd(shape=batch["observations"].shape[1:])
            self.state_stats.update(batch["observations"])
        return {"gw_distance": float(np.mean(pending["gw"])), "gw_segments": float(len(pending["gw"])),
                "gw_imitator_unit": self.state_scale(batch),
                "gw_raw_reward_mean": float(pending["raw"].mean()),
                "gw_raw_reward_std": float(self.standardiser.recent.std()),
                "gw_sorted_share": share_of(self.sorted_term)}


def expert_trajectory(ctx: RunContext) -> tuple[np.ndarray, np.ndarray]:
    """The (noisy) states s_0..s_{T-1} of the one expert episode GWIL imitates, and its actions."""
    episode = ctx.demos.episodes[ctx.config["expert_episode"]]
    return episode.states[:-1], episode.actions


def reference_indices(n_episodes: int, cfg: dict) -> list[int]:
    """Which of `n_episodes` demonstrations the model is given to standardise by: the next
    `reference_episodes` after the imitated one, or, with `reference_choice: nearest`, every other
    one (the model keeps the nearest)."""
    first = cfg["expert_episode"] % n_episodes
    count = n_episodes - 1 if cfg.get("reference_choice", "next") == "nearest" else cfg.get("reference_episodes", 0)
    return [k for k in ((first + j) % n_episodes for j in range(1, 1 + count)) if k != first]


def reference_episodes(ctx: RunContext) -> list[tuple[np.ndarray, np.ndarray]]:
    """The demonstrations `reference_indices` picks (states, actions)."""
    episodes = ctx.demos.episodes
    return [(episodes[k].states[:-1], episodes[k].actions) for k in reference_indices(len(episodes), ctx.config)]


def reward_model(ctx: RunContext, gamma: float) -> GwilRewardModel:
    """The run's model; `gamma`: the discount of the learner that trains on its rewards."""
    return GwilRewardModel(*expert_trajectory(ctx), ctx.config, reference_episodes(ctx), gamma)


def train(ctx: RunContext) -> None:
    train_with_reward_model(ctx, reward_model(ctx, ctx.config["ppo"]["gamma"]))


def train_sac(ctx: RunContext) -> None:
    from algorithms.gwil_sac import train_gwil_sac
    train_gwil_sac(ctx, reward_model(ctx, ctx.config["sac"]["gamma"]))


GWIL_VARIANTS = [
    Algorithm("gwil", "GWIL: Gromov-Wasserstein coupling of each episode's state-action points with an "
              "expert trajectory, PPO learner",
              train, offline=False, config_file="gwil.yaml", settings=GwilSettings),
    Algorithm("gwil-sac", "GWIL with SB3 SAC as in the original (rewards set when an episode ends)",
              train_sac, False, "gwil.yaml", GwilSettings, kind="variant"),
]
