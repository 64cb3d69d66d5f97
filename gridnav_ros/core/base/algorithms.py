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

"""The algorithm names, by family: the one list the config, the factory, the records and the nodes read."""

from __future__ import annotations

#: Q-tables: a random walk, Q-learning, SARSA and Dyna-Q (:mod:`gridnav_ros.core.agents.tabular`).
TABULAR_ALGORITHMS = ("random", "q_learning", "sarsa", "dyna_q")
#: The off-policy continuous-action agents (:mod:`gridnav_ros.core.agents.pg.offpolicy`).
OFF_POLICY_ALGORITHMS = ("td3", "sac")
#: The policy-based agents (:mod:`gridnav_ros.core.agents.pg`), the off-policy ones included.
PG_ALGORITHMS = ("reinforce", "actor_critic", "a2c", "ppo") + OFF_POLICY_ALGORITHMS
#: Every algorithm, in the order the help lists them.
ALGORITHMS = TABULAR_ALGORITHMS + ("dqn",) + PG_ALGORITHMS


def uses_epsilon(algo: str | None) -> bool:
    """Whether ``algo`` explores ε-greedily (every algorithm but the policy-based ones, which sample)."""
    return algo not in PG_ALGORITHMS
