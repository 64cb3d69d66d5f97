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

"""Seed 001 (Q-learning with OpenAI Gym): the 4x4 grid with ±1 closer/farther shaping.

The paper trains Q-learning for 1000 episodes with an exponentially
decaying ε and shows ε and the total reward per episode (its figure 6) and
the learned Q-table (figure 4).  It does not give α, γ or the decay rate;
we use α = 0.1, γ = 0.9 and ε = max(0.01, 0.995^episode), which decays over
most of the 1000 episodes as its figure 6 does.

Its printed Q-table is not a 4x4 grid's: its values 5.695, 5.217, ..., 1.0 are
exactly (1 − 0.9^k)/0.1 for k = 8 ... 1 moves to the goal, V* of a 5x5 grid
(whose far corner is 8 moves away; the 4x4's is 6) with γ = 0.9.  The study
trains the same agent on a 5x5 grid too and sets its values beside the seed's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.agents.tabular import EpsilonSchedule
from ..core.worlds.grid import parse_map
from ..core.worlds.gridworld import GridWorld
from ..core.worlds.registry import make_world
from ..core.records.report import Report, fmt, mean_or_none
from .common import optimum, rollout, run_seeds, stack, success_rate, tabular_agent, window_mean
from .study import StudyContext

ALPHA, GAMMA = 0.1, 0.9
SCHEDULE = EpsilonSchedule("exponential", 1.0, 0.01, 0.995)
SEED_EPISODES = 1000                      # the paper's training length
ARROWS = {"up": "↑", "down": "↓", "left": "←", "right": "→"}
#: The values the seed's figure 4 prints, from the start outwards: max_a Q at 8, 7, ..., 1 moves from the goal.
SEED_Q = (5.695, 5.217, 4.686, 4.095, 3.439, 2.71, 1.9, 1.0)


def grid5(seed: int) -> GridWorld:
    """A 5x5 grid with grid4's reward and step limit: the grid of the seed's printed Q-table."""
    return GridWorld(parse_map(["S...."] + ["....."] * 3 + ["....G"], name="grid5"), "closer", max_steps=100,
                     seed=seed)


def _optimal_actions(q_star_row: np.ndarray) -> np.ndarray:
    return np.flatnonzero(q_star_row >= q_star_row.max() - 1e-9)


def _optimal_arrows(q_star_row: np.ndarray, names) -> str:
    return "".join(ARROWS[names[a]] for a in _optimal_actions(q_star_row))


def _optimal_fraction(Q: np.ndarray, q_star: np.ndarray, world) -> float:
    """Fraction of non-goal states whose greedy action (argmax Q) is one of Q*'s best actions."""
    states = [s for s in range(world.n_states) if not world.is_goal(s)]
    return float(np.mean([int(np.argmax(Q[s])) in _optimal_actions(q_star[s]) for s in states]))


@dataclass(frozen=True)
class Grid4Headline:
    final_return: float | None           # mean return of the last episodes
    success_rate: float | None           # all episodes
    greedy_steps: float | None           # learned greedy path (runs that reach the goal)
    greedy_return: float | None
    greedy_optimal_runs: int             # runs whose greedy path is a shortest one
    runs: int
    policy_match: float | None           # non-goal cells whose greedy action is one of Q*'s
    max_q_start: float | None            # max_a Q(start, a), learned
    optimal_steps: int | None
    optimal_return: float | None
    optimal_success: bool | None         # Q*'s greedy path reaches the goal within the step limit
    v_star_start: float
    seed_q_error: float                  # max |seed's figure 4 - V* of the 5x5 grid| along its start's path
    q5_error: float | None               # max |learned max_a Q - V*| on the 5x5 grid, those cells (mean of runs)


@dataclass
class Grid4Result:
    headline: Grid4Headline
    ctx: StudyContext
    episodes: int
    tail: int
    max_steps: int
    goal: tuple[int, int]
    rows: list[list]                     # learned beside the optimum
    q_rows: list[list]                   # the first seed's Q-table beside Q*
    q5_rows: list[list]                  # the seed's figure 4 beside the 5x5 grid's V* and learned values
    action_names: tuple[str, ...]
    returns: np.ndarray                  # (seeds, episodes)
    epsilons: np.ndarray


