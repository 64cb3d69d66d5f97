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

"""The goal in the corner versus the centre: :func:`goal_study` (also the actor-critic's, :mod:`.actor_critic`)
and ``s000_goal_centre_q``, the lecture's Q agent on the wrapping 5x5 grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.records.report import Report, fmt, mean_or_none
from ...core.worlds.registry import make_world
from ..common import convergence_episodes, optimum, run_seeds, stack, window_mean
from ..study import StudyContext
from .lecture import GAMMA, k_of_n, lecture_agent


@dataclass(frozen=True)
class GoalFigures:
    goal: tuple[int, int]
    optimal_steps: int | None
    optimal_return: float | None
    converged_runs: int                  # runs whose greedy path was a shortest one from some episode on
    runs: int
    convergence: float | None
    excess_steps: float | None           # mean steps − the shortest path, all episodes
    excess_first20: float | None


@dataclass(frozen=True)
class GoalCentreHeadline:
    corner: GoalFigures
    centre: GoalFigures


@dataclass
class GoalCentreResult:
    headline: GoalCentreHeadline
    ctx: StudyContext
    episodes: int
    rows: list[list]
    curves: dict[str, np.ndarray]
    tail: int | None = None              # the rows' last column: mean excess steps of the last ``tail`` episodes


FIRST_20 = 20


def goal_study(seeds, goals: dict[str, tuple[int, int]], world_of, agent_of, episodes: int, gamma: float,
               tail: int | None = None) -> tuple[list[list], dict[str, np.ndarray], GoalCentreHeadline]:
    """Runs of ``agent_of(world, seed)`` in ``world_of(goal, seed)`` for each named goal: the table rows
    (and, with ``tail``, the mean excess steps of the last ``tail`` episodes as a last column), the
    excess-steps curves and the headline figures.
    """
    rows, curves, figures = [], {}, {}
    for key, goal in goals.items():
        opt = optimum(world_of(goal, 0), gamma)
        runs = run_seeds(seeds, lambda s, goal=goal: world_of(goal, s), agent_of, episodes, gamma=gamma)
        excess = stack(runs, "steps", episodes) - opt.steps
        label = f"{key} {goal}"
        curves[label] = excess
        conv = convergence_episodes(runs)
        mean, first20 = window_mean(excess, 0), window_mean(excess, 0, FIRST_20)
        rows.append([label, opt.steps, opt.return_, k_of_n(c is not None for c in conv), conv, mean, first20]
                    + ([window_mean(excess, -tail)] if tail else []))
        figures[key] = GoalFigures(goal, opt.steps, opt.return_, sum(c is not None for c in conv), len(runs),
                                   mean_or_none(conv), mean_or_none(mean), mean_or_none(first20))
    return rows, curves, GoalCentreHeadline(**figures)


def compute_wrap_goal_centre(ctx: StudyContext) -> GoalCentreResult:
    """The wrapping 5x5 grid with the goal in the corner versus the centre."""
    episodes = ctx.pick(200, 15)
    rows, curves, headline = goal_study(ctx.seeds, {"corner": (4, 4), "centre": (2, 2)},
                                        lambda goal, s: make_world("wrap5", goal=goal, seed=s),
                                        lambda w, s: lecture_agent(w, s), episodes, GAMMA)
    return GoalCentreResult(headline, ctx, episodes, rows, curves)


def render_wrap_goal_centre(res: GoalCentreResult, rep: Report) -> None:
    """The corner-versus-centre table and curves, and the seed's claim."""
    corner, centre = res.headline.corner, res.headline.centre
    rep.text(f"The lecture's agent on the wrapping 5x5 grid, goal at the corner {corner.goal} -- "
             f"{corner.optimal_steps} wrapping moves from the start -- or at the centre {centre.goal}; "
             f"{res.episodes} episodes, {len(res.ctx.seeds)} seeds.  *Excess steps* = steps − the shortest "
             f"path; *converged* = the greedy path is a shortest path from then on (without ε the agent "
             f"may keep a longer path it found first, so not every run converges).")
    rep.table(["goal", "optimal steps", "optimal return", "runs converged", "convergence episode",
               "mean excess steps", f"mean excess steps, first {min(FIRST_20, res.episodes)}"], res.rows)
    rep.plot_curves("excess_steps_goal.png", res.curves, ylabel="steps − shortest path",
                    window=res.ctx.pick(5, 1), title="wrapping 5x5: goal in the corner vs the centre", logy=False)
    rep.claim([("goal at the centre: the optimal path takes longer to find", "yes",
                f"runs on the shortest path at the end: {centre.converged_runs}/{centre.runs} vs "
                f"{corner.converged_runs}/{corner.runs}; mean excess steps "
                f"{fmt(centre.excess_steps)} vs {fmt(corner.excess_steps)}",
                f"{centre.optimal_steps} vs {corner.optimal_steps} steps")])
