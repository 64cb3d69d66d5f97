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

"""Seed 003 (the thesis): Q-learning, Dyna-Q and DQN on the 25x25 maze, and the skid-steer robot.

Parameters are the thesis's table 3.1 (tabular agents): α = 0.8, γ = 0.9,
ε from 0.7 by ×0.9 per episode down to 0.01, n = 100 planning steps,
episodes of at most 500 steps, 1000 episodes; table 3.3 for the robot
(ε decay 0.99, floor 0.001 %, 2500 episodes).

Step limit.  The thesis lowers the step limit while training: "initially
set to 500 steps per episode and reassigned to the length of the shortest
discovered trajectory" (table 3.1; the robot: "the average of the shortest
discovered path and the latest path", table 3.3).  An episode that does not
reach the goal within that limit fails, which is why its success rates are
65-90 %.  Each table here runs both protocols: the fixed 500-step limit
(gridnav's default) and the thesis's shrinking limit
(:class:`~gridnav_ros.experiments.common.ThesisCap`).

Our maze is ``maze25`` (a seeded 25x25 maze of density 0.25, not the
thesis's gym-path-finding map), so path lengths differ from the thesis's 21
actions; every table gives the BFS optimum of our maze beside the learned
path.  Our reward is the thesis's shaping (−0.1 × distance to the goal per
step, −10 for a collision, +10 at the goal); the thesis's returns (0.799)
are on a scale we could not reconstruct, so only their ordering compares.

Convergence.  *conv.* is the first episode from which the greedy policy is
optimal (shortest path) after every episode; *thesis conv.* is the thesis's
own measure (its appendix code): the first episode whose length equals the
shortest successful episode of the run.  A run can settle on a longer path
for good: ε is down to 0.01 by episode ~40, and near the goal Q* is
positive, above Q₀ = 0, so an action never tried there never looks
attractive (e.g. table 4.3's Dyna-Q seed 3 keeps a 32-step path).

Each study is ``compute_NAME(ctx)`` (trains; the result's ``headline``
dataclass holds the figures) and ``render_NAME(result, report)``; the
thesis's own figures come from one place each (``THESIS_43``,
``THESIS_MAPS``, ``THESIS_48``).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..core.agents.tabular import EpsilonSchedule, thesis_epsilon
from ..core.worlds.gridworld import GridWorld
from ..core.worlds.grid import generate_maze
from ..core.records.metrics import PolicyScorer
from ..core.worlds.registry import MAZE25_DENSITY, MAZE25_SEED, make_world
from .common import (Run, ThesisCap, all_starts, convergence_episodes, optimum, stack, success_rate, tabular_agent,
                     train_run, window_mean)
from ..core.records.report import Report, fmt, mean_or_none
from .study import StudyContext, find

ALPHA, GAMMA, N_PLANNING, MAX_STEPS = 0.8, 0.9, 100, 500
PROTOCOLS = {"fixed": "fixed 500-step limit", "thesis": "thesis's shrinking limit"}
CAPS = {"fixed": None, "thesis": "shortest"}

#: DQN on maze25: the core's defaults (one-hot input, Double DQN, 3-step returns, Huber loss)
#: with an update every 4 steps, Adam lr 0.003 and ε ×0.97 per episode: it converges in ~150
#: episodes (~30 s); the thesis's own recipe (``preset: thesis``) needs hours.
DQN_OPTIONS: dict[str, Any] = {"preset": "default", "train_freq": 4, "lr": 0.003, "epsilon": 1.0,
                               "epsilon_decay": 0.97, "epsilon_min": 0.02}


@dataclass(frozen=True)
class ThesisFigures:
    """One column of the thesis's results tables, as the thesis gives it."""

    max_return: float
    conv: int                            # convergence speed, episodes
    success: float
    actions: int                         # actions of the optimal (learned) policy
    time_min: float | None = None        # training time
    episodes: int | None = None          # episodes trained


