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

"""The lecture's parameter sweeps: ``s000_learning_rate`` (α), ``s000_discount`` (γ) and ``s000_epsilon`` (ε)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.agents.tabular import EpsilonSchedule
from ...core.records.report import Report, fmt, mean_or_none
from ...core.worlds.registry import make_world
from ..common import all_starts, convergence_episodes, optimum, rollout, run_seeds, stack, success_rate, window_mean
from ..study import StudyContext, find
from .lecture import ALPHA, GAMMA, final_window, k_of_n, lecture_agent, static5

LEARNING_RATES = (0.01, 0.1, 0.2, 0.5, 0.9, 1.8, 1.9)


@dataclass(frozen=True)
class RateFigures:
    alpha: float
    episodes: int
    convergence: float | None            # mean over the runs that converged
    converged_runs: int
    runs: int
    mean_return: float | None
    final_return: float | None
    success_rate: float | None


@dataclass(frozen=True)
class LearningRateHeadline:
    rates: tuple[RateFigures, ...]       # one per α of LEARNING_RATES
    optimal_steps: int | None
    optimal_return: float | None

    def at(self, alpha: float) -> RateFigures:
        return find(self.rates, alpha=alpha)


@dataclass
class LearningRateResult:
    headline: LearningRateHeadline
    ctx: StudyContext
    episodes: int
    over_one: int                        # episodes for α > 1
    max_steps: int
    rows: list[list]
    curves: dict[float, np.ndarray]      # α -> (seeds, episodes) returns


def compute_learning_rate(ctx: StudyContext) -> LearningRateResult:
    """The learning-rate sweep, α from 0.01 to 1.9, on the static 5x5 grid."""
    episodes = ctx.pick(200, 15)
    over_one = ctx.pick(60, 5)
    tail = final_window(over_one)
    world = static5(0)
    opt = optimum(world, GAMMA)
    rows, curves, rates = [], {}, []
    for alpha in LEARNING_RATES:
        n = episodes if alpha <= 1 else over_one
        runs = run_seeds(ctx.seeds, static5, lambda w, s: lecture_agent(w, s, alpha=alpha, check=False),
                         n, gamma=GAMMA)
        ret = stack(runs, "return", n)
        curves[alpha] = ret
        conv = convergence_episodes(runs)
        mean, final, succ = window_mean(ret, 0), window_mean(ret, -tail), [success_rate(r) for r in runs]
        rows.append([alpha, conv, k_of_n(c is not None for c in conv), mean, final, succ])
        rates.append(RateFigures(alpha, n, mean_or_none(conv), sum(c is not None for c in conv), len(runs),
                                 mean_or_none(mean), mean_or_none(final), mean_or_none(succ)))
    headline = LearningRateHeadline(tuple(rates), opt.steps, opt.return_)
    return LearningRateResult(headline, ctx, episodes, over_one, world.max_steps, rows, curves)


def render_learning_rate(res: LearningRateResult, rep: Report) -> None:
    """The sweep's table, three plots of the return curves and the seed's claims."""
    h = res.headline
    rep.text(f"The lecture's agent with α ∈ {list(LEARNING_RATES)} on the static 5x5 grid, "
             f"{res.episodes} episodes ({res.over_one} for α > 1, where every episode runs into the "
             f"{res.max_steps}-step limit), {len(res.ctx.seeds)} seeds.  **α > 1 is outside the convergent "
             f"range (0, 1] of the Q-learning update**: `TabularAgent` refuses it unless built with "
             f"`check=False`, which this study does to reproduce the lecture's plots.  An α > 1 "
             f"update overshoots its target, Q-values flip sign and the greedy agent loops until "
             f"the {res.max_steps}-step limit.")
    rep.table(["α", "convergence episode", "runs converged", "mean return", "final return",
               "success rate"], res.rows, caption=f"optimal: {h.optimal_steps} steps, return {fmt(h.optimal_return)}")
    w, opt = res.ctx.pick(5, 1), {"optimal": h.optimal_return}
    for filename, title, low, high in (
            ("return_small_alpha.png", "α = 0.01, 0.1, 0.2", 0.0, 0.2),
            ("return_mid_alpha.png", "α = 0.1, 0.2, 0.5, 0.9", 0.1, 0.9),
            ("return_high_alpha.png", "α = 0.9, 1.8, 1.9 (α > 1: outside the convergent range)", 0.9, 2.0)):
        rep.plot_curves(filename, {f"α={a}": c for a, c in res.curves.items() if low <= a <= high},
                        ylabel="return", title=title, window=w, hlines=opt)
    a18, a19 = h.at(1.8), h.at(1.9)
    rep.claim([("larger α learns faster (0.01 → 0.9)", "yes; 0.01 shows no improvement for ~100 episodes",
                f"convergence episode {fmt(h.at(0.01).convergence)} (α=0.01), "
                f"{fmt(h.at(0.1).convergence)} (0.1), {fmt(h.at(0.9).convergence)} (0.9)", "—"),
               ("α = 1.8, 1.9", "worse; 1.9 much worse",
                f"runs converged: {a18.converged_runs}/{a18.runs} and {a19.converged_runs}/{a19.runs}; "
                f"mean return {fmt(a18.mean_return)} and {fmt(a19.mean_return)}",
                f"return {fmt(h.optimal_return)}")])


@dataclass(frozen=True)
class DiscountFigures:
    gamma: float
    mean_return: float | None
    final_return: float | None
    convergence: float | None
    greedy_steps: float | None           # learned greedy path from the start (runs that reach the goal)
    optimal_steps: int | None
    q_star_return: float | None          # of Q*'s greedy path at this γ (None: it does not reach the goal)
    v_star_start: float
    q_star_reach: int                    # Q*'s greedy path is shortest from every cell this close to the goal
    q_star_all_starts: float             # fraction of cells from which Q*'s greedy path is shortest


@dataclass(frozen=True)
class DiscountHeadline:
    low: DiscountFigures                 # γ = 0.1
    high: DiscountFigures                # γ = 0.95
    optimal_return: float | None         # return of the optimal path (Q*'s at the lecture's γ = 0.95)


@dataclass
class DiscountResult:
    headline: DiscountHeadline
    ctx: StudyContext
    episodes: int
    farthest: int                        # the largest BFS distance to the goal on the grid
    rows: list[list]
    curves: dict[str, np.ndarray]


def compute_discount(ctx: StudyContext) -> DiscountResult:
    """Discount 0.1 versus 0.95 on the 20x20 grid."""
    episodes = ctx.pick(200, 10)
    tail = final_window(episodes)
    world = make_world("grid20", seed=0)
    mdp = world.mdp()
    rows, curves, figures = [], {}, []
    for gamma in (0.1, 0.95):
        opt = optimum(world, gamma)
        every = all_starts(world, gamma)
        runs = run_seeds(ctx.seeds, lambda s: make_world("grid20", seed=s),
                         lambda w, s: lecture_agent(w, s, gamma=gamma), episodes, gamma=gamma)
        ret = stack(runs, "return", episodes)
        curves[f"γ={gamma}"] = ret
        conv = convergence_episodes(runs)
        mean, final = window_mean(ret, 0), window_mean(ret, -tail)
        greedy = [rollout(mdp, r.agent.Q, world.start_state, world.is_goal).goal_steps for r in runs]
        rows.append([gamma, mean, final, conv, greedy, opt.steps, opt.return_, opt.value])
        figures.append(DiscountFigures(gamma, mean_or_none(mean), mean_or_none(final), mean_or_none(conv),
                                       mean_or_none(greedy), opt.steps, opt.return_, opt.value,
                                       every.reach(every.q_star), every.q_star_fraction))
    farthest = int(max(every.dist[s] for s in every.starts))
    headline = DiscountHeadline(figures[0], figures[1], optimum(world, GAMMA).return_)
    return DiscountResult(headline, ctx, episodes, farthest, rows, curves)


def render_discount(res: DiscountResult, rep: Report) -> None:
    """The discount table and curves, and the seed's claim."""
    h = res.headline
    rep.text(f"The lecture's agent with γ = {h.low.gamma} or {h.high.gamma} on the 20x20 grid (α={ALPHA}), "
             f"{res.episodes} episodes, {len(res.ctx.seeds)} seeds.  With γ = {h.low.gamma} the goal's +100 "
             f"is worth 100·{h.low.gamma}^k after k steps, soon far below the precision of the values: "
             f"the exact model's Q* (value iteration) follows a shortest path only from the cells "
             f"within {h.low.q_star_reach} steps of the goal ({fmt(h.low.q_star_all_starts)} of the cells; "
             f"the start is {h.low.optimal_steps} steps away), so farther out the greedy policy has "
             f"nothing to follow.  With γ = {h.high.gamma} it does from the cells up to "
             f"{h.high.q_star_reach} steps away ({fmt(h.high.q_star_all_starts)} of the cells; the farthest "
             f"is {res.farthest} steps away).")
    rep.table(["γ", "mean return", "final return", "convergence episode", "greedy path steps",
               "optimal steps", "return of Q*'s path", "V*(start)"], res.rows)
    rep.plot_curves("return_discount.png", res.curves, ylabel="return", window=res.ctx.pick(5, 1),
                    title="20x20 grid: discount 0.1 vs 0.95", hlines={"optimal": h.optimal_return})
    rep.claim([("greater discount, better results", f"yes (γ={h.high.gamma} over {h.low.gamma})",
                f"mean return {fmt(h.high.mean_return)} ({h.high.gamma}) vs "
                f"{fmt(h.low.mean_return)} ({h.low.gamma})", f"return {fmt(h.optimal_return)}")])


