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

"""The environment-pool protocol every training loop and evaluation drives, and the pool of worlds.

A *pool* is K environments stepped together, shaped after Gymnasium's vector API with
``AutoresetMode.SAME_STEP`` (an environment whose episode ends is reset within that same step,
and the observation it reached is handed back in ``info["final_obs"]``).  A single world is a
pool of one.  Every pool has::

    pool.num_envs                          # K
    pool.n_actions or pool.action_low/high # Discrete actions, or a Box of continuous ones
    pool.n_states or pool.obs_shape        # integer states (a Q-table's rows), or vector observations
    obs, info = pool.reset()               # (K, ...) observations; info["start"]: each episode's start
    obs, rewards, terminated, truncated, info = pool.step(actions)
        # obs: what to act on next (a new episode's first observation where one ended; with
        #      autoreset=False the ended ones stay as they ended: a run's last episode)
        # info["final_obs"]: what each step reached (= obs where nothing ended)
        # info["event"]: each step's Event (core.worlds.rewards): MOVE, COLLISION, GOAL, HOLE, CLIFF
        # info["start"]: where an environment that ended began its next episode (None elsewhere)
    pool.survival                          # True: reaching the step limit is the success (seed 004)
    pool.autoreset                         # False: ended envs wait for pool.reset_envs(mask) (frozen)
    pool.extra(k)                          # what env k's episode records carry besides the counts

:class:`WorldPool` holds K one-environment worlds (grid worlds, the skid-steer world, Gymnasium
environments through :mod:`~gridnav_ros.core.worlds.gym_env`), each with ``reset() -> (s, info)``
and ``step(a) -> (s, r, terminated, truncated, info)`` with ``info["event"]``;
:class:`~gridnav_ros.core.arena.pool.ArenaPool` holds K arenas in one vectorised simulator.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..base.errors import ConfigError


def describe_state(world, state) -> dict[str, Any] | None:
    """A world state as a record names it (where an episode began): ``{"state": s}``, plus ``"cell"``
    (and ``"heading"``) in a grid world; None for a vector observation (nothing to name).
    """
    if np.ndim(state) != 0:
        return None
    out: dict[str, Any] = {"state": int(state)}
    if hasattr(world, "cell_of") and hasattr(world, "grid"):
        out["cell"] = [int(v) for v in world.cell_of(state)]
        if hasattr(world, "heading_of"):
            out["heading"] = int(world.heading_of(state))
    return out


class WorldPool:
    """K worlds with the one-environment interface, as a pool (see the module docstring).

    World ``k`` keeps its own seeded generator; a world's first ``reset`` is the one its
    constructor's seed fixes.  Observations are stacked: integer states as an ``int64`` array,
    vectors as ``float32`` rows.  ``autoreset=False``: a world whose episode ended stays as it ended
    until :meth:`reset_envs` (the evaluations).
    """

    survival = False

    def __init__(self, worlds: Sequence, name: str | None = None, autoreset: bool = True) -> None:
        if not worlds:
            raise ConfigError("a pool needs at least one world")
        self.autoreset = bool(autoreset)
        self.worlds = list(worlds)
        self.num_envs = len(self.worlds)
        first = self.worlds[0]
        self.name = name or getattr(first, "name", type(first).__name__)
        self.n_states = int(first.n_states) if hasattr(first, "n_states") else None     # integer states
        self.obs_dim = None if self.n_states is not None else int(first.obs_dim)         # else vectors
        self.obs_shape = (self.obs_dim,) if self.obs_dim is not None else ()
        self.continuous = bool(getattr(first, "continuous", False))
        self.n_actions = None if self.continuous else int(first.n_actions)
        if self.continuous:
            self.action_low, self.action_high = first.action_low, first.action_high
        self.max_steps = getattr(first, "max_steps", None)
        self._events = np.zeros(self.num_envs, dtype=np.int64)
        self._states: list[Any] = [None] * self.num_envs
        #: each world's generator state when its current episode began, before the reset drew from it
        #: (None for worlds without one): a checkpoint between episodes saves these, and a resumed run
        #: restores them and resets, drawing the same starts as the uninterrupted run
        self.began: list[dict | None] = [None] * self.num_envs

    @property
    def world(self):
        """The one world of a pool of one (``gridnav train``'s grids, the studies)."""
        if self.num_envs != 1:
            raise ConfigError(f"this pool holds {self.num_envs} worlds, not one")
        return self.worlds[0]

    def _stack(self, obs: list) -> np.ndarray:
        if self.obs_dim is None:
            return np.asarray(obs, dtype=np.int64)
        return np.stack(obs).astype(np.float32, copy=False)

    def _generator(self, k: int) -> np.random.Generator | None:
        """World ``k``'s generator, looked up each time (a Gymnasium environment's seeded reset replaces it)."""
        g = getattr(self.worlds[k], "np_random", None)
        return g if isinstance(g, np.random.Generator) else None

    @property
    def generators_saved(self) -> bool:
        """Whether every world's generator can be saved and restored (:attr:`began`): the grid worlds' and
        the Gymnasium environments' (``np_random``).
        """
        return all(self._generator(k) is not None for k in range(self.num_envs))

    def resume_seed(self, seed: int, done: int) -> int:
        """The seed a resumed run's worlds start from when their generators were not saved."""
        return int(seed) + 1000 * int(done)

    def reseed(self, seed: int) -> None:
        """World ``k`` begins its next episode seeded ``seed + k`` (a resumed continuation)."""
        for k, w in enumerate(self.worlds):
            w.reseed(int(seed) + k)

    def _mark(self, k: int) -> None:
        g = self._generator(k)
        if g is not None:
            self.began[k] = g.bit_generator.state

    def between_episodes(self) -> None:
        """The worlds' episodes ended and none has begun (a compiled episode runner's pace): the
        generator states now are those the next episodes begin with.
        """
        for k in range(self.num_envs):
            self._mark(k)

    def reset(self) -> tuple[np.ndarray, dict[str, Any]]:
        for k, w in enumerate(self.worlds):
            self._mark(k)
            self._states[k] = w.reset()[0]
        return self._stack(self._states), {"start": [describe_state(w, s) for w, s in zip(self.worlds, self._states)]}

    def step(self, actions, autoreset: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                                             dict[str, Any]]:
        K = self.num_envs
        rewards, term, trunc = np.empty(K), np.zeros(K, dtype=bool), np.zeros(K, dtype=bool)
        final: list[Any] = [None] * K           # the observations the episodes ended in
        start: list[Any] = [None] * K
        events = self._events
        reset = False
        for k, w in enumerate(self.worlds):
            a = actions[k] if self.continuous else int(actions[k])
            s2, r, te, tr, info = w.step(a)
            rewards[k], term[k], trunc[k], events[k] = r, te, tr, info["event"]
            final[k] = s2
            if te or tr:
                self._mark(k)
                if autoreset and self.autoreset:
                    s2, reset = w.reset()[0], True
                    start[k] = describe_state(w, s2)
            self._states[k] = s2
        obs = self._stack(self._states)
        info = {"final_obs": self._stack(final) if reset else obs, "event": events.copy(), "start": start}
        return obs, rewards, term, trunc, info

    def reset_envs(self, mask) -> np.ndarray:
        """Without ``autoreset``: begin new episodes in the worlds where ``mask`` is true; every world's observation."""
        for k in np.flatnonzero(mask):
            self._mark(k)
            self._states[k] = self.worlds[k].reset()[0]
        return self._stack(self._states)

    def extra(self, k: int) -> dict[str, Any]:
        return {}

    def close(self) -> None:
        for w in self.worlds:
            close = getattr(w, "close", None)
            if close is not None:
                close()


__all__ = ["WorldPool", "describe_state"]
