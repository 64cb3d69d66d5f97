"""Seed 001 (Q-learning with OpenAI Gym): the 4x4 grid with ±1 closer/farther shaping.

The paper trains Q-learning for 1000 episodes with an exponentially
decaying ε and shows ε and the total reward per episode (its figure 6) and
the learned Q-table (figure 4).  It does not give α, γ or the decay rate;
we use α = 0.1, γ = 0.9 and ε = max(0.01, 0.995^episode), which decays over
most of the 1000 episodes as its figure 6 does.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core.agents import EpsilonSchedule
from ..core.mdp import value_iteration
from ..core.worlds import make_world
from .common import optimum, rollout, run_seeds, stack, success_rate, tabular_agent, window_mean
from .report import fmt, mean_or_none, mean_std
from .study import StudyContext

ALPHA, GAMMA = 0.1, 0.9
ARROWS = {"up": "↑", "down": "↓", "left": "←", "right": "→"}


def _optimal_actions(q_star_row: np.ndarray) -> np.ndarray:
    return np.flatnonzero(q_star_row >= q_star_row.max() - 1e-9)


def _optimal_arrows(q_star_row: np.ndarray, names) -> str:
    return "".join(ARROWS[names[a]] for a in _optimal_actions(q_star_row))


def _optimal_fraction(Q: np.ndarray, q_star: np.ndarray, world) -> float:
    """Fraction of non-goal states whose greedy action (argmax Q) is one of Q*'s best actions."""
    states = [s for s in range(world.n_states) if not world.is_goal(s)]
    return float(np.mean([int(np.argmax(Q[s])) in _optimal_actions(q_star[s]) for s in states]))


def grid4(ctx: StudyContext) -> dict[str, Any]:
    """Q-learning on seed 001's 4x4 grid: ε and reward per episode, and the learned Q-table."""
    episodes = ctx.pick(1000, 60)
    schedule = EpsilonSchedule("exponential", 1.0, 0.01, 0.995)
    rep = ctx.report
    world = make_world("grid4", seed=0)
    mdp = world.mdp()
    opt = optimum(world, GAMMA)
    _, q_star, _ = value_iteration(mdp, GAMMA)
    rep.text(f"The 4x4 grid: start top-left, goal bottom-right, +1 for a move that ends closer to the "
             f"goal (Euclidean), −1 for one that ends farther or no closer (a bump), episodes of at "
             f"most 100 steps.  Q-learning, α={ALPHA}, γ={GAMMA}, Q₀ = 0, ε = max(0.01, 0.995^k) "
             f"(exponential decay per episode), {episodes} episodes, {len(ctx.seeds)} seeds.")
    runs = run_seeds(ctx.seeds, lambda s: make_world("grid4", seed=s),
                     lambda w, s: tabular_agent(w, "q_learning", seed=s, alpha=ALPHA, gamma=GAMMA,
                                                epsilon=schedule), episodes, gamma=GAMMA)
    ret = stack(runs, "return", episodes)
    eps = stack(runs, "epsilon", episodes)
    tail = min(100, episodes // 5)
    paths = [rollout(mdp, r.agent.Q, world.start_state, world.is_goal) for r in runs]
    q = runs[0].agent.Q
    start_q = [float(r.agent.Q[world.start_state].max()) for r in runs]
    policy_match = [_optimal_fraction(r.agent.Q, q_star, world) for r in runs]
    out = {"final_return": mean_or_none(window_mean(ret, -tail)),
           "success_rate": mean_or_none([success_rate(r) for r in runs]),
           "greedy_steps": mean_or_none([p.steps if p.success else None for p in paths]),
           "greedy_return": mean_or_none([p.return_ if p.success else None for p in paths]),
           "optimal_steps": opt.steps, "optimal_return": opt.return_,
           "max_q_start": mean_or_none(start_q), "v_star_start": opt.value}
    rep.table(["measure", "learned (mean ± std)", "optimum"], [
        ["return per episode, last %d" % tail, mean_std(window_mean(ret, -tail)), fmt(opt.return_)],
        ["success rate (all episodes)", mean_std([success_rate(r) for r in runs]), "1"],
        ["greedy path steps", mean_std([p.steps if p.success else None for p in paths]), fmt(opt.steps)],
        ["greedy path return", mean_std([p.return_ if p.success else None for p in paths]), fmt(opt.return_)],
        ["max_a Q(start, a)", mean_std(start_q), f"V*(start) = {fmt(opt.value)}"],
        ["non-goal cells whose greedy action is optimal", mean_std(policy_match), "1"],
    ])
    rep.plot_curves("epsilon.png", {"ε": eps}, ylabel="ε", title="ε per episode")
    rep.plot_curves("reward.png", {"total reward": ret}, ylabel="total reward", window=ctx.pick(10, 1),
                    title="total reward per episode", hlines={"optimal": opt.return_})
    rep.heading(f"Learned Q-table (seed {ctx.seeds[0]}) beside Q*", 3)
    names = world.action_names
    rows = []
    for s in range(world.n_states):
        r, c = world.cell_of(s)
        rows.append([f"({r}, {c})"] + [fmt(q[s, a]) for a in range(world.n_actions)]
                    + [ARROWS[names[int(np.argmax(q[s]))]], _optimal_arrows(q_star[s], names)]
                    + [fmt(q_star[s].max())])
    rep.table(["cell"] + [f"Q(·, {n})" for n in names] + ["greedy", "optimal (all)", "V*"], rows,
              caption="the goal (3, 3) is terminal: its row is never updated")
    ctx.claim([("the agent learns the 4x4 grid in 1000 episodes", "yes (figures 5, 6)",
                f"greedy path {fmt(out['greedy_steps'])} steps, return {fmt(out['greedy_return'])}; "
                f"last-{tail} episode return {fmt(out['final_return'])}",
                f"{opt.steps} steps, return {fmt(opt.return_)}")])
    return out
