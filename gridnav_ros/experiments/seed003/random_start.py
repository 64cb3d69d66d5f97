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

"""``s003_random_start``: Dyna-Q(100) on maze25 starting each episode in a random free cell (thesis 4.2.1)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.records.metrics import PolicyScorer
from ...core.records.report import Report, fmt, mean_or_none
from ..common import all_starts, greedy_paths, stack, success_rate, train_run, window_mean
from ..study import StudyContext
from .thesis import GAMMA, MAX_STEPS, N_PLANNING, maze, thesis_agent


@dataclass(frozen=True)
class MazeRandomStartHeadline:
    success_rate: float | None           # all episodes
    after: int                           # the episode the next two figures start after
    success_after: float | None
    excess_after: float | None           # mean steps − BFS distance from the start (successful episodes)
    all_starts_optimal_end: float        # start cells with a shortest greedy path, at the end
    n_starts: int                        # reachable start cells
    q_star_all_starts: float             # the same three figures for Q* (value iteration), over every start
    q_star_success: float
    q_star_excess: float | None


@dataclass
class MazeRandomStartResult:
    headline: MazeRandomStartHeadline
    ctx: StudyContext
    episodes: int
    every: int                           # episodes between evaluations
    success: np.ndarray                  # (seeds, episodes)
    evals: np.ndarray                    # (seeds, evaluations): all-starts optimal
    eval_episodes: np.ndarray
    rows: list[list]
    world: Any                           # maze25 (random start), for the paths
    paths: dict[str, tuple[list[int], bool]]   # seed 0's greedy path and BFS's, from the maze's start cell


def compute_random_start(ctx: StudyContext) -> MazeRandomStartResult:
    """Dyna-Q(100) starting each episode in a random free cell (thesis 4.2.1)."""
    episodes = ctx.pick(1000, 10)
    every = ctx.pick(50, 5)
    world = maze(0, random_start=True)
    starts = all_starts(world, GAMMA)
    runs = []
    for seed in ctx.seeds:
        w = maze(seed, random_start=True)
        runs.append(train_run(w, thesis_agent(w, seed), episodes, eval_every=every,
                              evaluate=lambda a: starts.fraction(a.Q)))
    excess = np.vstack([[rec.steps - starts.dist[s] if rec.success else np.nan
                         for rec, s in zip(r.records, r.starts)] for r in runs])
    succ = stack(runs, "success", episodes)
    evals = np.array([[r.evals[k] for k in sorted(r.evals)] for r in runs])
    after = min(100, episodes // 2)
    paths = starts.paths(starts.q_star, world.max_steps)
    q_success = float(np.mean([p.success for p in paths]))
    q_excess = mean_or_none([p.steps - starts.dist[s] for p, s in zip(paths, starts.starts) if p.success])
    rates = [success_rate(r) for r in runs]
    succ_after, excess_after = window_mean(succ, after), window_mean(excess, after)
    headline = MazeRandomStartHeadline(mean_or_none(rates), after, mean_or_none(succ_after),
                                       mean_or_none(excess_after), float(evals[:, -1].mean()),
                                       len(starts.starts), starts.q_star_fraction, q_success, q_excess)
    rows = [["success rate, all episodes", rates, q_success],
            [f"success rate after episode {after}", succ_after, q_success],
            [f"mean excess steps after episode {after}", excess_after, q_excess],
            ["all-starts optimal at the end", evals[:, -1], starts.q_star_fraction]]
    return MazeRandomStartResult(headline, ctx, episodes, every, succ, evals, np.array(sorted(runs[0].evals)), rows,
                                 world, greedy_paths(PolicyScorer(world, GAMMA), {"Dyna-Q": runs[0]}))


def render_random_start(res: MazeRandomStartResult, rep: Report) -> None:
    """The random-start table and curves, and the claim."""
    h = res.headline
    rep.text(f"Dyna-Q (n = {N_PLANNING}), thesis parameters, fixed {MAX_STEPS}-step limit, random start cell "
             f"each episode, {res.episodes} episodes, {len(res.ctx.seeds)} seeds.  *Excess steps* = steps − the "
             f"BFS distance from that episode's start (successful episodes); *all-starts optimal* = "
             f"fraction of the {h.n_starts} reachable start cells from which the greedy path is a "
             f"shortest path (every {res.every} episodes).  The thesis's shaping (−0.1 × distance to the "
             f"goal per step) is not potential-based: from some cells the reward-optimal path Q* "
             f"follows is longer than the shortest one, so even Q* scores {h.q_star_all_starts:.3f} here.  "
             f"The Q* column gives its greedy path from every start cell.")
    rep.table(["measure", "value (mean ± std)", "Q* (value iteration), all starts"], res.rows)
    rep.plot_curves("success_random_start.png", {"success": res.success}, ylabel="success",
                    window=res.ctx.pick(20, 1), title="random start: success per episode")
    rep.plot_curves("all_starts_optimal.png", {"all-starts optimal": res.evals}, x=res.eval_episodes,
                    ylabel="fraction", title="start cells with a shortest greedy path",
                    hlines={"Q*": h.q_star_all_starts})
    rep.plot_paths("paths_random_start.png", res.world, res.paths, title="random start: greedy path from S",
                   caption=f"The greedy path of Dyna-Q trained with seed {res.ctx.seeds[0]} (random starts) after "
                           f"its last episode, from the maze's start cell, beside a BFS shortest path over the "
                           f"exact model.")
    rep.claim([("reaches the goal in almost all episodes; short paths after ~100 episodes", "yes (fig. 4.12)",
                f"success after episode {h.after}: {fmt(h.success_after)}; excess steps "
                f"{fmt(h.excess_after)}; all-starts optimal {fmt(h.all_starts_optimal_end)}",
                f"{fmt(h.q_star_success)}; {fmt(h.q_star_excess)}; {fmt(h.q_star_all_starts)} (Q*)")])
