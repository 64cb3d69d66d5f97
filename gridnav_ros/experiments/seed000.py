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

"""Seed 000 (the co-op lecture notes): tabular worlds, random vs Q-learning, and the parameter studies.

The lecture's agent (its ``agent`` class): a Q-table drawn uniformly from
[-2, 0], learning rate 0.1, discount 0.95, the greedy ("max value") policy
with no ε -- the pessimistic random start of the table is its only
exploration -- and episodes of at most 1000 steps from state 0.  Rewards:
-1 per move, +100 for entering the goal.  Every study below uses that
agent unless it says otherwise.

Each study is ``compute_NAME(ctx) -> NAMEResult`` (trains; the result's
``headline`` dataclass holds the figures) and ``render_NAME(result, report)``
(writes the report from the result alone).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.agents.tabular import EpsilonSchedule
from ..core.records.metrics import PolicyScorer, streak_start
from ..core.worlds.registry import make_world
from .common import (Run, all_starts, convergence_episodes, final_greedy_steps, optimum, rollout, run_seeds, stack,
                     success_rate, tabular_agent, train_run, window_mean)
from ..core.records.report import Report, fmt, mean_or_none
from .study import StudyContext, find

ALPHA, GAMMA, Q_INIT = 0.1, 0.95, (-2.0, 0.0)


def lecture_agent(world, seed: int, *, algo: str = "q_learning", alpha: float = ALPHA,
                  gamma: float = GAMMA, epsilon: EpsilonSchedule | float = 0.0, check: bool = True):
    """Seed 000's agent (see the module docstring)."""
    return tabular_agent(world, algo, seed=seed, alpha=alpha, gamma=gamma, epsilon=epsilon,
                         q_init=Q_INIT, check=check)


def static5(seed: int | None = None, **kwargs):
    """The lecture's 5x5 "static" grid: wrap5's map with bounded edges (same state indices)."""
    return make_world("wrap5", edges="bounded", seed=seed, **kwargs)


