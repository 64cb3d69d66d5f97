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

"""Seed 000 (the co-op lecture notes): tabular worlds, random vs Q-learning, the parameter studies.

One module per study family, each readable alone; :mod:`.lecture` is what they share (the
lecture's agent and grid):

* :mod:`.random_vs_q` -- ``s000_random_vs_q``: random vs Q-learning on the 3x3 and 20x20 grids
* :mod:`.random_start` -- ``s000_random_start``: fixed vs random start
* :mod:`.parameters` -- ``s000_learning_rate``, ``s000_discount``, ``s000_epsilon``: the parameter sweeps
* :mod:`.transfer` -- ``s000_transfer``: a trained agent moved between the static and the wrapping grid
* :mod:`.cliff` -- ``s000_cliff``: SARSA vs Q-learning on the cliff
* :mod:`.sarsa_vs_q` -- ``s000_sarsa_vs_q``: SARSA vs Q-learning on the wrapping and the static grid
* :mod:`.goal_centre` -- ``s000_goal_centre_q``: the goal in the corner vs the centre
* :mod:`.actor_critic` -- ``s000_actor_critic``, ``s000_actor_critic_net``, ``s000_goal_centre``: the tabular
  and the neural actor-critic
* :mod:`.families` -- ``s000_compare``: every agent family on one grid
* :mod:`.dqn_encoding` -- ``s000_dqn_encoding``: DQN on one-hot vs coordinate input

Each study is ``compute_NAME(ctx) -> NAMEResult`` (trains; the result's
``headline`` dataclass holds the figures) and ``render_NAME(result, report)``
(writes the report from the result alone).
"""
