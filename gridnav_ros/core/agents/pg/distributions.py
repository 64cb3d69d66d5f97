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

"""The policies' action distributions in closed form: softmax (discrete) and Gaussian (continuous).

Log-probabilities and entropies are written out rather than taken from
``torch.distributions`` (whose argument checks and object construction
cost more than the arithmetic on these small batches).  Sampling happens in
numpy from the agent's seeded generator, so a run's actions follow its seed.

* softmax: ``log π(a|s) = z_a − logsumexp(z)``, ``H = −Σ π log π``;
* Gaussian (diagonal): ``log π(u|s) = Σ_i −½((u_i − μ_i)/σ_i)² − log σ_i − ½ log 2π``,
  ``H = Σ_i ½ + ½ log 2π + log σ_i``;
* tanh-squashed Gaussian (``a = tanh u``): ``log π(a|s) = log π(u|s) − Σ_i log(1 − tanh² u_i)``,
  with ``log(1 − tanh² u) = 2 (log 2 − u − softplus(−2u))`` (stable for large |u|).  Its
  entropy has no closed form; the Gaussian's is used for the bonus (as SB3 does).
"""

from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F

LOG_2PI = math.log(2.0 * math.pi)
LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0       # state-dependent log σ is clamped to this range


def categorical_log_prob(logits: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
    """``log π(a|s)`` of integer ``actions`` (B,) under ``logits`` (B, n)."""
    return logits.log_softmax(-1).gather(-1, actions.long().unsqueeze(-1)).squeeze(-1)


def categorical_entropy(logits: torch.Tensor) -> torch.Tensor:
    """Entropy (B,) of the softmax of ``logits`` (B, n), in nats."""
    logp = logits.log_softmax(-1)
    return -(logp.exp() * logp).sum(-1)


def gaussian_log_prob(mean: torch.Tensor, log_std: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
    """``log N(u; μ, σ²)`` summed over the action dimensions (B,)."""
    z = (u - mean) * torch.exp(-log_std)
    return (-0.5 * z * z - log_std - 0.5 * LOG_2PI).sum(-1)


def gaussian_entropy(log_std: torch.Tensor, batch_shape: torch.Size) -> torch.Tensor:
    """Entropy (B,) of a diagonal Gaussian with ``log_std`` ((d,) or (B, d))."""
    h = (0.5 + 0.5 * LOG_2PI + log_std).sum(-1)
    return h.expand(batch_shape) if h.dim() == 0 else h


def tanh_log_det(u: torch.Tensor) -> torch.Tensor:
    """``Σ_i log(1 − tanh² u_i)`` (B,): the log-Jacobian of ``a = tanh(u)``."""
    return (2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))).sum(-1)


def sample_categorical(logits: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One action per row of ``logits`` (B, n), drawn from its softmax (Gumbel-max)."""
    g = -np.log(-np.log(rng.random(logits.shape)))
    return np.argmax(logits + g, axis=-1)


def sample_gaussian(mean: np.ndarray, std: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``μ + σ ε`` with ε standard normal, of ``mean``'s shape."""
    return mean + std * rng.standard_normal(mean.shape)
