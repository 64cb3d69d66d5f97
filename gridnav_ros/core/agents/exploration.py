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

"""ε-greedy exploration settings, shared by the tabular agents and DQN, and each family's defaults.

The five settings (``epsilon``, ``epsilon_min``, ``epsilon_decay``,
``epsilon_schedule``, ``epsilon_decay_episodes``) mean the same to a Q-table and
to DQN: ε of episode ``k`` is :class:`~gridnav_ros.core.agents.tabular.EpsilonSchedule`'s.
Which defaults apply when a user sets none is decided here, once
(:data:`EPSILON_DEFAULTS`, :func:`epsilon_defaults`):

* the tabular agents (``random``, ``q_learning``, ``dyna_q``): the thesis's
  0.7 → 0.01 by ×0.9 per episode (seed 003, table 3.1); ``sarsa`` the same down to 0 (on-policy,
  it learns the values of the ε-greedy policy it follows: docs/tabular.md);
* ``dqn``: 0.5 → 0.02 by ×0.9, which DQN's ``epsilon_decay_steps`` replaces by default (0.5 → 0.02
  linear over 15 000 transitions: from 0.5, as the count-based optimism explores the untried pairs;
  docs/dqn.md); a DQN preset may set its own (``thesis``: from 1 down to 0.001 per episode,
  ``arena``: from 1 over 300 000 transitions), and settings a user gives win over the preset's;
* the policy-based agents explore by sampling their policy: no ε.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..base.algorithms import PG_ALGORITHMS
from ..base.schema import setting, settings_of
from .tabular import EpsilonSchedule

SCHEDULES = ("exponential", "linear", "constant")
#: The tabular agents' schedule (the thesis's; a TabularAgent's when it is given none).
_TABULAR = EpsilonSchedule()


@dataclass(frozen=True)
class EpsilonConfig:
    """ε per episode; the defaults are the tabular agents' (see the module docstring)."""

    epsilon: float = setting(_TABULAR.start, "float", "initial exploration rate ε, [0, 1]", group="agent")
    epsilon_min: float = setting(_TABULAR.end, "float", "floor of ε, [0, 1]", group="agent")
    epsilon_decay: float = setting(_TABULAR.decay, "float", "ε factor per episode (exponential schedule)",
                                   group="agent")
    epsilon_schedule: str = setting(_TABULAR.kind, "str", "how ε falls", choices=SCHEDULES,
                                    noun="epsilon schedule", group="agent")
    epsilon_decay_episodes: int = setting(_TABULAR.decay_episodes, "int", "episodes of the linear schedule",
                                          group="agent")

    def __post_init__(self) -> None:
        self.schedule()

    def schedule(self) -> EpsilonSchedule:
        """The schedule these settings describe (validated: ConfigError naming a bad value)."""
        return EpsilonSchedule(self.epsilon_schedule, self.epsilon, self.epsilon_min, self.epsilon_decay,
                               self.epsilon_decay_episodes)


#: The ε settings each family of algorithms gets when a user sets none.
EPSILON_DEFAULTS = {
    "tabular": EpsilonConfig(),
    "sarsa": EpsilonConfig(epsilon_min=0.0),
    "dqn": EpsilonConfig(epsilon=0.5, epsilon_min=0.02),
}
#: The names of the ε settings (the same in TrainConfig, DQNConfig, the command line and the ROS parameters).
EPSILON_FIELDS = tuple(settings_of(EpsilonConfig))


def epsilon_defaults(algo: str) -> EpsilonConfig | None:
    """The ε defaults of ``algo``'s family (None: a policy-based agent, which has no ε)."""
    if algo in PG_ALGORITHMS:
        return None
    return EPSILON_DEFAULTS[algo if algo in ("dqn", "sarsa") else "tabular"]


__all__ = ["EPSILON_DEFAULTS", "EPSILON_FIELDS", "EpsilonConfig", "SCHEDULES", "epsilon_defaults"]
