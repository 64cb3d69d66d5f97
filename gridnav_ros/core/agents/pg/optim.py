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

"""Adam and RMSprop over one flat parameter buffer: a gradient step in a handful of tensor operations.

:class:`FlatOptimizer` moves every parameter of a module into one contiguous
tensor (the parameters become views of it) and points every ``.grad`` at a view
of one gradient tensor, which autograd then accumulates into.  Zeroing the
gradients, clipping their global norm and the update itself are then each one
or a few operations on the whole buffer, instead of one per parameter plus
``torch.optim``'s bookkeeping -- on the small networks of these agents that
bookkeeping costs more than the arithmetic.  The update rules are torch's own:

* Adam (``torch.optim.Adam``, no AMSGrad, no weight decay):
  ``m ← β₁m + (1−β₁)g``, ``v ← β₂v + (1−β₂)g²``,
  ``θ ← θ − (lr / (1−β₁ᵗ)) · m / (√v / √(1−β₂ᵗ) + ε)``;
* RMSprop (``torch.optim.RMSprop``, not centred, no momentum):
  ``v ← αv + (1−α)g²``, ``θ ← θ − lr · g / (√v + ε)``;
* clipping as ``torch.nn.utils.clip_grad_norm_``: ``g ← g · min(1, c / (‖g‖₂ + 10⁻⁶))``.

``test/test_pg.py`` checks the parameters against torch's optimizers step for step.
"""

from __future__ import annotations

import math

import torch
from torch import nn


def flatten_parameters(module: nn.Module, grad: bool = True) -> tuple[torch.Tensor, torch.Tensor | None]:
    """Move the trainable parameters of ``module`` into one flat tensor (they become views of it) and, with
    ``grad``, point their ``.grad`` at views of one flat gradient tensor; returns both (the soft targets of
    :mod:`.offpolicy` are flat too: a target update is one operation).
    """
    params = [p for p in module.parameters() if p.requires_grad]
    n = sum(p.numel() for p in params)
    flat = torch.zeros(n)
    flat_grad = torch.zeros(n) if grad else None
    offset = 0
    for p in params:
        k = p.numel()
        flat[offset:offset + k].copy_(p.detach().reshape(-1))
        p.data = flat[offset:offset + k].view_as(p)
        if flat_grad is not None:
            p.grad = flat_grad[offset:offset + k].view_as(p)
        offset += k
    return flat, flat_grad


class FlatOptimizer:
    """Adam or RMSprop over all parameters of ``module`` (see the module docstring)."""

    def __init__(self, module: nn.Module, kind: str = "adam", lr: float = 3e-4, eps: float = 1e-5,
                 betas: tuple[float, float] = (0.9, 0.999), alpha: float = 0.99) -> None:
        if kind not in ("adam", "rmsprop"):
            raise ValueError(f"unknown optimizer {kind!r}")
        self.kind = kind
        self.lr = float(lr)
        self.eps = float(eps)
        self.betas = (float(betas[0]), float(betas[1]))
        self.alpha = float(alpha)
        self.flat, self.grad = flatten_parameters(module)
        n = self.flat.numel()
        self.exp_avg = torch.zeros(n)           # Adam's m
        self.exp_avg_sq = torch.zeros(n)        # Adam's v, RMSprop's square average
        self.t = 0

    def zero_grad(self) -> None:
        self.grad.zero_()

    def clip_grad_norm(self, max_norm: float) -> torch.Tensor:
        """Scale the gradient to a global norm of at most ``max_norm``; returns the norm before."""
        norm = torch.linalg.vector_norm(self.grad)
        self.grad.mul_(torch.clamp(max_norm / (norm + 1e-6), max=1.0))
        return norm

    def step(self) -> None:
        g = self.grad
        self.t += 1
        if self.kind == "rmsprop":
            self.exp_avg_sq.mul_(self.alpha).addcmul_(g, g, value=1.0 - self.alpha)
            self.flat.addcdiv_(g, self.exp_avg_sq.sqrt().add_(self.eps), value=-self.lr)
            return
        b1, b2 = self.betas
        self.exp_avg.mul_(b1).add_(g, alpha=1.0 - b1)
        self.exp_avg_sq.mul_(b2).addcmul_(g, g, value=1.0 - b2)
        denom = (self.exp_avg_sq.sqrt() / math.sqrt(1.0 - b2 ** self.t)).add_(self.eps)
        self.flat.addcdiv_(self.exp_avg, denom, value=-self.lr / (1.0 - b1 ** self.t))

    def state_dict(self) -> dict:
        return {"kind": self.kind, "t": self.t, "exp_avg": self.exp_avg.clone(), "exp_avg_sq": self.exp_avg_sq.clone()}

    def load_state_dict(self, state: dict) -> None:
        if state.get("kind") != self.kind or tuple(state["exp_avg"].shape) != tuple(self.exp_avg.shape):
            raise ValueError(f"optimizer state of a {state.get('kind')} over {tuple(state['exp_avg'].shape)} "
                             f"parameters, not {self.kind} over {tuple(self.exp_avg.shape)}")
        self.t = int(state["t"])
        self.exp_avg.copy_(state["exp_avg"])
        self.exp_avg_sq.copy_(state["exp_avg_sq"])
