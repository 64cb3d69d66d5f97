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

"""The training loop: world → observation → agent → action → world, for every pool and agent.

:func:`run` drives a pool (:mod:`gridnav_ros.core.worlds.pool`: K grid worlds, Gymnasium
environments or arenas) with a learner (:mod:`gridnav_ros.core.training.learners`), in named
stages::

    a = learner.act()                                       # act
    obs, r, terminated, truncated, info = pool.step(a)      # step (ended envs reset in the same step)
    learner.feedback(obs, info["final_obs"], r, ...)        # store and learn
    records of the episodes that ended                      # in env order; scored, then handed on
    learner.restart(ended, episode numbers)                 # their next episodes begin

Episodes are numbered in the order they end.  The run stops when ``episodes`` have ended (the
episodes still running then are dropped), after ``steps`` environment steps (of the K together), or
when ``stop()`` says so after a step.  A tabular agent in one world (the compiled path plays whole
episodes; its Python path does the same, so the result does not depend on a compiler) ends the episode
that crosses ``steps``.  In a pool of one, the run's last episode is not followed by a reset (as
the compiled path, and a run resumed from its checkpoint, expect: its next episode has not begun).
An episode's ``wall_time_s`` is the time since the previous episode ended (evaluation excluded),
so the records' times add up to the run's training time whatever K is.

A pool of one grid world with a tabular agent plays whole episodes in the compiled
:mod:`~gridnav_ros.core.agents.tabular_kernel` (same records, Q-table and generator states, bit for
bit).  :class:`EpisodeTally` is the one place an episode's counts become its record (the ROS
``agent_node`` keeps its tally here too); :func:`evaluate` plays a policy without learning.
"""

from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np

from ..agents.tabular import TabularAgent
from ..records.metrics import EpisodeEnd, EpisodeRecord, PolicyScorer
from ..worlds.pool import WorldPool
from ..worlds.rewards import Event
from .learners import make_learner

_COLLISION = int(Event.COLLISION)      # a plain int: numpy compares an enum member slowly


def episode_end(event: int, terminated: bool, survival: bool = False) -> tuple[bool, EpisodeEnd]:
    """``(success, end)`` of an episode whose last step had ``event``: the goal is a success; any other
    termination a failure (a collision, or a hole); the step limit a success where ``survival`` (seed
    004: surviving to the limit is the task), else a truncation.
    """
    if event == Event.GOAL:
        return True, EpisodeEnd.GOAL
    if terminated:
        return False, EpisodeEnd.COLLISION if event == Event.COLLISION else EpisodeEnd.HOLE
    return bool(survival), EpisodeEnd.TRUNCATED


class EpisodeTally:
    """Steps, return and collisions of K environments' current episodes, and their records.

    A few environments are counted in Python numbers, many in arrays: a numpy call costs more than
    a grid world's whole step.
    """

    def __init__(self, num_envs: int, survival: bool = False) -> None:
        self.survival, self._arrays = bool(survival), num_envs >= 8
        self.steps, self.returns, self.collisions = (
            (np.zeros(num_envs, np.int64), np.zeros(num_envs), np.zeros(num_envs, np.int64)) if self._arrays
            else ([0] * num_envs, [0.0] * num_envs, [0] * num_envs))
        self.starts: list[Any] = [None] * num_envs

    def begin(self, k: int, start: dict[str, Any] | None = None) -> None:
        self.steps[k], self.returns[k], self.collisions[k], self.starts[k] = 0, 0.0, 0, start

    def add(self, rewards, events) -> None:
        """Count one step of every environment."""
        if self._arrays:
            self.steps += 1
            self.returns += rewards
            self.collisions += np.equal(events, _COLLISION)
            return
        for k in range(len(self.steps)):
            self.steps[k] += 1
            self.returns[k] += rewards[k]
            self.collisions[k] += int(events[k] == _COLLISION)

    def record(self, k: int, episode: int, event: int, terminated: bool, epsilon: float, wall_time_s: float,
               **fields: Any) -> EpisodeRecord:
        """Environment ``k``'s episode that just ended (``episode``: its 1-based number)."""
        success, end = episode_end(event, terminated, self.survival)
        return EpisodeRecord(episode, int(self.steps[k]), float(self.returns[k]), success, int(self.collisions[k]),
                             float(epsilon), float(wall_time_s), end=end, start=self.starts[k], **fields)


