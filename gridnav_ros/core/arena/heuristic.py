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

"""A hand-written avoider for seed 004's arena: the baseline of its Table 4-2.

It reads the obstacles' true positions and velocities (a baseline, not a sensor-based policy).
"""

from __future__ import annotations

import numpy as np

from .config import ACTION_DIRECTIONS, N_ACTIONS
from .vec import VecArena


def heuristic_actions(arenas: VecArena, horizon: tuple[int, ...] = (3, 6, 9, 12, 18, 24)) -> np.ndarray:
    """A hand-written avoider: the action whose straight-line motion keeps the agent farthest
    from every obstacle (each moving on at its velocity) over the next ``horizon`` frames,
    a near frame counting more than a far one; ties and near-ties broken towards the
    arena's corners (where the spray is sparsest).  A move is followed as the arena does:
    it stops where the next frame's move would leave the area.
    """
    c = arenas.config
    K = arenas.num_envs
    moves = ACTION_DIRECTIONS * (c.agent_speed * c.dt)           # (9, 2) per frame
    lo, hi = c.radius, c.size - c.radius
    p = arenas.agent[:, None, :]                                 # (K, 1, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(moves > 0, (hi - p) / moves, np.where(moves < 0, (lo - p) / moves, np.inf))
    frames_left = np.floor(np.nan_to_num(room.min(axis=2), posinf=1e9))        # (K, 9)
    score = np.full((K, N_ACTIONS), np.inf)
    for h in horizon:
        n = np.minimum(h, frames_left)[..., None]
        a = p + moves[None] * n                                  # (K, 9, 2)
        ox = arenas.px + arenas.vx * (c.dt * h)                  # (K, S)
        oy = arenas.py + arenas.vy * (c.dt * h)
        d2 = (ox[:, None, :] - a[..., 0:1]) ** 2 + (oy[:, None, :] - a[..., 1:2]) ** 2
        d = np.sqrt(np.where(arenas.alive[:, None, :], d2, np.inf).min(axis=2)) - 2 * c.radius
        score = np.minimum(score, d * (horizon[0] / h) ** 0.5)
    cx, cy = c.centre
    end = p + moves[None] * np.minimum(horizon[-1], frames_left)[..., None]
    outward = np.hypot(end[..., 0] - cx, end[..., 1] - cy) / c.size
    safe = np.minimum(score, 2.0 * c.radius)                    # beyond that, clearance is enough
    return np.argmax(safe + 4.0 * outward, axis=1)


__all__ = ["heuristic_actions"]
