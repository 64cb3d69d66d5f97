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

"""The gridnav worlds as Gymnasium environments.

``import gridnav_ros.gym`` registers the ``gridnav/`` ids
(:mod:`gridnav_ros.gym.registration`); :class:`GridNavEnv` is the grid
worlds' environment class, :class:`ArenaEnv` the arena's, :class:`NavEnv` the laser navigation
world's.  The other way round,
any Gymnasium environment as a gridnav world (and K of them as a pool) is
:mod:`gridnav_ros.core.worlds.gym_env`.
"""

from .arena_env import ARENA_IDS, ArenaEnv, ArenaVectorEnv, register_arena_envs
from .env import GridNavEnv
from .nav_env import NAV_IDS, NavEnv, register_nav_envs
from .registration import ENV_IDS, WORLD_IDS, register_envs

register_envs()
register_arena_envs()
register_nav_envs()

__all__ = ["ARENA_IDS", "ArenaEnv", "ArenaVectorEnv", "ENV_IDS", "GridNavEnv", "NAV_IDS", "NavEnv", "WORLD_IDS",
           "register_arena_envs", "register_envs", "register_nav_envs"]
