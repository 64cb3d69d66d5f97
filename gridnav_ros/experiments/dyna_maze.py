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

"""Sutton & Barto's Dyna maze (Example 8.1, Figure 8.2): a reference check of Dyna-Q.

The 6x9 maze, +1 at the goal, γ = 0.95, α = 0.1, ε = 0.1, Q₀ = 0, 50
episodes, averaged over repetitions (the book: 30).  Figure 8.2 plots
steps per episode from episode 2 (the first is long for every n, since
nothing is learned before the goal is first reached): n = 0 needs
about 25 episodes to reach (near) the 14-step optimum, n = 5 about 5, and
n = 50 about 3.  Both of the core's planning modes run: ``vectorized`` (its
default: n model updates per step from the Q-table as it stood) and
``sequential`` (the book's loop).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.records.metrics import PolicyScorer, streak_start
from ..core.worlds.registry import make_world
from ..core.records.report import Report, fmt, mean_or_none
from .common import convergence_episodes, run_seeds, stack, tabular_agent
from .study import StudyContext, find

ALPHA, GAMMA, EPSILON = 0.1, 0.95, 0.1
SLACK = 1.5                               # "near-optimal": within SLACK × the shortest path
BOOK = {0: 25, 5: 5, 50: 3}               # fig. 8.2: episodes until (near) the optimum, per n
AGENTS = (("vectorized", 0), ("vectorized", 5), ("vectorized", 50), ("sequential", 5), ("sequential", 50))


def _near_optimal_episode(mean_steps: np.ndarray, optimal: int) -> int | None:
    """First episode (1-based) from which the mean curve stays within ``SLACK`` × the optimum."""
    return streak_start(mean_steps <= SLACK * optimal)


@dataclass(frozen=True)
class DynaFigures:
    planning: str                        # "vectorized" or "sequential"
    n: int
    episode1: float                      # mean steps of the first episode
    episode2: float | None
    near_optimal: int | None             # episode from which the mean curve stays near the optimum
    conv: float | None                   # mean convergence episode of the runs that converged
    last10: float                        # mean steps, last 10 episodes


@dataclass(frozen=True)
class DynaMazeHeadline:
    agents: tuple[DynaFigures, ...]      # one per AGENTS entry
    optimal_steps: int | None

    def at(self, planning: str, n: int) -> DynaFigures:
        return find(self.agents, planning=planning, n=n)


@dataclass
class DynaMazeResult:
    headline: DynaMazeHeadline
    ctx: StudyContext
    episodes: int
    rows: list[list]                     # per agent; conv. per seed
    curves: dict[str, np.ndarray]        # label -> steps per episode from episode 2


def _label(planning: str, n: int) -> str:
    return f"n={n}" + ("" if planning == "vectorized" else " (sequential)")


def compute_dyna_maze(ctx: StudyContext) -> DynaMazeResult:
    """Steps per episode for n = 0, 5, 50 (Figure 8.2)."""
    episodes = ctx.pick(50, 10)
    opt = PolicyScorer(make_world("dyna_maze", seed=0), GAMMA).optimal_steps
    rows, curves, agents = [], {}, []
    for planning, n in AGENTS:
        runs = run_seeds(ctx.seeds, lambda s: make_world("dyna_maze", seed=s),
                         lambda w, s: tabular_agent(w, "dyna_q" if n else "q_learning", seed=s,
                                                    alpha=ALPHA, gamma=GAMMA, epsilon=EPSILON,
                                                    n_planning=n, planning=planning),
                         episodes, gamma=GAMMA)
        steps = stack(runs, "steps", episodes)
        mean = steps.mean(axis=0)
        if planning == "vectorized" or n == 50:
            curves[_label(planning, n)] = steps[:, 1:]
        conv = convergence_episodes(runs)
        figures = DynaFigures(planning, n, float(mean[0]), float(mean[1]) if episodes > 1 else None,
                              _near_optimal_episode(mean, opt), mean_or_none(conv), float(mean[-10:].mean()))
        agents.append(figures)
        rows.append([_label(planning, n), figures.episode1, figures.episode2, figures.near_optimal, conv,
                     figures.last10, f"≈ {BOOK[n]} episodes"])
    return DynaMazeResult(DynaMazeHeadline(tuple(agents), opt), ctx, episodes, rows, curves)


def render_dyna_maze(res: DynaMazeResult, rep: Report) -> None:
    """The Dyna maze table, the steps curves (fig. 8.2) and the claim beside the book's."""
    h = res.headline
    opt = h.optimal_steps
    rep.text(f"Dyna-Q, α = {ALPHA}, γ = {GAMMA}, ε = {EPSILON}, Q₀ = 0, {res.episodes} episodes, "
             f"{len(res.ctx.seeds)} repetitions; the shortest path is {opt} steps.  *Near-optimal from* = "
             f"the first episode from which the mean curve stays within {SLACK} × {opt} steps; *conv.* "
             f"= greedy policy optimal from then on (per run).")
    rep.table(["agent", "steps, episode 1", "steps, episode 2", "near-optimal from", "conv.",
               "mean steps, last 10", "book (fig. 8.2)"], res.rows)
    rep.plot_curves("dyna_maze_steps.png", res.curves, x=np.arange(2, res.episodes + 1),
                    ylabel="steps per episode", title="Dyna maze (Sutton & Barto fig. 8.2)",
                    hlines={"optimal": opt}, ylim=(0, 800))
    v = [h.at("vectorized", n) for n in BOOK]
    rep.claim([("more planning, fewer episodes to a good policy",
                ", ".join(f"n={n}: ~{e}" for n, e in BOOK.items()) + " episodes",
                "near-optimal from episode " + " / ".join(fmt(a.near_optimal) for a in v)
                + f"; sequential n=50: {fmt(h.at('sequential', 50).near_optimal)}", f"{opt} steps")])
