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

"""Seed 000's actor-critic studies: a learning-rate ladder (×0.1, base, ×10, ×100, and the base with γ 0.5).

* ``s000_actor_critic`` -- the tabular one-step actor-critic (Sutton & Barto §13.5,
  :class:`~gridnav_ros.core.agents.pg.TabularActorCritic`, whose step size plays the learning rate's part) on
  the open 20x20 grid, goal 38 moves away: base 0.01, γ 0.95 (the lecture's), 2000 episodes (the seed's
  ×0.1 claim: "stabilises within 2000 episodes").
* ``s000_actor_critic_net`` -- the seed's own: a network (gridnav's one-step actor-critic, the ``grid``
  preset: base lr 1e-3) on the *wrapping* 20x20 grid with the goal in the last cell, two wrapping moves
  from the start; each run 300 episodes or 10,000 steps (×0.1: 30,000), whichever ends first (an update a step).
* ``s000_goal_centre`` -- the tabular actor-critic on the 20x20 *wrapping* grid (the seed: "an edge
  wrapping environment"), goal in the corner -- two wrapping moves from the start -- or the centre
  (:func:`~.goal_centre.goal_study`).

The seed gives neither its network nor its base rate.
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
from .lecture import final_window, gridnav_agent

AC_GAMMA = 0.95
AC_BASE_LR = 0.01
AC_EPISODES = 2000
NET_BASE_LR = 1e-3
NET_EPISODES, NET_STEP_BUDGET, NET_LOW_BUDGET = 300, 10_000, 30_000     # ×0.1: its 300 episodes take ~27,000
NET_GOAL = (19, 19)
SEED_BASE_EPISODES = 200                 # the seed: "at around 200 episodes ... achieved the optimal state"
#: (headline field, label, factor on the base rate, γ), in the order the runs go
LADDER = (("low", "×0.1", 0.1, AC_GAMMA), ("base", "base", 1.0, AC_GAMMA), ("high", "×10", 10.0, AC_GAMMA),
          ("very_high", "×100", 100.0, AC_GAMMA), ("gamma_half", "base, γ 0.5", 1.0, 0.5))


def actor_critic(world, seed: int, lr: float, gamma: float = AC_GAMMA):
    """The tabular actor-critic of these studies (actor and critic with the same step size)."""
    from ...core.agents.pg import TabularActorCritic

    return TabularActorCritic(world.n_states, world.n_actions, lr=lr, gamma=gamma, rng=agent_seed(seed))


def network_actor_critic(world, seed: int, lr: float, gamma: float = AC_GAMMA):
    """The neural one-step actor-critic of ``gridnav train``: the ``grid`` preset at learning rate ``lr``."""
    return gridnav_agent(world, seed, "actor_critic", {"preset": "grid", "lr": lr}, gamma)


def policy_entropy(prefs: np.ndarray) -> float:
    """Mean over the states of the entropy (nats) of the softmax of ``prefs``: ln 4 ≈ 1.39 for four equal actions."""
    p = np.exp(prefs - prefs.max(axis=1, keepdims=True))
    p /= p.sum(axis=1, keepdims=True)
    return float(-(p * np.log(np.where(p > 0, p, 1.0))).sum(axis=1).mean())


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
    episodes_run: float                  # mean over the runs (a step budget may end one early)
    entropy: float                       # policy_entropy at the end, mean over the runs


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
    step_budgets: dict[str, int] | None = None     # LADDER key -> each run's step budget (the network's)
    max_steps: int | None = None         # per episode


def _rate_figures(label, lr, gamma, runs: list[Run], tail: int) -> tuple[ActorCriticFigures, list]:
    conv = convergence_episodes(runs)
    greedy = [final_greedy_steps(r) for r in runs]
    steps = [window_mean(r.curve("steps"), -tail)[0] for r in runs]          # each run's own last episodes
    ret = [window_mean(r.curve("return"), -tail)[0] for r in runs]
    succ = [success_rate(r) for r in runs]
    ran = [len(r.records) for r in runs]
    ent = [policy_entropy(r.agent.q_values()) for r in runs]
    f = ActorCriticFigures(label, lr, gamma, sum(c is not None for c in conv), len(runs), mean_or_none(conv),
                           mean_or_none([g for g in greedy if g is not None]), mean_or_none(steps),
                           mean_or_none(ret), mean_or_none(succ), float(np.mean(ran)), float(np.mean(ent)))
    return f, [label, lr, gamma, f"{f.converged_runs}/{f.runs}", conv, greedy, steps, ret, succ, ran, ent]


def _ladder(ctx: StudyContext, world_of, agent_of, base_lr: float, episodes: int, tail: int, gamma_opt: float,
            budgets: dict[str, int] | None = None) -> tuple[ActorCriticHeadline, list[list], dict[str, np.ndarray]]:
    """Runs of ``agent_of(world, seed, lr, γ)`` in ``world_of(seed)`` for each rung of :data:`LADDER`, each
    ended by ``budgets[key]`` steps if given.
    """
    opt = optimum(world_of(0), gamma_opt)
    rows, curves, figs = [], {}, {}
    for key, label, factor, gamma in LADDER:
        lr = base_lr * factor
        runs = run_seeds(ctx.seeds, world_of, lambda w, s, lr=lr, g=gamma: agent_of(w, s, lr, g), episodes,
                         gamma=gamma, step_budget=(budgets or {}).get(key))
        curves[f"lr {lr:g}" + (f", γ {gamma:g}" if gamma != AC_GAMMA else "")] = stack(runs, "steps", episodes)
        figs[key], row = _rate_figures(label, lr, gamma, runs, tail)
        rows.append(row)
    return ActorCriticHeadline(opt.steps, opt.return_, **figs), rows, curves


def compute_actor_critic(ctx: StudyContext) -> ActorCriticResult:
    """The tabular actor-critic on the 20x20 grid: learning rate ×0.1 / ×1 / ×10 / ×100 and γ 0.5."""
    episodes = ctx.pick(AC_EPISODES, 15)
    tail = final_window(episodes, 50)
    headline, rows, curves = _ladder(ctx, lambda s: make_world("grid20", seed=s), actor_critic, AC_BASE_LR,
                                     episodes, tail, AC_GAMMA)
    return ActorCriticResult(headline, ctx, episodes, tail, rows, curves, max_steps=1000)


def compute_actor_critic_net(ctx: StudyContext) -> ActorCriticResult:
    """The seed's actor-critic network on the wrapping 20x20 grid: the same ladder."""
    episodes, max_steps = ctx.pick(NET_EPISODES, 5), ctx.pick(1000, 50)
    budgets = {key: ctx.pick(NET_LOW_BUDGET if key == "low" else NET_STEP_BUDGET, 250) for key, *_ in LADDER}
    tail = final_window(episodes, 50)
    headline, rows, curves = _ladder(
        ctx, lambda s: make_world("grid20", edges="wrap", goal=NET_GOAL, seed=s, max_steps=max_steps),
        network_actor_critic, NET_BASE_LR, episodes, tail, AC_GAMMA, budgets)
    return ActorCriticResult(headline, ctx, episodes, tail, rows, curves, budgets, max_steps)