def _tail(episodes: int) -> int:
    return max(1, min(20, episodes // 5))


def _count(flags) -> str:
    """``k/n``: how many of the per-seed ``flags`` hold."""
    flags = list(flags)
    return f"{sum(bool(f) for f in flags)}/{len(flags)}"


# ------------------------------------------------------------ random vs Q

@dataclass(frozen=True)
class RandomVsQWorld:
    """One grid's figures: the random agent, the lecture's Q-learning agent and the optimum."""

    optimal_steps: int | None
    optimal_return: float | None
    random_success: float | None
    random_final_return: float | None
    q_success: float | None
    q_final_return: float | None
    q_convergence: float | None          # mean over the runs that converged
    q_converged_runs: int
    q_greedy_steps: float | None         # mean greedy path length at the end (runs that have one)
    runs: int


@dataclass(frozen=True)
class RandomVsQHeadline:
    grid3: RandomVsQWorld
    grid20: RandomVsQWorld


@dataclass
class RandomVsQResult:
    headline: RandomVsQHeadline
    ctx: StudyContext
    episodes: int
    random_episodes: int
    tail: int
    max_steps: int
    rows: list[list]                               # per-seed values: world, agent, ...
    curves: dict[str, dict[str, np.ndarray]]       # world -> agent -> (seeds, episodes) returns


def compute_random_vs_q(ctx: StudyContext) -> RandomVsQResult:
    """Random and Q-learning agents on the 3x3 and the 20x20 grid."""
    episodes = ctx.pick(300, 15)
    random_episodes = ctx.pick(100, 10)
    tail = _tail(random_episodes)
    rows, curves, worlds = [], {}, {}
    for name in ("grid3", "grid20"):
        world = make_world(name, seed=0)
        opt = optimum(world, GAMMA)
        rnd, q = (run_seeds(ctx.seeds, lambda s: make_world(name, seed=s),
                            lambda w, s: lecture_agent(w, s, algo="random"), random_episodes, gamma=GAMMA),
                  run_seeds(ctx.seeds, lambda s: make_world(name, seed=s),
                            lambda w, s: lecture_agent(w, s), episodes, gamma=GAMMA))
        curves[name] = {"random": stack(rnd, "return"), "q_learning": stack(q, "return")}
        rnd_succ, q_succ = [success_rate(r) for r in rnd], [success_rate(r) for r in q]
        rnd_final = window_mean(curves[name]["random"], -tail)
        q_final = window_mean(curves[name]["q_learning"], -tail)
        conv = convergence_episodes(q)
        rows += [[name, "random", rnd_succ, rnd_final, opt.return_, "—", opt.steps],
                 [name, "q_learning", q_succ, q_final, opt.return_, conv, opt.steps]]
        worlds[name] = RandomVsQWorld(opt.steps, opt.return_, mean_or_none(rnd_succ), mean_or_none(rnd_final),
                                      mean_or_none(q_succ), mean_or_none(q_final), mean_or_none(conv),
                                      sum(c is not None for c in conv),
                                      mean_or_none([final_greedy_steps(r) for r in q]), len(q))
    return RandomVsQResult(RandomVsQHeadline(**worlds), ctx, episodes, random_episodes, tail,
                           world.max_steps, rows, curves)


def render_random_vs_q(res: RandomVsQResult, rep: Report) -> None:
    """The return curves, the table of both agents on both grids and the seed's claims."""
    rep.text(f"Agents: random ({res.random_episodes} episodes), and the lecture's Q-learning agent "
             f"(α={ALPHA}, γ={GAMMA}, greedy, Q₀ ~ U[{Q_INIT[0]:g}, {Q_INIT[1]:g}]; {res.episodes} episodes); "
             f"episodes of at most {res.max_steps} steps from the top-left corner; {len(res.ctx.seeds)} seeds.  "
             f"'final return' is the mean over the last {res.tail} episodes.")
    for name, curves in res.curves.items():
        rep.plot_curves(f"return_{name}.png", curves, ylabel="return", window=res.ctx.pick(5, 1),
                        title=f"{name}: return per episode",
                        hlines={"optimal": getattr(res.headline, name).optimal_return})
    rep.table(["world", "agent", "success rate", "final return", "optimal return",
               "convergence episode", "optimal steps"], res.rows)
    g3, g20 = res.headline.grid3, res.headline.grid20
    rep.claim([
        ("3x3: Q-learning settles on the shortest path", "after a short exploration phase",
         f"return {fmt(g3.q_final_return)}, converged at episode {fmt(g3.q_convergence)} "
         f"({g3.q_converged_runs}/{g3.runs} runs)", f"return {fmt(g3.optimal_return)}"),
        (f"20x20: random agent reaches the goal in {res.max_steps} steps", "no longer (rarely)",
         f"success rate {fmt(g20.random_success)}", "—"),
        ("20x20: Q-learning", "consistently reaches the goal once the path is found",
         f"success rate {fmt(g20.q_success)}, final return {fmt(g20.q_final_return)}",
         f"return {fmt(g20.optimal_return)}"),
    ])


# ------------------------------------------------------------ random start

@dataclass(frozen=True)
class StartFigures:
    settled: float | None                # mean over the runs that settled
    convergence: float | None            # greedy policy optimal from (0, 0) since (mean)
    all_starts_optimal: float | None     # at the end
    excess_first50: float | None         # mean excess steps, episodes 1 to EARLY


@dataclass(frozen=True)
class RandomStartHeadline:
    fixed: StartFigures
    random: StartFigures
    optimal_steps: int | None            # from (0, 0)
    n_starts: int                        # start cells the all-starts figure is over
    q_star_all_starts: float             # the same figure for Q* (value iteration)


@dataclass
class RandomStartResult:
    headline: RandomStartHeadline
    ctx: StudyContext
    episodes: int
    rows: list[list]
    curves: dict[str, np.ndarray]        # excess steps per episode


def _settled_episode(run: Run, dist: np.ndarray) -> int | None:
    """First episode from which every episode took a shortest path from its start."""
    return streak_start((rec.success and rec.steps == dist[s] for rec, s in zip(run.records, run.starts)),
                        (rec.episode for rec in run.records))


EARLY = 50                               # the random-start table's first episodes


def compute_random_start(ctx: StudyContext) -> RandomStartResult:
    """Fixed start versus a random start each episode (static 5x5 grid)."""
    episodes = ctx.pick(300, 20)
    world = static5(0)
    every = all_starts(world, GAMMA)
    rows, curves, figures = [], {}, {}
    for label, rnd in (("fixed start", False), ("random start", True)):
        runs = run_seeds(ctx.seeds, lambda s: static5(s, random_start=rnd),
                         lambda w, s: lecture_agent(w, s), episodes, gamma=GAMMA)
        excess = np.vstack([[rec.steps - every.dist[s] for rec, s in zip(r.records, r.starts)] for r in runs])
        curves[label] = excess
        settled = [_settled_episode(r, every.dist) for r in runs]
        conv = convergence_episodes(runs)
        allopt = [every.fraction(r.agent.Q) for r in runs]
        first50 = window_mean(excess, 0, EARLY)
        rows.append([label, settled, conv, allopt, first50])
        figures[label.split()[0]] = StartFigures(mean_or_none(settled), mean_or_none(conv),
                                                 mean_or_none(allopt), mean_or_none(first50))
    headline = RandomStartHeadline(figures["fixed"], figures["random"], world.optimal_steps(),
                                   len(every.starts), every.q_star_fraction)
    return RandomStartResult(headline, ctx, episodes, rows, curves)


def render_random_start(res: RandomStartResult, rep: Report) -> None:
    """The settling table, the excess-steps curves and the seed's claims."""
    h = res.headline
    rep.text(f"The lecture's Q-learning agent on the static 5x5 grid, {res.episodes} episodes, "
             f"{len(res.ctx.seeds)} seeds; either always from the corner (0, 0) or from a uniformly "
             f"random free cell.  *Excess steps* = steps taken − the BFS distance from that "
             f"episode's start; *settled* = the episode from which every episode took a shortest path; "
             f"*all-starts optimal* = fraction of the {h.n_starts} start cells whose greedy path is shortest "
             f"(at the end).")
    rep.table(["start", "settled episode", "greedy optimal from (0,0) since", "all-starts optimal",
               f"mean excess steps, episodes 1-{min(EARLY, res.episodes)}"], res.rows)
    rep.plot_curves("excess_steps.png", res.curves, ylabel="excess steps", window=res.ctx.pick(10, 1),
                    title="steps beyond the shortest path from the episode's start", logy=False)
    rep.claim([("random start: learning takes longer", "yes (it no longer follows one path)",
                f"settled at episode {fmt(h.random.settled)} vs {fmt(h.fixed.settled)} fixed", "—"),
               ("greedy policy optimal from every start", "(not measured)",
                f"{fmt(h.random.all_starts_optimal)} random vs {fmt(h.fixed.all_starts_optimal)} fixed",
                f"{fmt(h.q_star_all_starts)} (Q*)")])


# ------------------------------------------------------------ learning rate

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
    tail = _tail(over_one)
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
        rows.append([alpha, conv, _count(c is not None for c in conv), mean, final, succ])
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


# ------------------------------------------------------------ discount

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
    tail = _tail(episodes)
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


# ------------------------------------------------------------ epsilon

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
        rows.append([label, first, second, steps, _count(optimal)])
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


# ------------------------------------------------------------ transfer

@dataclass(frozen=True)
class TransferFigures:
    moved_early: float | None            # mean return, first episodes in the target grid
    fresh_early: float | None
    moved_mean: float | None             # mean return over all episodes in the target
    fresh_mean: float | None
    moved_convergence: float | None      # episodes in the target until the greedy path stayed optimal
    fresh_convergence: float | None
    optimal_steps: int | None            # in the target grid
    optimal_return: float | None


@dataclass(frozen=True)
class TransferHeadline:
    static_to_wrap: TransferFigures
    wrap_to_static: TransferFigures


@dataclass
class TransferResult:
    headline: TransferHeadline
    ctx: StudyContext
    pre: int                             # episodes in the source grid
    post: int                            # episodes in the target grid
    early: int
    rows: list[list]
    curves: dict[tuple[str, str], dict[str, np.ndarray]]    # (source, target) -> agent -> returns


def compute_transfer(ctx: StudyContext) -> TransferResult:
    """A trained agent moved between the static and the wrapping 5x5 grid (same state indices)."""
    pre, post = ctx.pick(100, 10), ctx.pick(100, 10)
    early = max(1, min(10, post // 2))
    worlds = {"static": static5, "wrap": lambda s=None: make_world("wrap5", seed=s)}
    rows, curves, figures = [], {}, {}
    for src, dst in (("static", "wrap"), ("wrap", "static")):
        target = worlds[dst](0)
        opt = optimum(target, GAMMA)
        scorer = PolicyScorer(target, GAMMA)
        moved, fresh = [], []
        for seed in ctx.seeds:
            agent = lecture_agent(worlds[src](seed), seed)
            train_run(worlds[src](seed), agent, pre)
            moved.append(train_run(worlds[dst](seed), agent, post, scorer=scorer, start_episode=pre))
            fresh.append(train_run(worlds[dst](seed), lecture_agent(worlds[dst](seed), seed), post,
                                   scorer=scorer))
        moved_ret, fresh_ret = stack(moved, "return", post), stack(fresh, "return", post)
        curves[src, dst] = {f"trained in {src}": moved_ret, "fresh": fresh_ret}
        moved_conv = [None if c is None else c - pre for c in convergence_episodes(moved)]
        fresh_conv = convergence_episodes(fresh)
        moved_early, fresh_early = window_mean(moved_ret, 0, early), window_mean(fresh_ret, 0, early)
        moved_mean, fresh_mean = window_mean(moved_ret, 0), window_mean(fresh_ret, 0)
        rows += [[f"{src} → {dst}", f"trained in {src}", moved_early, moved_mean, moved_conv, opt.steps, opt.return_],
                 [f"{src} → {dst}", "fresh", fresh_early, fresh_mean, fresh_conv, opt.steps, opt.return_]]
        figures[f"{src}_to_{dst}"] = TransferFigures(
            mean_or_none(moved_early), mean_or_none(fresh_early), mean_or_none(moved_mean), mean_or_none(fresh_mean),
            mean_or_none(moved_conv), mean_or_none(fresh_conv), opt.steps, opt.return_)
    return TransferResult(TransferHeadline(**figures), ctx, pre, post, early, rows, curves)


def render_transfer(res: TransferResult, rep: Report) -> None:
    """The transfer curves and table, and the seed's claims (the optimum: the target grid's)."""
    rep.text(f"The lecture's agent trains {res.pre} episodes in one 5x5 grid, then continues (same "
             f"Q-table) {res.post} episodes in the other; 'fresh' is a new agent trained only in the "
             f"target grid.  Both grids number cells the same way, so the Q-table carries over.  "
             f"{len(res.ctx.seeds)} seeds; 'early' = the first {res.early} episodes in the target.")
    for (src, dst), curves in res.curves.items():
        optimal = getattr(res.headline, f"{src}_to_{dst}").optimal_return
        rep.plot_curves(f"return_{src}_to_{dst}.png", curves, ylabel="return", window=res.ctx.pick(3, 1),
                        title=f"{src} → {dst}: return in the {dst} grid", hlines={"optimal": optimal})
    rep.table(["transfer", "agent", "early return", "mean return", "episodes to converge in target",
               "optimal steps", "optimal return"], res.rows)
    to_wrap, to_static = res.headline.static_to_wrap, res.headline.wrap_to_static
    rep.claim([("static → wrap: does fine at once", "yes",
                f"early return {fmt(to_wrap.moved_early)} vs fresh {fmt(to_wrap.fresh_early)}",
                fmt(to_wrap.optimal_return)),
               ("wrap → static: struggles at first, then adjusts", "yes",
                f"early return {fmt(to_static.moved_early)} vs fresh {fmt(to_static.fresh_early)}",
                fmt(to_static.optimal_return))])


# ------------------------------------------------------------ cliff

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
        rows.append([algo, online, steps, returns, margins, _count(p.success for p in paths)])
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


# ------------------------------------------------------------ goal in the centre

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
        rows.append([label, opt.steps, opt.return_, _count(c is not None for c in conv), conv, mean, first20]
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


# ------------------------------------------------------------ DQN encodings

DQN_LECTURE = dict(hidden=[50, 10], lr=0.002, gamma=0.99, epsilon=1.0, epsilon_min=0.05,
                   epsilon_decay=0.97, epsilon_schedule="exponential")
"""The lecture's "coordinate representation" runs: Env(5,5), learning rate 0.002, discount
0.99, hidden layers 50 and 10, ε down to 0.05 (the rest: the core's DQN defaults)."""

DQN_MAX_STEPS = 300
ENCODINGS = ("onehot", "coords")


@dataclass(frozen=True)
class EncodingFigures:
    encoding: str
    inputs: int                          # network inputs (the encoding table's width)
    convergence: float | None
    success_rate: float | None
    final_return: float | None
    greedy_steps: float | None
    all_starts_optimal: float | None
    time_s: float


@dataclass(frozen=True)
class DqnEncodingHeadline:
    onehot: EncodingFigures
    coords: EncodingFigures
    optimal_steps: int | None
    optimal_return: float | None
    q_star_all_starts: float             # the all-starts figure of Q* (value iteration)
    n_starts: int


@dataclass
class DqnEncodingResult:
    headline: DqnEncodingHeadline
    ctx: StudyContext
    episodes: int
    rows: list[list]
    curves: dict[str, np.ndarray]


def compute_dqn_encoding(ctx: StudyContext) -> DqnEncodingResult:
    """DQN with a one-hot state versus (row, col) coordinates on the static 5x5 grid."""
    from ..core.agents.dqn import DQNAgent, make_config
    from ..core.agents.dqn.encodings import encoding_table

    episodes = ctx.pick(300, 8)
    world = static5(0, max_steps=DQN_MAX_STEPS)
    mdp = world.mdp()
    every = all_starts(world, DQN_LECTURE["gamma"])
    scorer = PolicyScorer(world, DQN_LECTURE["gamma"])
    opt = optimum(world, GAMMA)
    tail = max(1, min(50, episodes // 5))
    rows, curves, figures = [], {}, {}
    for enc in ENCODINGS:
        config = make_config({**DQN_LECTURE, "encoding": enc})
        runs = []
        for seed in ctx.seeds:
            w = static5(seed, max_steps=DQN_MAX_STEPS)
            runs.append(train_run(w, DQNAgent(w.n_states, w.n_actions, config, world=w, seed=seed),
                                  episodes, scorer=scorer))
        ret = stack(runs, "return", episodes)
        curves[enc] = ret
        conv = convergence_episodes(runs)
        qs = [r.agent.q_values() for r in runs]
        steps = [rollout(mdp, q, world.start_state, world.is_goal).goal_steps for q in qs]
        allopt = [every.fraction(q) for q in qs]
        succ, final, times = [success_rate(r) for r in runs], window_mean(ret, -tail), [r.elapsed_s for r in runs]
        rows.append([enc, conv, succ, final, steps, allopt, times])
        figures[enc] = EncodingFigures(enc, int(encoding_table(world, enc).shape[1]), mean_or_none(conv),
                                       mean_or_none(succ), mean_or_none(final), mean_or_none(steps),
                                       mean_or_none(allopt), float(np.mean(times)))
    headline = DqnEncodingHeadline(**figures, optimal_steps=opt.steps, optimal_return=opt.return_,
                                   q_star_all_starts=every.q_star_fraction, n_starts=len(every.starts))
    return DqnEncodingResult(headline, ctx, episodes, rows, curves)


def render_dqn_encoding(res: DqnEncodingResult, rep: Report) -> None:
    """The encoding table and curves, and the seed's claims."""
    h = res.headline
    rep.text(f"The core's DQN on the static 5x5 grid (−1 per move, +100 at the goal), episodes of at "
             f"most {DQN_MAX_STEPS} steps from (0, 0), {res.episodes} episodes (the lecture: 2000), "
             f"{len(res.ctx.seeds)} seeds; options {DQN_LECTURE}.  Input: `onehot` ({h.onehot.inputs} inputs, "
             f"one per cell) or `coords` (the lecture's (row, col) coordinates, {h.coords.inputs} inputs).  "
             f"*All-starts optimal* = fraction of the {h.n_starts} cells from which the greedy path is shortest.")
    rep.table(["input", "convergence episode", "success rate", "final return", "greedy path steps",
               "all-starts optimal", "time (s)"], res.rows,
              caption=f"optimal: {h.optimal_steps} steps, return {fmt(h.optimal_return)}")
    rep.plot_curves("return_dqn_encoding.png", res.curves, ylabel="return", window=res.ctx.pick(10, 1),
                    title="DQN on the static 5x5 grid: one-hot vs coordinates", hlines={"optimal": h.optimal_return})
    rep.claim([("DQN learns the 5x5 grid from coordinates", "yes (parameter-tuning plots)",
                f"converged at episode {fmt(h.coords.convergence)} (coords) vs "
                f"{fmt(h.onehot.convergence)} (one-hot); final return {fmt(h.coords.final_return)} "
                f"vs {fmt(h.onehot.final_return)}", f"return {fmt(h.optimal_return)}"),
               ("coordinates let the network generalise across cells", "(not measured)",
                f"all-starts optimal {fmt(h.coords.all_starts_optimal)} (coords) vs "
                f"{fmt(h.onehot.all_starts_optimal)} (one-hot)", f"{fmt(h.q_star_all_starts)} (Q*)")])
