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

"""What every study uses: building agents, training seeded runs, scoring against the optimum.

A study trains one :class:`Run` per (setting, seed) with :func:`train_run`
and turns the runs into curves (``(seeds, episodes)`` arrays) and table
cells; each run that ends is told to :func:`runs_reported_to`'s listener (``gridnav experiment
run``'s progress) by :func:`report_run`.  The optimum always comes from the exact model: the world's
``optimal_steps()`` (BFS over the model, :func:`~gridnav_ros.core.worlds.mdp.optimal_steps`), value iteration
(:func:`~gridnav_ros.core.worlds.mdp.value_iteration`) and the greedy rollout of
Q* (:func:`rollout`).
"""

from __future__ import annotations

import math
import time
from collections import deque
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np

from ..core.agents.tabular import DEFAULT_PLANNING, EpsilonSchedule, TabularAgent
from ..core.worlds.mdp import TabularMDP, value_iteration
from ..core.records.metrics import EpisodeRecord, PolicyScorer, streak_start, summarize
from ..core.training.loop import train


# ------------------------------------------------------------------ agents

def agent_seed(seed: int, salt: int = 1) -> np.random.Generator:
    """The agent's generator for run ``seed`` (independent of the world's)."""
    return np.random.default_rng([int(seed), int(salt)])


def tabular_agent(world, algo: str, *, seed: int, alpha: float, gamma: float,
                  epsilon: EpsilonSchedule | float = 0.0, n_planning: int = 0,
                  q_init: float | tuple[float, float] = 0.0, planning: str = DEFAULT_PLANNING,
                  check: bool = True) -> TabularAgent:
    """A :class:`TabularAgent` for ``world``; ``q_init=(low, high)`` draws Q uniformly (seed 000)."""
    if not isinstance(epsilon, EpsilonSchedule):
        epsilon = EpsilonSchedule("constant", float(epsilon))
    rng = agent_seed(seed)
    agent = TabularAgent(world.n_states, world.n_actions, algorithm=algo, alpha=alpha, gamma=gamma,
                         n_planning=n_planning, epsilon=epsilon, planning=planning, rng=rng,
                         q_init=0.0 if isinstance(q_init, tuple) else q_init, check=check)
    if isinstance(q_init, tuple):
        agent.Q = rng.uniform(q_init[0], q_init[1], size=agent.Q.shape)
    return agent


# ------------------------------------------------------------------ training

_listeners: list[Callable[[str], None]] = []


@contextmanager
def runs_reported_to(listener: Callable[[str], None]) -> Iterator[None]:
    """While the block runs, ``listener(line)`` hears of each training run that ends (:func:`report_run`)."""
    _listeners.append(listener)
    try:
        yield
    finally:
        _listeners.remove(listener)


def report_run(what: str, episodes: int, elapsed_s: float, figure: str = "") -> None:
    """One run ended: ``what`` it was (algorithm, world), its episodes, its time and a ``figure`` (success, ...)."""
    relay_runs([f"{what}: {episodes} episodes{', ' + figure if figure else ''}  ({elapsed_s:.1f} s)"])


def relay_runs(lines: Sequence[str]) -> None:
    """Tell the listeners of runs that ended elsewhere (a study's parts in pool workers), one line each."""
    for line in lines:
        for listener in list(_listeners):
            listener(line)


class ThesisCap:
    """Seed 003's shrinking step limit, applied between episodes.

    ``shortest`` (table 3.1): after a success the limit becomes the shortest
    successful episode so far.  ``average`` (table 3.3, the robot): the mean
    of that and the latest successful episode, rounded up.
    """

    def __init__(self, kind: str = "shortest") -> None:
        self.kind = kind
        self.shortest: int | None = None

    def update(self, world, rec: EpisodeRecord) -> None:
        if not rec.success:
            return
        self.shortest = rec.steps if self.shortest is None else min(self.shortest, rec.steps)
        limit = self.shortest if self.kind == "shortest" else math.ceil((self.shortest + rec.steps) / 2)
        world.max_steps = max(1, int(limit))