THESIS_43 = {"q_learning": ThesisFigures(0.799, 170, 0.658, 21, time_min=20),
             "dyna_q": ThesisFigures(0.799, 24, 0.862, 21, time_min=45),
             "dqn": ThesisFigures(0.799, 600, 0.78, 21, time_min=360, episodes=2500)}
"""Table 4.3 (and 4.4 for the DQN), the thesis's figures: the one source of every "seed" cell of s003_table43."""

THESIS_MAPS = {"(a)": ThesisFigures(0.88, 29, 0.892, 13), "(b)": ThesisFigures(0.78, 23, 0.913, 23),
               "(c)": ThesisFigures(0.769, 24, 0.831, 24)}
"""Tables 4.5-4.7: Dyna-Q on the thesis's envs (a)-(c)."""

THESIS_48 = ThesisFigures(0.85, 440, 0.88, 16)
"""Table 4.8: the Dyna-Q robot."""


def _percent(x: float) -> str:
    return f"{100 * x:.3g} %"


def maze(seed: int | None, *, maze_seed: int = MAZE25_SEED, random_start: bool = False,
         max_steps: int = MAX_STEPS) -> GridWorld:
    """maze25, or another seeded 25x25 maze of the same density, with the thesis's reward."""
    if maze_seed == MAZE25_SEED:
        return make_world("maze25", seed=seed, random_start=random_start, max_steps=max_steps)
    grid = generate_maze(25, MAZE25_DENSITY, maze_seed, name=f"maze25-s{maze_seed}")
    return GridWorld(grid, "thesis", random_start=random_start, max_steps=max_steps, seed=seed,
                     name=grid.name)


def thesis_agent(world, seed: int, algo: str = "dyna_q", n: int = N_PLANNING,
                 epsilon: EpsilonSchedule | None = None):
    return tabular_agent(world, algo, seed=seed, alpha=ALPHA, gamma=GAMMA, n_planning=n,
                         epsilon=epsilon or thesis_epsilon())


def floor_episode(schedule: EpsilonSchedule) -> int:
    """The first (1-based) episode at which ``schedule`` has reached its floor."""
    return next(k + 1 for k in itertools.count() if schedule(k) <= schedule.end)


def _train(seeds, make_world: Callable[[int], Any], make_agent, episodes: int,
           cap_kind: str | None, scorer: PolicyScorer | None) -> list[Run]:
    runs = []
    for seed in seeds:
        world = make_world(seed)
        runs.append(train_run(world, make_agent(world, seed), episodes, scorer=scorer,
                              cap=ThesisCap(cap_kind) if cap_kind else None))
    return runs


@dataclass(frozen=True)
class AgentFigures:
    """Table 4.3's measures of one agent, means over its runs."""

    max_return: float | None
    conv: float | None                   # mean over the runs that converged
    thesis_conv: float | None
    success: float | None
    greedy_steps: float | None           # learned greedy path (runs that have one)
    optimal_runs: int                    # runs whose greedy path is a shortest one
    runs: int
    time_s: float | None


@dataclass
class Measures:
    """Table 4.3's measures of a set of runs, one value per run."""

    max_return: list[float]
    conv: list[int | None]
    thesis_conv: list[int | None]
    success: list[float]
    greedy_steps: list[int | None]
    time: list[float]

    @classmethod
    def of(cls, runs: list[Run], scorer: PolicyScorer) -> "Measures":
        summaries = [r.summary(scorer) for r in runs]
        return cls([s["max_return"] for s in summaries], convergence_episodes(runs),
                   [s["thesis_convergence_episode"] for s in summaries], [s["success_rate"] for s in summaries],
                   [s["greedy_steps"] for s in summaries], [s["wall_time_s"] for s in summaries])

    def figures(self, optimal_steps: int | None) -> AgentFigures:
        return AgentFigures(mean_or_none(self.max_return), mean_or_none(self.conv), mean_or_none(self.thesis_conv),
                            mean_or_none(self.success), mean_or_none(self.greedy_steps),
                            sum(g is not None and g == optimal_steps for g in self.greedy_steps),
                            len(self.success), mean_or_none(self.time))

    def rows(self, optimal_steps: int | None) -> list[list]:
        return [["maximum cumulative reward", self.max_return],
                ["convergence (conv.), episodes", self.conv],
                ["convergence (thesis conv.), episodes", self.thesis_conv],
                ["success rate", self.success],
                [f"actions of the learned policy (optimal: {optimal_steps})", self.greedy_steps],
                ["training time, s", self.time]]