def _render_ladder(res: ActorCriticResult, rep: Report, what: str, filename: str, title: str) -> None:
    h = res.headline
    budget = ""
    if res.step_budgets:
        steps = ", ".join(f"{label} {res.step_budgets[key]:,}" for key, label, *_ in LADDER)
        budget = f" or a number of steps ({steps}), whichever ends first"
    rep.text(f"{what} (-1 a move, +100 at the goal, shortest path {h.optimal_steps} moves, optimal return "
             f"{fmt(h.optimal_return)}); {res.episodes} episodes{budget}, at most {res.max_steps} steps each, "
             f"{len(res.ctx.seeds)} seed(s).  *Converged*: the greedy path is a shortest path from that episode "
             f"to the end.  *Entropy*: of the softmax policy, mean over the cells (ln 4 = 1.39: uniform).")
    rep.table(["setting", "learning rate", "γ", "runs converged", "convergence episode", "final greedy steps",
               f"mean steps, last {res.tail}", f"mean return, last {res.tail}", "success rate", "episodes run",
               "policy entropy"], res.rows, caption=f"optimum: {h.optimal_steps} steps, return {fmt(h.optimal_return)}")
    rep.plot_curves(filename, res.curves, ylabel="steps per episode", logy=True, window=res.ctx.pick(10, 1),
                    title=title, hlines={"shortest path": h.optimal_steps})


