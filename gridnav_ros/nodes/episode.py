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

"""One episode driven by observations instead of ``world.step`` (no rclpy).

:class:`EpisodeRunner` makes exactly the agent calls of
:func:`gridnav_ros.core.training.loop.run_episode`, in the same order::

    agent.begin_episode(ep); a = agent.act(s)
    loop: (robot moves) s2 observed -> r, terminated from the world model
          agent.observe(s, a, r, s2, terminated, truncated); a = agent.act(s2)

so with the same agent seed and the same observed states it produces the same
actions, updates and records as a headless run.  Truncation follows the
world's rule: not terminated and ``steps >= max_steps``.
"""

from __future__ import annotations

import time

from ..core.records.metrics import EpisodeEnd, EpisodeRecord
from ..core.worlds.rewards import Event
from .worlds import OutcomeTable


class EpisodeRunner:
    """Learner side of one episode at a time (see the module docstring)."""

    def __init__(self, agent, table: OutcomeTable, max_steps: int | None, learn: bool = True) -> None:
        self.agent = agent
        self.table = table
        self.max_steps = max_steps
        self.learn = learn
        self.active = False
        self.episode = 0
        self.state = self.action = -1
        self._reset_counters(0.0)

    def _reset_counters(self, sim_time: float) -> None:
        self.steps = 0
        self.ret = 0.0
        self.collisions = 0
        self._t0 = time.perf_counter()
        self._sim0 = sim_time
        self._sim = sim_time

    def begin(self, episode: int, state: int, sim_time: float = 0.0) -> int:
        """Start episode ``episode`` (0-based) in ``state``; returns the first action."""
        self.agent.begin_episode(episode)
        self.episode = episode
        self.active = True
        self._reset_counters(sim_time)
        self.start_state = state
        self.state = state
        self.action = self.agent.act(state)
        return self.action

    def step(self, s2: int, sim_time: float = 0.0) -> int | None:
        """The robot was observed in ``s2`` after the last action: learn; the next action or None (ended)."""
        s, a = self.state, self.action
        r, terminated, event = self.table.lookup(s, a, s2)
        self.steps += 1
        truncated = (not terminated) and self.max_steps is not None and self.steps >= self.max_steps
        if self.learn:
            self.agent.observe(s, a, r, s2, terminated, truncated)
        self.ret += r
        if event == Event.COLLISION:
            self.collisions += 1
        self._sim = sim_time
        self.state = s2
        if terminated or truncated:
            self.active = False
            self._end = (EpisodeEnd.GOAL if event == Event.GOAL else
                         EpisodeEnd.HOLE if terminated else EpisodeEnd.TRUNCATED)
            return None
        self.action = self.agent.act(s2)
        return self.action

    def stop(self, end: EpisodeEnd = EpisodeEnd.STOPPED) -> None:
        """End the running episode early: ``stopped`` (shutdown, a new goal) or ``stuck``."""
        if self.active:
            self.active = False
            self._end = end

    def result(self) -> EpisodeRecord:
        """The record of the episode that just ended (``episode`` is 1-based)."""
        return EpisodeRecord(self.episode + 1, self.steps, float(self.ret),
                             self._end == EpisodeEnd.GOAL, self.collisions,
                             float(self.agent.epsilon), time.perf_counter() - self._t0,
                             end=self._end, sim_time_s=self._sim - self._sim0, time=time.time())
