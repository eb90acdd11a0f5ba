"""PPO's clipped loss and its gradients for SB3's MLP actor-critic, by hand: autograd's numbers
without autograd.

Why (issue 14): after FastPPO's trimming, PPO's update (320 minibatch steps of 64 rows per 2,048-step
rollout) was still half of a GAIL run, and most of each step was not arithmetic but the overhead
of tiny tensors: recording the autograd graph in the forward pass, then the engine walking ~40
nodes back. Doing the backward here, as plain tensor operations under `no_grad`, makes the update
1.4-1.5x cheaper (docs/tuning.md, session 24).

Bit for bit: each gradient is computed with the operation and the operand order autograd's own
derivative formulas use (PyTorch's `derivatives.yaml`: `addmm` through `mm_mat2_backward`'s
column-major branch, `tanh_backward`, `mse_loss_backward`, `minimum`'s tie rule, `clamp`'s mask,
`pow`'s `grad * (2 * x)`, `div`'s `-grad * ((a / b) / b)`, broadcast sums as `sum_to`'s `sum(0)`),
and where one tensor feeds several consumers (the actions' std feeds the log-probability twice and
the entropy once) the gradients are summed in the order autograd's engine adds them.
tests/test_ppo_backward.py checks one minibatch's gradients against autograd's, and
tests/test_fast_sb3.py the parameters after whole updates and runs against SB3's own code, with
`torch.equal`: a result made with either is the same result.

Supported: SB3's MlpPolicy with a diagonal Gaussian (state-independent log std), separate policy
and value MLPs of Linear layers with Tanh or ReLU between them, no value clipping; `applies` says
whether a policy is of that form (FastPPO falls back to autograd otherwise).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from stable_baselines3.common.policies import ActorCriticPolicy
from torch import nn

aten = torch.ops.aten
LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))  # torch.distributions.Normal's constant
ENTROPY_OFFSET = 0.5 + 0.5 * math.log(2 * math.pi)  # Normal.entropy() = ENTROPY_OFFSET + log(std)
ACTIVATION_TYPES = (nn.Tanh, nn.ReLU)  # the activations `_forward` and `_mlp_backward` know


@dataclass
class MinibatchLoss:
    """The loss terms SB3 logs, and the gradient of the loss for every parameter of the policy."""

    policy_loss: torch.Tensor
    value_loss: torch.Tensor
    entropy_loss: torch.Tensor
    log_prob: torch.Tensor
    ratio: torch.Tensor
    grads: dict[nn.Parameter, torch.Tensor]
    ent_coef: float
    vf_coef: float

    def loss(self) -> torch.Tensor:
        """PPO's loss, SB3's sum in SB3's order; computed on demand (SB3 logs the last minibatch's only)."""
        with torch.no_grad():
            return self.policy_loss + self.ent_coef * self.entropy_loss + self.vf_coef * self.value_loss


def _mlp_layers_apply(net: nn.Sequential) -> bool:
    layers = list(net)
    return (len(layers) % 2 == 0 and all(isinstance(layer, nn.Linear) and layer.bias is not None
                                         for layer in layers[0::2])
            and all(type(layer) in ACTIVATION_TYPES for layer in layers[1::2]))


def applies(policy: ActorCriticPolicy) -> bool:
    """Whether `policy`'s networks are the form this module differentiates (a 2-D Linear + Tanh/ReLU
    stack for each of the actor and the critic, linear heads with biases)."""
    extractor = policy.mlp_extractor
    return (_mlp_layers_apply(extractor.policy_net) and _mlp_layers_apply(extractor.value_net)
            and policy.action_net.bias is not None and policy.value_net.bias is not None
            and len(list(extractor.parameters())) == len(list(extractor.policy_net.parameters()))
            + len(list(extractor.value_net.parameters())))


Layer = tuple[nn.Parameter, nn.Parameter, bool]  # weight, bias, followed by tanh (else ReLU)
Head = tuple[nn.Parameter, nn.Parameter]  # weight, bias of the linear output layer


def _layers(net: nn.Sequential) -> list[Layer]:
    modules = list(net)
    return [(linear.weight, linear.bias, isinstance(activation, nn.Tanh))
            for linear, activation in zip(modules[0::2], modules[1::2])]


def _forward(layers: list[Layer], x: torch.Tensor) -> list[torch.Tensor]:
    """The inputs of every Linear layer and the net's output: [x, h1, ..., h_last]."""
    outputs = [x]
    for weight, bias, tanh in layers:
        x = torch.addmm(bias, x, weight.t())  # F.linear on a 2-D input
        x = torch.tanh(x) if tanh else torch.relu(x)
        outputs.append(x)
    return outputs


def _linear_backward(grads: dict, weight: nn.Parameter, bias: nn.Parameter, grad_out: torch.Tensor,
                     x: torch.Tensor, need_input: bool) -> torch.Tensor | None:
    """addmm(b, x, W.t())'s backward: W's gradient as mm_mat2_backward gives it for the column-major
    W.t() (then transposed back), the bias's as sum_to's reduction, x's as mm_mat1_backward."""
    grads[weight] = grad_out.t().mm(x)
    grads[bias] = grad_out.sum(0)
    return grad_out.mm(weight) if need_input else None