@dataclass
class Run:
    """One seeded training run."""

    records: list[EpisodeRecord]
    agent: Any
    elapsed_s: float
    starts: list[int] = field(default_factory=list)
    diverged_at: int | None = None            # episode whose Q-table went non-finite
    evals: dict[int, float] = field(default_factory=dict)   # episode -> custom evaluation

    def curve(self, name: str, episodes: int | None = None) -> np.ndarray:
        """Per-episode ``return``/``steps``/``success``/``epsilon``/``greedy_steps``, NaN-padded."""
        key = "return_" if name == "return" else name
        vals = [np.nan if getattr(r, key) is None else float(getattr(r, key)) for r in self.records]
        n = episodes or len(vals)
        return np.array(vals + [np.nan] * (n - len(vals)))

    def summary(self, scorer: PolicyScorer | None = None, **context) -> dict[str, Any]:
        final = scorer.greedy_steps(self.agent.q_values()) if scorer and self.diverged_at is None else None
        out = summarize(self.records, optimal_steps=scorer.optimal_steps if scorer else None,
                        final_greedy_steps=final, **context)
        out["elapsed_s"] = self.elapsed_s
        out["diverged_at"] = self.diverged_at
        return out


def train_run(world, agent, episodes: int, *, scorer: PolicyScorer | None = None,
              score_every: int = 1, cap: ThesisCap | None = None, start_episode: int = 0,
              evaluate: Callable[[Any], float] | None = None, eval_every: int = 10,
              step_budget: int | None = None) -> Run:
    """Train ``agent`` in ``world`` for ``episodes`` episodes (:func:`~gridnav_ros.core.training.loop.train`).

    ``scorer`` scores the greedy policy every ``score_every`` episodes (and
    after the last); ``evaluate(agent)`` is called every ``eval_every``.  A
    Q-table that turns NaN/inf (α > 1) stops the run: ``diverged_at``.
    ``step_budget`` ends the run with the episode that brings its steps to it.
    """
    records: list[EpisodeRecord] = []
    run = Run(records, agent, 0.0)
    last = start_episode + episodes - 1
    taken = [0]

    def after(rec: EpisodeRecord) -> None:
        ep = rec.episode - 1
        records.append(rec)
        taken[0] += rec.steps
        q = agent.q_values() if hasattr(agent, "q_values") else None
        if q is not None and hasattr(q, "dtype") and not np.all(np.isfinite(q)):
            run.diverged_at = ep + 1
            return
        if scorer is not None and ((ep - start_episode) % score_every == 0 or ep == last):
            rec.greedy_steps, rec.greedy_optimal = scorer.score(q)
        if evaluate is not None and ((ep - start_episode + 1) % eval_every == 0 or ep == last):
            run.evals[ep + 1] = float(evaluate(agent))
        if cap is not None:
            cap.update(world, rec)

    t0 = time.perf_counter()
    with np.errstate(over="ignore", invalid="ignore"):
        try:
            train(world, agent, episodes, callback=after, start_episode=start_episode, keep=False,
                  stop=lambda: run.diverged_at is not None or step_budget is not None and taken[0] >= step_budget)
        except (ValueError, IndexError):      # argmax over a NaN row
            run.diverged_at = start_episode + len(records) + 1
    run.elapsed_s = time.perf_counter() - t0
    run.starts = [rec.start["state"] for rec in records]
    algo = getattr(agent, "algorithm", None) or getattr(getattr(agent, "config", None), "algo", None) or \
        type(agent).__name__.replace("Agent", "")
    report_run(f"{algo} on {getattr(world, 'name', type(world).__name__)}", len(records), run.elapsed_s,
               f"success {success_rate(run):.0%}" + (f", diverged at {run.diverged_at}" if run.diverged_at else ""))
    return run


def final_greedy_steps(run: Run) -> int | None:
    """Greedy path length after the last episode, as scored (None: no path, unscored or diverged)."""
    if run.diverged_at is not None or not run.records:
        return None
    return run.records[-1].greedy_steps


def stack(runs: Sequence[Run], name: str, episodes: int | None = None) -> np.ndarray:
    """``(seeds, episodes)`` array of one per-episode field."""
    n = episodes or max(len(r.records) for r in runs)
    return np.vstack([r.curve(name, n) for r in runs])


# ------------------------------------------------------------------ scoring

BFS_PATH = "BFS optimum"


def greedy_paths(scorer: PolicyScorer, runs: Mapping[str, Run]) -> dict[str, tuple[list[int], bool]]:
    """What :meth:`~gridnav_ros.core.records.report.Report.plot_paths` draws: each run's final greedy path from
    the scorer's start and, last, :data:`BFS_PATH`, a shortest path over the exact model.
    """
    paths = {label: scorer.greedy_path(run.agent.q_values()) for label, run in runs.items()}
    bfs = scorer.optimal_path()
    if bfs is not None:
        paths[BFS_PATH] = (bfs, True)
    return paths