def _columns(results: dict[str, Measures], optimal_steps: int | None) -> tuple[list, list]:
    """One table, a column per agent: its :meth:`Measures.rows`."""
    headers = ["measure"] + list(results)
    rows = None
    for m in results.values():
        col = m.rows(optimal_steps)
        rows = [[r[0]] for r in col] if rows is None else rows
        for row, c in zip(rows, col):
            row.append(c[1])
    return headers, rows


# ------------------------------------------------------------ Table 4.3

@dataclass(frozen=True)
class Table43Headline:
    optimal_steps: int | None
    optimal_success: float               # success rate of Q*'s greedy policy (1: it reaches the goal in time)
    fixed_q_learning: AgentFigures
    fixed_dyna_q: AgentFigures
    thesis_q_learning: AgentFigures
    thesis_dyna_q: AgentFigures
    fixed_dqn: AgentFigures | None       # None: torch is not installed


@dataclass
class Table43Result:
    headline: Table43Headline
    ctx: StudyContext
    episodes: int
    dqn_episodes: int
    epsilon_floor_episode: int
    tables: dict[str, dict[str, Measures]]        # protocol -> agent label -> measures
    curves: dict[str, dict[str, np.ndarray]]      # protocol -> agent -> steps per episode


def compute_table43(ctx: StudyContext) -> Table43Result:
    """Table 4.3: Q-learning vs Dyna-Q(100) vs DQN on maze25."""
    episodes = ctx.pick(1000, 30)
    dqn_episodes = ctx.pick(200, 1)
    scorer = PolicyScorer(maze(0), GAMMA)
    best = optimum(maze(0), GAMMA)
    opt = best.steps
    tables, curves, figures = {}, {}, {}
    for proto, kind in CAPS.items():
        tables[proto], curves[proto] = {}, {}
        for algo, label, n in (("q_learning", "Q-learning", 0), ("dyna_q", "Dyna-Q (n=100)", N_PLANNING)):
            runs = _train(ctx.seeds, maze, lambda w, s: thesis_agent(w, s, algo, n), episodes, kind, scorer)
            tables[proto][label] = m = Measures.of(runs, scorer)
            curves[proto][algo] = stack(runs, "steps", episodes)
            figures[f"{proto}_{algo}"] = m.figures(opt)
    dqn_runs = _dqn_runs(ctx.seeds[:1], dqn_episodes, scorer)
    figures["fixed_dqn"] = None
    if dqn_runs is not None:
        tables["fixed"]["DQN"] = m = Measures.of(dqn_runs, scorer)
        figures["fixed_dqn"] = m.figures(opt)
    return Table43Result(Table43Headline(opt, float(best.success), **figures), ctx, episodes, dqn_episodes,
                         floor_episode(thesis_epsilon()), tables, curves)


