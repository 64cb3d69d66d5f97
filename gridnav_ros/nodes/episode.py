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


"""One episode driven by observations instead of a pool's step (no rclpy).

:class:`ObservedEpisode` drives the training loop's own learner
(:func:`~gridnav_ros.core.training.learners.make_learner`) and keeps the loop's episode
tally (:class:`~gridnav_ros.core.training.loop.EpisodeTally`), making the calls of
:func:`gridnav_ros.core.training.loop.run` in the same order::

    learner.start([s], [episode]); a = learner.act()
    loop: (robot moves) s2 observed -> r, terminated from the world model
          learner.feedback([s2], [s2], [r], [terminated], [truncated]); a = learner.act()

so with the same agent seed and the same observed states it produces the same
actions, updates and records as a headless run.  Truncation follows the
world's rule: not terminated and ``steps >= max_steps``.
"""

from __future__ import annotations

import time

import numpy as np

from ..core.records.metrics import EpisodeEnd, EpisodeRecord
from ..core.training.learners import make_learner
from ..core.training.loop import EpisodeTally, episode_end
from .worlds import OutcomeTable


class ObservedEpisode:
    """The learner's side of one episode at a time (see the module docstring)."""

    def __init__(self, agent, table: OutcomeTable, max_steps: int | None, learn: bool = True) -> None:
        self.agent = agent
        self.learner = make_learner(agent, 1, learn=learn)
        self.tally = EpisodeTally(1)
        self.table = table
        self.max_steps = max_steps
        self.active = False
        self.episode = 0
        self.state = self.action = -1
        self.start_state = -1
        self._end = EpisodeEnd.STOPPED
        self._event = 0
        self._t0 = time.perf_counter()
        self._sim0 = self._sim = 0.0

    @property
    def steps(self) -> int:
        """The running (or last) episode's steps so far."""
        return int(self.tally.steps[0])

    @property
    def collisions(self) -> int:
        """The running (or last) episode's blocked moves so far."""
        return int(self.tally.collisions[0])

    def begin(self, episode: int, state: int, sim_time: float = 0.0) -> int:
        """Start episode ``episode`` (0-based) in ``state``; returns the first action."""
        self.learner.start(np.array([state], dtype=np.int64), [episode])
        self.tally.begin(0)
        self.episode = episode
        self.active = True
        self._t0 = time.perf_counter()
        self._sim0 = self._sim = sim_time
        self.start_state = self.state = state
        self.action = int(self.learner.act()[0])
        return self.action

    def step(self, s2: int, sim_time: float = 0.0) -> int | None:
        """The robot was observed in ``s2`` after the last action: learn; the next action or None (ended)."""
        r, terminated, event = self.table.lookup(self.state, self.action, s2)
        truncated = (not terminated) and self.max_steps is not None and self.steps + 1 >= self.max_steps
        obs = np.array([s2], dtype=np.int64)
        self.learner.feedback(obs, obs, np.array([r]), np.array([terminated]), np.array([truncated]))
        self.tally.add(np.array([r]), [event])
        self._sim = sim_time
        self.state = s2
        if terminated or truncated:
            self.active = False
            self._event = int(event)
            self._end = episode_end(int(event), bool(terminated))[1]
            return None
        self.action = int(self.learner.act()[0])
        return self.action

    def stop(self, end: EpisodeEnd = EpisodeEnd.STOPPED) -> None:
        """End the running episode early: ``stopped`` (shutdown, a new goal) or ``stuck``."""
        if self.active:
            self.active = False
            self._end = end

    def result(self) -> EpisodeRecord:
        """The record of the episode that just ended (``episode`` is 1-based)."""
        rec = self.tally.record(0, self.episode + 1, self._event, self._end is EpisodeEnd.HOLE,
                                self.learner.epsilon(0), time.perf_counter() - self._t0,
                                sim_time_s=self._sim - self._sim0, time=time.time())
        rec.end, rec.success = self._end, self._end is EpisodeEnd.GOAL
        return rec
