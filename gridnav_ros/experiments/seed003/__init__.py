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

"""Seed 003 (the thesis): Q-learning, Dyna-Q and DQN on the 25x25 maze, and the skid-steer robot.

:mod:`.thesis` holds what every study shares (the thesis's parameters, its two step-limit
protocols, the maze, the agent and table 4.3's measures); one module per study besides:

* :mod:`.table43` -- ``s003_table43``: Q-learning vs Dyna-Q vs DQN on maze25 (tables 4.3, 4.4)
* :mod:`.planning` -- ``s003_planning``: planning steps n = 0, 5, 50, 100 (figures 3.3, 3.4)
* :mod:`.random_start` -- ``s003_random_start``: Dyna-Q with a random start (section 4.2.1), the robot's
  too (figures 4.30, 4.31)
* :mod:`.maps` -- ``s003_maps``: three other seeded mazes (tables 4.5-4.7), the robot on two (4.9, 4.10)
* :mod:`.robot` -- ``s003_ssmr``: the skid-steer robot with Dyna-Q (table 4.8)

Each study is ``compute_NAME(ctx)`` (trains; the result's ``headline`` dataclass
holds the figures) and ``render_NAME(result, report)``; the thesis's own figures
come from one place each (``table43.THESIS_43``, ``maps.THESIS_MAPS``, ``maps.THESIS_ROBOT_MAPS``,
``random_start.THESIS_ROBOT_SUCCESS``, ``robot.THESIS_48``).
"""
