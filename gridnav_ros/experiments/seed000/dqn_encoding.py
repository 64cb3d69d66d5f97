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

"""``s000_dqn_encoding``: the core's DQN on the static 5x5 grid with a one-hot state versus (row, col) coordinates,
and the lecture's three coordinate runs: (a) hidden 50-10, (b) hidden 100-50, (c) hidden 100-50 from a random start
with lr 0.0005 and ε down to 1e-5.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.records.metrics import PolicyScorer
from ...core.records.report import Report, fmt, mean_or_none
from ..common import all_starts, convergence_episodes, optimum, rollout, stack, success_rate, train_run, window_mean
from ..study import StudyContext
from .lecture import GAMMA, final_window, static5

DQN_LECTURE = dict(preset="optimistic", hidden=[50, 10], lr=0.002, gamma=0.99, epsilon=1.0, epsilon_min=0.05,
                   epsilon_decay=0.97, epsilon_schedule="exponential")
"""The lecture's "coordinate representation" runs: Env(5,5), learning rate 0.002, discount
0.99, hidden layers 50 and 10, ε down to 0.05 (the rest: the ``optimistic`` preset's, the DQN default until
issue 24)."""

DQN_MAX_STEPS = 300
SEED_EPISODES = 2000
#: (headline field, label, options over DQN_LECTURE, random start): the one-hot baseline and runs (a), (b), (c)
RUNS = (("onehot", "one-hot, 50-10", {"encoding": "onehot"}, False),
        ("coords", "(a) coords, 50-10", {"encoding": "coords"}, False),
        ("coords_100_50", "(b) coords, 100-50", {"encoding": "coords", "hidden": [100, 50]}, False),
        ("coords_random_start", "(c) coords, 100-50, random start",
         {"encoding": "coords", "hidden": [100, 50], "lr": 0.0005, "epsilon_min": 1e-5}, True))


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
    coords: EncodingFigures              # (a)
    coords_100_50: EncodingFigures       # (b)
    coords_random_start: EncodingFigures     # (c): its return and success are from random starts
    optimal_steps: int | None
    optimal_return: float | None
    q_star_all_starts: float             # the all-starts figure of Q* (value iteration)
    random_start_optimal_return: float   # Q*'s return, mean over the start cells (run (c)'s optimum)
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

    episodes = ctx.pick(500, 8)          # the lecture's 2000: three to four times the steps (an update each)
    world = static5(0, max_steps=DQN_MAX_STEPS)
    mdp = world.mdp()
    every = all_starts(world, DQN_LECTURE["gamma"])
    scorer = PolicyScorer(world, DQN_LECTURE["gamma"])
    opt = optimum(world, GAMMA)
    tail = final_window(episodes, 50)
    rows, curves, figures = [], {}, {}
    for key, label, options, random_start in RUNS:
        config = make_config({**DQN_LECTURE, **options})
        enc = config.encoding
        runs = []
        for seed in ctx.seeds:
            w = static5(seed, max_steps=DQN_MAX_STEPS, random_start=random_start)
            runs.append(train_run(w, DQNAgent(w.n_states, w.n_actions, config, world=w, seed=seed),
                                  episodes, scorer=scorer))
        ret = stack(runs, "return", episodes)
        curves[label] = ret
        conv = convergence_episodes(runs)
        qs = [r.agent.q_values() for r in runs]
        steps = [rollout(mdp, q, world.start_state, world.is_goal).goal_steps for q in qs]
        allopt = [every.fraction(q) for q in qs]
        succ, final, times = [success_rate(r) for r in runs], window_mean(ret, -tail), [r.elapsed_s for r in runs]
        rows.append([label, conv, succ, final, steps, allopt, times])
        figures[key] = EncodingFigures(enc, int(encoding_table(world, enc).shape[1]), mean_or_none(conv),
                                       mean_or_none(succ), mean_or_none(final), mean_or_none(steps),
                                       mean_or_none(allopt), float(np.mean(times)))
    headline = DqnEncodingHeadline(**figures, optimal_steps=opt.steps, optimal_return=opt.return_,
                                   q_star_all_starts=every.q_star_fraction, n_starts=len(every.starts),
                                   random_start_optimal_return=float(np.mean(
                                       [p.return_ for p in every.paths(every.q_star, DQN_MAX_STEPS)])))
    return DqnEncodingResult(headline, ctx, episodes, rows, curves)


def render_dqn_encoding(res: DqnEncodingResult, rep: Report) -> None:
    """The runs' table and curves, and the seed's claims."""
    h = res.headline
    rep.text(f"The core's DQN on the static 5x5 grid (−1 per move, +100 at the goal), episodes of at "
             f"most {DQN_MAX_STEPS} steps from (0, 0) (run (c): from a random cell), {res.episodes} episodes "
             f"(the lecture: {SEED_EPISODES}), {len(res.ctx.seeds)} seeds; options {DQN_LECTURE}, each run's "
             f"changes: {dict((label, options) for _, label, options, _ in RUNS)}.  Input: `onehot` "
             f"({h.onehot.inputs} inputs, one per cell) or `coords` (the lecture's (row, col) coordinates, "
             f"{h.coords.inputs} inputs).  *All-starts optimal* = fraction of the {h.n_starts} cells from which "
             f"the greedy path is shortest.  Run (c)'s success and return are from its random starts (Q*'s mean "
             f"return over them: {fmt(h.random_start_optimal_return)}).")
    rep.table(["run", "convergence episode", "success rate", "final return", "greedy path steps",
               "all-starts optimal", "time (s)"], res.rows,
              caption=f"optimal from (0, 0): {h.optimal_steps} steps, return {fmt(h.optimal_return)}")
    rep.plot_curves("return_dqn_encoding.png", res.curves, ylabel="return", window=res.ctx.pick(10, 1),
                    title="DQN on the static 5x5 grid: one-hot vs coordinates", hlines={"optimal": h.optimal_return})
    shorter = f"{res.episodes} of the lecture's {SEED_EPISODES} episodes"

    def run(f: EncodingFigures, optimal_return: float | None) -> str:
        return (f"converged at episode {fmt(f.convergence)}, greedy path {fmt(f.greedy_steps)} steps, all-starts "
                f"optimal {fmt(f.all_starts_optimal)}, final return {fmt(f.final_return)} (optimum "
                f"{fmt(optimal_return)}); {shorter}, {fmt(f.time_s)} s a run")

    best = f"{h.optimal_steps} steps; all-starts {fmt(h.q_star_all_starts)}"
    rep.claim([("(a) coordinates, hidden 50-10, lr 0.002, ε to 0.05", "learns (a learning curve; no figure in "
                "the text)", run(h.coords, h.optimal_return), best),
               ("(b) coordinates, hidden 100-50, start 0", "learns (a learning curve)",
                run(h.coords_100_50, h.optimal_return), best),
               ("(c) coordinates, hidden 100-50, random start, lr 0.0005, ε to 1e-5", "learns (a learning curve)",
                run(h.coords_random_start, h.random_start_optimal_return), best),
               ("coordinates let the network generalise across cells", "(not measured)",
                f"all-starts optimal {fmt(h.coords.all_starts_optimal)} (coords) vs "
                f"{fmt(h.onehot.all_starts_optimal)} (one-hot)", f"{fmt(h.q_star_all_starts)} (Q*)")])
