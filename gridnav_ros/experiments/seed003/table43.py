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

"""``s003_table43``: the thesis's table 4.3 (and 4.4 for the DQN), Q-learning vs Dyna-Q(100) vs DQN on
maze25, under both step-limit protocols (:mod:`.thesis`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.agents.tabular import thesis_epsilon
from ...core.records.metrics import PolicyScorer
from ...core.records.report import Report, fmt
from ..common import Run, greedy_paths, optimum, stack, train_run
from ..study import StudyContext
from .thesis import (ALPHA, CAPS, GAMMA, N_PLANNING, PROTOCOLS, AgentFigures, Measures, ThesisFigures, floor_episode,
                     maze, measure_table, path_return, percent, thesis_agent, train_seeds)

#: DQN on maze25: the ``optimistic`` preset (the DQN default until issue 24: one-hot input, Double DQN, Huber)
#: with an update every 4 steps, Adam lr 0.003 and ε ×0.97 per episode: it converges in ~150
#: episodes (~30 s); the thesis's own recipe (``preset: thesis``) needs hours.
DQN_OPTIONS: dict[str, Any] = {"preset": "optimistic", "train_freq": 4, "lr": 0.003, "epsilon": 1.0,
                               "epsilon_decay": 0.97, "epsilon_min": 0.02}


THESIS_43 = {"q_learning": ThesisFigures(0.799, 170, 0.658, 21, time_min=20),
             "dyna_q": ThesisFigures(0.799, 24, 0.862, 21, time_min=45),
             "dqn": ThesisFigures(0.799, 600, 0.78, 21, time_min=360, episodes=2500)}
"""Table 4.3 (and 4.4 for the DQN), the thesis's figures: the one source of every "seed" cell of s003_table43."""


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
    returns: dict[str, dict[str, np.ndarray]]     # protocol -> agent -> return per episode
    world: Any                                    # maze25, for the paths
    paths: dict[str, dict[str, tuple[list[int], bool]]]   # protocol -> seed 0's greedy paths and BFS's


