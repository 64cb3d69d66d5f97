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

"""``s003_planning``: Dyna-Q with n = 0, 5, 50, 100 planning steps on maze25 (the thesis's figures 3.3, 3.4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.records.metrics import PolicyScorer
from ...core.records.report import Report, fmt, mean_or_none
from ..common import stack, window_mean
from ..study import StudyContext, find
from .thesis import GAMMA, MAX_STEPS, Measures, maze, thesis_agent, train_seeds

PLANNING_STEPS = (0, 5, 50, 100)


@dataclass(frozen=True)
class PlanningFigures:
    n: int
    conv: float | None
    thesis_conv: float | None
    first10_steps: float | None          # mean steps per episode, episodes 1-10
    success: float | None
    time_s: float | None


@dataclass(frozen=True)
class PlanningHeadline:
    by_n: tuple[PlanningFigures, ...]    # one per n of PLANNING_STEPS
    optimal_steps: int | None

    def at(self, n: int) -> PlanningFigures:
        return find(self.by_n, n=n)


@dataclass
class PlanningResult:
    headline: PlanningHeadline
    ctx: StudyContext
    episodes: int
    rows: list[list]
    steps: dict[str, np.ndarray]         # "n=…" -> steps per episode
    returns: dict[str, np.ndarray]


def compute_planning_sweep(ctx: StudyContext) -> PlanningResult:
    """Planning steps n = 0, 5, 50, 100 (the thesis's figures 3.3 and 3.4)."""
    episodes = ctx.pick(200, 15)
    scorer = PolicyScorer(maze(0), GAMMA)
    rows, steps, rets, figures = [], {}, {}, []
    for n in PLANNING_STEPS:
        runs = train_seeds(ctx.seeds, maze, lambda w, s: thesis_agent(w, s, "dyna_q" if n else "q_learning", n),
                           episodes, None, scorer)
        m = Measures.of(runs, scorer)
        steps[f"n={n}"] = stack(runs, "steps", episodes)
        rets[f"n={n}"] = stack(runs, "return", episodes)
        first = window_mean(steps[f"n={n}"], 0, 10)
        rows.append([n, m.conv, m.thesis_conv, first, m.success, m.time])
        figures.append(PlanningFigures(n, mean_or_none(m.conv), mean_or_none(m.thesis_conv), mean_or_none(first),
                                       mean_or_none(m.success), mean_or_none(m.time)))
    return PlanningResult(PlanningHeadline(tuple(figures), scorer.optimal_steps), ctx, episodes, rows, steps, rets)


def render_planning_sweep(res: PlanningResult, rep: Report) -> None:
    """The planning table, the steps and reward curves (figs. 3.3, 3.4) and the claim."""
    h = res.headline
    rep.text(f"Dyna-Q with n planning steps after every real step (n = 0 is Q-learning), thesis "
             f"parameters, fixed {MAX_STEPS}-step limit, {res.episodes} episodes, {len(res.ctx.seeds)} seeds, "
             f"maze25 (optimum {h.optimal_steps} actions).")
    rep.table(["n", "conv. (episodes)", "thesis conv.", "mean steps, episodes 1-10", "success rate",
               "time (s)"], res.rows)
    w = res.ctx.pick(5, 1)
    rep.plot_curves("planning_steps.png", res.steps, ylabel="steps", window=w, logy=True,
                    title="steps per episode (thesis fig. 3.3)", hlines={"optimal": h.optimal_steps})
    rep.plot_curves("planning_reward.png", res.returns, ylabel="cumulative reward", window=w,
                    title="cumulative reward per episode (thesis fig. 3.4)")
    rep.claim([("more planning steps converge faster; n = 100 chosen", "yes (figs. 3.3, 3.4)",
                "conv. " + " / ".join(fmt(p.conv) for p in h.by_n) + " episodes for n = "
                + " / ".join(str(p.n) for p in h.by_n), "—")])
