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

"""``s000_random_start``: the lecture's agent from a fixed start versus a random start each episode."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.records.metrics import streak_start
from ...core.records.report import Report, fmt, mean_or_none
from ..common import Run, all_starts, convergence_episodes, run_seeds, window_mean
from ..study import StudyContext
from .lecture import GAMMA, lecture_agent, static5


@dataclass(frozen=True)
class StartFigures:
    settled: float | None                # mean over the runs that settled
    convergence: float | None            # greedy policy optimal from (0, 0) since (mean)
    all_starts_optimal: float | None     # at the end
    excess_first50: float | None         # mean excess steps, episodes 1 to EARLY


@dataclass(frozen=True)
class RandomStartHeadline:
    fixed: StartFigures
    random: StartFigures
    optimal_steps: int | None            # from (0, 0)
    n_starts: int                        # start cells the all-starts figure is over
    q_star_all_starts: float             # the same figure for Q* (value iteration)


@dataclass
class RandomStartResult:
    headline: RandomStartHeadline
    ctx: StudyContext
    episodes: int
    rows: list[list]
    curves: dict[str, np.ndarray]        # excess steps per episode


def _settled_episode(run: Run, dist: np.ndarray) -> int | None:
    """First episode from which every episode took a shortest path from its start."""
    return streak_start((rec.success and rec.steps == dist[s] for rec, s in zip(run.records, run.starts)),
                        (rec.episode for rec in run.records))


EARLY = 50                               # the random-start table's first episodes


def compute_random_start(ctx: StudyContext) -> RandomStartResult:
    """Fixed start versus a random start each episode (static 5x5 grid)."""
    episodes = ctx.pick(300, 20)
    world = static5(0)
    every = all_starts(world, GAMMA)
    rows, curves, figures = [], {}, {}
    for label, rnd in (("fixed start", False), ("random start", True)):
        runs = run_seeds(ctx.seeds, lambda s: static5(s, random_start=rnd),
                         lambda w, s: lecture_agent(w, s), episodes, gamma=GAMMA)
        excess = np.vstack([[rec.steps - every.dist[s] for rec, s in zip(r.records, r.starts)] for r in runs])
        curves[label] = excess
        settled = [_settled_episode(r, every.dist) for r in runs]
        conv = convergence_episodes(runs)
        allopt = [every.fraction(r.agent.Q) for r in runs]
        first50 = window_mean(excess, 0, EARLY)
        rows.append([label, settled, conv, allopt, first50])
        figures[label.split()[0]] = StartFigures(mean_or_none(settled), mean_or_none(conv),
                                                 mean_or_none(allopt), mean_or_none(first50))
    headline = RandomStartHeadline(figures["fixed"], figures["random"], world.optimal_steps(),
                                   len(every.starts), every.q_star_fraction)
    return RandomStartResult(headline, ctx, episodes, rows, curves)


def render_random_start(res: RandomStartResult, rep: Report) -> None:
    """The settling table, the excess-steps curves and the seed's claims."""
    h = res.headline
    rep.text(f"The lecture's Q-learning agent on the static 5x5 grid, {res.episodes} episodes, "
             f"{len(res.ctx.seeds)} seeds; either always from the corner (0, 0) or from a uniformly "
             f"random free cell.  *Excess steps* = steps taken − the BFS distance from that "
             f"episode's start; *settled* = the episode from which every episode took a shortest path; "
             f"*all-starts optimal* = fraction of the {h.n_starts} start cells whose greedy path is shortest "
             f"(at the end).")
    rep.table(["start", "settled episode", "greedy optimal from (0,0) since", "all-starts optimal",
               f"mean excess steps, episodes 1-{min(EARLY, res.episodes)}"], res.rows)
    rep.plot_curves("excess_steps.png", res.curves, ylabel="excess steps", window=res.ctx.pick(10, 1),
                    title="steps beyond the shortest path from the episode's start", logy=False)
    rep.claim([("random start: learning takes longer", "yes (it no longer follows one path)",
                f"settled at episode {fmt(h.random.settled)} vs {fmt(h.fixed.settled)} fixed", "—"),
               ("greedy policy optimal from every start", "(not measured)",
                f"{fmt(h.random.all_starts_optimal)} random vs {fmt(h.fixed.all_starts_optimal)} fixed",
                f"{fmt(h.q_star_all_starts)} (Q*)")])