def _mlp_backward(grads: dict, layers: list[Layer], head: Head, activations: list[torch.Tensor],
                  grad_head: torch.Tensor) -> None:
    grad = _linear_backward(grads, *head, grad_head, activations[-1], need_input=True)
    for index in range(len(layers) - 1, -1, -1):
        weight, bias, tanh = layers[index]
        output = activations[index + 1]
        grad = aten.tanh_backward(grad, output) if tanh else aten.threshold_backward(grad, output, 0)
        grad = _linear_backward(grads, weight, bias, grad, activations[index], need_input=index > 0)


class PPOLoss:
    """SB3 PPO.train's loss on a minibatch (advantages already normalised) and its gradients, for one
    policy and one update's clip range and coefficients (built once per update: the layers are
    looked up once, not per minibatch)."""

    def __init__(self, policy: ActorCriticPolicy, clip_range: float, ent_coef: float, vf_coef: float):
        self.policy_layers = _layers(policy.mlp_extractor.policy_net)
        self.value_layers = _layers(policy.mlp_extractor.value_net)
        self.action_head: Head = (policy.action_net.weight, policy.action_net.bias)
        self.value_head: Head = (policy.value_net.weight, policy.value_net.bias)
        self.log_std = policy.log_std
        self.clip_range, self.ent_coef, self.vf_coef = clip_range, ent_coef, vf_coef
        self.one = torch.ones((), dtype=policy.log_std.dtype)
        self.grad_value_loss = self.one * vf_coef
        self.grad_min: dict[int, tuple[torch.Tensor, torch.Tensor]] = {}  # per minibatch size

    def _grad_min(self, n: int) -> tuple[torch.Tensor, torch.Tensor]:
        """The gradient reaching min(loss_1, loss_2) (NegBackward, MeanBackward) and its half (ties)."""
        if n not in self.grad_min:
            grad = (-self.one).expand(n) / n
            self.grad_min[n] = grad, grad / 2
        return self.grad_min[n]

    @torch.no_grad()
    def __call__(self, obs: torch.Tensor, actions: torch.Tensor, old_log_prob: torch.Tensor,
                 advantages: torch.Tensor, returns: torch.Tensor) -> MinibatchLoss:
        clip_range, ent_coef, one = self.clip_range, self.ent_coef, self.one
        features = obs.float().flatten(1)
        pi = _forward(self.policy_layers, features)
        vf = _forward(self.value_layers, features)
        (action_weight, action_bias), (value_weight, value_bias) = self.action_head, self.value_head
        mean_actions = torch.addmm(action_bias, pi[-1], action_weight.t())
        std_unit = self.log_std.exp()
        action_std = torch.ones_like(mean_actions) * std_unit
        values = torch.addmm(value_bias, vf[-1], value_weight.t()).flatten()

        diff = actions - mean_actions
        neg_squared = -(diff**2)
        var2 = 2 * action_std**2
        scaled = neg_squared / var2  # feeds the log-probability and the divisor's gradient
        log_action_std = action_std.log()  # feeds the log-probability and the entropy
        log_prob = (scaled - log_action_std - LOG_SQRT_2PI).sum(dim=1)
        entropy = (ENTROPY_OFFSET + log_action_std).sum(dim=1)
        ratio = torch.exp(log_prob - old_log_prob)
        loss_1 = advantages * ratio
        loss_2 = advantages * torch.clamp(ratio, 1 - clip_range, 1 + clip_range)
        policy_loss = -torch.min(loss_1, loss_2).mean()
        value_loss = torch.nn.functional.mse_loss(returns, values)
        entropy_loss = -torch.mean(entropy)

        n, act_dim = actions.shape
        grad_min, grad_min_half = self._grad_min(n)
        halved = torch.where(loss_1 == loss_2, grad_min_half, grad_min)  # minimum's rule for ties
        inside = (ratio >= 1 - clip_range).logical_and_(ratio <= 1 + clip_range)  # clamp's mask
        grad_ratio = (halved.masked_fill(loss_1 > loss_2, 0) * advantages
                      + torch.where(inside, halved.masked_fill(loss_1 < loss_2, 0) * advantages, 0))
        grad_log_prob = (grad_ratio * ratio).unsqueeze(1).expand(n, act_dim)
        grad_var2 = -grad_log_prob * (scaled / var2)  # DivBackward, for the divisor
        grad_diff = (-(grad_log_prob / var2)) * (2.0 * diff)  # DivBackward, NegBackward, PowBackward
        grad_std = (grad_var2 * 2) * (2.0 * action_std)  # var2 = 2 * std**2
        grad_std_log = (-grad_log_prob).div(action_std)
        if ent_coef != 0:  # else the entropy's term is -0.0 everywhere, which leaves every sum as it is
            grad_entropy = ((one * ent_coef).neg().expand(n) / n).unsqueeze(1).expand(n, act_dim)
            grad_std_log = grad_entropy.div(action_std) + grad_std_log
        grad_std = grad_std_log + grad_std  # the order autograd's engine adds the three

        grads: dict[nn.Parameter, torch.Tensor] = {self.log_std: grad_std.sum(0) * std_unit}
        _mlp_backward(grads, self.policy_layers, self.action_head, pi, -grad_diff)
        grad_values = aten.mse_loss_backward(self.grad_value_loss, values, returns, 1)
        _mlp_backward(grads, self.value_layers, self.value_head, vf, grad_values.unsqueeze(1))
        return MinibatchLoss(policy_loss, value_loss, entropy_loss, log_prob, ratio, grads, ent_coef, self.vf_coef)
