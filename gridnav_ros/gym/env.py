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

:class:`GridNavEnv` wraps any world :func:`~gridnav_ros.core.worlds.registry.make_world`
builds (a built-in name or a map file): observations ``Discrete(n_states)``, actions
``Discrete(n_actions)``, one generator shared with the world (``reset(seed=s)`` replays
exactly), the world's own ``max_steps`` as truncation, ``info["event"]`` and ``info["cell"]``,
``ansi``, ``rgb_array`` and ``human`` rendering (:mod:`~gridnav_ros.core.worlds.render`'s images), and the
exact model as data (:meth:`GridNavEnv.mdp`, :attr:`GridNavEnv.P`: the tables that
drive :meth:`step`).  Spaces, seeding and episode ends in full: docs/gymnasium.md.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from ..core.base.errors import ConfigError
from ..core.worlds.mdp import TabularMDP
from ..core.worlds.registry import make_world
from ..core.worlds.render import GridTrail, LiveView

RENDER_MODES = ("ansi", "rgb_array", "human")


class ImageRendering:
    """``rgb_array`` and ``human`` of an env that draws its frames: ``self._view`` is its window (``human``)
    or None (``rgb_array``: the frame is returned).
    """

    _view: LiveView | None = None

    def _present(self, frame: np.ndarray) -> np.ndarray | None:
        if self._view is None:
            return frame
        self._view.show(frame)
        return None

    def close(self) -> None:
        if self._view is not None:
            self._view.close()
            self._view = None


class GridNavEnv(ImageRendering, gymnasium.Env):
    """A gridnav world behind Gymnasium's API.

    ``world`` is a built-in world name (``gridnav worlds`` lists them) or a
    map file; every other keyword goes to
    :func:`~gridnav_ros.core.worlds.registry.make_world` (``reward``, ``max_steps``,
    ``slip``, ``random_start``, ``start``, ``goal``, ...).  ``seed`` seeds the
    world before the first ``reset``.  ``render_mode``: ``ansi`` (text), ``rgb_array`` (the map, the path
    driven this episode and the robot), ``human`` (that image in a window; no display: a ConfigError).
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 4}

    def __init__(self, world: str = "maze25", render_mode: str | None = None,
                 seed: int | None = None, **world_kwargs: Any) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ConfigError(f"render_mode={render_mode!r} is not supported (choose from {', '.join(RENDER_MODES)})")
        self.world = make_world(world, seed=seed, **world_kwargs)
        self.render_mode = render_mode
        self._trail = GridTrail(self.world) if render_mode in ("rgb_array", "human") else None
        self._view = LiveView(f"gridnav {self.world.name}", self.metadata["render_fps"]) \
            if render_mode == "human" else None
        self.observation_space = spaces.Discrete(self.world.n_states)
        self.action_space = spaces.Discrete(self.world.n_actions)
        self._np_random = self.world.np_random      # one generator for env and world
        self._P: dict[int, dict[int, list[tuple[float, int, float, bool]]]] | None = None

    # ------------------------------------------------------------ Gymnasium
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode; ``options`` may hold ``state`` or ``random_start``."""
        super().reset(seed=seed)
        self.world.np_random = self._np_random
        state, info = self.world.reset(options=options)
        if self._trail is not None:
            self._trail.begin()
        if self._view is not None:
            self.render()
        return int(state), dict(info)

    def step(self, action):
        """One move: ``(obs, reward, terminated, truncated, info)``."""
        a = int(action)
        if not 0 <= a < self.world.n_actions:
            raise ConfigError(f"action {action!r} is outside Discrete({self.world.n_actions})")
        s2, r, terminated, truncated, info = self.world.step(a)
        if self._trail is not None:
            self._trail.add()
        if self._view is not None:
            self.render()
        return int(s2), float(r), bool(terminated), bool(truncated), dict(info)

    def render(self) -> str | np.ndarray | None:
        """``ansi``: the map as text, the robot as ``@``; ``rgb_array``: the image; ``human``: shown (None)."""
        if self.render_mode == "ansi":
            return self.world.render() + "\n"
        return None if self._trail is None else self._present(self._trail.image())

    # ------------------------------------------------------------ the model
    @property
    def action_names(self) -> tuple[str, ...]:
        return tuple(self.world.action_names)

    @property
    def start_state(self) -> int:
        return int(self.world.start_state)

    def is_goal(self, state: int) -> bool:
        return bool(self.world.is_goal(state))

    def mdp(self) -> TabularMDP:
        """The exact tabular model of the world (what value iteration solves)."""
        return self.world.mdp()

    @property
    def P(self) -> dict[int, dict[int, list[tuple[float, int, float, bool]]]]:
        """``P[s][a] = [(probability, next_state, reward, terminated), ...]`` (FrozenLake's form)."""
        if self._P is None:
            self._P = {s: {a: [(float(o.prob), int(o.state), float(o.reward), bool(o.terminated))
                               for o in self.world.outcomes(s, a)]
                           for a in range(self.world.n_actions)}
                       for s in range(self.world.n_states)}
        return self._P

    def initial_state_distribution(self) -> np.ndarray:
        """Probability of each state at ``reset()`` (uniform over free cells with ``random_start``)."""
        dist = np.zeros(self.world.n_states)
        starts = self.world.start_states() if self.world.random_start else [self.world.start_state]
        dist[starts] = 1.0 / len(starts)
        return dist