def _score(rec: EpisodeRecord, scorer, agent, score=None) -> None:
    """The greedy policy's figures after ``rec``'s episode, from where it began (not timed: evaluation)."""
    start = rec.start["state"]
    rec.greedy_steps, rec.greedy_optimal = (score or scorer.score)(agent.q_values(), start)
    rec.extra["optimal_steps"] = scorer.optimal_from(start)


def run(pool, learner, *, episodes: int | None = None, steps: int | None = None,
        stop: Callable[[], bool] | None = None, callback: Callable[[EpisodeRecord], None] | None = None,
        start_episode: int = 0, scorer: PolicyScorer | None = None, kernel: bool = True) -> int:
    """Train ``learner`` in ``pool`` (see the module docstring); returns the episodes that ended.

    ``scorer`` scores the learner's greedy policy (its agent's ``q_values()``) after every episode,
    from where that episode began.  ``kernel``: play whole episodes compiled where the pool and agent
    allow it (:mod:`~gridnav_ros.core.agents.tabular_kernel`; a C compiler, or the library built
    already, and ``GRIDNAV_KERNEL`` not ``python``).
    """
    if episodes is None and steps is None and stop is None:
        raise ValueError("run needs episodes, steps or stop")
    if kernel:
        compiled = _compiled(pool, learner)
        if compiled is not None and episodes is not None:
            return _run_compiled(compiled, pool, learner, episodes, steps, stop, callback, start_episode, scorer)
    K = pool.num_envs
    tally = EpisodeTally(K, pool.survival)
    obs, info = pool.reset()
    for k in range(K):
        tally.begin(k, info["start"][k])
    learner.start(obs, np.arange(start_episode, start_episode + K))
    begun = start_episode + K          # the next episode's 0-based number
    done = taken = 0
    last = time.perf_counter()
    upcoming = np.zeros(K, dtype=np.int64)
    whole = steps is not None and _whole_episodes(pool, learner)
    last_one = K == 1 and (episodes is not None or whole)   # one env: its episode that ends the run is not followed
    while True:
        actions = learner.act()
        final_step = last_one and (episodes is not None and done + 1 >= episodes or whole and taken + 1 >= steps)
        obs, rewards, terminated, truncated, info = pool.step(actions, autoreset=not final_step)
        learner.feedback(obs, info["final_obs"], rewards, terminated, truncated)
        tally.add(rewards, info["event"])
        taken += K
        ends = (terminated | truncated).nonzero()[0]      # not .any(): a bool reduction costs microseconds
        if len(ends):
            now = time.perf_counter()
            events = info["event"]
            for k in ends:
                done += 1
                rec = tally.record(k, start_episode + done, int(events[k]), bool(terminated[k]),
                                   learner.epsilon(k), now - last, extra=pool.extra(k))
                if scorer is not None:
                    _score(rec, scorer, learner.agent)
                if callback is not None:
                    callback(rec)
                now = last = time.perf_counter()
                if episodes is not None and done >= episodes or final_step:
                    learner.finish(start_episode + done)
                    return done
                tally.begin(k, info["start"][k])
                upcoming[k] = begun
                begun += 1
            learner.restart(terminated | truncated, upcoming)
        if steps is not None and taken >= steps and not whole or stop is not None and stop():
            learner.finish(start_episode + done)
            return done


def _whole_episodes(pool, learner) -> bool:
    """Whether a step budget ends at the end of the episode that crosses it: a tabular agent in one world."""
    return isinstance(pool, WorldPool) and pool.num_envs == 1 and type(getattr(learner, "agent", None)) is TabularAgent


