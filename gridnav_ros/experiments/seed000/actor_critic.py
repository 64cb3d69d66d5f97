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

"""Seed 000's actor-critic studies, with the tabular one-step actor-critic.

* ``s000_actor_critic`` -- on the 20x20 grid: a base learning rate, ×0.1, ×10, ×100, and the base
  with γ 0.5.  The seed does not give its network or its base rate; we use the tabular one-step
  actor-critic (Sutton & Barto §13.5, :class:`~gridnav_ros.core.agents.pg.TabularActorCritic`), whose
  step size plays the learning rate's part, with the base 0.01 and γ 0.95 (the lecture's).
* ``s000_goal_centre`` -- the same actor-critic on the 20x20 *wrapping* grid (the seed: "an edge
  wrapping environment"), goal in the corner -- two wrapping moves from the start -- or the centre
  (:func:`~.goal_centre.goal_study`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.records.report import Report, fmt, mean_or_none
from ...core.worlds.registry import make_world
from ..common import (Run, agent_seed, convergence_episodes, final_greedy_steps, optimum, run_seeds, stack,
                      success_rate, window_mean)
from ..study import StudyContext
from .goal_centre import FIRST_20, GoalCentreResult, goal_study
from .lecture import final_window

AC_GAMMA = 0.95
AC_BASE_LR = 0.01


def actor_critic(world, seed: int, lr: float, gamma: float = AC_GAMMA):
    """The tabular actor-critic of these studies (actor and critic with the same step size)."""
    from ...core.agents.pg import TabularActorCritic

    return TabularActorCritic(world.n_states, world.n_actions, lr=lr, gamma=gamma, rng=agent_seed(seed))


@dataclass(frozen=True)
class ActorCriticFigures:
    label: str
    lr: float
    gamma: float
    converged_runs: int
    runs: int
    convergence: float | None            # mean over the converged runs: the greedy path optimal from then on
    final_greedy_steps: float | None     # mean over the runs with a greedy path
    final_steps: float | None            # mean steps of the last episodes
    final_return: float | None
    success_rate: float | None


@dataclass(frozen=True)
class ActorCriticHeadline:
    optimal_steps: int
    optimal_return: float | None
    base: ActorCriticFigures
    low: ActorCriticFigures              # ×0.1
    high: ActorCriticFigures             # ×10
    very_high: ActorCriticFigures        # ×100
    gamma_half: ActorCriticFigures       # base, γ 0.5


@dataclass
class ActorCriticResult:
    headline: ActorCriticHeadline
    ctx: StudyContext
    episodes: int
    tail: int
    rows: list[list]
    curves: dict[str, np.ndarray]


def _rate_figures(label, lr, gamma, runs: list[Run], episodes: int, tail: int) -> tuple[ActorCriticFigures, list]:
    conv = convergence_episodes(runs)
    greedy = [final_greedy_steps(r) for r in runs]
    steps = window_mean(stack(runs, "steps", episodes), -tail)
    ret = window_mean(stack(runs, "return", episodes), -tail)
    succ = [success_rate(r) for r in runs]
    f = ActorCriticFigures(label, lr, gamma, sum(c is not None for c in conv), len(runs), mean_or_none(conv),
                           mean_or_none([g for g in greedy if g is not None]), mean_or_none(steps),
                           mean_or_none(ret), mean_or_none(succ))
    return f, [label, lr, gamma, f"{f.converged_runs}/{f.runs}", conv, greedy, steps, ret, succ]


def compute_actor_critic(ctx: StudyContext) -> ActorCriticResult:
    """The tabular actor-critic on the 20x20 grid: learning rate ×0.1 / ×1 / ×10 / ×100 and γ 0.5."""
    episodes = ctx.pick(800, 15)
    tail = final_window(episodes, 50)
    world = make_world("grid20", seed=0)
    opt = optimum(world, AC_GAMMA)
    rows, curves, figs = [], {}, {}
    for key, label, factor, gamma in (("low", "×0.1", 0.1, AC_GAMMA), ("base", "base", 1.0, AC_GAMMA),
                                      ("high", "×10", 10.0, AC_GAMMA), ("very_high", "×100", 100.0, AC_GAMMA),
                                      ("gamma_half", "base, γ 0.5", 1.0, 0.5)):
        lr = AC_BASE_LR * factor
        runs = run_seeds(ctx.seeds, lambda s: make_world("grid20", seed=s),
                         lambda w, s, lr=lr, g=gamma: actor_critic(w, s, lr, g), episodes, gamma=gamma)
        curves[f"lr {lr:g}" + (f", γ {gamma:g}" if gamma != AC_GAMMA else "")] = stack(runs, "steps", episodes)
        figs[key], row = _rate_figures(label, lr, gamma, runs, episodes, tail)
        rows.append(row)
    return ActorCriticResult(ActorCriticHeadline(opt.steps, opt.return_, **figs), ctx, episodes, tail, rows, curves)


def render_actor_critic(res: ActorCriticResult, rep: Report) -> None:
    """The learning-rate table and curves, and the seed's four claims."""
    h = res.headline
    rep.text(f"The tabular one-step actor-critic (softmax preferences, TD(0) critic, actor and critic with "
             f"the same step size) on the open 20x20 grid (-1 a move, +100 at the goal, shortest path "
             f"{h.optimal_steps} moves, optimal return {fmt(h.optimal_return)}); {res.episodes} episodes, "
             f"{len(res.ctx.seeds)} seeds.  *Converged*: the greedy path is a shortest path from that episode "
             f"to the end.  The seed's network and base rate are not given: base = {AC_BASE_LR:g}.")
    rep.table(["setting", "learning rate", "γ", "runs converged", "convergence episode", "final greedy steps",
               f"mean steps, last {res.tail}", f"mean return, last {res.tail}", "success rate"], res.rows,
              caption=f"optimum: {h.optimal_steps} steps, return {fmt(h.optimal_return)}")
    rep.plot_curves("actor_critic_steps.png", res.curves, ylabel="steps per episode", logy=True,
                    window=res.ctx.pick(10, 1), title="20x20 grid: tabular actor-critic, learning rates",
                    hlines={"shortest path": h.optimal_steps})

    def conv(f: ActorCriticFigures) -> str:
        return f"{f.converged_runs}/{f.runs} converged, at {fmt(f.convergence)}; last steps {fmt(f.final_steps)}"

    rep.claim([
        ("learning rate ×0.1: slower to the optimum, still stabilises", "yes", conv(h.low), f"{h.optimal_steps}"),
        ("learning rate ×10: much faster", "yes", conv(h.high), f"{h.optimal_steps}"),
        ("learning rate ×100: overshoots, not precise enough", "yes", conv(h.very_high), f"{h.optimal_steps}"),
        ("γ 0.5: no visible effect", "no effect", conv(h.gamma_half) + f" (base: {conv(h.base)})",
         f"{h.optimal_steps}"),
    ])


