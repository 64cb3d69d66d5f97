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

"""``s000_cliff``: SARSA versus Q-learning on Sutton & Barto's cliff walk (example 6.6), as in the lecture."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.records.report import Report, fmt, mean_or_none
from ...core.worlds.registry import make_world
from ..common import optimum, rollout, run_seeds, stack, tabular_agent, window_mean
from ..study import StudyContext
from .lecture import k_of_n

CLIFF_ALPHA, CLIFF_GAMMA, CLIFF_EPSILON = 0.5, 1.0, 0.1


@dataclass(frozen=True)
class CliffAgentFigures:
    online_return: float | None          # ε-greedy return while learning, last episodes
    path_steps: float | None             # greedy path at the end (runs that reach the goal)
    path_return: float | None
    cliff_margin: float | None           # rows between the cliff and the greedy path (0 = along its edge)
    paths_reaching_goal: int
    runs: int


@dataclass(frozen=True)
class CliffHeadline:
    sarsa: CliffAgentFigures
    q_learning: CliffAgentFigures
    optimal_steps: int | None
    optimal_return: float | None


@dataclass
class CliffResult:
    headline: CliffHeadline
    ctx: StudyContext
    episodes: int
    tail: int
    rows: list[list]
    curves: dict[str, np.ndarray]
    maps: dict[str, str]                 # agent -> its first seed's greedy path drawn on the map


def _path_map(world, states) -> str:
    rows = [list(line) for line in world.grid.to_strings()]
    for s in states[1:-1]:
        r, c = world.cell_of(s)
        rows[r][c] = "*"
    return "\n".join("".join(r) for r in rows)


def _cliff_margin(world, states) -> int:
    """Free rows between the cliff (bottom row) and the path, over the cliff's columns."""
    inner = [world.cell_of(s) for s in states if 0 < world.cell_of(s)[1] < world.grid.cols - 1]
    return min(world.grid.rows - 2 - r for r, _ in inner) if inner else 0


def compute_cliff(ctx: StudyContext) -> CliffResult:
    """SARSA versus Q-learning on the cliff: return during learning and the paths they settle on."""
    episodes = ctx.pick(500, 150)
    world = make_world("cliff", seed=0)
    mdp = world.mdp()
    opt = optimum(world, CLIFF_GAMMA)
    tail = min(100, episodes // 2)
    rows, curves, maps, figures = [], {}, {}, {}
    for algo, label in (("sarsa", "SARSA"), ("q_learning", "Q-learning")):
        runs = run_seeds(ctx.seeds, lambda s: make_world("cliff", seed=s),
                         lambda w, s: tabular_agent(w, algo, seed=s, alpha=CLIFF_ALPHA, gamma=CLIFF_GAMMA,
                                                    epsilon=CLIFF_EPSILON), episodes)
        ret = stack(runs, "return", episodes)
        curves[label] = ret
        paths = [rollout(mdp, r.agent.Q, world.start_state, world.is_goal) for r in runs]
        steps, returns = [p.goal_steps for p in paths], [p.goal_return for p in paths]
        margins = [_cliff_margin(world, p.states) if p.success else None for p in paths]
        online = window_mean(ret, -tail)
        rows.append([algo, online, steps, returns, margins, k_of_n(p.success for p in paths)])
        figures[algo] = CliffAgentFigures(mean_or_none(online), mean_or_none(steps), mean_or_none(returns),
                                          mean_or_none(margins), sum(p.success for p in paths), len(paths))
        maps[algo] = _path_map(world, paths[0].states) if paths[0].success else "(no path)"
    headline = CliffHeadline(**figures, optimal_steps=opt.steps, optimal_return=opt.return_)
    return CliffResult(headline, ctx, episodes, tail, rows, curves, maps)


def render_cliff(res: CliffResult, rep: Report) -> None:
    """The cliff table, the online-return curves, the greedy paths and the seed's claims."""
    h = res.headline
    rep.text(f"Sutton & Barto's cliff walk (example 6.6), as in the lecture: −1 per step, −100 and "
             f"back to the start for stepping on the cliff.  Both agents: α={CLIFF_ALPHA}, γ={CLIFF_GAMMA}, "
             f"constant ε={CLIFF_EPSILON}, Q₀ = 0, {res.episodes} episodes, {len(res.ctx.seeds)} seeds.  "
             f"*Online return* is the return of the ε-greedy episodes while learning; the *path* is the "
             f"greedy policy at the end; *cliff margin* is how many rows above the cliff the path runs "
             f"(0 = right along its edge).")
    rep.table(["agent", f"online return (last {res.tail})", "greedy path steps", "greedy path return",
               "cliff margin (rows)", "paths reaching the goal"], res.rows,
              caption=f"optimal (greedy, no exploration): {h.optimal_steps} steps, return {fmt(h.optimal_return)}")
    rep.plot_curves("return_cliff.png", res.curves, ylabel="online return", window=res.ctx.pick(10, 5),
                    title=f"cliff walk: return during learning (ε = {CLIFF_EPSILON})", ylim=(-100, 0),
                    hlines={"optimal path": h.optimal_return})
    for algo, text in res.maps.items():
        rep.text(f"Greedy path of {algo} (seed {res.ctx.seeds[0]}), `*` = path:")
        rep.code(text)
    rep.claim([("SARSA earns more while learning", "yes (steady, higher reward)",
                f"online return {fmt(h.sarsa.online_return)} (SARSA) vs {fmt(h.q_learning.online_return)} (Q)",
                "—"),
               ("Q-learning's path runs along the cliff; SARSA's is safer", "yes",
                f"paths {fmt(h.q_learning.path_steps)} vs {fmt(h.sarsa.path_steps)} steps, "
                f"margins {fmt(h.q_learning.cliff_margin)} vs {fmt(h.sarsa.cliff_margin)} rows",
                f"{h.optimal_steps} steps")])
