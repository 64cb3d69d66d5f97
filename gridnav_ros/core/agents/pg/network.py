# Copyright 2026 gridnav_ros developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The actor-critic network: an MLP body (shared, or one each), a policy head and a value head.

``forward(x)`` returns ``(policy_out, value)``: the logits ``(B, n)`` of a
softmax policy, or the mean ``(B, d)`` of a Gaussian one (whose log σ is a
learned vector, or the second half of the head with ``state_dependent_std``).
With ``hidden=[]`` the heads act on the input directly (a linear policy and
value, e.g. over one-hot states).  Separate bodies (``shared=False``, SB3's
``MlpPolicy`` layout) are one :class:`TwinMLP`.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from .distributions import LOG_STD_MAX, LOG_STD_MIN

SDE_EPS = 1e-6            # gSDE: added to the action variance (SB3's epsilon)

_ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU}


def mlp(n_in: int, hidden: list[int], activation: str) -> tuple[nn.Sequential, int]:
    """The body ``n_in → hidden...`` with ``activation`` after each layer, and its output width."""
    layers: list[nn.Module] = []
    width = n_in
    for h in hidden:
        layers += [nn.Linear(width, int(h)), _ACTIVATIONS[activation]()]
        width = int(h)
    return nn.Sequential(*layers), width


class TwinMLP(nn.Module):
    """Two MLPs of the same shape -- the actor's body and the critic's -- evaluated together.

    Layer ``i`` holds both networks' weights as one ``(2, n_in, n_out)`` tensor and is one
    batched matrix product (``baddbmm``), so the pair costs the operator calls of one
    network.  Output ``(2, B, width)``: ``[0]`` the actor's features, ``[1]`` the critic's.
    The two never mix: this is exactly two separate networks, in half the calls.
    """

    def __init__(self, n_in: int, hidden: list[int], activation: str) -> None:
        super().__init__()
        widths = [int(n_in)] + [int(h) for h in hidden]
        self.weights = nn.ParameterList(nn.Parameter(torch.empty(2, a, b)) for a, b in zip(widths, widths[1:]))
        self.biases = nn.ParameterList(nn.Parameter(torch.zeros(2, 1, b)) for b in widths[1:])
        self.act = torch.tanh if activation == "tanh" else torch.relu
        self.width = widths[-1]
        for w in self.weights:          # nn.Linear's default initialisation, per network
            bound = 1.0 / math.sqrt(w.shape[1])
            nn.init.uniform_(w, -bound, bound)
        for b, w in zip(self.biases, self.weights):
            bound = 1.0 / math.sqrt(w.shape[1])
            nn.init.uniform_(b, -bound, bound)

    def orthogonal_(self, gain: float) -> None:
        with torch.no_grad():
            for w, b in zip(self.weights, self.biases):
                for k in range(2):
                    nn.init.orthogonal_(w[k].T, gain)       # as nn.Linear's (out, in) weight
                b.zero_()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = x.unsqueeze(0).expand(2, *x.shape)
        for w, b in zip(self.weights, self.biases):
            h = self.act(torch.baddbmm(b, h, w))
        return h


