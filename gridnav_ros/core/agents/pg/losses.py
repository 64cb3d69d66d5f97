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

"""The policy and value losses, as pure functions of tensors (what :class:`~.agent.PolicyAgent` minimises).

* :func:`clipped_surrogate` -- PPO's ``−E[min(ρ A, clip(ρ, 1 − ε, 1 + ε) A)]`` with ``ρ = π/π_old``;
* :func:`vanilla_policy_loss` -- ``−E[log π(a|s) A]`` (REINFORCE, actor-critic, A2C);
* :func:`value_loss` -- ``E[(G − V)²]``, or with ``clip_vf`` the pessimistic
  ``E[max((G − V)², (G − V_clip)²)]``, ``V_clip = V_old + clip(V − V_old, −c, c)`` (PPO2, CleanRL).
"""

from __future__ import annotations

import torch


def clipped_surrogate(log_ratio: torch.Tensor, adv: torch.Tensor, clip: float) -> torch.Tensor:
    """The clipped policy loss of PPO (a scalar to minimise) from ``log ρ`` and the advantages."""
    ratio = log_ratio.exp()
    return -torch.min(ratio * adv, ratio.clamp(1.0 - clip, 1.0 + clip) * adv).mean()


def vanilla_policy_loss(logp: torch.Tensor, adv: torch.Tensor) -> torch.Tensor:
    """The score-function policy loss ``−mean(log π · A)``."""
    return -(logp * adv).mean()


def value_loss(values: torch.Tensor, returns: torch.Tensor, old_values: torch.Tensor | None = None,
               clip_vf: float | None = None) -> torch.Tensor:
    """The critic's squared error, optionally with PPO's value clipping around ``old_values``."""
    err = (returns - values) ** 2
    if clip_vf is None:
        return err.mean()
    clipped = old_values + (values - old_values).clamp(-clip_vf, clip_vf)
    return torch.max(err, (returns - clipped) ** 2).mean()