def render_table43(res: Table43Result, rep: Report) -> None:
    """Table 4.3 under both step limits, its curves, the thesis's table and the claims."""
    h, eps = res.headline, thesis_epsilon()
    dqn = THESIS_43["dqn"]
    rep.text(f"Thesis parameters (table 3.1), {res.episodes} episodes, {len(res.ctx.seeds)} seeds, maze25 "
             f"(BFS optimum {h.optimal_steps} actions).  '(k/n none)' counts runs whose greedy "
             f"path is not a shortest one at the end: with ε at its floor {eps.end} from episode "
             f"{res.epsilon_floor_episode} and Q* > 0 = Q₀ near the goal, an action never tried there is "
             f"never tried.  DQN: the core's DQN ({DQN_OPTIONS}), {res.dqn_episodes} episodes, seed "
             f"{res.ctx.seeds[0]} only, fixed limit -- the thesis trained its DQN for {dqn.episodes} "
             f"episodes in {dqn.time_min / 60:g} hours.")
    if h.fixed_dqn is None:
        rep.text("DQN row left out: torch is not installed.")
    for proto, tables in res.tables.items():
        rep.heading(f"Table 4.3, {PROTOCOLS[proto]}")
        rep.table(*_columns(tables, h.optimal_steps))
        rep.plot_curves(f"steps_{proto}.png", res.curves[proto], ylabel="steps", window=res.ctx.pick(10, 1),
                        title=f"maze25, {PROTOCOLS[proto]}: steps per episode", logy=True,
                        hlines={"optimal": h.optimal_steps})
    q, d = THESIS_43["q_learning"], THESIS_43["dyna_q"]
    rep.heading("The thesis's Table 4.3")
    columns = (q, d, dqn)
    rep.table(["measure", "Q-learning", "Dyna-Q", "DQN (table 4.4)"],
              [["maximum cumulative reward"] + [f"{t.max_return}" for t in columns],
               ["convergence speed"] + [f"{t.conv} episodes" for t in columns],
               ["success rate"] + [_percent(t.success) for t in columns],
               ["actions of the optimal policy"] + [f"{t.actions}" for t in columns],
               ["training time"] + [f"{t.time_min:g} min" for t in columns]])
    fq, fd, tq, td, fn = h.fixed_q_learning, h.fixed_dyna_q, h.thesis_q_learning, h.thesis_dyna_q, h.fixed_dqn
    rep.claim([("Dyna-Q converges much faster than Q-learning", f"{d.conv} vs {q.conv} episodes",
                f"thesis conv. {fmt(td.thesis_conv)} vs {fmt(tq.thesis_conv)}; "
                f"conv. (fixed limit) {fmt(fd.conv)} vs {fmt(fq.conv)}", "—"),
               ("Dyna-Q succeeds more often", f"{_percent(d.success)} vs {_percent(q.success)}",
                f"{fmt(td.success)} vs {fmt(tq.success)} (thesis limit); "
                f"{fmt(fd.success)} vs {fmt(fq.success)} (fixed)", f"{fmt(h.optimal_success)} (Q*)"),
               ("both reach the same optimal path", f"{d.actions} = {q.actions} actions",
                f"{fmt(fd.greedy_steps)} and {fmt(fq.greedy_steps)}", f"{h.optimal_steps}"),
               ("DQN", f"converges in {dqn.conv} episodes, {_percent(dqn.success)} success, "
                       f"{dqn.time_min / 60:g} h",
                f"conv. {fmt(fn and fn.conv)}, success {fmt(fn and fn.success)}, "
                f"path {fmt(fn and fn.greedy_steps)}, {fmt(fn and fn.time_s)} s "
                f"({res.dqn_episodes} episodes)", f"{h.optimal_steps}"),
               ("Dyna-Q costs more time per episode", f"{d.time_min:g} vs {q.time_min:g} min",
                f"{fmt(fd.time_s)} vs {fmt(fq.time_s)} s", "—")])


def _dqn_runs(seeds, episodes: int, scorer: PolicyScorer) -> list[Run] | None:
    try:
        from ..core.agents.dqn import DQNAgent, make_config
    except ImportError:
        return None
    config = make_config(DQN_OPTIONS)
    runs = []
    for seed in seeds:
        world = maze(seed)
        agent = DQNAgent(world.n_states, world.n_actions, config, world=world, seed=seed)
        runs.append(train_run(world, agent, episodes, scorer=scorer))
    return runs


