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

"""``s003_maps``: Dyna-Q(100) on three other seeded 25x25 mazes, for the thesis's map invariance (tables 4.5-4.7),
and the skid-steer robot on two of them (tables 4.9, 4.10).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.records.metrics import PolicyScorer
from ...core.records.report import Report, fmt
from ...core.worlds.registry import MAZE25_DENSITY
from ..common import greedy_paths, stack
from ..study import StudyContext, find
from .thesis import (CAPS, GAMMA, N_PLANNING, PROTOCOLS, ROBOT_CAPS, ROBOT_SCHEDULE, AgentFigures, Measures,
                     ThesisFigures, maze, path_return, percent, thesis_agent, train_seeds)

THESIS_MAPS = {"(a)": ThesisFigures(0.88, 29, 0.892, 13), "(b)": ThesisFigures(0.78, 23, 0.913, 23),
               "(c)": ThesisFigures(0.769, 24, 0.831, 24)}
"""Tables 4.5-4.7: Dyna-Q on the thesis's envs (a)-(c)."""

THESIS_ROBOT_MAPS = {"(a)": ThesisFigures(0.95, 251, 0.93, 6), "(b)": ThesisFigures(0.77, 553, 0.81, 24)}
"""Tables 4.9, 4.10: the Dyna-Q robot on the thesis's robot envs (a), (b) (figs. 4.32, 4.33)."""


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
    robot_maps: tuple[MapFigures, ...]   # the same for the skid-steer robot (tables 4.9, 4.10)

    def at(self, env: str, protocol: str, robot: bool = False) -> MapFigures:
        return find(self.robot_maps if robot else self.maps, env=env, protocol=protocol)


@dataclass
class MapRuns:
    """One agent's runs on the maps, as the report shows them."""

    rows: list[list]
    curves: dict[str, np.ndarray]                # env -> steps / optimal steps, fixed limit
    returns: dict[str, np.ndarray]               # env -> return per episode, fixed limit
    paths: dict[str, tuple[Any, dict]]           # env -> (its world, seed 0's greedy paths and BFS's)


@dataclass
class MapInvarianceResult:
    headline: MapInvarianceHeadline
    ctx: StudyContext
    episodes: int
    robot_episodes: int
    robot_max_steps: int                         # the robot's fixed step limit
    grids: dict[str, tuple[Any, Any, str]]       # env -> (start, goal, the map as text)
    grid: MapRuns
    robot: MapRuns


def compute_map_invariance(ctx: StudyContext) -> MapInvarianceResult:
    """Dyna-Q(100) on three other seeded 25x25 mazes (thesis tables 4.5-4.7), the robot on two (4.9, 4.10)."""
    episodes, robot_episodes = ctx.pick(1000, 6), ctx.pick(4000, 100)
    maps, grid = _dyna_q_on_maps(ctx, THESIS_MAPS, episodes, robot=False)
    robot_maps, robot = _dyna_q_on_maps(ctx, THESIS_ROBOT_MAPS, robot_episodes, robot=True)
    grids = {label: (w.grid.start, w.grid.goal, str(w.grid)) for label, (w, _) in grid.paths.items()}
    return MapInvarianceResult(MapInvarianceHeadline(maps, robot_maps), ctx, episodes, robot_episodes,
                               robot.paths["(a)"][0].max_steps, grids, grid, robot)


