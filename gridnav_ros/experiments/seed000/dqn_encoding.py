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

"""``s000_dqn_encoding``: the core's DQN on the static 5x5 grid with a one-hot state versus (row, col) coordinates."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.records.metrics import PolicyScorer
from ...core.records.report import Report, fmt, mean_or_none
from ..common import all_starts, convergence_episodes, optimum, rollout, stack, success_rate, train_run, window_mean
from ..study import StudyContext
from .lecture import GAMMA, final_window, static5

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
    from ...core.agents.dqn import DQNAgent, make_config
    from ...core.agents.dqn.encodings import encoding_table

    episodes = ctx.pick(300, 8)
    world = static5(0, max_steps=DQN_MAX_STEPS)
    mdp = world.mdp()
    every = all_starts(world, DQN_LECTURE["gamma"])
    scorer = PolicyScorer(world, DQN_LECTURE["gamma"])
    opt = optimum(world, GAMMA)
    tail = final_window(episodes, 50)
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