class ActorCriticNet(nn.Module):
    """Policy and value of observations ``x`` (B, n_in)."""

    def __init__(self, n_in: int, n_out: int, *, continuous: bool, hidden: list[int], activation: str = "tanh",
                 shared: bool = False, state_dependent_std: bool = False, log_std_init: float = 0.0,
                 ortho_init: bool = True, sde: bool = False) -> None:
        super().__init__()
        self.continuous = bool(continuous)
        self.state_dependent_std = bool(continuous and state_dependent_std)
        self.n_out = int(n_out)
        self._activation = activation
        self.shared = bool(shared) or not hidden
        if self.shared:
            self.body, width = mlp(n_in, hidden, activation)
        else:
            self.body = TwinMLP(n_in, hidden, activation)
            width = self.body.width
        self.pi = nn.Linear(width, 2 * n_out if self.state_dependent_std else n_out)
        self.vf = nn.Linear(width, 1)
        # gSDE: one log σ per (feature, action) pair, the scale of the noise matrix's entries
        self.sde = bool(continuous and sde and not self.state_dependent_std)
        self.log_std = nn.Parameter(torch.full((width, n_out) if self.sde else (n_out,), float(log_std_init))) \
            if continuous and not self.state_dependent_std else None
        if ortho_init:
            self._orthogonal()
        if self.state_dependent_std:
            with torch.no_grad():
                self.pi.bias[n_out:] = float(log_std_init)

    def _orthogonal(self) -> None:
        if self.shared:
            for m in self.body:
                if isinstance(m, nn.Linear):
                    nn.init.orthogonal_(m.weight, math.sqrt(2.0))
                    nn.init.zeros_(m.bias)
        else:
            self.body.orthogonal_(math.sqrt(2.0))
        for head, gain in ((self.pi, 0.01), (self.vf, 1.0)):
            nn.init.orthogonal_(head.weight, gain)
            nn.init.zeros_(head.bias)

    def _features(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        if self.shared:
            h = self.body(x)
            return h, h
        h = self.body(x)
        return h[0], h[1]

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        hp, hv = self._features(x)
        return self.pi(hp), self.vf(hv).squeeze(-1)

    def forward_features(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """:meth:`forward`'s ``(policy_out, value)`` and the policy's last hidden features (gSDE's)."""
        hp, hv = self._features(x)
        return self.pi(hp), self.vf(hv).squeeze(-1), hp

    def policy(self, x: torch.Tensor) -> torch.Tensor:
        """The policy head's output alone."""
        return self.pi(self._features(x)[0])

    def value(self, x: torch.Tensor) -> torch.Tensor:
        return self.vf(self._features(x)[1]).squeeze(-1)

    def numpy_policy(self, features: bool = False):
        """A numpy function ``x (B, n_in) float32 → policy head output`` (with ``features``: ``(the policy's
        last hidden features, that output)``), reading the live weights.

        Acting needs one small forward pass per step, where numpy's calls cost a fraction of
        torch's.  The arrays are views of the parameters (taken once: call this after anything
        that replaces the parameter tensors, such as :class:`~.optim.FlatOptimizer`), so the
        function always sees the current weights.
        """
        act = np.tanh if self._activation == "tanh" else (lambda h: np.maximum(h, 0.0))
        if self.shared:
            layers = [(m.weight.detach().numpy().T, m.bias.detach().numpy())
                      for m in self.body if isinstance(m, nn.Linear)]
        else:
            layers = [(w.detach().numpy()[0], b.detach().numpy()[0])
                      for w, b in zip(self.body.weights, self.body.biases)]
        head_w, head_b = self.pi.weight.detach().numpy().T, self.pi.bias.detach().numpy()

        def forward(x: np.ndarray):
            h = x
            for w, b in layers:
                h = act(h @ w + b)
            out = h @ head_w + head_b
            return (h, out) if features else out

        return forward

    def numpy_log_std(self) -> np.ndarray | None:
        """A view of the state-independent log σ (gSDE: of its noise matrix's entries; None if σ depends on
        the state).
        """
        return None if self.log_std is None else self.log_std.detach().numpy()

    def gaussian(self, out: torch.Tensor, features: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """``(mean, log σ)`` of a Gaussian policy's head output (gSDE: and of the policy's ``features``).

        gSDE's action is ``μ + h W`` with ``W[j, i] ~ N(0, σ[j, i]²)``, so given the features ``h`` (held
        constant: SB3's ``learn_features=False``) it is Gaussian with variance ``Σ_j h_j² σ[j, i]²``
        (plus 1e-6, as SB3).
        """
        if self.sde:
            std2 = torch.exp(2.0 * self.log_std.clamp(LOG_STD_MIN, LOG_STD_MAX))
            variance = (features.detach() ** 2) @ std2 + SDE_EPS
            return out, 0.5 * torch.log(variance)
        if self.state_dependent_std:
            mean, log_std = out[..., :self.n_out], out[..., self.n_out:]
            return mean, log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)
        return out, self.log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)