def _conv(f: ActorCriticFigures) -> str:
    return (f"{f.converged_runs}/{f.runs} converged, at {fmt(f.convergence)}; last steps {fmt(f.final_steps)}, "
            f"entropy {fmt(f.entropy)}")


def _claims(h: ActorCriticHeadline, why: dict[str, str]) -> list[tuple]:
    """The seed's five claims on the ladder, each with ``why[key]`` appended where ours differs."""
    def done(f: ActorCriticFigures) -> bool:
        return f.converged_runs == f.runs

    holds = {"base": done(h.base) and SEED_BASE_EPISODES / 2 <= h.base.convergence <= 2 * SEED_BASE_EPISODES,
             "low": done(h.low) and h.low.convergence >= h.base.convergence if done(h.base) else done(h.low),
             "high": done(h.high) and (not done(h.base) or h.high.convergence < h.base.convergence),
             "very_high": h.very_high.converged_runs < h.very_high.runs,
             "gamma_half": h.gamma_half.converged_runs == h.base.converged_runs}
    seed = {"base": f"stabilises at about episode {SEED_BASE_EPISODES}",
            "low": "slower, still stabilises within 2000 episodes", "high": "much faster to the optimum",
            "very_high": "overshoots, not precise enough", "gamma_half": "no visible effect"}
    rows = []
    for key, label, factor, gamma in LADDER:
        f = getattr(h, key)
        here = _conv(f) + (f" (base: {_conv(h.base)})" if key == "gamma_half" else "")
        rows.append((f"{label}: lr {f.lr:g}, γ {f.gamma:g}, {f.episodes_run:g} episodes", seed[key],
                     here if holds[key] else f"{here}; differs: {why.get(key, 'see the table')}",
                     f"{h.optimal_steps} steps"))
    return rows


def render_actor_critic(res: ActorCriticResult, rep: Report) -> None:
    """The tabular ladder's table and curves, and the seed's claims."""
    h = res.headline
    _render_ladder(res, rep, "The tabular one-step actor-critic (softmax preferences, TD(0) critic, actor and critic "
                   f"with the same step size; the seed's network and base rate are not given: base {AC_BASE_LR:g}) "
                   "on the open 20x20 grid from (0, 0)", "actor_critic_steps.png",
                   "20x20 grid: tabular actor-critic, learning rates")
    far = 100 * 0.5 ** (h.optimal_steps - 1)
    why = {"base": f"the goal is {h.optimal_steps} moves from the start here, 2 in the seed's wrapping grid "
                   f"(s000_actor_critic_net), and a tabular step of {AC_BASE_LR:g} carries the goal's value back "
                   f"one cell at a time",
           "low": f"a tenth of the base's step, and the base itself needs {fmt(h.base.convergence)} episodes",
           "gamma_half": f"at γ 0.5 the goal's +100 is worth {far:.1g} at the start, {h.optimal_steps} moves "
                         f"away, so the critic points nowhere (in the seed's grid it is 2 moves away)"}
    rep.claim(_claims(h, why))


def render_actor_critic_net(res: ActorCriticResult, rep: Report) -> None:
    """The network ladder's table and curves, and the seed's claims."""
    h = res.headline
    _render_ladder(res, rep, f"gridnav's neural one-step actor-critic (`--pg-preset grid`: two 64-64 tanh "
                   f"bodies over a one-hot state, Adam, an update after every step; base lr {NET_BASE_LR:g}, the "
                   f"preset's) on the wrapping 20x20 grid from (0, 0), goal {NET_GOAL}", "actor_critic_net_steps.png",
                   "wrapping 20x20 grid: actor-critic network, learning rates")
    why = {"base": f"our base rate is the grid preset's {NET_BASE_LR:g} (the seed's rate and network are not "
                   f"given), and it finds the goal 2 moves away within a few episodes",
           "high": f"Adam steps of {NET_BASE_LR * 10:g} on single transitions make the softmax near-deterministic "
                   f"(entropy {fmt(h.high.entropy)}) before it has learned the way, and a deterministic policy that "
                   f"misses the goal loops round the torus"}
    rep.claim(_claims(h, why))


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
