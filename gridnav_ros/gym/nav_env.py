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

"""Laser goal navigation as Gymnasium environments: TB3's four stages, discrete or continuous (:class:`NavEnv`).

The ids, spaces and episode ends are in docs/gymnasium.md, the world itself in docs/nav.md; every keyword is
:class:`~gridnav_ros.core.nav.config.NavConfig`'s.  The world draws from the environment's ``np_random``
(``reset(seed=s)`` replays exactly).  ``rgb_array`` frames show the robot's trail this episode.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from ..core.nav.config import NavConfig, make_nav_config
from ..core.nav.vec import VecNav
from ..core.worlds.render import LiveView
from ..core.worlds.rewards import Event
from .env import ImageRendering

#: id -> the options it stands for
NAV_IDS: dict[str, dict[str, str]] = {
    **{f"gridnav/NavStage{n}-v0": {"stage": f"nav_stage{n}"} for n in (1, 2, 3, 4)},
    **{f"gridnav/NavStage{n}Continuous-v0": {"stage": f"nav_stage{n}", "actions": "continuous"} for n in (1, 2, 3, 4)},
}


class NavEnv(ImageRendering, gymnasium.Env):
    """One navigation world (see the module docstring); keywords are NavConfig's.

    Observation ``Box(beams + 4)``: ranges / max_range, the goal's distance / max_range and angle / pi, the last
    ``v / max_speed`` and ``ω / max_yaw_rate``.  Actions ``Discrete(yaw_actions)`` (TB3's yaw rates, action 0
    the leftmost, at ``forward_speed``) or ``Box(-1, 1, (2,))``: ``(v, ω)`` from ``(min_speed, -max_yaw_rate)`` to
    ``(max_speed, max_yaw_rate)`` (:meth:`~gridnav_ros.core.nav.config.NavConfig.unit_command`).
    ``info``: ``event`` (GOAL, COLLISION or MOVE), ``success``, ``collided``, ``distance``, ``pose``, ``goal``.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 5}

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode not in (None, "rgb_array", "human"):
            raise gymnasium.error.Error(f"render_mode {render_mode!r} is not supported (rgb_array, human)")
        self.config: NavConfig = make_nav_config(options)
        self.render_mode = render_mode
        self.nav = VecNav(self.config, 1)
        self._view = LiveView("gridnav nav", self.metadata["render_fps"]) if render_mode == "human" else None
        self._trail, self._seeded = None, False
        low, high = self.nav.obs_bounds()
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        c = self.config
        self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32) if c.continuous \
            else spaces.Discrete(c.yaw_actions)

    @property
    def max_steps(self) -> int:
        """The world's own step limit (it truncates itself)."""
        return int(self.config.max_steps)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None or not self._seeded:         # a seeded reset begins the world's goal sequence anew
            self.nav.seed([self.np_random])
            self._seeded = True
        obs = self.nav.reset()
        self._moved(restart=True)
        return obs[0], self._info()

    def step(self, action):
        a = self.config.unit_command(action) if self.config.continuous else np.array([int(action)])
        obs, r, term, trunc = self.nav.step(a)
        self._moved()
        return obs[0], float(r[0]), bool(term[0]), bool(trunc[0]), self._info()

    def _info(self) -> dict[str, Any]:
        n = self.nav
        event = Event.GOAL if n.success[0] else Event.COLLISION if n.collided[0] else Event.MOVE
        return {"event": int(event), "success": bool(n.success[0]), "collided": bool(n.collided[0]),
                "distance": float(n.distance[0]), "pose": tuple(float(v) for v in n.pose[0]),
                "goal": tuple(float(v) for v in n.goal[0])}

    def _moved(self, restart: bool = False) -> None:
        """Extend the trail (a new one after a reset); in ``human`` mode, show the frame."""
        if self.render_mode is None:
            return
        if restart:
            self._trail = self.nav.trail()
        self.nav.follow(self._trail)
        if self._view is not None:
            self.render()

    def render(self):
        """``rgb_array``: the world, the robot's trail this episode; ``human``: shown (None)."""
        return None if self._trail is None else self._present(self.nav.render_rgb(0, self._trail))


def register_nav_envs() -> tuple[str, ...]:
    """Register the navigation ids; again is harmless."""
    for env_id, options in NAV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point="gridnav_ros.gym.nav_env:NavEnv", kwargs=dict(options),
                               max_episode_steps=NavConfig().max_steps)
    return tuple(NAV_IDS)
