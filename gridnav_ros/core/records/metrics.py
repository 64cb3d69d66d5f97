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

"""Per-episode records, policy scoring against the exact optimum, and run summaries.

The one definition of each figure -- ``optimal_steps`` (:meth:`GridWorld.optimal_steps
<gridnav_ros.core.worlds.gridworld.GridWorld.optimal_steps>`), ``greedy_steps`` and
``greedy_optimal`` (:class:`PolicyScorer`; in a stochastic world V^π(start) within
1e-3·max(1, |V*(start)|) of V*(start)), ``convergence_episode``, ``thesis_convergence_episode``,
``success_rate``, ``max_return`` -- is here; README.md, Metrics, states them in words.
"""

from __future__ import annotations

import enum
import itertools
import math
from collections import deque
from dataclasses import dataclass, field, fields
from typing import Any, Iterable

import numpy as np

from ..worlds.mdp import greedy_path, greedy_path_length, mdp_shortest_path, policy_evaluation, value_iteration


class EpisodeEnd(str, enum.Enum):
    """Why an episode ended."""

    GOAL = "goal"
    HOLE = "hole"                # a terminal failure (a hole, a terminating non-goal state)
    TRUNCATED = "truncated"      # the step limit
    STOPPED = "stopped"          # training was stopped in the middle of it (shutdown, a new goal)
    STUCK = "stuck"              # a real robot made no progress on the same move several times
    COLLISION = "collision"      # the arena: an obstacle hit the agent


@dataclass
class EpisodeRecord:
    """What one episode did: the one record of ``gridnav train``, the agent node and the trainer.

    ``return_`` is serialised as ``return``.  Headless runs leave ``sim_time_s``,
    ``start`` and ``time`` unset; the agent node fills them (sim time from the
    odometry stamps, the start cell (and heading), the UNIX time at the end).
    ``extra`` carries any other keys through :meth:`to_dict` / :meth:`from_dict`.
    """

    episode: int
    steps: int
    return_: float
    success: bool
    collisions: int
    epsilon: float
    wall_time_s: float
    greedy_steps: int | None = None
    greedy_optimal: bool | None = None
    end: EpisodeEnd | None = None
    sim_time_s: float | None = None
    start: dict[str, Any] | None = None
    time: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        ordered = {k: getattr(self, a) for k, a in _ATTRIBUTES}      # in RECORD_FIELDS' order
        ordered["end"] = None if self.end is None else EpisodeEnd(self.end).value
        ordered.update(self.extra)
        return ordered

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "EpisodeRecord":
        """The record of a dict written by :meth:`to_dict` (a ConfigError names a bad field)."""
        from ..base.errors import ConfigError

        d = dict(d)
        try:
            rec = cls(int(d.pop("episode")), int(d.pop("steps")), float(d.pop("return")),
                      bool(d.pop("success")), int(d.pop("collisions")), float(d.pop("epsilon")),
                      float(d.pop("wall_time_s")))
            for name in ("greedy_steps", "sim_time_s", "time"):
                value = d.pop(name, None)
                if value is not None:
                    setattr(rec, name, (int if name == "greedy_steps" else float)(value))
            optimal = d.pop("greedy_optimal", None)
            rec.greedy_optimal = None if optimal is None else bool(optimal)
            end = d.pop("end", None)
            rec.end = None if end is None else EpisodeEnd(end)
            start = d.pop("start", None)
            rec.start = dict(start) if start is not None else None
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"not an episode record: {type(exc).__name__}: {exc}") from None
        rec.extra = d
        return rec


RECORD_FIELDS = ("episode", "steps", "return", "success", "collisions", "epsilon", "wall_time_s",
                 "greedy_steps", "greedy_optimal", "end", "sim_time_s", "start", "time")
"""The keys of :meth:`EpisodeRecord.to_dict`, in order (before ``extra``)."""
_ATTRIBUTES = tuple((k, "return_" if k == "return" else k) for k in RECORD_FIELDS)
assert {a for _, a in _ATTRIBUTES} == {f.name for f in fields(EpisodeRecord)} - {"extra"}


