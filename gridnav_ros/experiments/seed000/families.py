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

"""``s000_compare``: Q-learning, DQN, REINFORCE, the neural and the tabular actor-critic, A2C and PPO on the
lecture's 5x5 grid, one table beside the optimum.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.records.metrics import PolicyScorer
from ...core.records.report import Report, fmt, mean_or_none
from ..common import convergence_episodes, final_greedy_steps, optimum, stack, success_rate, train_run, window_mean
from ..study import StudyContext
from .lecture import final_window, gridnav_agent, static5


@dataclass(frozen=True)
class FamilyFigures:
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
    agents: tuple[FamilyFigures, ...]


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


def compute_compare(ctx: StudyContext) -> CompareResult:
    """Q-learning vs DQN vs the policy-based agents on the lecture's 5x5 grid."""
    episodes = ctx.pick(300, 10)
    tail = final_window(episodes, 50)
    world = static5(seed=0, max_steps=COMPARE_MAX_STEPS)
    opt = optimum(world, 0.95)
    scorer = PolicyScorer(world, 0.95)
    rows, curves, figs = [], {}, []
    for label, algo, options in COMPARE_AGENTS:
        runs = []
        for s in ctx.seeds:
            w = static5(seed=s, max_steps=COMPARE_MAX_STEPS)
            runs.append(train_run(w, gridnav_agent(w, s, algo, options), episodes, scorer=scorer))
        conv = convergence_episodes(runs)
        greedy = [final_greedy_steps(r) for r in runs]
        ret = window_mean(stack(runs, "return", episodes), -tail)
        succ = [success_rate(r) for r in runs]
        wall = [r.elapsed_s for r in runs]
        curves[label] = stack(runs, "return", episodes)
        f = FamilyFigures(label, sum(c is not None for c in conv), len(runs), mean_or_none(conv),
                          mean_or_none([g for g in greedy if g is not None]), mean_or_none(succ),
                          mean_or_none(ret), mean_or_none(wall))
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
