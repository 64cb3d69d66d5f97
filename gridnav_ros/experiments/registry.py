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

from . import dyna_maze, seed001, seed004
from .seed000 import (actor_critic, cliff, dqn_encoding, families, goal_centre, parameters, random_start,
                      random_vs_q, sarsa_vs_q, transfer)
from .seed002 import cartpole, frozenlake, policy_gradient
from .seed003 import maps, planning, random_start as maze_random_start, robot, table43
from .study import Study

_TEN = tuple(range(1, 11))

STUDIES: tuple[Study, ...] = (
    Study("s000_random_vs_q", "000", "Random vs Q-learning on the 3x3 and 20x20 grids",
          random_vs_q.compute_random_vs_q, random_vs_q.render_random_vs_q),
    Study("s000_random_start", "000", "Fixed vs random start",
          random_start.compute_random_start, random_start.render_random_start),
    Study("s000_learning_rate", "000", "Learning-rate sweep (α = 0.01 … 1.9)",
          parameters.compute_learning_rate, parameters.render_learning_rate),
    Study("s000_discount", "000", "Discount 0.1 vs 0.95",
          parameters.compute_discount, parameters.render_discount, seeds=(1, 2, 3)),
    Study("s000_epsilon", "000", "ε-greedy exploration: 0.1, 0.5, 0.9, 0.9 decaying",
          parameters.compute_epsilon, parameters.render_epsilon),
    Study("s000_transfer", "000", "Transfer static ↔ wrapping grid",
          transfer.compute_transfer, transfer.render_transfer),
    Study("s000_cliff", "000", "SARSA vs Q-learning on the cliff",
          cliff.compute_cliff, cliff.render_cliff, seeds=_TEN, smoke_seeds=(1, 2, 3)),
    Study("s000_sarsa_vs_q", "000", "SARSA vs Q-learning on the wrapping and static 5x5 grids",
          sarsa_vs_q.compute_sarsa_vs_q, sarsa_vs_q.render_sarsa_vs_q, seeds=_TEN),
    Study("s000_goal_centre_q", "000", "Wrapping 5x5 grid, the lecture's Q agent: goal in the corner vs the centre",
          goal_centre.compute_wrap_goal_centre, goal_centre.render_wrap_goal_centre, seeds=_TEN),
    Study("s000_actor_critic", "000", "Actor-critic on the 20x20 grid: learning rate ×0.1 … ×100, γ 0.5",
          actor_critic.compute_actor_critic, actor_critic.render_actor_critic, seeds=(1, 2, 3), smoke_seeds=(1,)),
    Study("s000_actor_critic_net", "000", "The seed's actor-critic network on the wrapping 20x20 grid: learning rate "
          "×0.1 … ×100, γ 0.5", actor_critic.compute_actor_critic_net, actor_critic.render_actor_critic_net,
          seeds=(1,), smoke_seeds=(1,), needs=("torch",)),
    Study("s000_goal_centre", "000", "Actor-critic on the wrapping 20x20 grid: goal in the corner vs the centre",
          actor_critic.compute_goal_centre, actor_critic.render_goal_centre, seeds=(1, 2, 3), smoke_seeds=(1,)),
    Study("s000_compare", "000", "Q-learning vs DQN vs REINFORCE vs actor-critic vs A2C vs PPO on one grid",
          families.compute_compare, families.render_compare, seeds=(1, 2, 3), smoke_seeds=(1,), needs=("torch",)),
    Study("s000_dqn_encoding", "000", "DQN: one-hot vs coordinate state input",
          dqn_encoding.compute_dqn_encoding, dqn_encoding.render_dqn_encoding,
          seeds=(1, 2, 3), smoke_seeds=(1,), needs=("torch",)),
    Study("s001_grid4", "001", "The 4x4 grid with ±1 shaping: ε, reward and the Q-table",
          seed001.compute_grid4, seed001.render_grid4),
    Study("s002_frozenlake", "002", "Slippery FrozenLake: learned vs optimal success rate",
          frozenlake.compute_frozenlake, frozenlake.render_frozenlake, seeds=(1, 2, 3)),
    Study("s002_cartpole", "002", "CartPole-v1: hard-coded policy and replay-buffer DQN",
          cartpole.compute_cartpole, cartpole.render_cartpole,
          seeds=(1, 2, 3), smoke_seeds=(1,), needs=("torch", "gymnasium")),
    Study("s002_policy_gradient", "002", "CartPole-v1: REINFORCE and PPO vs the hard-coded policy and DQN",
          policy_gradient.compute_policy_gradient, policy_gradient.render_policy_gradient,
          seeds=(1, 2, 3), smoke_seeds=(1,), needs=("torch", "gymnasium"),
          parts=policy_gradient.policy_gradient_parts),
    Study("s003_table43", "003", "Table 4.3: Q-learning vs Dyna-Q vs DQN on maze25",
          table43.compute_table43, table43.render_table43, smoke_seeds=(1,)),
    Study("s003_planning", "003", "Planning steps n = 0, 5, 50, 100",
          planning.compute_planning_sweep, planning.render_planning_sweep, smoke_seeds=(1,)),
    Study("s003_random_start", "003", "Dyna-Q with a random start, and the robot (figs. 4.30, 4.31)",
          maze_random_start.compute_random_start, maze_random_start.render_random_start,
          seeds=(1, 2, 3), smoke_seeds=(1,)),
    Study("s003_maps", "003", "Map invariance: three other seeded mazes, the robot on two (tables 4.9, 4.10)",
          maps.compute_map_invariance, maps.render_map_invariance, seeds=(1, 2, 3), smoke_seeds=(1,)),
    Study("s003_ssmr", "003", "Table 4.8: the skid-steer robot with Dyna-Q",
          robot.compute_ssmr_robot, robot.render_ssmr_robot, seeds=(1, 2, 3), smoke_seeds=(1,)),
    Study("s004_avoidance", "004", "Dodging sprayed obstacles: DQN and PPO vs random vs a heuristic (Table 4-2)",
          seed004.compute_avoidance, seed004.render_avoidance, seeds=(1,), smoke_seeds=(1,), needs=("torch",),
          parts=seed004.avoidance_parts),
    Study("sb_dyna_maze", "S&B", "Dyna maze, Sutton & Barto fig. 8.2 (reference check)",
          dyna_maze.compute_dyna_maze, dyna_maze.render_dyna_maze, seeds=tuple(range(1, 31)), smoke_seeds=(1, 2)),
)
