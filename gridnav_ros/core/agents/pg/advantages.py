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

"""Returns-to-go and generalised advantage estimates over a rollout, in numpy.

Arrays are time-major: ``(T,)`` for one environment or ``(T, K)`` for K
environments stepped together.  Step ``t`` holds the reward ``r[t]`` of the
transition from ``s[t]``, whether the episode *terminated* there (a true end:
nothing follows) or was *truncated* (a time limit: the world goes on, so the
return is bootstrapped from the value of the state it stopped in), and
``next_values[t] = V(s'[t])``, the value of the state the step reached (the
final state of the episode where one ended there).

    δ[t] = r[t] + γ · (1 − terminated[t]) · V(s'[t]) − V(s[t])
    A[t] = δ[t] + γλ · (1 − done[t]) · A[t+1]          done = terminated or truncated

At the rollout's last step ``A[T] = 0``: the estimate is cut there and
bootstraps from ``V(s'[T−1])`` (the state the next rollout starts from).
λ = 1 gives the n-step (Monte Carlo where the rollout holds whole episodes)
advantage ``G − V``; λ = 0 the one-step TD error.
"""

from __future__ import annotations

import numpy as np

from ...base.errors import check_range


def gae(rewards, values, next_values, terminated, truncated, gamma: float, lam: float) -> np.ndarray:
    """Advantages ``A[t]`` (float64, the shape of ``rewards``); see the module docstring."""
    check_range("gamma", gamma, 0.0, 1.0)
    check_range("gae_lambda", lam, 0.0, 1.0)
    r = np.asarray(rewards, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    nv = np.asarray(next_values, dtype=np.float64)
    term = np.asarray(terminated, dtype=bool)
    done = term | np.asarray(truncated, dtype=bool)
    delta = r + gamma * np.where(term, 0.0, nv) - v
    carry = np.where(done, 0.0, gamma * lam)
    adv = np.empty_like(delta)
    a = np.zeros(delta.shape[1:])
    for t in range(len(delta) - 1, -1, -1):
        a = delta[t] + carry[t] * a
        adv[t] = a
    return adv


def returns_to_go(rewards, terminated, truncated, next_values, gamma: float) -> np.ndarray:
    """Discounted returns ``G[t] = r[t] + γ G[t+1]`` within each episode, float64.

    A step that *truncated* the episode, and the rollout's last step if the episode
    goes on past it, bootstrap: ``G[t] = r[t] + γ V(s'[t])``.  A terminated step
    adds nothing after its reward.  Equal to ``gae(..., lam=1) + values``.
    """
    check_range("gamma", gamma, 0.0, 1.0)
    r = np.asarray(rewards, dtype=np.float64)
    nv = np.asarray(next_values, dtype=np.float64)
    term = np.asarray(terminated, dtype=bool)
    trunc = np.asarray(truncated, dtype=bool) & ~term
    out = np.empty_like(r)
    g = np.zeros(r.shape[1:])
    for t in range(len(r) - 1, -1, -1):
        follow = nv[t] if t == len(r) - 1 else np.where(trunc[t], nv[t], g)
        g = r[t] + gamma * np.where(term[t], 0.0, follow)
        out[t] = g
    return out