def _dyna_q_on_maps(ctx: StudyContext, thesis: dict[str, ThesisFigures], episodes: int, robot: bool):
    """Dyna-Q(100) (``robot``: the robot, table 3.3's ε) on the stand-ins for ``thesis``'s envs, both step limits:
    the figures and the runs as the report shows them.
    """
    rows, maps, curves, returns, paths = [], [], {}, {}, {}
    for label, mseed in zip(thesis, MAP_SEEDS):
        world = maze(0, maze_seed=mseed, robot=robot)
        scorer = PolicyScorer(world, GAMMA)
        first = {}
        for proto, kind in (ROBOT_CAPS if robot else CAPS).items():
            runs = train_seeds(ctx.seeds, lambda s: maze(s, maze_seed=mseed, robot=robot),
                               lambda w, s: thesis_agent(w, s, epsilon=ROBOT_SCHEDULE if robot else None),
                               episodes, kind, scorer)
            m = Measures.of(runs, scorer)
            limit = PROTOCOLS[proto] if kind else f"fixed {world.max_steps}-step limit"
            first[f"Dyna-Q, {limit}"] = runs[0]
            if kind is None:
                curves[f"env {label}"] = stack(runs, "steps", episodes) / scorer.optimal_steps
                returns[f"env {label}"] = stack(runs, "return", episodes)
            th = thesis[label]
            rows.append([label, limit, m.max_return, [path_return(g) for g in m.greedy_steps], m.conv,
                         m.thesis_conv, m.success, m.greedy_steps, scorer.optimal_steps,
                         f"{th.max_return}, {th.conv} ep., {th.success:.1%}, {th.actions} actions"])
            maps.append(MapFigures(label, mseed, proto, scorer.optimal_steps, m.figures(scorer.optimal_steps)))
        paths[label] = (world, greedy_paths(scorer, first))
    return tuple(maps), MapRuns(rows, curves, returns, paths)


def render_map_invariance(res: MapInvarianceResult, rep: Report) -> None:
    """Each maze, the table over both step limits, the curves, the paths and the claim; the robot's likewise."""
    h, g, r = res.headline, res.grid, res.robot
    rep.text(f"Dyna-Q (n = {N_PLANNING}), thesis parameters, {res.episodes} episodes, {len(res.ctx.seeds)} seeds, "
             f"on `generate_maze(25, {MAZE25_DENSITY}, seed)` for seeds {list(MAP_SEEDS)} (the thesis's "
             f"envs (a)-(c) are other gym-path-finding maps).  Both step-limit protocols.")
    for label, (start, goal, text) in res.grids.items():
        fixed = h.at(label, "fixed")
        rep.text(f"Env {label} = maze seed {fixed.maze_seed}, start {start}, goal {goal}, "
                 f"optimum {fixed.optimal_steps} actions:")
        rep.code(text)
    headers = ["env", "step limit", "max return (shaping)", "path return (+1 goal, −0.01 a step)", "conv.",
               "thesis conv.", "success rate", "learned actions", "optimal actions",
               "thesis (return, conv., success, actions)"]
    rep.table(headers, g.rows)
    rep.plot_curves("maps_steps.png", g.curves, ylabel="steps / optimal steps", window=res.ctx.pick(5, 1),
                    logy=True, title="steps per episode on three other mazes (figs. 4.17, 4.20, 4.23)",
                    hlines={"optimal": 1.0})
    rep.plot_curves("maps_reward.png", g.returns, ylabel="cumulative reward (stated shaping)",
                    window=res.ctx.pick(5, 1), title="cumulative reward per episode (figs. 4.18, 4.21, 4.24)")
    _plot_paths(res, rep, g, "", "Dyna-Q", {"(a)": " (fig. 4.19)", "(b)": " (fig. 4.22)"})  # none drawn in (c)
    envs, robot_envs, s = list(res.grids), list(THESIS_ROBOT_MAPS), ROBOT_SCHEDULE
    rep.heading("The skid-steer robot on envs (a), (b): tables 4.9, 4.10")
    rep.text(f"The robot of `s003_ssmr` (state = cell × heading; forward, backward, spin left, spin right; "
             f"facing east at the start) on envs {', '.join(robot_envs)} above: Dyna-Q (n = {N_PLANNING}), "
             f"table 3.3's parameters (ε {s.start} ×{s.decay} per episode, floor {100 * s.end:g} %), "
             f"{res.robot_episodes} episodes (table 3.3's count), {len(res.ctx.seeds)} seeds.  Step limits: a fixed "
             f"{res.robot_max_steps} and the thesis's ({res.robot_max_steps}, then the mean of the shortest and the "
             f"latest successful episode).  Optimum: BFS over the robot's state graph.  The thesis's robot envs "
             f"(figs. 4.32, 4.33, \"two randomly selected environments\") have optima of "
             f"{' and '.join(str(t.actions) for t in THESIS_ROBOT_MAPS.values())} robot actions (its envs (a), (b) "
             f"of tables 4.5, 4.6: {' and '.join(str(t.actions) for t in list(THESIS_MAPS.values())[:2])} "
             f"grid actions).")
    rep.table(headers, r.rows)
    rep.plot_curves("robot_maps_steps.png", r.curves, ylabel="steps / optimal steps", window=res.ctx.pick(20, 1),
                    logy=True, hlines={"optimal": 1.0},
                    title="the robot: steps per episode, fixed limit (figs. 4.34, 4.37)")
    rep.plot_curves("robot_maps_reward.png", r.returns, ylabel="cumulative reward (stated shaping)",
                    window=res.ctx.pick(20, 1), title="the robot: cumulative reward per episode, fixed limit "
                                                      "(figs. 4.35, 4.38)")
    _plot_paths(res, rep, r, "robot_", "the Dyna-Q robot", {"(a)": " (fig. 4.36)", "(b)": " (fig. 4.39)"})
    convs, succs = [t.conv for t in THESIS_MAPS.values()], [t.success for t in THESIS_MAPS.values()]
    rows = [("Dyna-Q is map invariant: fast convergence, high success on every map",
             f"{min(convs)}-{max(convs)} episodes, {100 * min(succs):.0f}-{100 * max(succs):.0f} % success",
             _invariance(h, envs, robot=False), "—")]
    for table, env in zip((9, 10), robot_envs):
        t, th = THESIS_ROBOT_MAPS[env], h.at(env, "thesis", robot=True)
        opt = th.optimal_steps
        rows.append((f"Table 4.{table}: the Dyna-Q robot in env {env} (return on +1 at the goal, −0.01 a step)",
                     f"{t.max_return}, {t.conv} episodes, {percent(t.success)}, {t.actions} actions",
                     f"{fmt(th.dyna_q.path_return)}, thesis conv. {fmt(th.dyna_q.thesis_conv)}, success "
                     f"{fmt(th.dyna_q.success)}, {fmt(th.dyna_q.greedy_steps)} actions (thesis limit): our env "
                     f"{env} is a stand-in (maze seed {th.maze_seed}) whose optimum is {opt} actions to the "
                     f"thesis's {t.actions}, and the return 1 − 0.01·(actions − 1) follows the path's length",
                     f"{fmt(path_return(opt))}, {opt} actions"))
    rconvs = [t.conv for t in THESIS_ROBOT_MAPS.values()]
    rsuccs = [t.success for t in THESIS_ROBOT_MAPS.values()]
    rows.append(("the Dyna-Q robot is map invariant: converges quickly to an optimal path, high success",
                 f"{min(rconvs)}-{max(rconvs)} episodes, {100 * min(rsuccs):.0f}-{100 * max(rsuccs):.0f} % success",
                 _invariance(h, robot_envs, robot=True), "—"))
    rep.claim(rows)


