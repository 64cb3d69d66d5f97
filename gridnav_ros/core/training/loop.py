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

"""The headless training loop: world → observation → agent → action → world.

:func:`run_episode` plays one episode and returns its :class:`EpisodeRecord`;
:func:`train` runs many, scoring the greedy policy after each against the
exact optimum (:class:`~gridnav_ros.core.records.metrics.PolicyScorer`), and calls an
optional callback with each record (progress bars, JSONL writers, ROS
publishers).  The ROS ``agent_node`` drives the same agent methods in the
same order, which is why a lock-step ROS run reproduces a headless one.
"""

from __future__ import annotations

import time
from typing import Callable

from ..agents.tabular import TabularAgent
from ..records.metrics import EpisodeEnd, EpisodeRecord, PolicyScorer, describe_start
from ..worlds.rewards import Event


def run_episode(world, agent, episode: int, learn: bool = True) -> EpisodeRecord:
    """Play episode ``episode`` (0-based index); the record says ``episode + 1``."""
    t0 = time.perf_counter()
    agent.begin_episode(episode)
    s, _ = world.reset()
    start = s
    ret, steps, collisions, success = 0.0, 0, 0, False
    while True:
        a = agent.act(s)
        s2, r, terminated, truncated, info = world.step(a)
        if learn:
            agent.observe(s, a, r, s2, terminated, truncated)
        ret += r
        steps += 1
        event = info["event"]
        collisions += event == Event.COLLISION
        s = s2
        if terminated or truncated:
            success = event == Event.GOAL
            break
    end = EpisodeEnd.GOAL if success else EpisodeEnd.HOLE if terminated else EpisodeEnd.TRUNCATED
    return EpisodeRecord(episode + 1, steps, float(ret), bool(success), int(collisions),
                         float(agent.epsilon), time.perf_counter() - t0, end=end,
                         start=describe_start(world, start))


def train(world, agent, episodes: int, *, scorer: PolicyScorer | None = None,
          callback: Callable[[EpisodeRecord], None] | None = None,
          start_episode: int = 0, keep: bool = True, kernel: bool = True) -> list[EpisodeRecord]:
    """Train ``agent`` for ``episodes`` episodes; returns every record (``keep``), else none.

    ``keep=False`` holds no record in memory (a long run would grow without bound;
    ``callback`` sees each one, and the run folder has them on disk).

    ``kernel``: play the episodes (and score deterministic worlds) in the compiled
    :mod:`~gridnav_ros.core.agents.tabular_kernel` where it supports the world and agent --
    the same records, Q-table and generator states as the Python loop, so the two
    may take turns within a run.  True (default): where it can run (a C compiler,
    or the library already built; ``GRIDNAV_KERNEL`` not ``python``); False: never.
    """
    play, score = run_episode, (scorer.score if scorer is not None else None)
    if kernel and type(agent) is TabularAgent:
        from ..agents import tabular_kernel as tk

        if tk.supports(world, agent):
            play = tk.EpisodeRunner(world, agent)
            if scorer is not None and tk.KernelScorer.usable(scorer):
                score = tk.KernelScorer(scorer).score
    records = []
    for ep in range(start_episode, start_episode + episodes):
        rec = play(world, agent, ep)
        if scorer is not None:      # from where the episode began; not timed: evaluation
            start = rec.start["state"]
            rec.greedy_steps, rec.greedy_optimal = score(agent.q_values(), start)
            rec.extra["optimal_steps"] = scorer.optimal_from(start)
        if keep:
            records.append(rec)
        if callback is not None:
            callback(rec)
    return records