class PolicyScorer:
    """Scores a Q-table's greedy policy against the world's exact optimum.

    Every figure is from a start state: by default the world's start, or the
    state an episode really began in (``start``: random starts, a robot that
    starts wherever it stands), so ``optimal_steps``, ``greedy_steps`` and
    ``greedy_optimal`` of an episode are all measured from the same place.
    """

    def __init__(self, world, gamma: float) -> None:
        self.world = world
        self.mdp = world.mdp()
        self.start = world.start_state
        self.is_goal = world.is_goal
        self.deterministic = self.mdp.deterministic
        self._optimal: dict[int, int | None] = {}
        self.optimal_steps = self.optimal_from(self.start)
        self.max_steps = max(world.max_steps or 0, 4 * self.mdp.n_states)
        self.gamma = gamma
        self._V = None
        if not self.deterministic:
            self._V, _, _ = value_iteration(self.mdp, gamma, tol=1e-9)

    def optimal_from(self, start: int) -> int | None:
        """The world's ``optimal_steps`` from ``start`` (cached)."""
        start = int(start)
        if start not in self._optimal:
            self._optimal[start] = self.world.optimal_steps(start)
        return self._optimal[start]

    def greedy_steps(self, Q: np.ndarray, start: int | None = None) -> int | None:
        s = self.start if start is None else int(start)
        return greedy_path_length(self.mdp, Q, s, self.is_goal, self.max_steps)

    def greedy_path(self, Q: np.ndarray, start: int | None = None) -> tuple[list[int], bool]:
        """The states of ``Q``'s greedy path from ``start`` (the one :meth:`greedy_steps` counts)
        and whether it reaches the goal.
        """
        s = self.start if start is None else int(start)
        return greedy_path(self.mdp, Q, s, self.is_goal, self.max_steps)

    def optimal_path(self) -> list[int] | None:
        """The states of a shortest path from the start (BFS over the exact model; ``optimal_steps`` moves)."""
        return mdp_shortest_path(self.mdp, self.start, self.is_goal)

    def score(self, Q: np.ndarray, start: int | None = None) -> tuple[int | None, bool]:
        """``(greedy_steps, greedy_optimal)`` of ``Q``'s greedy policy from ``start``."""
        s = self.start if start is None else int(start)
        steps = self.greedy_steps(Q, s)
        if self.deterministic:
            return steps, steps is not None and steps == self.optimal_from(s)
        v_star = float(self._V[s])
        v = float(policy_evaluation(self.mdp, np.argmax(Q, axis=1), self.gamma, tol=1e-9)[s])
        return steps, bool(v >= v_star - 1e-3 * max(1.0, abs(v_star)))


class Streak:
    """The start of the current unbroken run of true flags (the "optimal streak").

    :meth:`update` takes one flag and the index it belongs to (an episode
    number) and returns the index at which the current run of true flags
    began, or None after a false flag.  A flag of None (not scored) leaves the
    streak as it is when ``skip_none``, else it breaks it.  This is the one
    definition behind ``convergence_episode`` and every "from which episode on
    did it stay good" figure of the studies and benchmarks.
    """

    def __init__(self, skip_none: bool = False) -> None:
        self.skip_none = skip_none
        self.start: int | None = None
        self.length = 0

    def update(self, flag: bool | None, index: int) -> int | None:
        if flag is None and self.skip_none:
            return self.start
        if flag:
            if self.start is None:
                self.start = index
            self.length += 1
        else:
            self.start, self.length = None, 0
        return self.start


def streak_start(flags: Iterable[bool | None], indices: Iterable[int] | None = None,
                 skip_none: bool = False) -> int | None:
    """Where the final unbroken run of true ``flags`` began (1-based, or from ``indices``).

    None if the last (scored) flag is false.
    """
    streak = Streak(skip_none)
    for i, flag in zip(indices if indices is not None else itertools.count(1), flags):
        streak.update(flag, i)
    return streak.start


class ConvergenceTracker:
    """Online convergence episode and moving-window statistics over records."""

    def __init__(self, window: int = 100) -> None:
        self.window = int(window)
        self._success: deque[bool] = deque(maxlen=self.window)
        self._returns: deque[float] = deque(maxlen=self.window)
        self._streak = Streak()

    @property
    def streak_start(self) -> int | None:
        return self._streak.start

    def update(self, rec: EpisodeRecord) -> dict[str, Any]:
        self._success.append(bool(rec.success))
        self._returns.append(float(rec.return_))
        self._streak.update(bool(rec.greedy_optimal), rec.episode)
        return {"success_rate": sum(self._success) / len(self._success),
                "mean_return": sum(self._returns) / len(self._returns),
                "convergence_episode": self._streak.start}