def compute_table43(ctx: StudyContext) -> Table43Result:
    """Table 4.3: Q-learning vs Dyna-Q(100) vs DQN on maze25."""
    episodes = ctx.pick(1000, 30)
    dqn_episodes = ctx.pick(200, 1)
    scorer = PolicyScorer(maze(0), GAMMA)
    best = optimum(maze(0), GAMMA)
    opt = best.steps
    tables, curves, returns, first, figures = {}, {}, {}, {}, {}
    for proto, kind in CAPS.items():
        tables[proto], curves[proto], returns[proto], first[proto] = {}, {}, {}, {}
        for algo, label, n in (("q_learning", "Q-learning", 0), ("dyna_q", "Dyna-Q (n=100)", N_PLANNING)):
            runs = train_seeds(ctx.seeds, maze, lambda w, s: thesis_agent(w, s, algo, n), episodes, kind, scorer)
            tables[proto][label] = m = Measures.of(runs, scorer)
            curves[proto][algo], returns[proto][algo] = stack(runs, "steps", episodes), stack(runs, "return", episodes)
            first[proto][label] = runs[0]
            figures[f"{proto}_{algo}"] = m.figures(opt)
    dqn_runs = _dqn_runs(ctx.seeds[:1], dqn_episodes, scorer)
    figures["fixed_dqn"] = None
    if dqn_runs is not None:
        tables["fixed"]["DQN"] = m = Measures.of(dqn_runs, scorer)
        curves["fixed"]["dqn"], returns["fixed"]["dqn"] = stack(dqn_runs, "steps"), stack(dqn_runs, "return")
        first["fixed"]["DQN"] = dqn_runs[0]
        figures["fixed_dqn"] = m.figures(opt)
    return Table43Result(Table43Headline(opt, float(best.success), **figures), ctx, episodes, dqn_episodes,
                         floor_episode(thesis_epsilon()), tables, curves, returns, scorer.world,
                         {proto: greedy_paths(scorer, runs) for proto, runs in first.items()})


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
        rep.table(*measure_table(tables, h.optimal_steps))
        agents = len(res.curves[proto])        # Q-learning, Dyna-Q, DQN: the thesis's figs. 4.3-4.5, 4.6-4.8, 4.9-4.11
        figs = [", ".join(f"4.{3 * i + k}" for i in range(1, agents + 1)) for k in range(3)]   # steps, return, path
        dqn_note = f"DQN: {res.dqn_episodes} episodes, seed {res.ctx.seeds[0]} only." if agents > 2 else None
        rep.plot_curves(f"steps_{proto}.png", res.curves[proto], ylabel="steps", window=res.ctx.pick(10, 1),
                        title=f"{PROTOCOLS[proto]}: steps per episode (figs. {figs[0]})", logy=True,
                        hlines={"optimal": h.optimal_steps}, caption=dqn_note)
        rep.plot_curves(f"return_{proto}.png", res.returns[proto], ylabel="cumulative reward (stated shaping)",
                        window=res.ctx.pick(10, 1), caption=dqn_note,
                        title=f"{PROTOCOLS[proto]}: cumulative reward per episode (figs. {figs[1]})")
        rep.plot_paths(f"paths_{proto}.png", res.world, res.paths[proto],
                       title=f"maze25, {PROTOCOLS[proto]}: greedy paths (figs. {figs[2]})",
                       caption=f"The greedy path of each agent trained with seed {res.ctx.seeds[0]} after its last "
                               f"episode, beside a BFS shortest path over the exact model.")
    q, d = THESIS_43["q_learning"], THESIS_43["dyna_q"]
    rep.heading("The thesis's Table 4.3")
    rep.text(f"The thesis differs from itself here: its Table 4.2 gives Dyna-Q's success rate as 86.4 %, its "
             f"Table 4.3 {percent(d.success)} (quoted below); its text gives α = γ = 0.9, its Table 3.1 "
             f"α = 0.8, γ = 0.9 (used here, α = {ALPHA}).")
    columns = (q, d, dqn)
    rep.table(["measure", "Q-learning", "Dyna-Q", "DQN (table 4.4)"],
              [["maximum cumulative reward"] + [f"{t.max_return} (≈ 1 − 0.01·({t.actions} − 1))" for t in columns],
               ["convergence speed"] + [f"{t.conv} episodes" for t in columns],
               ["success rate"] + [percent(t.success) for t in columns],
               ["actions of the optimal policy"] + [f"{t.actions}" for t in columns],
               ["training time"] + [f"{t.time_min:g} min" for t in columns]])
    fq, fd, tq, td, fn = h.fixed_q_learning, h.fixed_dyna_q, h.thesis_q_learning, h.thesis_dyna_q, h.fixed_dqn
    rep.claim([("Dyna-Q converges much faster than Q-learning", f"{d.conv} vs {q.conv} episodes",
                f"thesis conv. {fmt(td.thesis_conv)} vs {fmt(tq.thesis_conv)}; "
                f"conv. (fixed limit) {fmt(fd.conv)} vs {fmt(fq.conv)}", "—"),
               ("Dyna-Q succeeds more often", f"{percent(d.success)} vs {percent(q.success)}",
                f"{fmt(td.success)} vs {fmt(tq.success)} (thesis limit); "
                f"{fmt(fd.success)} vs {fmt(fq.success)} (fixed)", f"{fmt(h.optimal_success)} (Q*)"),
               ("maximum cumulative reward (gym-pathfinding's +1 at the goal, −0.01 a step)",
                f"{d.max_return} / {q.max_return} (Dyna-Q / Q-learning)",
                f"{fmt(fd.path_return)} / {fmt(fq.path_return)} (learned paths, fixed limit)",
                f"{path_return(h.optimal_steps)}"),
               ("both reach the same optimal path", f"{d.actions} = {q.actions} actions",
                f"{fmt(fd.greedy_steps)} and {fmt(fq.greedy_steps)}", f"{h.optimal_steps}"),
               ("DQN", f"converges in {dqn.conv} episodes, {percent(dqn.success)} success, "
                       f"{dqn.time_min / 60:g} h",
                f"conv. {fmt(fn and fn.conv)}, success {fmt(fn and fn.success)}, "
                f"path {fmt(fn and fn.greedy_steps)}, {fmt(fn and fn.time_s)} s "
                f"({res.dqn_episodes} episodes)", f"{h.optimal_steps}"),
               ("Dyna-Q costs more time per episode", f"{d.time_min:g} vs {q.time_min:g} min",
                f"{fmt(fd.time_s)} vs {fmt(fq.time_s)} s", "—")])


def _dqn_runs(seeds, episodes: int, scorer: PolicyScorer) -> list[Run] | None:
    try:
        from ...core.agents.dqn import DQNAgent, make_config
    except ImportError:
        return None
    config = make_config(DQN_OPTIONS)
    runs = []
    for seed in seeds:
        world = maze(seed)
        agent = DQNAgent(world.n_states, world.n_actions, config, world=world, seed=seed)
        runs.append(train_run(world, agent, episodes, scorer=scorer))
    return runs
