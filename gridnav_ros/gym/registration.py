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

"""Gymnasium ids for the built-in worlds, under the ``gridnav/`` namespace (the table: docs/gymnasium.md).

``import gridnav_ros.gym`` registers them (idempotently); so does
``gymnasium.make("gridnav_ros.gym:gridnav/Maze25-v0")``, which imports the module first.  Each spec's
``max_episode_steps`` is its world's own step limit, as Gymnasium's toy_text ids have.
"""

from __future__ import annotations

import gymnasium

NAMESPACE = "gridnav"
ENTRY_POINT = "gridnav_ros.gym.env:GridNavEnv"

#: world name -> Gymnasium id
WORLD_IDS: dict[str, str] = {
    "linear4": "gridnav/Linear4-v0",
    "grid3": "gridnav/Grid3-v0",
    "grid20": "gridnav/Grid20-v0",
    "wrap5": "gridnav/Wrap5-v0",
    "windy5": "gridnav/Windy5-v0",
    "cliff": "gridnav/Cliff-v0",
    "grid4": "gridnav/Grid4-v0",
    "frozenlake4": "gridnav/FrozenLake4-v0",
    "maze25": "gridnav/Maze25-v0",
    "ssmr_maze25": "gridnav/SsmrMaze25-v0",
    "dyna_maze": "gridnav/DynaMaze-v0",
}

ENV_IDS: tuple[str, ...] = tuple(WORLD_IDS.values())


def register_envs() -> tuple[str, ...]:
    """Register every gridnav world with Gymnasium (again is harmless); returns the ids."""
    from ..core.worlds.registry import BUILTIN_WORLDS

    for world, env_id in WORLD_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(id=env_id, entry_point=ENTRY_POINT, kwargs={"world": world},
                           max_episode_steps=BUILTIN_WORLDS[world].options.get("max_steps"))
    return ENV_IDS