def _plot_paths(res: MapInvarianceResult, rep: Report, runs: MapRuns, prefix: str, agent: str,
                figures: dict[str, str]) -> None:
    """Each env's greedy paths beside BFS's, into ``{prefix}paths_a.png``, ... (``figures``: the thesis's)."""
    for label, (world, paths) in runs.paths.items():
        rep.plot_paths(f"{prefix}paths_{label.strip('()')}.png", world, paths,
                       title=f"{prefix.replace('_', ', ')}env {label}: greedy paths{figures.get(label, '')}",
                       caption=f"The greedy path of {agent} trained with seed {res.ctx.seeds[0]} after its last "
                               f"episode, under each step limit, beside a BFS shortest path over the exact model.")


def _invariance(h: MapInvarianceHeadline, envs: list[str], robot: bool) -> str:
    """The invariance claim's figures: thesis conv. and success (thesis limit), optimal runs (fixed limit)."""
    thesis, fixed = [h.at(e, "thesis", robot).dyna_q for e in envs], [h.at(e, "fixed", robot).dyna_q for e in envs]
    return ("thesis conv. " + ", ".join(fmt(a.thesis_conv) for a in thesis)
            + "; success (thesis limit) " + ", ".join(fmt(a.success) for a in thesis)
            + "; optimal path found in " + ", ".join(f"{a.optimal_runs}/{a.runs}" for a in fixed) + " runs")
