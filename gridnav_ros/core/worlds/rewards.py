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

"""Reward functions, selectable by name.

Every world step ends in one :class:`Event`; a reward maps the event and the
distance to the goal before and after the step to a number.

=============  =================================================================
name           reward
=============  =================================================================
``thesis``     seed 003's potential shaping: −0.1 × Euclidean distance (in cells)
               from the new cell to the goal each step, −10 for hitting an
               obstacle or wall (or falling in a hole), +10 for reaching the goal
``step``       seed 000's: −1 per step, +100 at the goal (``goal`` is a parameter:
               the linear track uses +2)
``closer``     seed 001's: +1 when the move ends closer to the goal (Euclidean),
               −1 when it ends farther or at the same distance
``sparse``     +1 at the goal, 0 otherwise (FrozenLake's)
``goal_step``  gym-pathfinding's: +1 at the goal, −0.01 for every other step
               (the reward behind seed 003's returns: 1 − 0.01·(actions − 1))
=============  =================================================================

Stepping on a cliff cell always gives the world's ``cliff_penalty`` (−100 by
default), whatever the reward.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from ..base.errors import ConfigError


class Event(enum.IntEnum):
    """What one step did."""

    MOVE = 0        # moved (or was pushed) to a free cell
    COLLISION = 1   # bumped an obstacle or a bounded edge and stayed in place
    GOAL = 2        # entered the goal: the episode ends, a success
    HOLE = 3        # fell in a hole: the episode ends, a failure
    CLIFF = 4       # stepped on a cliff: penalty, sent back to the start


@dataclass(frozen=True)
class Reward:
    """A reward function: ``reward(event, dist_before, dist_after)``.

    ``kind`` is ``"distance"`` (``step`` × distance after the move),
    ``"constant"`` (``step`` per move) or ``"closer"`` (±``step``).
    """

    name: str
    kind: str
    step: float
    goal: float
    collision: float | None = None   # None: a collision is scored as a move
    hole: float = 0.0

    def __call__(self, event: Event, dist_before: float, dist_after: float) -> float:
        if event == Event.GOAL:
            return self.goal
        if event == Event.HOLE:
            return self.hole
        if event == Event.COLLISION and self.collision is not None:
            return self.collision
        if self.kind == "distance":
            return self.step * dist_after
        if self.kind == "closer":
            return self.step if dist_after < dist_before else -self.step
        return self.step


_REWARDS = {
    "thesis": dict(kind="distance", step=-0.1, goal=10.0, collision=-10.0, hole=-10.0),
    "step": dict(kind="constant", step=-1.0, goal=100.0, collision=None, hole=-1.0),
    "closer": dict(kind="closer", step=1.0, goal=1.0, collision=None, hole=-1.0),
    "sparse": dict(kind="constant", step=0.0, goal=1.0, collision=None, hole=0.0),
    "goal_step": dict(kind="constant", step=-0.01, goal=1.0, collision=None, hole=-0.01),
}

REWARD_NAMES = tuple(_REWARDS)


def make_reward(name: str, **overrides: float) -> Reward:
    """Build a reward by name; keyword arguments override its constants."""
    if isinstance(name, Reward):
        return name
    if name not in _REWARDS:
        raise ConfigError(f"unknown reward {name!r} (choose from {', '.join(REWARD_NAMES)})")
    params = dict(_REWARDS[name])
    for key, value in overrides.items():
        if key not in ("step", "goal", "collision", "hole"):
            raise ConfigError(f"reward {name!r} has no parameter {key!r}")
        params[key] = value
    return Reward(name=name, **params)