@dataclass(frozen=True)
class Rollout:
    success: bool
    steps: int
    return_: float
    states: tuple[int, ...]

    @property
    def goal_steps(self) -> int | None:
        """Steps to the goal, or None if the path never gets there."""
        return self.steps if self.success else None

    @property
    def goal_return(self) -> float | None:
        """Return of the path to the goal, or None if it never gets there."""
        return self.return_ if self.success else None


def rollout(mdp: TabularMDP, Q: np.ndarray, start: int, is_goal, max_steps: int = 10_000) -> Rollout:
    """Follow the greedy policy of ``Q`` (ties: lowest action) along the most likely outcomes."""
    s, ret, states = int(start), 0.0, [int(start)]
    greedy = np.argmax(Q, axis=1)
    seen = {s}
    for step in range(1, max_steps + 1):
        a = int(greedy[s])
        k = int(np.argmax(mdp.prob[s, a]))
        ret += float(mdp.reward[s, a, k])
        s, done = int(mdp.next_state[s, a, k]), bool(mdp.terminal[s, a, k])
        states.append(s)
        if done:
            return Rollout(bool(is_goal(s)), step, ret, tuple(states))
        if s in seen:
            return Rollout(False, step, ret, tuple(states))
        seen.add(s)
    return Rollout(False, max_steps, ret, tuple(states))


@dataclass(frozen=True)
class Optimum:
    """The exact optimum of a world from its start state."""

    steps: int | None          # fewest steps to the goal (the world's optimal_steps: BFS over the model)
    return_: float | None      # undiscounted return of the optimal greedy path (deterministic worlds)
    success: bool | None       # whether that path reaches the goal within the step limit (deterministic)
    value: float               # V*(start), discounted by gamma
    Q: np.ndarray


def optimum(world, gamma: float) -> Optimum:
    """Value iteration on ``world.mdp()``, plus the path that Q* follows from the start."""
    mdp = world.mdp()
    V, Q, _ = value_iteration(mdp, gamma, tol=1e-9)
    ret = success = None
    if mdp.deterministic:
        r = rollout(mdp, Q, world.start_state, world.is_goal)
        ret = r.return_ if r.success else None
        success = r.success and r.steps <= (world.max_steps or r.steps)
    return Optimum(world.optimal_steps(), ret, success, float(V[world.start_state]), Q)


def success_probability(mdp: TabularMDP, policy: np.ndarray | None, horizon: int | None = None,
                        tol: float = 1e-12, max_iter: int = 200_000) -> np.ndarray:
    """P(reach a +1 terminal) from every state: of ``policy`` (``policy[s]`` an action, or ``policy[s, a]``
    a probability), or the best one if None.

    Sparse-reward worlds pay 1 exactly on entering the goal, so the
    undiscounted value is the success probability (:func:`goal_reward` makes
    such a model of any world).  ``horizon`` limits the episode to that many
    steps (the 100-step limit); otherwise iterate to convergence.
    """
    V = np.zeros(mdp.n_states)
    for i in range(horizon or max_iter):
        Q = mdp.backup(V, 1.0)
        if policy is None:
            V_new = Q.max(axis=1)
        else:
            V_new = Q[np.arange(mdp.n_states), policy] if policy.ndim == 1 else (policy * Q).sum(axis=1)
        if horizon is None and np.max(np.abs(V_new - V)) < tol:
            return V_new
        V = V_new
    return V


def goal_reward(world) -> TabularMDP:
    """``world``'s model paying 1 for entering the goal and 0 otherwise (for :func:`success_probability`)."""
    mdp = world.mdp()
    hit = mdp.terminal & np.vectorize(world.is_goal, otypes=[bool])(mdp.next_state)
    return replace(mdp, reward=hit.astype(np.float64))


def goal_distances(mdp: TabularMDP, is_goal) -> np.ndarray:
    """Fewest steps from every state to a goal (over outcomes with p > 0); -1 if unreachable."""
    S, A, K = mdp.prob.shape
    dist = np.full(S, -1, dtype=np.int64)
    preds: list[list[int]] = [[] for _ in range(S)]
    for s, a, k in zip(*np.nonzero(mdp.prob > 0)):
        s2 = int(mdp.next_state[s, a, k])
        if not mdp.terminal[s, a, k] or is_goal(s2):
            preds[s2].append(int(s))
    frontier = deque(s for s in range(S) if is_goal(s))
    for s in frontier:
        dist[s] = 0
    while frontier:
        s2 = frontier.popleft()
        for s in preds[s2]:
            if dist[s] < 0:
                dist[s] = dist[s2] + 1
                frontier.append(s)
    return dist