def compute_grid4(ctx: StudyContext) -> Grid4Result:
    """Q-learning on seed 001's 4x4 grid: ε and reward per episode, and the learned Q-table."""
    episodes = ctx.pick(SEED_EPISODES, 60)
    world = make_world("grid4", seed=0)
    mdp = world.mdp()
    opt = optimum(world, GAMMA)
    q_star = opt.Q
    runs = run_seeds(ctx.seeds, lambda s: make_world("grid4", seed=s),
                     lambda w, s: tabular_agent(w, "q_learning", seed=s, alpha=ALPHA, gamma=GAMMA,
                                                epsilon=SCHEDULE), episodes, gamma=GAMMA)
    ret = stack(runs, "return", episodes)
    tail = min(100, episodes // 5)
    paths = [rollout(mdp, r.agent.Q, world.start_state, world.is_goal) for r in runs]
    final, succ = window_mean(ret, -tail), [success_rate(r) for r in runs]
    steps, returns = [p.goal_steps for p in paths], [p.goal_return for p in paths]
    start_q = [float(r.agent.Q[world.start_state].max()) for r in runs]
    match = [_optimal_fraction(r.agent.Q, q_star, world) for r in runs]
    q5_rows, seed_q_error, q5_error = _seed_q_table(ctx, episodes)
    headline = Grid4Headline(mean_or_none(final), mean_or_none(succ), mean_or_none(steps), mean_or_none(returns),
                             sum(s is not None and s == opt.steps for s in steps), len(runs), mean_or_none(match),
                             mean_or_none(start_q), opt.steps, opt.return_, opt.success, opt.value, seed_q_error,
                             q5_error)
    rows = [[f"return per episode, last {tail}", final, opt.return_],
            ["success rate (all episodes; optimum: Q*'s path)", succ, float(opt.success)],
            ["greedy path steps", steps, opt.steps],
            ["greedy path return", returns, opt.return_],
            ["max_a Q(start, a) (optimum: V*(start))", start_q, opt.value],
            ["non-goal cells whose greedy action is optimal (optimum: Q*'s)", match,
             _optimal_fraction(q_star, q_star, world)]]
    names = world.action_names
    q = runs[0].agent.Q
    q_rows = [[f"{world.cell_of(s)}"] + list(q[s]) + [ARROWS[names[int(np.argmax(q[s]))]],
                                                      _optimal_arrows(q_star[s], names), q_star[s].max()]
              for s in range(world.n_states)]
    return Grid4Result(headline, ctx, episodes, tail, world.max_steps, world.grid.goal, rows, q_rows, q5_rows,
                       names, ret, stack(runs, "epsilon", episodes))


def _seed_q_table(ctx: StudyContext, episodes: int) -> tuple[list[list], float, float | None]:
    """The seed's figure 4 beside (1 − γ^k)/(1 − γ), V* of the 5x5 grid and the learned max_a Q, at the cells
    from its start along the top row and down the right column (k moves from the goal).
    """
    world = grid5(0)
    v_star = optimum(world, GAMMA).Q.max(axis=1)

    def agent(w, s):
        return tabular_agent(w, "q_learning", seed=s, alpha=ALPHA, gamma=GAMMA, epsilon=SCHEDULE)

    runs = run_seeds(ctx.seeds, grid5, agent, episodes)
    cells = [(0, c) for c in range(5)] + [(r, 4) for r in range(1, 4)]          # 8 ... 1 moves from (4, 4)
    rows, seed_err, learned_err = [], 0.0, []
    for value, cell in zip(SEED_Q, cells):
        s = world.state_of(cell)
        k = abs(4 - cell[0]) + abs(4 - cell[1])
        learned = [float(r.agent.Q[s].max()) for r in runs]
        seed_err = max(seed_err, abs(value - float(v_star[s])))
        learned_err.append(max(abs(q - float(v_star[s])) for q in learned))
        rows.append([f"{cell}", k, value, (1 - GAMMA ** k) / (1 - GAMMA), float(v_star[s]), learned])
    return rows, seed_err, mean_or_none(learned_err)


def render_grid4(res: Grid4Result, rep: Report) -> None:
    """The learned-versus-optimal table, the ε and reward curves, the Q-table and the seed's claim."""
    h = res.headline
    rep.text(f"The 4x4 grid: start top-left, goal bottom-right, +1 for a move that ends closer to the "
             f"goal (Euclidean), −1 for one that ends farther or no closer (a bump), episodes of at "
             f"most {res.max_steps} steps.  Q-learning, α={ALPHA}, γ={GAMMA}, Q₀ = 0, "
             f"ε = max({SCHEDULE.end}, {SCHEDULE.decay}^k) (exponential decay per episode), {res.episodes} "
             f"episodes, {len(res.ctx.seeds)} seeds.")
    rep.table(["measure", "learned (mean ± std)", "optimum"], res.rows)
    rep.plot_curves("epsilon.png", {"ε": res.epsilons}, ylabel="ε", title="ε per episode")
    rep.plot_curves("reward.png", {"total reward": res.returns}, ylabel="total reward",
                    window=res.ctx.pick(10, 1), title="total reward per episode",
                    hlines={"optimal": h.optimal_return})
    rep.heading(f"Learned Q-table (seed {res.ctx.seeds[0]}) beside Q*", 3)
    rep.table(["cell"] + [f"Q(·, {n})" for n in res.action_names] + ["greedy", "optimal (all)", "V*"],
              res.q_rows, caption=f"the goal {res.goal} is terminal: its row is never updated")
    rep.heading("The seed's Q-table (its figure 4) is a 5x5 grid's", 3)
    rep.text(f"Its values are (1 − γ^k)/(1 − γ) with γ = {GAMMA}: V* of a cell k moves from the goal, on a 5x5 "
             f"grid (the 4x4 grid has no cell 7 or 8 moves away).  The seed's table differs from the 5x5 grid's "
             f"V* by at most {h.seed_q_error:.4f} (its rounding); Q-learning as above on the 5x5 grid "
             f"({res.episodes} episodes) learns them to within {fmt(h.q5_error)}.")
    rep.table(["cell (5x5)", "moves to the goal k", "seed's figure 4", "(1 − γ^k)/(1 − γ)", "V* (5x5)",
               "learned max_a Q (mean ± std)"], res.q5_rows)
    rep.claim([(f"the agent learns the 4x4 grid in {SEED_EPISODES} episodes", "yes (figures 5, 6)",
                f"greedy path {fmt(h.greedy_steps)} steps, return {fmt(h.greedy_return)}; "
                f"last-{res.tail} episode return {fmt(h.final_return)}",
                f"{h.optimal_steps} steps, return {fmt(h.optimal_return)}")])
