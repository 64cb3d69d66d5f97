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

"""Parallel actors (seed 004, section 3.2.2.6): one learner, K copies of the world.

:func:`train_parallel` steps ``K`` worlds in lock-step.  Each step, the
actions of all K actors come from **one** batched forward pass of the online
network (:meth:`DQNAgent.act_batch`); each actor's transition goes into the
shared replay buffer through its own n-step window, and learning happens as
in :meth:`DQNAgent.observe` (``train_freq`` counts transitions of all
actors, so the replay ratio -- updates per transition -- does not change
with K).  Everything runs in one process: on a 2-core machine the win is the
batched forward pass, not extra cores.

Episodes are numbered in the order they *finish*; the episode an actor
starts uses ε of the number of episodes started before it.  Exactly
``episodes`` episodes are played: once that many have started, actors that
finish stop.  With K = 1 the run is identical to
:func:`gridnav_ros.core.training.loop.train` with the same seeds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ...base.errors import ConfigError
from ...records.metrics import EpisodeRecord, PolicyScorer
from ...worlds.rewards import Event


@dataclass
class _Actor:
    state: int = 0
    epsilon: float = 0.0
    ret: float = 0.0
    steps: int = 0
    collisions: int = 0
    active: bool = True


def train_parallel(worlds: Sequence, agent, episodes: int, *, scorer: PolicyScorer | None = None,
                   callback: Callable[[EpisodeRecord], None] | None = None, start_episode: int = 0,
                   learn: bool = True) -> list[EpisodeRecord]:
    """Play ``episodes`` episodes spread over the ``worlds`` (K actors); returns the records.

    ``scorer`` scores the greedy policy after every finished episode (not
    timed); a record's ``wall_time_s`` is the time since the previous episode
    finished, so the records' times add up to the run's.  ``learn=False``
    only collects (no storing, no updates): the pure acting throughput.
    """
    if not worlds:
        raise ConfigError("train_parallel needs at least one world")
    if int(episodes) < 1:
        raise ConfigError(f"episodes={episodes!r} must be at least 1")
    started, end = int(start_episode), int(start_episode) + int(episodes)
    actors = [_Actor() for _ in worlds]
    for k, world in enumerate(worlds):
        if started < end:
            _start(agent, world, actors[k], started, k)
            started += 1
        else:
            actors[k].active = False
    records: list[EpisodeRecord] = []
    t_last = time.perf_counter()
    while any(a.active for a in actors):
        live = [k for k, a in enumerate(actors) if a.active]
        acts = agent.act_batch([actors[k].state for k in live], [actors[k].epsilon for k in live])
        for k, action in zip(live, acts):
            actor, world = actors[k], worlds[k]
            s = actor.state
            s2, r, terminated, truncated, info = world.step(int(action))
            if learn:
                agent.observe(s, int(action), r, s2, terminated, truncated, actor=k)
            actor.state = s2
            actor.ret += r
            actor.steps += 1
            actor.collisions += info["event"] == Event.COLLISION
            if not (terminated or truncated):
                continue
            now = time.perf_counter()
            rec = EpisodeRecord(start_episode + len(records) + 1, actor.steps, float(actor.ret),
                                info["event"] == Event.GOAL, int(actor.collisions), float(actor.epsilon),
                                now - t_last)
            if scorer is not None:
                rec.greedy_steps, rec.greedy_optimal = scorer.score(agent.q_values())
            records.append(rec)
            if callback is not None:
                callback(rec)
            if started < end:
                _start(agent, world, actor, started, k)
                started += 1
            else:
                actor.active = False
            t_last = time.perf_counter()
    return records


def _start(agent, world, actor: _Actor, episode: int, k: int) -> None:
    agent.begin_episode(episode, actor=k)
    s, _ = world.reset()
    actor.state, actor.epsilon = int(s), float(agent.epsilon)
    actor.ret, actor.steps, actor.collisions, actor.active = 0.0, 0, 0, True


def collect_throughput(worlds: Sequence, agent, steps: int) -> float:
    """Environment steps per second of acting alone (batched ε-greedy, no learning)."""
    actors = [int(w.reset()[0]) for w in worlds]
    eps = np.full(len(worlds), float(agent.epsilon))
    t0 = time.perf_counter()
    done = 0
    while done < steps:
        acts = agent.act_batch(actors, eps)
        for k, (world, action) in enumerate(zip(worlds, acts)):
            s2, _, terminated, truncated, _ = world.step(int(action))
            actors[k] = int(world.reset()[0]) if (terminated or truncated) else int(s2)
        done += len(worlds)
    return done / (time.perf_counter() - t0)