# ------------------------------------------------------------ planning steps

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
    episodes = ctx.pick(200, 10)
    scorer = PolicyScorer(maze(0), GAMMA)
    rows, steps, rets, figures = [], {}, {}, []
    for n in PLANNING_STEPS:
        runs = _train(ctx.seeds, maze, lambda w, s: thesis_agent(w, s, "dyna_q" if n else "q_learning", n),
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


# ------------------------------------------------------------ random start

@dataclass(frozen=True)
class MazeRandomStartHeadline:
    success_rate: float | None           # all episodes
    after: int                           # the episode the next two figures start after
    success_after: float | None
    excess_after: float | None           # mean steps − BFS distance from the start (successful episodes)
    all_starts_optimal_end: float        # start cells with a shortest greedy path, at the end
    n_starts: int                        # reachable start cells
    q_star_all_starts: float             # the same three figures for Q* (value iteration), over every start
    q_star_success: float
    q_star_excess: float | None


@dataclass
class MazeRandomStartResult:
    headline: MazeRandomStartHeadline
    ctx: StudyContext
    episodes: int
    every: int                           # episodes between evaluations
    success: np.ndarray                  # (seeds, episodes)
    evals: np.ndarray                    # (seeds, evaluations): all-starts optimal
    eval_episodes: np.ndarray
    rows: list[list]


def compute_random_start(ctx: StudyContext) -> MazeRandomStartResult:
    """Dyna-Q(100) starting each episode in a random free cell (thesis 4.2.1)."""
    episodes = ctx.pick(1000, 10)
    every = ctx.pick(50, 5)
    world = maze(0, random_start=True)
    starts = all_starts(world, GAMMA)
    runs = []
    for seed in ctx.seeds:
        w = maze(seed, random_start=True)
        runs.append(train_run(w, thesis_agent(w, seed), episodes, eval_every=every,
                              evaluate=lambda a: starts.fraction(a.Q)))
    excess = np.vstack([[rec.steps - starts.dist[s] if rec.success else np.nan
                         for rec, s in zip(r.records, r.starts)] for r in runs])
    succ = stack(runs, "success", episodes)
    evals = np.array([[r.evals[k] for k in sorted(r.evals)] for r in runs])
    after = min(100, episodes // 2)
    paths = starts.paths(starts.q_star, world.max_steps)
    q_success = float(np.mean([p.success for p in paths]))
    q_excess = mean_or_none([p.steps - starts.dist[s] for p, s in zip(paths, starts.starts) if p.success])
    rates = [success_rate(r) for r in runs]
    succ_after, excess_after = window_mean(succ, after), window_mean(excess, after)
    headline = MazeRandomStartHeadline(mean_or_none(rates), after, mean_or_none(succ_after),
                                       mean_or_none(excess_after), float(evals[:, -1].mean()),
                                       len(starts.starts), starts.q_star_fraction, q_success, q_excess)
    rows = [["success rate, all episodes", rates, q_success],
            [f"success rate after episode {after}", succ_after, q_success],
            [f"mean excess steps after episode {after}", excess_after, q_excess],
            ["all-starts optimal at the end", evals[:, -1], starts.q_star_fraction]]
    return MazeRandomStartResult(headline, ctx, episodes, every, succ, evals, np.array(sorted(runs[0].evals)), rows)


def render_random_start(res: MazeRandomStartResult, rep: Report) -> None:
    """The random-start table and curves, and the claim."""
    h = res.headline
    rep.text(f"Dyna-Q (n = {N_PLANNING}), thesis parameters, fixed {MAX_STEPS}-step limit, random start cell "
             f"each episode, {res.episodes} episodes, {len(res.ctx.seeds)} seeds.  *Excess steps* = steps − the "
             f"BFS distance from that episode's start (successful episodes); *all-starts optimal* = "
             f"fraction of the {h.n_starts} reachable start cells from which the greedy path is a "
             f"shortest path (every {res.every} episodes).  The thesis's shaping (−0.1 × distance to the "
             f"goal per step) is not potential-based: from some cells the reward-optimal path Q* "
             f"follows is longer than the shortest one, so even Q* scores {h.q_star_all_starts:.3f} here.  "
             f"The Q* column gives its greedy path from every start cell.")
    rep.table(["measure", "value (mean ± std)", "Q* (value iteration), all starts"], res.rows)
    rep.plot_curves("success_random_start.png", {"success": res.success}, ylabel="success",
                    window=res.ctx.pick(20, 1), title="random start: success per episode")
    rep.plot_curves("all_starts_optimal.png", {"all-starts optimal": res.evals}, x=res.eval_episodes,
                    ylabel="fraction", title="start cells with a shortest greedy path",
                    hlines={"Q*": h.q_star_all_starts})
    rep.claim([("reaches the goal in almost all episodes; short paths after ~100 episodes", "yes (fig. 4.12)",
                f"success after episode {h.after}: {fmt(h.success_after)}; excess steps "
                f"{fmt(h.excess_after)}; all-starts optimal {fmt(h.all_starts_optimal_end)}",
                f"{fmt(h.q_star_success)}; {fmt(h.q_star_excess)}; {fmt(h.q_star_all_starts)} (Q*)")])


# ------------------------------------------------------------ map invariance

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

    def at(self, env: str, protocol: str) -> MapFigures:
        return find(self.maps, env=env, protocol=protocol)


@dataclass
class MapInvarianceResult:
    headline: MapInvarianceHeadline
    ctx: StudyContext
    episodes: int
    grids: dict[str, tuple[Any, Any, str]]       # env -> (start, goal, the map as text)
    rows: list[list]
    curves: dict[str, np.ndarray]                # env -> steps / optimal steps, fixed limit


def compute_map_invariance(ctx: StudyContext) -> MapInvarianceResult:
    """Dyna-Q(100) on three other seeded 25x25 mazes (thesis tables 4.5-4.7)."""
    episodes = ctx.pick(1000, 6)
    rows, maps, curves, grids = [], [], {}, {}
    for label, mseed in zip(THESIS_MAPS, MAP_SEEDS):
        world = maze(0, maze_seed=mseed)
        scorer = PolicyScorer(world, GAMMA)
        grids[label] = (world.grid.start, world.grid.goal, str(world.grid))
        for proto, kind in CAPS.items():
            runs = _train(ctx.seeds, lambda s: maze(s, maze_seed=mseed), lambda w, s: thesis_agent(w, s),
                          episodes, kind, scorer)
            m = Measures.of(runs, scorer)
            if kind is None:
                curves[f"env {label}"] = stack(runs, "steps", episodes) / scorer.optimal_steps
            th = THESIS_MAPS[label]
            rows.append([label, PROTOCOLS[proto], m.max_return, m.conv, m.thesis_conv, m.success, m.greedy_steps,
                         scorer.optimal_steps, f"{th.conv} ep., {th.success:.1%}, {th.actions} actions"])
            maps.append(MapFigures(label, mseed, proto, scorer.optimal_steps, m.figures(scorer.optimal_steps)))
    return MapInvarianceResult(MapInvarianceHeadline(tuple(maps)), ctx, episodes, grids, rows, curves)


def render_map_invariance(res: MapInvarianceResult, rep: Report) -> None:
    """Each maze, the table over both step limits, the curves and the claim."""
    h = res.headline
    rep.text(f"Dyna-Q (n = {N_PLANNING}), thesis parameters, {res.episodes} episodes, {len(res.ctx.seeds)} seeds, "
             f"on `generate_maze(25, {MAZE25_DENSITY}, seed)` for seeds {list(MAP_SEEDS)} (the thesis's "
             f"envs (a)-(c) are other gym-path-finding maps).  Both step-limit protocols.")
    for label, (start, goal, text) in res.grids.items():
        fixed = h.at(label, "fixed")
        rep.text(f"Env {label} = maze seed {fixed.maze_seed}, start {start}, goal {goal}, "
                 f"optimum {fixed.optimal_steps} actions:")
        rep.code(text)
    rep.table(["env", "step limit", "max return", "conv.", "thesis conv.", "success rate",
               "learned actions", "optimal actions", "thesis (conv., success, actions)"], res.rows)
    rep.plot_curves("maps_steps.png", res.curves, ylabel="steps / optimal steps", window=res.ctx.pick(5, 1),
                    logy=True, title="steps per episode on three other mazes (figs. 4.17, 4.20, 4.23)",
                    hlines={"optimal": 1.0})
    envs = list(res.grids)
    convs, succs = [t.conv for t in THESIS_MAPS.values()], [t.success for t in THESIS_MAPS.values()]
    rep.claim([("Dyna-Q is map invariant: fast convergence, high success on every map",
                f"{min(convs)}-{max(convs)} episodes, {100 * min(succs):.0f}-{100 * max(succs):.0f} % success",
                "thesis conv. " + ", ".join(fmt(h.at(e, "thesis").dyna_q.thesis_conv) for e in envs)
                + "; success (thesis limit) " + ", ".join(fmt(h.at(e, "thesis").dyna_q.success) for e in envs)
                + "; optimal path found in "
                + ", ".join(f"{h.at(e, 'fixed').dyna_q.optimal_runs}/{h.at(e, 'fixed').dyna_q.runs}" for e in envs)
                + " runs", "—")])


# ------------------------------------------------------------ the SSMR robot

ROBOT_SCHEDULE = EpsilonSchedule("exponential", 0.7, 1e-5, 0.99)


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


def compute_ssmr_robot(ctx: StudyContext) -> SsmrResult:
    """The skid-steer robot (state = cell × heading) with Dyna-Q and Q-learning (table 4.8)."""
    episodes = ctx.pick(2500, 6)
    seeds = ctx.seeds[:ctx.pick(3, 1)]
    world = make_world("ssmr_maze25", seed=0)
    scorer = PolicyScorer(world, GAMMA)
    opt = scorer.optimal_steps
    tables, curves, figures = {}, {}, {}
    for key, label, algo, n, kind in (
            ("dyna_q_thesis", "Dyna-Q robot, thesis limit", "dyna_q", N_PLANNING, "average"),
            ("q_learning_thesis", "Q-learning robot, thesis limit", "q_learning", 0, "average"),
            ("dyna_q_fixed", f"Dyna-Q robot, fixed {world.max_steps}", "dyna_q", N_PLANNING, None)):
        runs = _train(seeds, lambda s: make_world("ssmr_maze25", seed=s),
                      lambda w, s: thesis_agent(w, s, algo, n, epsilon=ROBOT_SCHEDULE), episodes, kind, scorer)
        tables[label] = m = Measures.of(runs, scorer)
        curves[label] = stack(runs, "return", episodes)
        figures[key] = m.figures(opt)
    headline = SsmrHeadline(opt, world.n_states, world.heading_bins, **figures)
    return SsmrResult(headline, ctx, episodes, seeds, world.max_steps, tables, curves)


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
    rep.table(*_columns(res.tables, h.optimal_steps))
    rep.table(["measure", "thesis, table 4.8 (Dyna-Q robot)"],
              [["maximum cumulative reward", f"{t.max_return}"], ["convergence speed", f"{t.conv} episodes"],
               ["success rate", _percent(t.success)], ["actions of the optimal policy", f"{t.actions}"]])
    rep.plot_curves("robot_return.png", res.curves, ylabel="cumulative reward", window=res.ctx.pick(20, 1),
                    title="SSMR robot: cumulative reward per episode (figs. 4.25, 4.26)")
    dt, qt, df = h.dyna_q_thesis, h.q_learning_thesis, h.dyna_q_fixed
    rep.claim([("Dyna-Q robot converges (table 4.8)",
                f"{t.conv} episodes, {_percent(t.success)} success, {t.actions} actions",
                f"thesis conv. {fmt(dt.thesis_conv)}, success {fmt(dt.success)}, {fmt(dt.greedy_steps)} actions",
                f"{h.optimal_steps} actions"),
               ("Dyna-Q robot settles in about half the episodes of the Q-learning robot", "yes (figs. 4.25, 4.26)",
                f"conv. {fmt(df.conv)} (fixed limit) / {fmt(dt.conv)} vs {fmt(qt.conv)} (thesis limit)", "—")])