class RunSummary:
    """The run summary, accumulated one record at a time (memory does not grow with the run).

    :meth:`add` feeds one record and returns its moving-window figures
    (``success_rate``, ``mean_return``, ``convergence_episode``: the
    :class:`ConvergenceTracker` of the run); :meth:`result` gives seed 003's
    Table 4.3 measures and the gap to the optimum.  ``gridnav train``, the
    trainer node and :func:`summarize` all compute the summary here, so a
    headless run and a ROS run of the same seed report the same figures
    (:data:`RESULT_FIELDS`).
    """

    @classmethod
    def of_records(cls, records, window: int = 100) -> "RunSummary":
        """A summary fed with records as ``episodes.jsonl`` holds them (resuming a run folder)."""
        summary = cls(window)
        for r in records:
            summary.add(EpisodeRecord.from_dict({k: v for k, v in r.items() if k in RECORD_FIELDS}))
        return summary

    def __init__(self, window: int = 100, tail: int = 100) -> None:
        self.tracker = ConvergenceTracker(window)
        self._tail: deque[float] = deque(maxlen=tail)
        self.episodes = self.successes = self.total_steps = self.collisions = 0
        self.max_return = -math.inf
        self.wall_time_s = 0.0
        self._best_steps: int | None = None
        self.thesis_convergence_episode: int | None = None
        self._wall_at_streak: float | None = None
        self.last: EpisodeRecord | None = None

    def add(self, rec: EpisodeRecord) -> dict[str, Any]:
        stats = self.tracker.update(rec)
        self.episodes += 1
        self.successes += bool(rec.success)
        self.total_steps += int(rec.steps)
        self.collisions += int(rec.collisions)
        self.max_return = max(self.max_return, float(rec.return_))
        self._tail.append(float(rec.return_))
        self.wall_time_s += float(rec.wall_time_s)
        if rec.success and (self._best_steps is None or rec.steps < self._best_steps):
            self._best_steps, self.thesis_convergence_episode = int(rec.steps), rec.episode
        if stats["convergence_episode"] == rec.episode:      # a streak began with this episode
            self._wall_at_streak = self.wall_time_s
        self.last = rec
        return stats

    def result(self, *, optimal_steps: int | None, final_greedy_steps: int | None,
               **context: Any) -> dict[str, Any]:
        conv = self.tracker.streak_start
        gap = (final_greedy_steps - optimal_steps
               if final_greedy_steps is not None and optimal_steps is not None else None)
        out = dict(context)
        out.update({
            "episodes": self.episodes,
            "convergence_episode": conv,
            "thesis_convergence_episode": self.thesis_convergence_episode,
            "success_rate": self.successes / self.episodes if self.episodes else 0.0,
            "max_return": self.max_return,
            "final_mean_return": float(np.mean(self._tail)) if self._tail else None,
            "greedy_steps": final_greedy_steps,
            "optimal_steps": optimal_steps,
            "greedy_gap": gap,
            "total_steps": self.total_steps,
            "collisions": self.collisions,
            "wall_time_s": self.wall_time_s,
            "time_to_converge_s": self._wall_at_streak if conv else None,
        })
        return out


#: The summary figures that depend only on the seed and the settings (not on timing or
#: transport): a headless run and a lock-step ROS run of one seed agree on all of them.
RESULT_FIELDS = ("episodes", "convergence_episode", "thesis_convergence_episode", "success_rate",
                 "max_return", "final_mean_return", "greedy_steps", "optimal_steps", "greedy_gap",
                 "total_steps", "collisions")


def summarize(records: Iterable[EpisodeRecord], *, optimal_steps: int | None,
              final_greedy_steps: int | None, **context: Any) -> dict[str, Any]:
    """The run summary of ``records`` (:class:`RunSummary` over them)."""
    acc = RunSummary()
    for r in records:
        acc.add(r)
    return acc.result(optimal_steps=optimal_steps, final_greedy_steps=final_greedy_steps, **context)
