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

"""The policy-based studies of seeds 000 and 002: actor-critic learning rates and goals, one table of
every agent family, and policy gradients on CartPole.

* ``s000_actor_critic`` -- seed 000's actor-critic on the 20x20 grid: a base learning rate, ×0.1,
  ×10, ×100, and the base with γ 0.5.  The seed does not give its network or its base rate; we use
  the tabular one-step actor-critic (Sutton & Barto §13.5, :class:`~gridnav_ros.core.agents.pg.TabularActorCritic`),
  whose step size plays the learning rate's part, with the base 0.01 and γ 0.95 (the lecture's).
* ``s000_goal_centre`` -- the same actor-critic on the 20x20 *wrapping* grid (the seed: "an edge
  wrapping environment"), goal in the corner -- two wrapping moves from the start -- or the centre.
* ``s000_compare`` -- Q-learning, DQN, REINFORCE, the neural and the tabular actor-critic, A2C and
  PPO on the lecture's 5x5 grid, one table beside the optimum.
* ``s002_policy_gradient`` -- REINFORCE and PPO on CartPole-v1 beside the seed's hard-coded policy
  and its replay-buffer DQN (the ``s002_cartpole`` recipe), episodes cut at 200 steps as there.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..core.training.config import make_config
from ..core.records.metrics import PolicyScorer
from ..core.worlds.registry import make_world
from ..core.records.report import Report, fmt, mean_or_none
from .common import (Run, agent_seed, convergence_episodes, final_greedy_steps, optimum, run_seeds, stack,
                     success_rate, train_run, window_mean)
from .seed000 import FIRST_20, GoalCentreResult, goal_study
from .study import StudyContext

AC_GAMMA = 0.95
AC_BASE_LR = 0.01


def actor_critic(world, seed: int, lr: float, gamma: float = AC_GAMMA):
    """The tabular actor-critic of these studies (actor and critic with the same step size)."""
    from ..core.agents.pg import TabularActorCritic

    return TabularActorCritic(world.n_states, world.n_actions, lr=lr, gamma=gamma, rng=agent_seed(seed))


def _tail(episodes: int) -> int:
    return max(1, min(50, episodes // 5))


@dataclass(frozen=True)
class RateFigures:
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
    base: RateFigures
    low: RateFigures                     # ×0.1
    high: RateFigures                    # ×10
    very_high: RateFigures               # ×100
    gamma_half: RateFigures              # base, γ 0.5


@dataclass
class ActorCriticResult:
    headline: ActorCriticHeadline
    ctx: StudyContext
    episodes: int
    tail: int
    rows: list[list]
    curves: dict[str, np.ndarray]


def _rate_figures(label, lr, gamma, runs: list[Run], episodes: int, tail: int) -> tuple[RateFigures, list]:
    conv = convergence_episodes(runs)
    greedy = [final_greedy_steps(r) for r in runs]
    steps = window_mean(stack(runs, "steps", episodes), -tail)
    ret = window_mean(stack(runs, "return", episodes), -tail)
    succ = [success_rate(r) for r in runs]
    f = RateFigures(label, lr, gamma, sum(c is not None for c in conv), len(runs), mean_or_none(conv),
                    mean_or_none([g for g in greedy if g is not None]), mean_or_none(steps), mean_or_none(ret),
                    mean_or_none(succ))
    return f, [label, lr, gamma, f"{f.converged_runs}/{f.runs}", conv, greedy, steps, ret, succ]


def compute_actor_critic(ctx: StudyContext) -> ActorCriticResult:
    """The tabular actor-critic on the 20x20 grid: learning rate ×0.1 / ×1 / ×10 / ×100 and γ 0.5."""
    episodes = ctx.pick(800, 15)
    tail = _tail(episodes)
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

    def conv(f: RateFigures) -> str:
        return f"{f.converged_runs}/{f.runs} converged, at {fmt(f.convergence)}; last steps {fmt(f.final_steps)}"

    rep.claim([
        ("learning rate ×0.1: slower to the optimum, still stabilises", "yes", conv(h.low), f"{h.optimal_steps}"),
        ("learning rate ×10: much faster", "yes", conv(h.high), f"{h.optimal_steps}"),
        ("learning rate ×100: overshoots, not precise enough", "yes", conv(h.very_high), f"{h.optimal_steps}"),
        ("γ 0.5: no visible effect", "no effect", conv(h.gamma_half) + f" (base: {conv(h.base)})",
         f"{h.optimal_steps}"),
    ])


# ------------------------------------------------------------ goal in the centre

AC_GOAL_LR = 0.1


def compute_goal_centre(ctx: StudyContext) -> GoalCentreResult:
    """The actor-critic on the wrapping 20x20 grid, goal in the corner versus the centre."""
    episodes = ctx.pick(400, 15)
    tail = _tail(episodes)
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


# ------------------------------------------------------------ every family on one grid

@dataclass(frozen=True)
class AgentFigures:
    agent: str
    converged_runs: int
    runs: int
    convergence: float | None
    final_greedy_steps: float | None
    success_rate: float | None
    final_return: float | None
    wall_s: float | None


@dataclass(frozen=True)
class CompareHeadline:
    optimal_steps: int
    optimal_return: float | None
    agents: tuple[AgentFigures, ...]


@dataclass
class CompareResult:
    headline: CompareHeadline
    ctx: StudyContext
    episodes: int
    tail: int
    rows: list[list]
    curves: dict[str, np.ndarray]


COMPARE_MAX_STEPS = 200                 # per episode (the lecture's 1000 would let a lost agent wander long)
#: (label, algorithm, options) of s000_compare; the tabular ones come from seed 000's lecture agent
COMPARE_AGENTS = (
    ("Q-learning (the lecture's agent)", "q_learning", {}),
    ("DQN (default preset)", "dqn", {}),
    ("REINFORCE + baseline", "reinforce", {"preset": "grid"}),
    ("actor-critic (neural, one-step)", "actor_critic", {"preset": "grid"}),
    ("actor-critic (tabular)", "actor_critic", {"network": "tabular", "lr": 0.1}),
    ("A2C", "a2c", {"preset": "grid"}),
    ("PPO", "ppo", {"preset": "grid"}),
)


def _compare_agent(world, seed: int, algo: str, options: dict):
    from ..core.training.factory import build_agent
    from .seed000 import lecture_agent

    if algo == "q_learning":
        return lecture_agent(world, seed)
    key = "dqn" if algo == "dqn" else "pg"
    cfg = make_config({"world": "grid4", "algo": algo, "seed": seed, "gamma": 0.95, key: dict(options)})
    return build_agent(cfg, world.n_states, world.n_actions, world)


def compute_compare(ctx: StudyContext) -> CompareResult:
    """Q-learning vs DQN vs the policy-based agents on the lecture's 5x5 grid."""
    from .seed000 import static5

    episodes = ctx.pick(300, 10)
    tail = _tail(episodes)
    world = static5(seed=0, max_steps=COMPARE_MAX_STEPS)
    opt = optimum(world, 0.95)
    scorer = PolicyScorer(world, 0.95)
    rows, curves, figs = [], {}, []
    for label, algo, options in COMPARE_AGENTS:
        runs = []
        for s in ctx.seeds:
            w = static5(seed=s, max_steps=COMPARE_MAX_STEPS)
            runs.append(train_run(w, _compare_agent(w, s, algo, options), episodes, scorer=scorer))
        conv = convergence_episodes(runs)
        greedy = [final_greedy_steps(r) for r in runs]
        ret = window_mean(stack(runs, "return", episodes), -tail)
        succ = [success_rate(r) for r in runs]
        wall = [r.elapsed_s for r in runs]
        curves[label] = stack(runs, "return", episodes)
        f = AgentFigures(label, sum(c is not None for c in conv), len(runs), mean_or_none(conv),
                         mean_or_none([g for g in greedy if g is not None]), mean_or_none(succ), mean_or_none(ret),
                         mean_or_none(wall))
        figs.append(f)
        rows.append([label, f"{f.converged_runs}/{f.runs}", conv, greedy, opt.steps, ret, opt.return_, succ, wall])
    return CompareResult(CompareHeadline(opt.steps, opt.return_, tuple(figs)), ctx, episodes, tail, rows, curves)


