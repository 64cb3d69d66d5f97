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

"""Seed 000's lecture agent and grid: what every seed 000 study uses.

The lecture's agent (its ``agent`` class): a Q-table drawn uniformly from
[-2, 0], learning rate 0.1, discount 0.95, the greedy ("max value") policy
with no ε -- the pessimistic random start of the table is its only
exploration -- and episodes of at most 1000 steps from state 0.  Rewards:
-1 per move, +100 for entering the goal.  Every seed 000 study uses that
agent unless it says otherwise.
"""

from __future__ import annotations

from ...core.agents.tabular import EpsilonSchedule
from ...core.worlds.registry import make_world
from ..common import tabular_agent

ALPHA, GAMMA, Q_INIT = 0.1, 0.95, (-2.0, 0.0)


def lecture_agent(world, seed: int, *, algo: str = "q_learning", alpha: float = ALPHA,
                  gamma: float = GAMMA, epsilon: EpsilonSchedule | float = 0.0, check: bool = True):
    """Seed 000's agent (see the module docstring)."""
    return tabular_agent(world, algo, seed=seed, alpha=alpha, gamma=gamma, epsilon=epsilon,
                         q_init=Q_INIT, check=check)


def gridnav_agent(world, seed: int, algo: str, options: dict, gamma: float = GAMMA):
    """``algo`` as ``gridnav train`` builds it for ``world`` (``options``: its ``dqn`` or ``pg`` mapping);
    ``q_learning`` is the lecture's agent.
    """
    from ...core.training.config import make_config
    from ...core.training.factory import build_agent

    if algo == "q_learning":
        return lecture_agent(world, seed, gamma=gamma)
    key = "dqn" if algo == "dqn" else "pg"
    cfg = make_config({"world": "grid4", "algo": algo, "seed": seed, "gamma": gamma, key: dict(options)})
    return build_agent(cfg, world.n_states, world.n_actions, world)


def static5(seed: int | None = None, **kwargs):
    """The lecture's 5x5 "static" grid: wrap5's map with bounded edges (same state indices)."""
    return make_world("wrap5", edges="bounded", seed=seed, **kwargs)


def final_window(episodes: int, most: int = 20) -> int:
    """How many last episodes a *final* figure averages: a fifth of the run, 1 to ``most``."""
    return max(1, min(most, episodes // 5))


def k_of_n(flags) -> str:
    """``k/n``: how many of the per-seed ``flags`` hold."""
    flags = list(flags)
    return f"{sum(bool(f) for f in flags)}/{len(flags)}"
