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

"""The named studies, in the order ``run all`` runs them: each one's compute and render step."""

from __future__ import annotations

from . import dyna_maze, policy, seed000, seed001, seed002, seed003, seed004
from .study import Study

_TEN = tuple(range(1, 11))

STUDIES: tuple[Study, ...] = (
    Study("s000_random_vs_q", "000", "Random vs Q-learning on the 3x3 and 20x20 grids",
          seed000.compute_random_vs_q, seed000.render_random_vs_q),
    Study("s000_random_start", "000", "Fixed vs random start",
          seed000.compute_random_start, seed000.render_random_start),
    Study("s000_learning_rate", "000", "Learning-rate sweep (α = 0.01 … 1.9)",
          seed000.compute_learning_rate, seed000.render_learning_rate),
    Study("s000_discount", "000", "Discount 0.1 vs 0.95",
          seed000.compute_discount, seed000.render_discount, seeds=(1, 2, 3)),
    Study("s000_epsilon", "000", "ε-greedy exploration: 0.1, 0.5, 0.9, 0.9 decaying",
          seed000.compute_epsilon, seed000.render_epsilon),
    Study("s000_transfer", "000", "Transfer static ↔ wrapping grid",
          seed000.compute_transfer, seed000.render_transfer),
    Study("s000_cliff", "000", "SARSA vs Q-learning on the cliff",
          seed000.compute_cliff, seed000.render_cliff, seeds=_TEN, smoke_seeds=(1, 2, 3)),
    Study("s000_goal_centre_q", "000", "Wrapping 5x5 grid, the lecture's Q agent: goal in the corner vs the centre",
          seed000.compute_wrap_goal_centre, seed000.render_wrap_goal_centre, seeds=_TEN),
    Study("s000_actor_critic", "000", "Actor-critic on the 20x20 grid: learning rate ×0.1 … ×100, γ 0.5",
          policy.compute_actor_critic, policy.render_actor_critic, seeds=(1, 2, 3), smoke_seeds=(1,)),
    Study("s000_goal_centre", "000", "Actor-critic on the wrapping 20x20 grid: goal in the corner vs the centre",
          policy.compute_goal_centre, policy.render_goal_centre, seeds=(1, 2, 3), smoke_seeds=(1,)),
    Study("s000_compare", "000", "Q-learning vs DQN vs REINFORCE vs actor-critic vs A2C vs PPO on one grid",
          policy.compute_compare, policy.render_compare, seeds=(1, 2, 3), smoke_seeds=(1,), needs=("torch",)),
    Study("s000_dqn_encoding", "000", "DQN: one-hot vs coordinate state input",
          seed000.compute_dqn_encoding, seed000.render_dqn_encoding,
          seeds=(1, 2, 3), smoke_seeds=(1,), needs=("torch",)),
    Study("s001_grid4", "001", "The 4x4 grid with ±1 shaping: ε, reward and the Q-table",
          seed001.compute_grid4, seed001.render_grid4),
    Study("s002_frozenlake", "002", "Slippery FrozenLake: learned vs optimal success rate",
          seed002.compute_frozenlake, seed002.render_frozenlake, seeds=(1, 2, 3)),
    Study("s002_cartpole", "002", "CartPole-v1: hard-coded policy and replay-buffer DQN",
          seed002.compute_cartpole, seed002.render_cartpole,
          seeds=(1, 2, 3), smoke_seeds=(1,), needs=("torch", "gymnasium")),
    Study("s002_policy_gradient", "002", "CartPole-v1: REINFORCE and PPO vs the hard-coded policy and DQN",
          policy.compute_policy_gradient, policy.render_policy_gradient,
          seeds=(1, 2, 3), smoke_seeds=(1,), needs=("torch", "gymnasium")),
    Study("s003_table43", "003", "Table 4.3: Q-learning vs Dyna-Q vs DQN on maze25",
          seed003.compute_table43, seed003.render_table43, smoke_seeds=(1,)),
    Study("s003_planning", "003", "Planning steps n = 0, 5, 50, 100",
          seed003.compute_planning_sweep, seed003.render_planning_sweep, smoke_seeds=(1,)),
    Study("s003_random_start", "003", "Dyna-Q with a random start",
          seed003.compute_random_start, seed003.render_random_start, seeds=(1, 2, 3), smoke_seeds=(1,)),
    Study("s003_maps", "003", "Map invariance: three other seeded mazes",
          seed003.compute_map_invariance, seed003.render_map_invariance, seeds=(1, 2, 3), smoke_seeds=(1,)),
    Study("s003_ssmr", "003", "Table 4.8: the skid-steer robot with Dyna-Q",
          seed003.compute_ssmr_robot, seed003.render_ssmr_robot, seeds=(1, 2, 3), smoke_seeds=(1,)),
    Study("s004_avoidance", "004", "Dodging sprayed obstacles: DQN and PPO vs random vs a heuristic (Table 4-2)",
          seed004.compute_avoidance, seed004.render_avoidance, seeds=(1,), smoke_seeds=(1,), needs=("torch",)),
    Study("sb_dyna_maze", "S&B", "Dyna maze, Sutton & Barto fig. 8.2 (reference check)",
          dyna_maze.compute_dyna_maze, dyna_maze.render_dyna_maze, seeds=tuple(range(1, 31)), smoke_seeds=(1, 2)),
)


def study_names() -> tuple[str, ...]:
    return tuple(s.name for s in STUDIES)