def render_compare(res: CompareResult, rep: Report) -> None:
    """One table of every agent family beside the optimum, and their return curves."""
    h = res.headline
    rep.text(f"Seed 000's 5x5 grid (bounded edges, -1 a move, +100 at the goal, episodes cut at "
             f"{COMPARE_MAX_STEPS} steps), {res.episodes} episodes, "
             f"{len(res.ctx.seeds)} seeds, γ 0.95 for every agent.  Q-learning is the lecture's agent (α 0.1, "
             f"greedy over a pessimistic random Q-table); DQN the core's default preset; the policy agents "
             f"sample their softmax policy (no ε) with gridnav's `grid` preset; the greedy path of a policy "
             f"agent follows the argmax of its preferences.")
    rep.table(["agent", "runs converged", "convergence episode", "final greedy steps", "optimal steps",
               f"mean return, last {res.tail}", "optimal return", "success rate", "wall time (s)"], res.rows)
    rep.plot_curves("compare_returns.png", res.curves, ylabel="return", window=res.ctx.pick(10, 1),
                    title="5x5 grid: every agent family", hlines={"optimum": h.optimal_return or 0.0})

    def conv(prefix: str) -> str:
        f = next(a for a in h.agents if a.agent.startswith(prefix))
        return f"{fmt(f.convergence)} ({f.converged_runs}/{f.runs})"

    rep.claim([("actor-critic learns more efficiently than the policy network or the value-based method alone",
                "yes", f"convergence episode: actor-critic neural {conv('actor-critic (neural')}, tabular "
                f"{conv('actor-critic (tabular')}; REINFORCE {conv('REINFORCE')}; Q-learning {conv('Q-learning')}; "
                f"DQN {conv('DQN')}", f"{h.optimal_steps} steps")])


# ------------------------------------------------------------ CartPole