AC_GOAL_LR = 0.1


def compute_goal_centre(ctx: StudyContext) -> GoalCentreResult:
    """The actor-critic on the wrapping 20x20 grid, goal in the corner versus the centre."""
    episodes = ctx.pick(400, 15)
    tail = final_window(episodes, 50)
    rows, curves, headline = goal_study(ctx.seeds, {"corner": (19, 19), "centre": (10, 10)},
                                        lambda goal, s: make_world("grid20", edges="wrap", goal=goal, seed=s),
                                        lambda w, s: actor_critic(w, s, AC_GOAL_LR), episodes, AC_GAMMA, tail=tail)
    return GoalCentreResult(headline, ctx, episodes, rows, curves, tail=tail)


def render_goal_centre(res: GoalCentreResult, rep: Report) -> None:
    """The corner-versus-centre table and curves, and the seed's claim."""
    c, m = res.headline.corner, res.headline.centre
    rep.text(f"The tabular actor-critic (step size {AC_GOAL_LR:g}, γ {AC_GAMMA}) on the wrapping 20x20 "
             f"grid (-1 a move, +100 at the goal) from (0, 0): the corner goal {c.goal} is {c.optimal_steps} "
             f"wrapping moves away, the centre {m.goal} {m.optimal_steps}; {res.episodes} episodes, "
             f"{len(res.ctx.seeds)} seeds.  *Excess steps* = steps − the shortest path.")
    rep.table(["goal", "optimal steps", "optimal return", "runs converged", "convergence episode",
               "mean excess steps", f"mean excess steps, first {min(FIRST_20, res.episodes)}",
               f"mean excess steps, last {res.tail}"], res.rows)
    rep.plot_curves("excess_steps_goal.png", res.curves, ylabel="steps − shortest path", logy=True,
                    window=res.ctx.pick(10, 1), title="wrapping 20x20: goal in the corner vs the centre")
    rep.claim([("goal at the centre: the optimal path takes longer to find", "yes",
                f"convergence episode {fmt(m.convergence)} ({m.converged_runs}/{m.runs}) vs {fmt(c.convergence)} "
                f"({c.converged_runs}/{c.runs}); mean excess steps {fmt(m.excess_steps)} vs {fmt(c.excess_steps)}",
                f"{m.optimal_steps} vs {c.optimal_steps} steps")])
