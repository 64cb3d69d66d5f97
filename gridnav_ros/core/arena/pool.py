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

"""K arenas as a pool (:mod:`gridnav_ros.core.worlds.pool`): what the training loop and the evaluations drive.

An arena's episode ends in a collision (terminated; the step's event is ``COLLISION``) or at the
frame limit (truncated, the success: the agent survived, ``survival`` is true), and the arena starts
its next episode within that step -- or, with ``autoreset=False`` (the evaluations), stays as it
ended until :meth:`ArenaPool.reset_envs` begins another (an ended arena is frozen).  Arena ``k``
is seeded ``[seed, k]`` (``seed`` may be a tuple: :func:`~gridnav_ros.core.arena.config.arena_seeds`).
``workers`` > 0 steps the arenas in that many processes (seed 004's parallel actors,
:mod:`~gridnav_ros.core.arena.workers`): the same results.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..worlds.rewards import Event
from .config import N_ACTIONS, ArenaConfig, arena_seeds
from .vec import VecArena


class ArenaPool:
    """``num_envs`` arenas of ``config`` stepped together; ``continuous``: velocity commands
    (:meth:`~gridnav_ros.core.arena.vec.VecArena.step_velocity`) instead of the 9 actions.
    """

    survival = True
    n_states = None

    def __init__(self, config: ArenaConfig, num_envs: int, seed=0, continuous: bool = False,
                 workers: int = 0, autoreset: bool = True) -> None:
        self.config, self.workers = config, int(workers)
        self.arenas = self._make(num_envs, seed)
        self.name = "arena"
        self.num_envs = self.arenas.num_envs
        self.obs_shape = tuple(config.obs_shape)
        self.obs_dim = int(np.prod(self.obs_shape))
        self.continuous = bool(continuous)
        self.autoreset = bool(autoreset)
        self.n_actions = None if continuous else N_ACTIONS
        if continuous:
            self.action_low, self.action_high = (-1.0, -1.0), (1.0, 1.0)
        self.max_steps = config.max_steps
        self._frames = np.zeros(self.num_envs, dtype=np.int64)

    def _make(self, num_envs: int, seed):
        if self.workers:
            from .workers import WorkerArenas

            return WorkerArenas(self.config, num_envs, self.workers, seed=seed)
        arenas = VecArena(self.config, num_envs)
        arenas.seed(arena_seeds(seed, arenas.num_envs))
        return arenas

    def reset(self) -> tuple[np.ndarray, dict[str, Any]]:
        return self.arenas.reset(), {"start": [None] * self.num_envs}

    def step(self, actions, autoreset: bool = True):
        step = self.arenas.step_velocity if self.continuous else self.arenas.step
        obs, rewards, terminated, truncated = step(actions)
        final = obs
        ended = terminated | truncated
        start: list[Any] = [None] * self.num_envs
        if ended.any() and self.autoreset and autoreset:
            self._frames[ended] = self.arenas.t[ended]
            self.arenas.reset_arenas(ended)
            obs = self.arenas.observe()
        events = np.where(terminated, int(Event.COLLISION), int(Event.MOVE))
        return obs, rewards, terminated, truncated, {"final_obs": final, "event": events, "start": start}

    def resume_seed(self, seed, done: int) -> tuple:
        """A resumed run's arenas: arena ``k`` seeded ``[seed, done, k]`` (the arenas are not saved)."""
        return (int(seed), int(done))

    def reseed(self, seed) -> None:
        """The arenas begin anew from ``seed`` (arena ``k``: ``[*seed, k]``)."""
        self.close()
        self.arenas = self._make(self.num_envs, seed)

    def reset_envs(self, mask) -> np.ndarray:
        """Without ``autoreset``: begin new episodes where ``mask`` is true; every arena's observation."""
        self.arenas.reset_arenas(mask)
        return self.arenas.observe()

    def extra(self, k: int) -> dict[str, Any]:
        """An arena episode's record also names the arena and the frames it lasted."""
        return {"arena": int(k), "frames": int(self._frames[k])}

    def close(self) -> None:
        close = getattr(self.arenas, "close", None)
        if close is not None:
            close()


__all__ = ["ArenaPool"]