def greedy_optimal_fraction(mdp: TabularMDP, Q: np.ndarray, starts: Sequence[int], is_goal,
                            dist: np.ndarray) -> float:
    """Fraction of ``starts`` from which the greedy path of ``Q`` is a shortest path."""
    return float(np.mean(shortest_from(mdp, Q, starts, is_goal, dist))) if len(starts) else 0.0


def shortest_from(mdp: TabularMDP, Q: np.ndarray, starts: Sequence[int], is_goal,
                  dist: np.ndarray) -> list[bool]:
    """For each of ``starts``: whether the greedy path of ``Q`` from it is a shortest path."""
    out = []
    for s in starts:
        r = rollout(mdp, Q, s, is_goal, max_steps=int(dist.max()) + 2)
        out.append(bool(r.success and r.steps == dist[s]))
    return out


@dataclass(frozen=True)
class AllStarts:
    """Every start cell of a world from which the goal is reachable, and Q*'s score over them."""

    mdp: TabularMDP
    is_goal: Callable[[int], bool]
    starts: tuple[int, ...]
    dist: np.ndarray            # BFS steps to the goal from every state (-1: unreachable)
    q_star: np.ndarray          # value iteration's Q* at the study's discount

    def fraction(self, Q: np.ndarray) -> float:
        """Fraction of the start cells from which ``Q``'s greedy path is a shortest path."""
        return greedy_optimal_fraction(self.mdp, Q, self.starts, self.is_goal, self.dist)

    def reach(self, Q: np.ndarray) -> int:
        """The largest d such that ``Q``'s greedy path is shortest from every start within d steps."""
        ok = shortest_from(self.mdp, Q, self.starts, self.is_goal, self.dist)
        worst = [int(self.dist[s]) for s, good in zip(self.starts, ok) if not good]
        return min(worst) - 1 if worst else int(max(self.dist[s] for s in self.starts))

    def paths(self, Q: np.ndarray, max_steps: int) -> list[Rollout]:
        """``Q``'s greedy path from every start cell, cut at ``max_steps``."""
        return [rollout(self.mdp, Q, s, self.is_goal, max_steps=max_steps) for s in self.starts]

    @property
    def q_star_fraction(self) -> float:
        return self.fraction(self.q_star)


def all_starts(world, gamma: float) -> AllStarts:
    """The reachable start cells of ``world``, their BFS distances and Q* at discount ``gamma``."""
    mdp = world.mdp()
    dist = goal_distances(mdp, world.is_goal)
    _, q_star, _ = value_iteration(mdp, gamma, tol=1e-9)
    starts = tuple(s for s in world.start_states() if dist[s] >= 0)
    return AllStarts(mdp, world.is_goal, starts, dist, q_star)


def convergence_episode(run: Run) -> int | None:
    """The episode from which the scored greedy policy stayed optimal to the end (None if not).

    Unscored episodes (``greedy_optimal`` None) neither break nor start the streak.
    """
    if run.diverged_at is not None:
        return None
    return streak_start((rec.greedy_optimal for rec in run.records), (rec.episode for rec in run.records),
                        skip_none=True)


def convergence_episodes(runs: Sequence[Run]) -> list[int | None]:
    return [convergence_episode(run) for run in runs]


def window_mean(arr: np.ndarray, start: int, stop: int | None = None) -> list[float]:
    """Per-seed mean of episodes ``start..stop`` (0-based slice) ignoring NaN."""
    with np.errstate(all="ignore"):
        out = []
        for row in np.atleast_2d(arr):
            part = row[start:stop]
            part = part[np.isfinite(part)]
            out.append(float(part.mean()) if part.size else float("nan"))
        return out


def run_seeds(seeds: Sequence[int], make_world: Callable[[int], Any],
              make_agent: Callable[[Any, int], Any], episodes: int, *,
              gamma: float | None = None, **train_kwargs) -> list[Run]:
    """One :func:`train_run` per seed; scored against the optimum when ``gamma`` is given."""
    runs = []
    scorer = None
    for seed in seeds:
        world = make_world(seed)
        if gamma is not None and scorer is None:
            scorer = PolicyScorer(world, gamma)
        runs.append(train_run(world, make_agent(world, seed), episodes, scorer=scorer, **train_kwargs))
    return runs


def success_rate(run: Run) -> float:
    return sum(r.success for r in run.records) / max(1, len(run.records))
