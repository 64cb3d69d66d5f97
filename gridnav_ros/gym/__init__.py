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

"""Gymnasium, both ways: the gridnav worlds as Gymnasium environments, and
gridnav agents on any Gymnasium environment.

``import gridnav_ros.gym`` registers the ``gridnav/`` ids
(:mod:`gridnav_ros.gym.registration`); :class:`GridNavEnv` is the
environment class; :func:`make_gym_world` wraps any Gymnasium id as a world
the core's trainer and scorer accept (:mod:`gridnav_ros.gym.adapter`).
"""

from .adapter import BoxGymWorld, GymWorld, SuccessRule, TabularGymWorld, make_gym_world, mdp_from_P
from .arena_env import ARENA_IDS, ArenaEnv, ArenaVectorEnv, register_arena_envs
from .env import GridNavEnv
from .registration import ENV_IDS, WORLD_IDS, register_envs

register_envs()
register_arena_envs()

__all__ = ["ARENA_IDS", "ArenaEnv", "ArenaVectorEnv", "BoxGymWorld", "ENV_IDS", "GridNavEnv", "GymWorld",
           "SuccessRule", "TabularGymWorld", "WORLD_IDS", "make_gym_world", "mdp_from_P", "register_arena_envs",
           "register_envs"]