@dataclass(frozen=True)
class EpsilonFigures:
    label: str
    first_half: float | None             # mean return, first half of the episodes
    second_half: float | None
    greedy_steps: float | None           # greedy path at the end (runs that reach the goal)
    greedy_optimal_runs: int             # runs whose greedy path at the end is a shortest one
    runs: int


@dataclass(frozen=True)
class EpsilonHeadline:
    greedy: EpsilonFigures               # ε = 0, the lecture's normal agent
    eps_0_1: EpsilonFigures
    eps_0_5: EpsilonFigures
    eps_0_9: EpsilonFigures
    eps_0_9_decaying: EpsilonFigures     # 0.9 → 0 over the first half
    optimal_steps: int | None
    optimal_return: float | None


@dataclass
class EpsilonResult:
    headline: EpsilonHeadline
    ctx: StudyContext
    episodes: int
    half: int
    rows: list[list]
    curves: dict[str, np.ndarray]


def compute_epsilon(ctx: StudyContext) -> EpsilonResult:
    """ε-greedy exploration: 0 (the normal agent), 0.1, 0.5, 0.9 and 0.9 decaying over the first half."""
    episodes = ctx.pick(300, 20)
    half = episodes // 2
    world = static5(0)
    mdp = world.mdp()
    opt = optimum(world, GAMMA)
    settings = {
        "greedy": ("normal (ε=0)", 0.0),
        "eps_0_1": ("ε=0.1", 0.1),
        "eps_0_5": ("ε=0.5", 0.5),
        "eps_0_9": ("ε=0.9", 0.9),
        "eps_0_9_decaying": ("ε=0.9 → 0 over the first half",
                             EpsilonSchedule("linear", 0.9, 0.0, decay_episodes=max(1, half))),
    }
    rows, curves, figures = [], {}, {}
    for key, (label, eps) in settings.items():
        runs = run_seeds(ctx.seeds, static5, lambda w, s: lecture_agent(w, s, epsilon=eps), episodes,
                         gamma=GAMMA)
        ret = stack(runs, "return", episodes)
        curves[label] = ret
        steps = [rollout(mdp, r.agent.Q, world.start_state, world.is_goal).goal_steps for r in runs]
        first, second = window_mean(ret, 0, half), window_mean(ret, half)
        optimal = [g is not None and g == opt.steps for g in steps]
        rows.append([label, first, second, steps, k_of_n(optimal)])
        figures[key] = EpsilonFigures(label, mean_or_none(first), mean_or_none(second), mean_or_none(steps),
                                      sum(optimal), len(runs))
    headline = EpsilonHeadline(**figures, optimal_steps=opt.steps, optimal_return=opt.return_)
    return EpsilonResult(headline, ctx, episodes, half, rows, curves)


