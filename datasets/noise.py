"""Noise operators on demonstration states (paper §3): s~ = A s + B, and beyond-paper variants.

An operator is drawn once from (env, noise, seed) and then fixed: applying it twice gives the same
result, and it can be applied to any set of episodes (the noisy expert data, or random-policy
rollouts for TPIL's anchor buffer). Operators act on whole episodes of states s_0..s_T, so that
observations and next observations are transformed by the same operator and still line up
(next_obs[t] == obs[t+1]). Inputs are never mutated; actions are never touched.
"""
from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

import numpy as np

from datasets.errors import UserError, unknown

Episodes = Sequence[np.ndarray]  # each (T+1, n): the states of one episode


class NoiseOperator(Protocol):
    def __call__(self, episodes: Episodes) -> list[np.ndarray]: ...


@dataclass(frozen=True)
class Identity:
    def __call__(self, episodes: Episodes) -> list[np.ndarray]:
        return [np.array(ep, copy=True) for ep in episodes]


@dataclass(frozen=True, eq=False)
class Linear:
    """s~ = A s + B with one A and one B for every state (the strict LTI noise)."""

    A: np.ndarray
    B: np.ndarray

    def __call__(self, episodes: Episodes) -> list[np.ndarray]:
        return [ep @ self.A.T + self.B for ep in episodes]


@dataclass(frozen=True)
class PerSampleGaussian:
    """A = I, B ~ N(mu, sigma^2) drawn afresh for every state (the paper's Gaussian noise).

    The draws come from the operator's own seed, so applying it is still a pure function.
    """

    mu: float
    sigma: float
    seed: int

    def __call__(self, episodes: Episodes) -> list[np.ndarray]:
        rng = np.random.default_rng(self.seed)
        return [ep + rng.normal(self.mu, self.sigma, size=ep.shape) for ep in episodes]


@dataclass(frozen=True)
class Combined:
    """Episodes split uniformly at random into len(parts) near-equal groups, one operator each."""

    parts: tuple[NoiseOperator, ...]
    seed: int

    def assignment(self, n_episodes: int) -> np.ndarray:
        """Which part each episode goes to: a random permutation cut into equal groups."""
        order = np.random.default_rng(self.seed).permutation(n_episodes)
        part = np.empty(n_episodes, dtype=np.int64)
        for k, idx in enumerate(np.array_split(order, len(self.parts))):
            part[idx] = k
        return part

    def __call__(self, episodes: Episodes) -> list[np.ndarray]:
        part = self.assignment(len(episodes))
        out: list[np.ndarray | None] = [None] * len(episodes)
        for k, op in enumerate(self.parts):
            idx = np.flatnonzero(part == k)
            for i, noisy in zip(idx, op([episodes[i] for i in idx])):
                out[i] = noisy
        return out  # type: ignore[return-value]


@dataclass(frozen=True, eq=False)
class TimeVarying:
    """A drifts linearly over each episode from A_start (t = 0) to A_end (t = T)."""

    A_start: np.ndarray
    A_end: np.ndarray

    def __call__(self, episodes: Episodes) -> list[np.ndarray]:
        out = []
        for ep in episodes:
            w = np.linspace(0.0, 1.0, len(ep))[:, None]
            out.append((1 - w) * (ep @ self.A_start.T) + w * (ep @ self.A_end.T))
        return out


@dataclass(frozen=True, eq=False)
class Nonlinear:
    """s~ = tanh(A s + B): a squashing sensor, invertible but not linear."""

    A: np.ndarray
    B: np.ndarray

    def __call__(self, episodes: Episodes) -> list[np.ndarray]:
        return [np.tanh(ep @ self.A.T + self.B) for ep in episodes]


@dataclass(frozen=True)
class Dropout:
    """Each state dimension is zeroed independently with probability `rate` in every state."""

    rate: float
    seed: int

    def __call__(self, episodes: Episodes) -> list[np.ndarray]:
        rng = np.random.default_rng(self.seed)
        return [np.where(rng.random(ep.shape) < self.rate, 0.0, ep) for ep in episodes]


