"""Per-episode records, policy scoring against the exact optimum, and run summaries.

Definitions (the README repeats them):

* **optimal_steps** -- the fewest steps from the start to the goal in the
  world's exact model (:meth:`GridWorld.optimal_steps
  <gridnav_ros.core.env.GridWorld.optimal_steps>`: breadth-first search over
  the transitions of positive probability; in a deterministic world the
  shortest path on the map, in a windy or slippery one the fewest steps the
  luckiest run can take).  Every report of the figure -- ``gridnav train``,
  ``gridnav worlds``, the trainer node, the studies -- comes from that one method.
* **greedy_steps** -- steps the learned greedy policy (argmax Q, ties to the
  lowest action) takes from the start to the goal in the noise-free model, or
  None if it never gets there.
* **greedy_optimal** -- whether the greedy policy is optimal after an episode:
  in a deterministic world, ``greedy_steps == optimal_steps``; in a stochastic
  one, its value from the start V^π(start) is within 1e-3·max(1, |V*(start)|)
  of the optimum V*(start) (value iteration).
* **convergence_episode** -- the first episode E (1-based) such that the greedy
  policy was optimal after E and after every episode since.  While training
  runs it is the start of the current unbroken optimal streak, or None.
* **thesis_convergence_episode** -- seed 003's own measure (its appendix code):
  the first episode whose length equals the shortest successful episode of
  the run.
* **success_rate** -- fraction of episodes that reached the goal.
* **max_return** -- the largest undiscounted episode return of the run.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from dataclasses import asdict, dataclass, field
from typing import Any, Iterable

import numpy as np

from .mdp import greedy_path_length, mdp_shortest_steps, policy_evaluation, value_iteration


@dataclass
class EpisodeRecord:
    """What one episode did.  ``return_`` is serialised as ``return``."""

    episode: int
    steps: int
    return_: float
    success: bool
    collisions: int
    epsilon: float
    wall_time_s: float
    greedy_steps: int | None = None
    greedy_optimal: bool | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["return"] = d.pop("return_")
        d.update(d.pop("extra"))
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "EpisodeRecord":
        d = dict(d)
        known = {k: d.pop(k) for k in ("episode", "steps", "success", "collisions", "epsilon",
                                        "wall_time_s", "greedy_steps", "greedy_optimal") if k in d}
        return cls(return_=d.pop("return"), extra=d, **known)


class PolicyScorer:
    """Scores a Q-table's greedy policy against the world's exact optimum."""

    def __init__(self, world, gamma: float) -> None:
        self.mdp = world.mdp()
        self.start = world.start_state
        self.is_goal = world.is_goal
        self.deterministic = self.mdp.deterministic
        self.optimal_steps = world.optimal_steps()
        self.max_steps = max(world.max_steps or 0, 4 * self.mdp.n_states)
        self.gamma = gamma
        self._v_star = None
        if not self.deterministic:
            V, _, _ = value_iteration(self.mdp, gamma, tol=1e-9)
            self._v_star = float(V[self.start])

    def greedy_steps(self, Q: np.ndarray) -> int | None:
        return greedy_path_length(self.mdp, Q, self.start, self.is_goal, self.max_steps)

    def score(self, Q: np.ndarray) -> tuple[int | None, bool]:
        """``(greedy_steps, greedy_optimal)`` of ``Q``'s greedy policy."""
        steps = self.greedy_steps(Q)
        if self.deterministic:
            return steps, steps is not None and steps == self.optimal_steps
        v = float(policy_evaluation(self.mdp, np.argmax(Q, axis=1), self.gamma, tol=1e-9)[self.start])
        return steps, bool(v >= self._v_star - 1e-3 * max(1.0, abs(self._v_star)))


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


def summarize(records: Iterable[EpisodeRecord], *, optimal_steps: int | None,
              final_greedy_steps: int | None, **context: Any) -> dict[str, Any]:
    """The run summary: seed 003's Table 4.3 measures and the gap to the optimum."""
    recs = list(records)
    tracker = ConvergenceTracker()
    for r in recs:
        tracker.update(r)
    conv = tracker.streak_start
    succ_steps = [r.steps for r in recs if r.success]
    thesis_conv = None
    if succ_steps:
        best = min(succ_steps)
        thesis_conv = next(r.episode for r in recs if r.success and r.steps == best)
    wall = sum(r.wall_time_s for r in recs)
    time_to_conv = (sum(r.wall_time_s for r in recs if r.episode <= conv) if conv else None)
    gap = (final_greedy_steps - optimal_steps
           if final_greedy_steps is not None and optimal_steps is not None else None)
    out = dict(context)
    out.update({
        "episodes": len(recs),
        "convergence_episode": conv,
        "thesis_convergence_episode": thesis_conv,
        "success_rate": (sum(r.success for r in recs) / len(recs)) if recs else 0.0,
        "max_return": max((r.return_ for r in recs), default=-math.inf),
        "final_mean_return": (float(np.mean([r.return_ for r in recs[-100:]])) if recs else None),
        "greedy_steps": final_greedy_steps,
        "optimal_steps": optimal_steps,
        "greedy_gap": gap,
        "total_steps": sum(r.steps for r in recs),
        "collisions": sum(r.collisions for r in recs),
        "wall_time_s": wall,
        "time_to_converge_s": time_to_conv,
    })
    return out
