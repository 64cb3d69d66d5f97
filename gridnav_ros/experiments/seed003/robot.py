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

"""``s003_ssmr``: the skid-steer robot (state = cell × heading, :mod:`gridnav_ros.core.worlds.kinematic`) with
Dyna-Q and Q-learning on maze25 (the thesis's table 4.8).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.records.metrics import PolicyScorer
from ...core.records.report import Report, fmt
from ..common import greedy_paths, stack
from ..study import StudyContext
from .thesis import (ALPHA, GAMMA, N_PLANNING, ROBOT_CAPS, ROBOT_SCHEDULE, AgentFigures, Measures, ThesisFigures,
                     maze, measure_table, percent, thesis_agent, train_seeds)

THESIS_48 = ThesisFigures(0.85, 440, 0.88, 16)
"""Table 4.8: the Dyna-Q robot."""


@dataclass(frozen=True)
class SsmrHeadline:
    optimal_steps: int | None            # BFS over the robot's (cell, heading) state graph
    n_states: int
    heading_bins: int
    dyna_q_thesis: AgentFigures          # Dyna-Q robot, thesis limit
    q_learning_thesis: AgentFigures      # Q-learning robot, thesis limit
    dyna_q_fixed: AgentFigures           # Dyna-Q robot, fixed limit


@dataclass
class SsmrResult:
    headline: SsmrHeadline
    ctx: StudyContext
    episodes: int
    seeds: tuple[int, ...]               # the seeds it ran (the first of the study's at smoke size)
    max_steps: int
    tables: dict[str, Measures]          # label -> measures
    curves: dict[str, np.ndarray]        # label -> returns
    steps: dict[str, np.ndarray]         # label -> steps per episode
    world: Any                           # ssmr_maze25, for the paths
    paths: dict[str, tuple[list[int], bool]]   # seed 0's greedy paths and BFS's


def compute_ssmr_robot(ctx: StudyContext) -> SsmrResult:
    """The skid-steer robot (state = cell × heading) with Dyna-Q and Q-learning (table 4.8)."""
    episodes = ctx.pick(2500, 6)
    seeds = ctx.seeds[:ctx.pick(3, 1)]
    world = maze(0, robot=True)
    scorer = PolicyScorer(world, GAMMA)
    opt = scorer.optimal_steps
    tables, curves, steps, first, figures = {}, {}, {}, {}, {}
    for key, label, algo, n, kind in (
            ("dyna_q_thesis", "Dyna-Q robot, thesis limit", "dyna_q", N_PLANNING, ROBOT_CAPS["thesis"]),
            ("q_learning_thesis", "Q-learning robot, thesis limit", "q_learning", 0, ROBOT_CAPS["thesis"]),
            ("dyna_q_fixed", f"Dyna-Q robot, fixed {world.max_steps}", "dyna_q", N_PLANNING, None)):
        runs = train_seeds(seeds, lambda s: maze(s, robot=True),
                           lambda w, s: thesis_agent(w, s, algo, n, epsilon=ROBOT_SCHEDULE), episodes, kind,
                           scorer)
        tables[label] = m = Measures.of(runs, scorer)
        curves[label], steps[label] = stack(runs, "return", episodes), stack(runs, "steps", episodes)
        first[label] = runs[0]
        figures[key] = m.figures(opt)
    headline = SsmrHeadline(opt, world.n_states, world.heading_bins, **figures)
    return SsmrResult(headline, ctx, episodes, seeds, world.max_steps, tables, curves, steps, world,
                      greedy_paths(scorer, first))


def render_ssmr_robot(res: SsmrResult, rep: Report) -> None:
    """The robot's table beside the thesis's table 4.8, its curves and the claims."""
    h, t, s = res.headline, THESIS_48, ROBOT_SCHEDULE
    rep.text(f"`ssmr_maze25`: maze25 driven by the skid-steer kinematics (forward, backward, spin "
             f"left, spin right; {h.heading_bins} heading bins, {h.n_states} states).  Table 3.3's parameters: "
             f"α = {ALPHA}, γ = {GAMMA}, ε {s.start} ×{s.decay} per episode (floor {100 * s.end:g} %), "
             f"n = {N_PLANNING}; "
             f"{res.episodes} episodes, {len(res.seeds)} seeds.  Step limits: the thesis's ({res.max_steps}, then "
             f"the mean of the shortest and the latest successful episode) and a fixed {res.max_steps}.  "
             f"Optimum: {h.optimal_steps} actions (BFS over the robot's state graph).")
    rep.table(*measure_table(res.tables, h.optimal_steps))
    rep.table(["measure", "thesis, table 4.8 (Dyna-Q robot)"],
              [["maximum cumulative reward", f"{t.max_return} (≈ 1 − 0.01·({t.actions} − 1))"],
               ["convergence speed", f"{t.conv} episodes"],
               ["success rate", percent(t.success)], ["actions of the optimal policy", f"{t.actions}"]])
    rep.plot_curves("robot_return.png", res.curves, ylabel="cumulative reward", window=res.ctx.pick(20, 1),
                    title="SSMR robot: cumulative reward per episode (figs. 4.25, 4.26)")
    rep.plot_curves("robot_steps.png", res.steps, ylabel="steps", window=res.ctx.pick(20, 1), logy=True,
                    title="SSMR robot: steps per episode (figs. 4.27, 4.28)", hlines={"optimal": h.optimal_steps})
    rep.plot_paths("robot_paths.png", res.world, res.paths, title="SSMR robot: greedy paths (fig. 4.29)",
                   caption=f"The greedy path of each robot trained with seed {res.seeds[0]} after its last episode, "
                           f"beside a BFS shortest path over its exact model (a spin stays in its cell).")
    dt, qt, df = h.dyna_q_thesis, h.q_learning_thesis, h.dyna_q_fixed
    rep.claim([("Dyna-Q robot converges (table 4.8)",
                f"{t.conv} episodes, {percent(t.success)} success, {t.actions} actions",
                f"thesis conv. {fmt(dt.thesis_conv)}, success {fmt(dt.success)}, {fmt(dt.greedy_steps)} actions",
                f"{h.optimal_steps} actions"),
               ("Dyna-Q robot settles in about half the episodes of the Q-learning robot", "yes (figs. 4.25, 4.26)",
                f"conv. {fmt(df.conv)} (fixed limit) / {fmt(dt.conv)} vs {fmt(qt.conv)} (thesis limit)"
                + ("" if qt.conv is not None else
                   f": the Q-learning robot succeeds in {fmt(qt.success)} of its episodes under the thesis's "
                   "limit, which shrinks to the mean of the shortest and the latest successful episode faster "
                   "than Q-learning finds the path, so it has no convergence episode to compare"), "—")])