# --- drawing the random matrices -----------------------------------------------------------------

def random_permutation_matrix(n: int, rng: np.random.Generator) -> np.ndarray:
    """A uniformly drawn permutation matrix other than the identity (n >= 2)."""
    while True:
        perm = rng.permutation(n)
        if not np.array_equal(perm, np.arange(n)):
            return np.eye(n)[perm]


def random_doubly_stochastic(n: int, rng: np.random.Generator) -> np.ndarray:
    """A Dirichlet-weighted mix of n random permutations (Birkhoff): rows and columns sum to 1.

    With n >= 2 distinct permutations and strictly positive weights it is never a permutation.
    """
    while True:
        weights = rng.dirichlet(np.ones(n))
        mats = [np.eye(n)[rng.permutation(n)] for _ in range(n)]
        A = sum(w * m for w, m in zip(weights, mats))
        if A.max() < 1.0 - 1e-9:
            return A


# --- the registry --------------------------------------------------------------------------------

Drawer = Callable[[int, np.random.Generator, dict], NoiseOperator]


@dataclass(frozen=True)
class NoiseType:
    name: str
    description: str
    draw: Drawer
    defaults: dict = field(default_factory=dict)
    in_paper: bool = True


def _seed(rng: np.random.Generator) -> int:
    return int(rng.integers(2**32))


def _gaussian(n, rng, p):
    return PerSampleGaussian(float(p["mu"]), float(p["sigma"]), _seed(rng))


def _gaussian_fixed(n, rng, p):
    return Linear(np.eye(n), rng.normal(float(p["mu"]), float(p["sigma"]), size=n))


COMBINED_PARTS = ("shuffle", "doubly-stochastic", "normal", "gaussian")


def _combined(n, rng, p):
    """Every part drawn, then those whose flag is 0 left out (`combined:gaussian=0`: the mix
    without its Gaussian part, a control for which part an imitator learns from)."""
    parts = tuple(NOISES[name].draw(n, rng, dict(NOISES[name].defaults)) for name in COMBINED_PARTS)
    return Combined(tuple(op for name, op in zip(COMBINED_PARTS, parts) if p[name]), _seed(rng))


NOISES: dict[str, NoiseType] = {t.name: t for t in [
    NoiseType("none", "clean demonstrations (A = I, B = 0)", lambda n, rng, p: Identity()),
    NoiseType("recorded", "the demonstrations as recorded, already noisy (a user's own data): no operator "
              "applied, and scores normalised by the dataset's own expert return", lambda n, rng, p: Identity(),
              in_paper=False),
    NoiseType("shuffle", "A a random permutation matrix (not the identity), B = 0",
              lambda n, rng, p: Linear(random_permutation_matrix(n, rng), np.zeros(n))),
    NoiseType("doubly-stochastic", "A non-negative, rows and columns sum to 1, not a permutation; B = 0",
              lambda n, rng, p: Linear(random_doubly_stochastic(n, rng), np.zeros(n))),
    NoiseType("normal", "A with i.i.d. N(0, 1) entries, B = 0",
              lambda n, rng, p: Linear(rng.normal(size=(n, n)), np.zeros(n))),
    NoiseType("gaussian", "A = I, B ~ N(mu, sigma^2) per element, drawn per state (mu=0, sigma=0.1)",
              _gaussian, {"mu": 0.0, "sigma": 0.1}),
    NoiseType("combined", "episodes split in four: shuffle, doubly-stochastic, normal, gaussian "
              "(a part's flag 0 leaves it out, e.g. combined:gaussian=0)",
              _combined, dict.fromkeys(COMBINED_PARTS, 1.0)),
    NoiseType("gaussian-fixed", "A = I, one offset B ~ N(mu, sigma^2) for the whole dataset",
              _gaussian_fixed, {"mu": 0.0, "sigma": 0.1}, in_paper=False),
    NoiseType("time-varying", "A drifts over each episode between two doubly-stochastic matrices",
              lambda n, rng, p: TimeVarying(random_doubly_stochastic(n, rng),
                                            random_doubly_stochastic(n, rng)), in_paper=False),
    NoiseType("nonlinear", "tanh(A s + B), A ~ N(0, 1/n), B ~ N(0, 0.1^2)",
              lambda n, rng, p: Nonlinear(rng.normal(size=(n, n)) / np.sqrt(n),
                                          rng.normal(0.0, 0.1, size=n)), in_paper=False),
    NoiseType("dropout", "sensor dropout: each dimension zeroed with probability rate (0.1) per state",
              lambda n, rng, p: Dropout(float(p["rate"]), _seed(rng)), {"rate": 0.1}, in_paper=False),
]}
PAPER_NOISES = ("none", "shuffle", "doubly-stochastic", "normal", "gaussian", "combined")