@dataclass(frozen=True)
class PgFigures:
    agent: str
    episodes: int
    runs: int
    max_return: float | None
    final: float | None                  # mean return of the last episodes
    at_limit: float | None               # share of episodes at the step limit
    env_steps: float | None
    wall_s: float | None


@dataclass(frozen=True)
class PolicyGradientHeadline:
    max_steps: int
    basic_mean: float
    reinforce: PgFigures
    ppo: PgFigures
    dqn: PgFigures


@dataclass
class PolicyGradientResult:
    headline: PolicyGradientHeadline
    ctx: StudyContext
    tail: int
    rows: list[list]
    curves: dict[str, np.ndarray]


def _pg_cartpole(algo: str, options: dict, episodes: int, seed: int, max_steps: int):
    from ..core.agents.pg.vector import train_vector
    from ..gym.pg_run import pool_agent
    from ..gym.pool import EnvPool

    cfg = make_config({"env": "CartPole-v1", "algo": algo, "seed": seed, "max_steps": max_steps, "pg": options})
    t0 = time.perf_counter()
    pool = EnvPool("CartPole-v1", int(options.get("envs", 1)), seed=seed, max_steps=max_steps)
    agent = pool_agent(cfg, pool)
    returns: list[float] = []
    train_vector(pool, agent, episodes=episodes, callback=lambda r: returns.append(r.return_))
    pool.close()
    return np.array(returns), agent.steps, time.perf_counter() - t0


def compute_policy_gradient(ctx: StudyContext) -> PolicyGradientResult:
    """REINFORCE and PPO on CartPole-v1 beside the hard-coded policy and the seed's DQN."""
    from .seed002 import SEED_DQN, _basic_policy_returns, _dqn_run

    max_steps = 200
    episodes = ctx.pick(600, 12)
    tail = max(1, min(100, episodes // 4))
    basic = np.concatenate([_basic_policy_returns(ctx.pick(100, 10), s, max_steps) for s in ctx.seeds])
    rows, curves, figs = [], {}, {}
    recipes = (("reinforce", "REINFORCE + baseline (1 env)", "reinforce", {"lr": 1e-3, "gamma": 0.99}),
               ("ppo", "PPO (rl-zoo CartPole settings, 8 envs)", "ppo", {"preset": "cartpole"}))
    for key, label, algo, options in recipes:
        results = [_pg_cartpole(algo, options, episodes, s, max_steps) for s in ctx.seeds]
        figs[key], row, curves[label] = _pg_row(label, episodes, results, max_steps, tail)
        rows.append(row)
    dqn = []
    for s in ctx.seeds:
        ret, wall = _dqn_run(SEED_DQN, episodes, s, max_steps)
        dqn.append((ret, int(ret.sum()), wall))
    figs["dqn"], row, curves["seed 002's DQN"] = _pg_row("seed 002's DQN (s002_cartpole)", episodes, dqn,
                                                         max_steps, tail)
    rows.append(row)
    rows.append(["hard-coded policy (pole angle)", len(basic), float(basic.max()), float(basic.mean()),
                 float((basic >= max_steps).mean()), "—", "—"])
    return PolicyGradientResult(PolicyGradientHeadline(max_steps, float(basic.mean()), **figs), ctx, tail, rows,
                                curves)


def _pg_row(label, episodes, results, max_steps, tail):
    ret = np.vstack([r for r, _, _ in results])
    final = window_mean(ret, -tail)
    f = PgFigures(label, episodes, len(results), float(ret.max()), mean_or_none(final),
                  float((ret >= max_steps).mean()), float(np.mean([n for _, n, _ in results])),
                  float(np.mean([w for _, _, w in results])))
    return f, [label, episodes, ret.max(axis=1).tolist(), final, f.at_limit, f.env_steps, f.wall_s], ret


def render_policy_gradient(res: PolicyGradientResult, rep: Report) -> None:
    """The CartPole table and curves, and the seed's claim that policy gradients learn it."""
    h = res.headline
    rep.text(f"CartPole-v1, episodes cut at {h.max_steps} steps as in `s002_cartpole`; {len(res.ctx.seeds)} seeds. "
             f"REINFORCE updates after every episode with a learned baseline (A = G − V); PPO is the "
             f"rl-baselines3-zoo recipe (8 environments, 32 steps each, 20 epochs, GAE 0.8).")
    rep.table(["agent", "episodes", "max return per seed", f"mean return, last {res.tail}",
               f"episodes at the {h.max_steps} limit", "env steps", "wall time (s)"], res.rows)
    rep.plot_curves("cartpole_policy_gradient.png", res.curves, ylabel="return", window=res.ctx.pick(10, 1),
                    title="CartPole-v1: policy gradients vs DQN",
                    hlines={"hard-coded policy": h.basic_mean, f"limit {h.max_steps}": h.max_steps})
    rep.claim([("policy gradient learns CartPole", "yes",
                f"REINFORCE final {fmt(h.reinforce.final)}, PPO final {fmt(h.ppo.final)}, DQN final "
                f"{fmt(h.dqn.final)}; hard-coded {fmt(h.basic_mean)}", f"{h.max_steps}")])
