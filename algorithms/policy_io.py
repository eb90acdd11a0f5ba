"""A trained policy saved without pickle: its actor network's tensors (`policy.pt`, read back
with `torch.load(weights_only=True)`) and a small JSON (`policy.json`) saying how observations go
in and actions come out. Every method's deterministic policy is an MLP between an input
transform and an output map, so one format serves all of them:

- input: `vecnormalize` (SB3's VecNormalize: clip((s - mean) / sqrt(var + eps), -c, c), in
  float64 as SB3 computes it), `standardize` (BC's (s - mean) / std, float32) or `raw` (SAC);
- output: `clip` to the action bounds (PPO's Gaussian mean, BC) or `tanh_scale` (SAC's squashed
  mean, rescaled to the bounds).

The operations are SB3's own, in its order, so a reloaded policy acts bit for bit like the one
that was trained (tests/test_policy_io.py): `bench eval` reproduces a run's final result.
"""
from __future__ import annotations

import json
import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from algorithms.mlp import ACTIVATIONS, mlp

FORMAT = 1


@dataclass
class PolicySnapshot:
    net: nn.Sequential
    meta: dict[str, Any]  # format, dims, hidden, activation, input, output (+ eps, clip)
    arrays: dict[str, np.ndarray]  # obs statistics and action bounds

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Deterministic actions for a batch of raw observations (n, obs_dim) -> (n, act_dim)."""
        a = self.arrays
        if self.meta["input"] == "vecnormalize":
            x = torch.as_tensor(np.clip((obs - a["obs_mean"]) / np.sqrt(a["obs_var"] + self.meta["epsilon"]),
                                        -self.meta["clip_obs"], self.meta["clip_obs"])).float()
        elif self.meta["input"] == "standardize":
            x = ((torch.as_tensor(obs, dtype=torch.float32) - torch.as_tensor(a["obs_mean"]))
                 / torch.as_tensor(a["obs_std"]))
        else:
            x = torch.as_tensor(obs).float()
        with torch.no_grad():
            out = self.net(x)
        if self.meta["output"] == "tanh_scale":
            squashed = torch.tanh(out).numpy()
            return a["action_low"] + (0.5 * (squashed + 1.0) * (a["action_high"] - a["action_low"]))
        return np.clip(out.numpy(), a["action_low"], a["action_high"])

    def save(self, folder: Path) -> None:
        tensors = {f"net.{k}": v for k, v in self.net.state_dict().items()}
        tensors.update({k: torch.as_tensor(v) for k, v in self.arrays.items()})
        torch.save(tensors, folder / "policy.pt")
        (folder / "policy.json").write_text(json.dumps(self.meta, indent=1) + "\n")

    @classmethod
    def load(cls, folder: Path) -> "PolicySnapshot":
        meta = json.loads((folder / "policy.json").read_text())
        if meta.get("format") != FORMAT:
            raise ValueError(f"{folder / 'policy.json'}: policy format {meta.get('format')!r}, expected {FORMAT}")
        try:  # weights only: a file that needs pickle's general objects is refused, not run
            tensors = torch.load(folder / "policy.pt", weights_only=True)
        except (pickle.UnpicklingError, EOFError, RuntimeError) as e:
            raise ValueError(f"{folder / 'policy.pt'}: not a weights file this project wrote "
                             f"({type(e).__name__})") from None
        net = mlp(meta["obs_dim"], meta["hidden"], meta["act_dim"], ACTIVATIONS[meta["activation"]])
        net.load_state_dict({k[4:]: v for k, v in tensors.items() if k.startswith("net.")})
        arrays = {k: v.numpy() for k, v in tensors.items() if not k.startswith("net.")}
        return cls(net.eval(), meta, arrays)


def _sequential(linears: list[nn.Linear], activation: str) -> nn.Sequential:
    """The project's `mlp` with the given Linear layers' weights (hidden layers then the output)."""
    net = mlp(linears[0].in_features, [l.out_features for l in linears[:-1]], linears[-1].out_features,
              ACTIVATIONS[activation])
    for mine, theirs in zip([m for m in net if isinstance(m, nn.Linear)], linears):
        mine.load_state_dict(theirs.state_dict())
    return net


def _meta(net: nn.Sequential, activation: str, **extra) -> dict[str, Any]:
    linears = [m for m in net if isinstance(m, nn.Linear)]
    return {"format": FORMAT, "obs_dim": linears[0].in_features, "act_dim": linears[-1].out_features,
            "hidden": [l.out_features for l in linears[:-1]], "activation": activation, **extra}


def _activation_name(module_type: type) -> str:
    return next(name for name, cls in ACTIVATIONS.items() if cls is module_type)


def from_ppo(model, norm) -> PolicySnapshot:
    """SB3 PPO's actor (policy_net, then action_net: the Gaussian's mean) behind VecNormalize."""
    linears = [m for m in model.policy.mlp_extractor.policy_net if isinstance(m, nn.Linear)] + [model.policy.action_net]
    activation = _activation_name(model.policy.activation_fn)
    net = _sequential(linears, activation)
    space = model.action_space
    return PolicySnapshot(net, _meta(net, activation, input="vecnormalize", output="clip", epsilon=norm.epsilon,
                                     clip_obs=norm.clip_obs),
                          {"obs_mean": norm.obs_rms.mean.copy(), "obs_var": norm.obs_rms.var.copy(),
                           "action_low": space.low.copy(), "action_high": space.high.copy()})


def from_sac(model) -> PolicySnapshot:
    """SB3 SAC's actor (latent_pi, then mu), squashed by tanh and rescaled to the action bounds."""
    actor = model.actor
    hidden = [m for m in actor.latent_pi if isinstance(m, nn.Linear)]
    activation = _activation_name(type(next(m for m in actor.latent_pi if not isinstance(m, nn.Linear))))
    net = _sequential(hidden + [actor.mu], activation)
    space = model.action_space
    return PolicySnapshot(net, _meta(net, activation, input="raw", output="tanh_scale"),
                          {"action_low": space.low.copy(), "action_high": space.high.copy()})


def from_mlp(net: nn.Sequential, mean: torch.Tensor, std: torch.Tensor, low: np.ndarray,
             high: np.ndarray, activation: str = "relu") -> PolicySnapshot:
    """An `mlp` on standardised inputs, clipped to the bounds (BC)."""
    return PolicySnapshot(net, _meta(net, activation, input="standardize", output="clip"),
                          {"obs_mean": mean.numpy().copy(), "obs_std": std.numpy().copy(),
                           "action_low": np.asarray(low).copy(), "action_high": np.asarray(high).copy()})