def _compiled(pool, learner):
    """The compiled episode runner for this pool and learner, or None where only the Python path runs."""
    if not _whole_episodes(pool, learner) or not getattr(learner, "learn", False):
        return None
    from ..agents import tabular_kernel as tk

    world, agent = pool.world, learner.agent
    if not tk.supports(world, agent):
        return None
    return tk.CompiledEpisodes(world, agent)


def _run_compiled(runner, pool, learner, episodes, steps, stop, callback, start_episode, scorer) -> int:
    from ..agents import tabular_kernel as tk

    world, agent = runner.world, runner.agent
    score, taken = None, 0
    if scorer is not None:
        score = tk.KernelScorer(scorer).score if tk.KernelScorer.usable(scorer) else scorer.score
    for done in range(1, episodes + 1):
        rec = runner(world, agent, start_episode + done - 1)
        pool.between_episodes()
        if scorer is not None:
            _score(rec, scorer, agent, score)
        if callback is not None:
            callback(rec)
        taken += rec.steps
        if stop is not None and stop() or steps is not None and taken >= steps:
            return done
    return episodes


def train(world, agent, episodes: int, *, scorer: PolicyScorer | None = None,
          callback: Callable[[EpisodeRecord], None] | None = None, stop: Callable[[], bool] | None = None,
          start_episode: int = 0, keep: bool = True, kernel: bool = True) -> list[EpisodeRecord]:
    """:func:`run` ``agent`` in one ``world`` for ``episodes`` episodes; returns their records (``keep``)."""
    records: list[EpisodeRecord] = []

    def collect(rec: EpisodeRecord) -> None:
        if keep:
            records.append(rec)
        if callback is not None:
            callback(rec)

    run(WorldPool([world]), make_learner(agent), episodes=episodes, callback=collect, stop=stop,
        start_episode=start_episode, scorer=scorer, kernel=kernel)
    return records


def evaluate(pool, act: Callable[[np.ndarray], np.ndarray], episodes: int, *,
             on_step: Callable[[Any], None] | None = None) -> dict[str, np.ndarray]:
    """Play ``act`` (observations -> actions, no learning) in ``pool`` until ``episodes`` episodes ended.

    An environment begins a new episode only while more are owed, so with ``pool.num_envs ==
    episodes`` every environment plays exactly its first episode (short ones are not over-counted).
    Returns the episodes' ``steps``, ``returns`` and ``success`` (arrays in the order they ended);
    ``on_step(pool)`` is called after the first reset and after every step (trajectory snapshots).
    """
    K = pool.num_envs
    obs, _ = pool.reset()
    if on_step is not None:
        on_step(pool)
    tally = EpisodeTally(K, pool.survival)
    active = np.ones(K, dtype=bool)
    owed = episodes - K                 # episodes still to begin
    out: dict[str, list] = {"steps": [], "returns": [], "success": []}
    while len(out["steps"]) < episodes:
        obs, rewards, terminated, truncated, info = pool.step(act(obs))
        tally.add(rewards, info["event"])
        if on_step is not None:
            on_step(pool)
        again = np.zeros(K, dtype=bool)
        for k in np.flatnonzero((terminated | truncated) & active):
            success, _ = episode_end(int(info["event"][k]), bool(terminated[k]), pool.survival)
            out["steps"].append(int(tally.steps[k]))
            out["returns"].append(float(tally.returns[k]))
            out["success"].append(success)
            tally.begin(k)
            if owed > 0:
                owed -= 1
                again[k] = True
            else:
                active[k] = False
        if not pool.autoreset and again.any():      # the others stay as they ended
            obs = pool.reset_envs(again)
    return {key: np.asarray(v[:episodes]) for key, v in out.items()}


__all__ = ["EpisodeTally", "episode_end", "evaluate", "run", "train"]
