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

"""``s000_random_vs_q``: a random agent and the lecture's Q-learning agent on the 3x3 and the 20x20 grid."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.records.report import Report, fmt, mean_or_none
from ...core.worlds.registry import make_world
from ..common import (convergence_episodes, final_greedy_steps, goal_reward, optimum, run_seeds, stack,
                      success_probability, success_rate, window_mean)
from ..study import StudyContext
from .lecture import ALPHA, GAMMA, Q_INIT, final_window, lecture_agent


@dataclass(frozen=True)
class RandomVsQWorld:
    """One grid's figures: the random agent, the lecture's Q-learning agent and the optimum."""

    optimal_steps: int | None
    optimal_return: float | None
    random_success: float | None
    random_success_exact: float          # P(a uniformly random walk reaches the goal within the step limit)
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
    episodes: dict[str, int]                       # Q-learning's, per world
    random_episodes: int
    tail: int
    max_steps: int
    rows: list[list]                               # per-seed values: world, agent, ...
    curves: dict[str, dict[str, np.ndarray]]       # world -> agent -> (seeds, episodes) returns


def compute_random_vs_q(ctx: StudyContext) -> RandomVsQResult:
    """Random and Q-learning agents on the 3x3 and the 20x20 grid."""
    episodes = {"grid3": ctx.pick(300, 15), "grid20": ctx.pick(1500, 15)}     # 20x20: ~1100 to the optimum
    random_episodes = ctx.pick(100, 10)
    tail = final_window(random_episodes)
    rows, curves, worlds = [], {}, {}
    for name in ("grid3", "grid20"):
        world = make_world(name, seed=0)
        opt = optimum(world, GAMMA)
        rnd, q = (run_seeds(ctx.seeds, lambda s: make_world(name, seed=s),
                            lambda w, s: lecture_agent(w, s, algo="random"), random_episodes, gamma=GAMMA),
                  run_seeds(ctx.seeds, lambda s: make_world(name, seed=s),
                            lambda w, s: lecture_agent(w, s), episodes[name], gamma=GAMMA))
        curves[name] = {"random": stack(rnd, "return"), "q_learning": stack(q, "return")}
        rnd_succ, q_succ = [success_rate(r) for r in rnd], [success_rate(r) for r in q]
        rnd_final = window_mean(curves[name]["random"], -tail)
        q_final = window_mean(curves[name]["q_learning"], -tail)
        conv = convergence_episodes(q)
        rows += [[name, "random", rnd_succ, rnd_final, opt.return_, "—", opt.steps],
                 [name, "q_learning", q_succ, q_final, opt.return_, conv, opt.steps]]
        uniform = np.full((world.n_states, world.n_actions), 1.0 / world.n_actions)
        exact = float(success_probability(goal_reward(world), uniform, world.max_steps)[world.start_state])
        worlds[name] = RandomVsQWorld(opt.steps, opt.return_, mean_or_none(rnd_succ), exact, mean_or_none(rnd_final),
                                      mean_or_none(q_succ), mean_or_none(q_final), mean_or_none(conv),
                                      sum(c is not None for c in conv),
                                      mean_or_none([final_greedy_steps(r) for r in q]), len(q))
    return RandomVsQResult(RandomVsQHeadline(**worlds), ctx, episodes, random_episodes, tail,
                           world.max_steps, rows, curves)


def render_random_vs_q(res: RandomVsQResult, rep: Report) -> None:
    """The return curves, the table of both agents on both grids and the seed's claims."""
    rep.text(f"Agents: random ({res.random_episodes} episodes), and the lecture's Q-learning agent "
             f"(α={ALPHA}, γ={GAMMA}, greedy, Q₀ ~ U[{Q_INIT[0]:g}, {Q_INIT[1]:g}]; {res.episodes['grid3']} "
             f"episodes on the 3x3 grid, "
             f"{res.episodes['grid20']} on the 20x20, where it needs about 1100 to hold the shortest path); "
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
         f"success rate {fmt(g20.random_success)}; differs: a uniform random walk from the corner reaches the "
         f"far corner within {res.max_steps} steps with probability {fmt(g20.random_success_exact)} (exact, "
         f"from the model), so 'not able' holds for most episodes, not all",
         f"{fmt(g20.random_success_exact)} (random walk, exact)"),
        ("20x20: Q-learning", "consistently reaches the goal once the path is found",
         f"success rate {fmt(g20.q_success)}, final return {fmt(g20.q_final_return)}, converged at episode "
         f"{fmt(g20.q_convergence)} ({g20.q_converged_runs}/{g20.runs} runs), final greedy path "
         f"{fmt(g20.q_greedy_steps)} steps", f"return {fmt(g20.optimal_return)}, {g20.optimal_steps} steps"),
    ])