def parse_noise(text: str) -> tuple[str, dict[str, float]]:
    """'gaussian:sigma=0.5,mu=0' -> ('gaussian', {'mu': 0.0, 'sigma': 0.5}), defaults filled in."""
    name, _, rest = text.partition(":")
    if name not in NOISES:
        raise unknown("noise", name, NOISES)
    params = dict(NOISES[name].defaults)
    for item in filter(None, rest.split(",")):
        key, eq, value = item.partition("=")
        if not eq or key not in NOISES[name].defaults:
            raise UserError(f"bad parameter {item!r} for noise {name!r}; valid parameters: "
                            f"{', '.join(NOISES[name].defaults) or 'none'} (as key=value)")
        try:
            params[key] = float(value)
        except ValueError:
            raise UserError(f"noise parameter {key!r} must be a number, got {value!r}") from None
        if not math.isfinite(params[key]):
            raise UserError(f"noise parameter {key!r} must be a finite number, got {value!r}")
    if params.get("sigma", 0.0) < 0:
        raise UserError(f"noise {text!r}: sigma must be >= 0, got {params['sigma']:g}")
    if not 0.0 <= params.get("rate", 0.0) <= 1.0:
        raise UserError(f"noise {text!r}: rate must be in [0, 1], got {params['rate']:g}")
    if name == "combined" and (any(v not in (0.0, 1.0) for v in params.values()) or not any(params.values())):
        raise UserError(f"noise {text!r}: each part's flag must be 0 (left out) or 1, and one part at least kept")
    return name, params


def split_noises(text: str) -> list[str]:
    """'gaussian:sigma=0.5,mu=0,shuffle' -> ['gaussian:sigma=0.5,mu=0', 'shuffle']: a comma separates
    noises and a noise's parameters alike, so a piece `key=value` belongs to the noise before it."""
    out: list[str] = []
    for piece in text.split(","):
        if "=" in piece and ":" not in piece and out:
            out[-1] += "," + piece
        else:
            out.append(piece)
    return out


def canonical_noise(text: str) -> str:
    """One spelling per noise setting: parameters only where they differ from the defaults."""
    name, params = parse_noise(text)
    changed = {k: v for k, v in params.items() if v != NOISES[name].defaults[k]}
    return name + (":" + ",".join(f"{k}={v:g}" for k, v in sorted(changed.items())) if changed else "")


def stable_hash(text: str) -> int:
    return zlib.crc32(text.encode())


def draw_noise(noise: str, env: str, dim: int, seed: int) -> NoiseOperator:
    """The operator for one (env, noise, seed): fixed for that triple, different across seeds."""
    name, params = parse_noise(noise)
    rng = np.random.default_rng([seed, stable_hash(env), stable_hash(canonical_noise(noise))])
    return NOISES[name].draw(dim, rng, params)
