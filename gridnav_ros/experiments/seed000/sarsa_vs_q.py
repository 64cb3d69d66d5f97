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

"""``s000_sarsa_vs_q``: SARSA versus Q-learning on the lecture's wrapping and static 5x5 grids."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.records.report import Report, fmt, mean_or_none
from ...core.worlds.registry import make_world
from ..common import convergence_episodes, final_greedy_steps, optimum, run_seeds, stack, window_mean
from ..study import StudyContext
from .lecture import ALPHA, GAMMA, final_window, lecture_agent, static5

#: SARSA and Q-learning differ only where the agent explores: the lecture's "low" ε, constant
SVQ_EPSILON = 0.1
GRIDS = {"wrap": lambda s: make_world("wrap5", seed=s), "static": static5}
AGENTS = {"sarsa": "SARSA", "q_learning": "Q-learning"}


@dataclass(frozen=True)
class SarsaVsQFigures:
    grid: str
    algo: str
    converged_runs: int
    runs: int
    convergence: float | None            # episodes to the optimum: the greedy path shortest from then on
    final_greedy_steps: float | None     # mean over the runs whose greedy path reaches the goal
    optimal_paths: int                   # runs whose final greedy path is a shortest path
    final_return: float | None           # online (ε-greedy) return, last episodes
    optimal_steps: int
    optimal_return: float | None


@dataclass(frozen=True)
class SarsaVsQHeadline:
    wrap_sarsa: SarsaVsQFigures
    wrap_q_learning: SarsaVsQFigures
    static_sarsa: SarsaVsQFigures
    static_q_learning: SarsaVsQFigures


@dataclass
class SarsaVsQResult:
    headline: SarsaVsQHeadline
    ctx: StudyContext
    episodes: int
    tail: int
    rows: list[list]
    curves: dict[str, dict[str, np.ndarray]]     # grid -> agent -> (seeds, episodes) returns


def compute_sarsa_vs_q(ctx: StudyContext) -> SarsaVsQResult:
    """The lecture's agent as SARSA and as Q-learning, ε-greedy, on the wrapping and the static 5x5 grid."""
    episodes = ctx.pick(1000, 60)
    tail = final_window(episodes, 50)
    rows, curves, figs = [], {}, {}
    for grid, world_of in GRIDS.items():
        opt = optimum(world_of(0), GAMMA)
        curves[grid] = {}
        for algo, label in AGENTS.items():
            runs = run_seeds(ctx.seeds, world_of,
                             lambda w, s, algo=algo: lecture_agent(w, s, algo=algo, epsilon=SVQ_EPSILON),
                             episodes, gamma=GAMMA)
            curves[grid][label] = stack(runs, "return", episodes)
            conv, greedy = convergence_episodes(runs), [final_greedy_steps(r) for r in runs]
            final = window_mean(curves[grid][label], -tail)
            f = SarsaVsQFigures(grid, algo, sum(c is not None for c in conv), len(runs), mean_or_none(conv),
                                mean_or_none([g for g in greedy if g is not None]),
                                sum(g == opt.steps for g in greedy), mean_or_none(final), opt.steps, opt.return_)
            figs[f"{grid}_{algo}"] = f
            rows.append([grid, label, f"{f.converged_runs}/{f.runs}", conv, greedy, opt.steps, final, opt.return_])
    return SarsaVsQResult(SarsaVsQHeadline(**figs), ctx, episodes, tail, rows, curves)


def render_sarsa_vs_q(res: SarsaVsQResult, rep: Report) -> None:
    """One return curve per grid (both agents), the table and the seed's two claims."""
    h = res.headline
    rep.text(f"The lecture's agent (α={ALPHA}, γ={GAMMA}, Q₀ ~ U[-2, 0]) as SARSA and as Q-learning, both "
             f"ε-greedy with a constant ε={SVQ_EPSILON} (the two differ only in how they value exploring "
             f"moves), on the lecture's two 5x5 grids from (0, 0): wrapping edges (the goal (4, 4) two wrapping "
             f"moves away) and static edges; {res.episodes} episodes, {len(res.ctx.seeds)} seeds.  *Episodes to "
             f"the optimum*: the greedy path is a shortest path from that episode to the end; *final return*: "
             f"the ε-greedy return of the last {res.tail} episodes.")
    for grid, curves in res.curves.items():
        rep.plot_curves(f"return_{grid}.png", curves, ylabel="return", window=res.ctx.pick(10, 1),
                        title=f"{grid} 5x5 grid: SARSA vs Q-learning (ε = {SVQ_EPSILON})",
                        hlines={"optimal": getattr(h, f"{grid}_sarsa").optimal_return})
    rep.table(["grid", "agent", "runs converged", "episodes to the optimum", "final greedy steps",
               "optimal steps", f"final return (last {res.tail})", "optimal return"], res.rows)

    def row(grid: str, where: str) -> tuple:
        s, q = getattr(h, f"{grid}_sarsa"), getattr(h, f"{grid}_q_learning")
        return (f"{where}: SARSA and Q-learning perform very similarly", "yes (no benefit of either)",
                f"episodes to the optimum {fmt(s.convergence)} ({s.converged_runs}/{s.runs}) vs "
                f"{fmt(q.convergence)} ({q.converged_runs}/{q.runs}); final greedy path {fmt(s.final_greedy_steps)} "
                f"vs {fmt(q.final_greedy_steps)} steps ({s.optimal_paths} vs {q.optimal_paths} shortest); final "
                f"return {fmt(s.final_return)} vs {fmt(q.final_return)}",
                f"{s.optimal_steps} steps, return {fmt(s.optimal_return)}")

    rep.claim([row("wrap", "edge-wrapping 5x5"), row("static", "static 5x5")])