def render_epsilon(res: EpsilonResult, rep: Report) -> None:
    """The ε table and curves, and the seed's claims."""
    h = res.headline
    rep.text(f"The lecture's agent on the static 5x5 grid with ε-greedy exploration, {res.episodes} "
             f"episodes, {len(res.ctx.seeds)} seeds.  The decaying schedule falls linearly from 0.9 to 0 "
             f"over the first {res.half} episodes, then the agent is greedy.")
    rep.table(["agent", "mean return, first half", "mean return, second half",
               "greedy path steps (end)", "greedy path optimal"], res.rows,
              caption=f"optimal: {h.optimal_steps} steps, return {fmt(h.optimal_return)}")
    rep.plot_curves("return_epsilon.png", res.curves, ylabel="return", window=res.ctx.pick(10, 1),
                    title="static 5x5: ε-greedy exploration", hlines={"optimal": h.optimal_return})
    best = fmt(h.optimal_return)
    rep.claim([("ε = 0.1: slightly worse than ε = 0 (random spikes)", "yes",
                f"2nd-half return {fmt(h.eps_0_1.second_half)} vs {fmt(h.greedy.second_half)}", best),
               ("ε = 0.9: not beneficial", "yes (mostly random)",
                f"2nd-half return {fmt(h.eps_0_9.second_half)}", best),
               ("ε = 0.9 only over the first half: much better than constant 0.9", "yes",
                f"2nd-half return {fmt(h.eps_0_9_decaying.second_half)}", best)])
