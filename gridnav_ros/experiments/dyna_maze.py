"""Sutton & Barto's Dyna maze (Example 8.1, Figure 8.2): a reference check of Dyna-Q.

The 6x9 maze, +1 at the goal, γ = 0.95, α = 0.1, ε = 0.1, Q₀ = 0, 50
episodes, averaged over repetitions (the book: 30).  Figure 8.2 plots
steps per episode from episode 2 (the first is long for every n, since
nothing is learned before the goal is first reached): n = 0 needs
about 25 episodes to reach (near) the 14-step optimum, n = 5 about 5, and
n = 50 about 3.  Both of the core's planning modes run: ``vectorized`` (its
default: n model updates per step from the Q-table as it stood) and
``sequential`` (the book's loop).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core.metrics import PolicyScorer
from ..core.worlds import make_world
from .common import convergence_episodes, run_seeds, stack, tabular_agent
from .report import fmt, mean_or_none, mean_std
from .study import StudyContext

ALPHA, GAMMA, EPSILON = 0.1, 0.95, 0.1
BOOK = {0: "≈ 25 episodes", 5: "≈ 5 episodes", 50: "≈ 3 episodes"}


def _near_optimal_episode(mean_steps: np.ndarray, optimal: int, slack: float = 1.5) -> int | None:
    """First episode (1-based) from which the mean curve stays within ``slack`` × the optimum."""
    ok = mean_steps <= slack * optimal
    idx = None
    for i, v in enumerate(ok, start=1):
        idx = (idx or i) if v else None
    return idx


def dyna_maze(ctx: StudyContext) -> dict[str, Any]:
    """Steps per episode for n = 0, 5, 50 (Figure 8.2)."""
    episodes = ctx.pick(50, 10)
    rep = ctx.report
    world = make_world("dyna_maze", seed=0)
    scorer = PolicyScorer(world, GAMMA)
    opt = scorer.optimal_steps
    rep.text(f"Dyna-Q, α = {ALPHA}, γ = {GAMMA}, ε = {EPSILON}, Q₀ = 0, {episodes} episodes, "
             f"{len(ctx.seeds)} repetitions; the shortest path is {opt} steps.  *Near-optimal from* = "
             f"the first episode from which the mean curve stays within 1.5 × {opt} steps; *conv.* "
             f"= greedy policy optimal from then on (per run).")
    rows, curves, out = [], {}, {"optimal_steps": opt}
    for planning in ("vectorized", "sequential"):
        for n in (0, 5, 50):
            if planning == "sequential" and n == 0:
                continue
            runs = run_seeds(ctx.seeds, lambda s: make_world("dyna_maze", seed=s),
                             lambda w, s: tabular_agent(w, "dyna_q" if n else "q_learning", seed=s,
                                                        alpha=ALPHA, gamma=GAMMA, epsilon=EPSILON,
                                                        n_planning=n, planning=planning),
                             episodes, gamma=GAMMA)
            steps = stack(runs, "steps", episodes)
            mean = steps.mean(axis=0)
            near = _near_optimal_episode(mean, opt)
            label = f"n={n}" + ("" if planning == "vectorized" else " (sequential)")
            if planning == "vectorized" or n == 50:
                curves[label] = steps[:, 1:]
            rows.append([label, fmt(float(mean[0])), fmt(float(mean[1])) if episodes > 1 else "—",
                         fmt(near), mean_std(convergence_episodes(runs)),
                         fmt(float(mean[-10:].mean())), BOOK[n]])
            key = f"{planning}_n{n}"
            out[f"{key}_episode2"] = float(mean[1]) if episodes > 1 else None
            out[f"{key}_near_optimal"] = near
            out[f"{key}_conv"] = mean_or_none(convergence_episodes(runs))
    rep.table(["agent", "steps, episode 1", "steps, episode 2", "near-optimal from", "conv.",
               "mean steps, last 10", "book (fig. 8.2)"], rows)
    rep.plot_curves("dyna_maze_steps.png", curves, x=np.arange(2, episodes + 1), ylabel="steps per episode",
                    title="Dyna maze (Sutton & Barto fig. 8.2)", hlines={"optimal": opt}, ylim=(0, 800))
    v = "vectorized"
    ctx.claim([("more planning, fewer episodes to a good policy", "n=0: ~25, n=5: ~5, n=50: ~3 episodes",
                f"near-optimal from episode {fmt(out[f'{v}_n0_near_optimal'])} / "
                f"{fmt(out[f'{v}_n5_near_optimal'])} / {fmt(out[f'{v}_n50_near_optimal'])}; sequential n=50: "
                f"{fmt(out['sequential_n50_near_optimal'])}", f"{opt} steps")])
    return out
