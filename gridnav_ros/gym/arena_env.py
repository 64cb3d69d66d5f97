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

"""Seed 004's arena as Gymnasium environments: one (:class:`ArenaEnv`) or K at once (:class:`ArenaVectorEnv`).

The ids, spaces, episode ends and ``make_vec``'s autoreset are in docs/gymnasium.md; every keyword is
:class:`~gridnav_ros.core.arena.config.ArenaConfig`'s.  ``rgb_array`` frames show the agent's trail this
episode; ``human`` shows them in a window (:class:`~gridnav_ros.core.worlds.render.LiveView`).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from ..core.arena.config import N_ACTIONS, ArenaConfig, make_arena_config
from ..core.arena.vec import VecArena
from ..core.worlds.render import LiveView
from .env import ImageRendering

ARENA_IDS: dict[str, str] = {
    "gridnav/Arena-v0": "pixels",
    "gridnav/ArenaScan-v0": "scan",
    "gridnav/ArenaState-v0": "state",
}


def _observation_space(config: ArenaConfig) -> spaces.Box:
    if config.obs == "pixels":
        return spaces.Box(0, 255, config.obs_shape, dtype=np.uint8)
    bound = 1.0 + config.speed_jitter          # state: velocities / 90 px/s reach 1 + jitter
    low = -bound if config.obs == "state" else 0.0
    high = bound if config.obs == "state" else 1.0
    return spaces.Box(low, high, config.obs_shape, dtype=np.float32)


def _info(arena: VecArena, k: int) -> dict[str, Any]:
    return {"frame": int(arena.t[k]), "collided": bool(arena.collided[k])}


class ArenaEnv(ImageRendering, gymnasium.Env):
    """One seed-004 arena (see the module docstring); keywords are ArenaConfig's."""

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 20}

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode not in (None, "rgb_array", "human"):
            raise gymnasium.error.Error(f"render_mode {render_mode!r} is not supported (rgb_array, human)")
        self.config = make_arena_config(options)
        self.render_mode = render_mode
        self._trail = None
        self._view = LiveView("gridnav arena", self.metadata["render_fps"]) if render_mode == "human" else None
        self.arena = VecArena(self.config, 1)
        self.observation_space = _observation_space(self.config)
        self.action_space = spaces.Discrete(N_ACTIONS)
        self._seeded = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.arena.seed([seed])
        elif not self._seeded:                      # no seed ever: one from Gymnasium's own generator
            self.arena.seed([int(self.np_random.integers(2 ** 63))])
        self._seeded = True
        obs = self.arena.reset()
        self._moved(restart=True)
        return obs[0], _info(self.arena, 0)

    def step(self, action):
        obs, r, term, trunc = self.arena.step(np.array([int(action)]))
        self._moved()
        return obs[0], float(r[0]), bool(term[0]), bool(trunc[0]), _info(self.arena, 0)

    def _moved(self, restart: bool = False) -> None:
        """Extend the trail (a new one after a reset); in ``human`` mode, show the frame."""
        if self.render_mode is None:
            return
        if restart:
            self._trail = self.arena.trail(int(self.config.size))
        self.arena.follow(self._trail)
        if self._view is not None:
            self.render()

    def render(self):
        """``rgb_array``: the whole frame, the agent's trail this episode in blue; ``human``: shown (None)."""
        return None if self._trail is None else self._present(self.arena.render_rgb(0, self._trail))


class ArenaVectorEnv(VectorEnv):
    """K seed-004 arenas in one :class:`~gridnav_ros.core.arena.vec.VecArena` (next-step autoreset);
    ``max_episode_steps`` truncates episodes as Gymnasium's ``TimeLimit`` does (``make_vec`` passes the spec's).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, render_mode: str | None = None, max_episode_steps: int | None = None,
                 **options: Any) -> None:
        self.config = make_arena_config(options)
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.arena = VecArena(self.config, num_envs)
        self.num_envs = self.arena.num_envs
        self.render_mode = render_mode
        self.single_observation_space = _observation_space(self.config)
        self.single_action_space = spaces.Discrete(N_ACTIONS)
        self.observation_space = gymnasium.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self._pending = np.zeros(self.num_envs, dtype=bool)
        self._steps = np.zeros(self.num_envs, dtype=np.int64)

    def _infos(self) -> dict[str, Any]:
        return {"frame": self.arena.t.copy(), "collided": self.arena.collided.copy()}

    def reset(self, *, seed=None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            seeds = list(seed) if isinstance(seed, (list, tuple)) else [int(seed) + k for k in range(self.num_envs)]
            self.arena.seed(seeds)
        self._pending[:] = False
        self._steps[:] = 0
        return self.arena.reset(), self._infos()

    def step(self, actions):
        actions = np.asarray(actions, dtype=np.int64)
        restart = self._pending.copy()
        running = ~restart
        step_actions = np.where(running, actions, 0)
        obs, rewards, term, trunc = self.arena.step(step_actions)     # restarting arenas are frozen
        if restart.any():
            self.arena.reset_arenas(restart)
            obs = self.arena.observe()
            rewards[restart], term[restart], trunc[restart] = 0.0, False, False
        self._steps = np.where(restart, 0, self._steps + 1)
        if self.max_episode_steps is not None:
            trunc |= running & (self._steps >= self.max_episode_steps)
        self._pending = term | trunc
        return obs, rewards, term, trunc, self._infos()

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        frames = self.arena.render(size=int(self.config.size))
        return tuple(np.repeat(f[:, :, None], 3, axis=2) for f in frames)


def register_arena_envs() -> tuple[str, ...]:
    """Register the arena ids (single and vector entry points); again is harmless."""
    for env_id, obs in ARENA_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(id=env_id, entry_point="gridnav_ros.gym.arena_env:ArenaEnv",
                           vector_entry_point="gridnav_ros.gym.arena_env:ArenaVectorEnv", kwargs={"obs": obs},
                           max_episode_steps=ArenaConfig().max_steps)
    return tuple(ARENA_IDS)
