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

"""``s003_maps``: Dyna-Q(100) on three other seeded 25x25 mazes, for the thesis's map invariance (tables 4.5-4.7)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.records.metrics import PolicyScorer
from ...core.records.report import Report, fmt
from ...core.worlds.registry import MAZE25_DENSITY
from ..common import greedy_paths, stack
from ..study import StudyContext, find
from .thesis import (CAPS, GAMMA, N_PLANNING, PROTOCOLS, AgentFigures, Measures, ThesisFigures, maze, path_return,
                     thesis_agent, train_seeds)

THESIS_MAPS = {"(a)": ThesisFigures(0.88, 29, 0.892, 13), "(b)": ThesisFigures(0.78, 23, 0.913, 23),
               "(c)": ThesisFigures(0.769, 24, 0.831, 24)}
"""Tables 4.5-4.7: Dyna-Q on the thesis's envs (a)-(c)."""


MAP_SEEDS = (1, 2, 3)


@dataclass(frozen=True)
class MapFigures:
    env: str                             # the thesis's env label it stands in for
    maze_seed: int
    protocol: str                        # "fixed" or "thesis" (the step limit)
    optimal_steps: int | None
    dyna_q: AgentFigures


@dataclass(frozen=True)
class MapInvarianceHeadline:
    maps: tuple[MapFigures, ...]         # every (env, protocol)

    def at(self, env: str, protocol: str) -> MapFigures:
        return find(self.maps, env=env, protocol=protocol)


@dataclass
class MapInvarianceResult:
    headline: MapInvarianceHeadline
    ctx: StudyContext
    episodes: int
    grids: dict[str, tuple[Any, Any, str]]       # env -> (start, goal, the map as text)
    rows: list[list]
    curves: dict[str, np.ndarray]                # env -> steps / optimal steps, fixed limit
    returns: dict[str, np.ndarray]               # env -> return per episode, fixed limit
    paths: dict[str, tuple[Any, dict]]           # env -> (its world, seed 0's greedy paths and BFS's)


def compute_map_invariance(ctx: StudyContext) -> MapInvarianceResult:
    """Dyna-Q(100) on three other seeded 25x25 mazes (thesis tables 4.5-4.7)."""
    episodes = ctx.pick(1000, 6)
    rows, maps, curves, returns, grids, paths = [], [], {}, {}, {}, {}
    for label, mseed in zip(THESIS_MAPS, MAP_SEEDS):
        world = maze(0, maze_seed=mseed)
        scorer = PolicyScorer(world, GAMMA)
        grids[label] = (world.grid.start, world.grid.goal, str(world.grid))
        first = {}
        for proto, kind in CAPS.items():
            runs = train_seeds(ctx.seeds, lambda s: maze(s, maze_seed=mseed), lambda w, s: thesis_agent(w, s),
                               episodes, kind, scorer)
            m = Measures.of(runs, scorer)
            first[f"Dyna-Q, {PROTOCOLS[proto]}"] = runs[0]
            if kind is None:
                curves[f"env {label}"] = stack(runs, "steps", episodes) / scorer.optimal_steps
                returns[f"env {label}"] = stack(runs, "return", episodes)
            th = THESIS_MAPS[label]
            rows.append([label, PROTOCOLS[proto], m.max_return, [path_return(g) for g in m.greedy_steps], m.conv,
                         m.thesis_conv, m.success, m.greedy_steps, scorer.optimal_steps,
                         f"{th.max_return}, {th.conv} ep., {th.success:.1%}, {th.actions} actions"])
            maps.append(MapFigures(label, mseed, proto, scorer.optimal_steps, m.figures(scorer.optimal_steps)))
        paths[label] = (world, greedy_paths(scorer, first))
    return MapInvarianceResult(MapInvarianceHeadline(tuple(maps)), ctx, episodes, grids, rows, curves, returns, paths)


def render_map_invariance(res: MapInvarianceResult, rep: Report) -> None:
    """Each maze, the table over both step limits, the curves and the claim."""
    h = res.headline
    rep.text(f"Dyna-Q (n = {N_PLANNING}), thesis parameters, {res.episodes} episodes, {len(res.ctx.seeds)} seeds, "
             f"on `generate_maze(25, {MAZE25_DENSITY}, seed)` for seeds {list(MAP_SEEDS)} (the thesis's "
             f"envs (a)-(c) are other gym-path-finding maps).  Both step-limit protocols.")
    for label, (start, goal, text) in res.grids.items():
        fixed = h.at(label, "fixed")
        rep.text(f"Env {label} = maze seed {fixed.maze_seed}, start {start}, goal {goal}, "
                 f"optimum {fixed.optimal_steps} actions:")
        rep.code(text)
    rep.table(["env", "step limit", "max return (shaping)", "path return (+1 goal, −0.01 a step)", "conv.",
               "thesis conv.", "success rate", "learned actions", "optimal actions",
               "thesis (return, conv., success, actions)"], res.rows)
    rep.plot_curves("maps_steps.png", res.curves, ylabel="steps / optimal steps", window=res.ctx.pick(5, 1),
                    logy=True, title="steps per episode on three other mazes (figs. 4.17, 4.20, 4.23)",
                    hlines={"optimal": 1.0})
    rep.plot_curves("maps_reward.png", res.returns, ylabel="cumulative reward (stated shaping)",
                    window=res.ctx.pick(5, 1), title="cumulative reward per episode (figs. 4.18, 4.21, 4.24)")
    for label, (world, paths) in res.paths.items():
        figure = {"(a)": " (fig. 4.19)", "(b)": " (fig. 4.22)"}.get(label, "")     # the thesis draws no path in (c)
        rep.plot_paths(f"paths_{label.strip('()')}.png", world, paths, title=f"env {label}: greedy paths{figure}",
                       caption=f"The greedy path of Dyna-Q trained with seed {res.ctx.seeds[0]} after its last "
                               f"episode, under each step limit, beside a BFS shortest path over the exact model.")
    envs = list(res.grids)
    convs, succs = [t.conv for t in THESIS_MAPS.values()], [t.success for t in THESIS_MAPS.values()]
    rep.claim([("Dyna-Q is map invariant: fast convergence, high success on every map",
                f"{min(convs)}-{max(convs)} episodes, {100 * min(succs):.0f}-{100 * max(succs):.0f} % success",
                "thesis conv. " + ", ".join(fmt(h.at(e, "thesis").dyna_q.thesis_conv) for e in envs)
                + "; success (thesis limit) " + ", ".join(fmt(h.at(e, "thesis").dyna_q.success) for e in envs)
                + "; optimal path found in "
                + ", ".join(f"{h.at(e, 'fixed').dyna_q.optimal_runs}/{h.at(e, 'fixed').dyna_q.runs}" for e in envs)
                + " runs", "—")])
