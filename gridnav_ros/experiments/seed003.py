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
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from ..core.agents import EpsilonSchedule, thesis_epsilon
from ..core.env import GridWorld
from ..core.grid import generate_maze
from ..core.mdp import value_iteration
from ..core.metrics import PolicyScorer
from ..core.worlds import MAZE25_DENSITY, MAZE25_SEED, make_world
from .common import (Run, ThesisCap, convergence_episodes, goal_distances, greedy_optimal_fraction,
                     stack, success_rate, tabular_agent, train_run, window_mean)
from .report import fmt, mean_or_none, mean_std
from .study import StudyContext

ALPHA, GAMMA, N_PLANNING, MAX_STEPS = 0.8, 0.9, 100, 500
PROTOCOLS = {"fixed 500-step limit": None, "thesis's shrinking limit": "shortest"}

#: DQN on maze25: the core's defaults (one-hot input, Double DQN, 3-step returns, Huber loss)
#: with an update every 4 steps, Adam lr 0.003 and ε ×0.97 per episode: it converges in ~150
#: episodes (~30 s); the thesis's own recipe (``preset: thesis``) needs hours.
DQN_OPTIONS: dict[str, Any] = {"preset": "default", "train_freq": 4, "lr": 0.003, "epsilon": 1.0,
                               "epsilon_decay": 0.97, "epsilon_min": 0.02}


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


def _train(ctx: StudyContext, make_world: Callable[[int], Any], make_agent, episodes: int,
           cap_kind: str | None, scorer: PolicyScorer | None, seeds=None) -> list[Run]:
    runs = []
    for seed in seeds or ctx.seeds:
        world = make_world(seed)
        runs.append(train_run(world, make_agent(world, seed), episodes, scorer=scorer,
                              cap=ThesisCap(cap_kind) if cap_kind else None))
    return runs


def _measures(runs: list[Run], scorer: PolicyScorer) -> dict[str, list]:
    summaries = [r.summary(scorer) for r in runs]
    return {"max_return": [s["max_return"] for s in summaries],
            "conv": convergence_episodes(runs),
            "thesis_conv": [s["thesis_convergence_episode"] for s in summaries],
            "success": [s["success_rate"] for s in summaries],
            "greedy_steps": [s["greedy_steps"] for s in summaries],
            "time": [s["wall_time_s"] for s in summaries],
            "time_to_conv": [s["time_to_converge_s"] for s in summaries]}


def _measure_rows(m: dict[str, list], optimal_steps: int | None) -> list[list[str]]:
    return [["maximum cumulative reward", mean_std(m["max_return"])],
            ["convergence (conv.), episodes", mean_std(m["conv"])],
            ["convergence (thesis conv.), episodes", mean_std(m["thesis_conv"])],
            ["success rate", mean_std(m["success"])],
            [f"actions of the learned policy (optimal: {optimal_steps})", mean_std(m["greedy_steps"])],
            ["training time, s", mean_std(m["time"])]]


def _columns(results: dict[str, dict[str, list]], optimal_steps: int | None) -> tuple[list, list]:
    headers = ["measure"] + list(results)
    rows = None
    for m in results.values():
        col = _measure_rows(m, optimal_steps)
        rows = [[r[0]] for r in col] if rows is None else rows
        for row, c in zip(rows, col):
            row.append(c[1])
    return headers, rows


# ------------------------------------------------------------ Table 4.3

THESIS_43 = {"q_learning": {"max_return": 0.799, "conv": 170, "success": 0.658, "steps": 21, "time_min": 20},
             "dyna_q": {"max_return": 0.799, "conv": 24, "success": 0.862, "steps": 21, "time_min": 45},
             "dqn": {"max_return": 0.799, "conv": 600, "success": 0.78, "steps": 21, "time_min": 360}}


def table43(ctx: StudyContext) -> dict[str, Any]:
    """Table 4.3: Q-learning vs Dyna-Q(100) vs DQN on maze25."""
    episodes = ctx.pick(1000, 8)
    dqn_episodes = ctx.pick(200, 1)
    rep = ctx.report
    world = maze(0)
    scorer = PolicyScorer(world, GAMMA)
    rep.text(f"Thesis parameters (table 3.1), {episodes} episodes, {len(ctx.seeds)} seeds, maze25 "
             f"(BFS optimum {scorer.optimal_steps} actions).  '(k/n none)' counts runs whose greedy "
             f"path is not a shortest one at the end: with ε at 0.01 after ~40 episodes and Q* > 0 = "
             f"Q₀ near the goal, an action never tried there is never tried.  DQN: the core's DQN "
             f"({DQN_OPTIONS}), {dqn_episodes} episodes, seed {ctx.seeds[0]} only, fixed limit -- "
             f"the thesis trained its DQN for 2500 episodes in 6 hours.")
    out: dict[str, Any] = {"optimal_steps": scorer.optimal_steps}
    for proto, kind in PROTOCOLS.items():
        results, curves = {}, {}
        for algo, n in (("q_learning", 0), ("dyna_q", N_PLANNING)):
            runs = _train(ctx, maze, lambda w, s: thesis_agent(w, s, algo, n), episodes, kind, scorer)
            results[f"{'Q-learning' if n == 0 else 'Dyna-Q (n=100)'}"] = m = _measures(runs, scorer)
            curves[algo] = stack(runs, "steps", episodes)
            for key in ("max_return", "conv", "thesis_conv", "success", "greedy_steps", "time"):
                out[f"{'thesis' if kind else 'fixed'}_{algo}_{key}"] = mean_or_none(m[key])
        if kind is None:
            dqn_runs = _dqn_runs(ctx, dqn_episodes, scorer)
            if dqn_runs is not None:
                results["DQN"] = m = _measures(dqn_runs, scorer)
                for key in ("max_return", "conv", "success", "greedy_steps", "time"):
                    out[f"fixed_dqn_{key}"] = mean_or_none(m[key])
        rep.heading(f"Table 4.3, {proto}")
        headers, rows = _columns(results, scorer.optimal_steps)
        rep.table(headers, rows)
        rep.plot_curves(f"steps_{'thesis' if kind else 'fixed'}.png", curves, ylabel="steps",
                        window=ctx.pick(10, 1), title=f"maze25, {proto}: steps per episode", logy=True,
                        hlines={"optimal": scorer.optimal_steps})
    rep.heading("The thesis's Table 4.3")
    rep.table(["measure", "Q-learning", "Dyna-Q", "DQN (table 4.4)"],
              [["maximum cumulative reward", "0.799", "0.799", "0.799"],
               ["convergence speed", "170 episodes", "24 episodes", "600 episodes"],
               ["success rate", "65.8 %", "86.2 %", "78 %"],
               ["actions of the optimal policy", "21", "21", "21"],
               ["training time", "20 min", "45 min", "360 min"]])
    t = "thesis"
    ctx.claim([("Dyna-Q converges much faster than Q-learning", "24 vs 170 episodes",
                f"thesis conv. {fmt(out[f'{t}_dyna_q_thesis_conv'])} vs {fmt(out[f'{t}_q_learning_thesis_conv'])}; "
                f"conv. (fixed limit) {fmt(out['fixed_dyna_q_conv'])} vs {fmt(out['fixed_q_learning_conv'])}", "—"),
               ("Dyna-Q succeeds more often", "86.2 % vs 65.8 %",
                f"{fmt(out[f'{t}_dyna_q_success'])} vs {fmt(out[f'{t}_q_learning_success'])} (thesis limit); "
                f"{fmt(out['fixed_dyna_q_success'])} vs {fmt(out['fixed_q_learning_success'])} (fixed)", "1"),
               ("both reach the same optimal path", "21 = 21 actions",
                f"{fmt(out['fixed_dyna_q_greedy_steps'])} and {fmt(out['fixed_q_learning_greedy_steps'])}",
                f"{scorer.optimal_steps}"),
               ("DQN", "converges in 600 episodes, 78 % success, 6 h",
                f"conv. {fmt(out.get('fixed_dqn_conv'))}, success {fmt(out.get('fixed_dqn_success'))}, "
                f"path {fmt(out.get('fixed_dqn_greedy_steps'))}, {fmt(out.get('fixed_dqn_time'))} s "
                f"({dqn_episodes} episodes)", f"{scorer.optimal_steps}"),
               ("Dyna-Q costs more time per episode", "45 vs 20 min",
                f"{fmt(out['fixed_dyna_q_time'])} vs {fmt(out['fixed_q_learning_time'])} s", "—")])
    return out


def _dqn_runs(ctx: StudyContext, episodes: int, scorer: PolicyScorer) -> list[Run] | None:
    try:
        from ..core.dqn import DQNAgent, make_config
    except ImportError:
        ctx.report.text("DQN row left out: torch is not installed.")
        return None
    config = make_config(DQN_OPTIONS)
    runs = []
    for seed in ctx.seeds[:1]:
        world = maze(seed)
        agent = DQNAgent(world.n_states, world.n_actions, config, world=world, seed=seed)
        runs.append(train_run(world, agent, episodes, scorer=scorer))
    return runs


# ------------------------------------------------------------ planning steps

def planning_sweep(ctx: StudyContext) -> dict[str, Any]:
    """Planning steps n = 0, 5, 50, 100 (the thesis's figures 3.3 and 3.4)."""
    episodes = ctx.pick(200, 6)
    rep = ctx.report
    world = maze(0)
    scorer = PolicyScorer(world, GAMMA)
    rep.text(f"Dyna-Q with n planning steps after every real step (n = 0 is Q-learning), thesis "
             f"parameters, fixed 500-step limit, {episodes} episodes, {len(ctx.seeds)} seeds, maze25 "
             f"(optimum {scorer.optimal_steps} actions).")
    rows, steps, rets, out = [], {}, {}, {}
    for n in (0, 5, 50, 100):
        runs = _train(ctx, maze, lambda w, s: thesis_agent(w, s, "dyna_q" if n else "q_learning", n),
                      episodes, None, scorer)
        m = _measures(runs, scorer)
        steps[f"n={n}"] = stack(runs, "steps", episodes)
        rets[f"n={n}"] = stack(runs, "return", episodes)
        first = window_mean(steps[f"n={n}"], 0, 10)
        rows.append([n, mean_std(m["conv"]), mean_std(m["thesis_conv"]), mean_std(first),
                     mean_std(m["success"]), mean_std(m["time"])])
        out[f"n{n}_conv"] = mean_or_none(m["conv"])
        out[f"n{n}_first10_steps"] = mean_or_none(first)
    rep.table(["n", "conv. (episodes)", "thesis conv.", "mean steps, episodes 1-10", "success rate",
               "time (s)"], rows)
    rep.plot_curves("planning_steps.png", steps, ylabel="steps", window=ctx.pick(5, 1), logy=True,
                    title="steps per episode (thesis fig. 3.3)", hlines={"optimal": scorer.optimal_steps})
    rep.plot_curves("planning_reward.png", rets, ylabel="cumulative reward", window=ctx.pick(5, 1),
                    title="cumulative reward per episode (thesis fig. 3.4)")
    ctx.claim([("more planning steps converge faster; n = 100 chosen", "yes (figs. 3.3, 3.4)",
                f"conv. {fmt(out['n0_conv'])} / {fmt(out['n5_conv'])} / {fmt(out['n50_conv'])} / "
                f"{fmt(out['n100_conv'])} episodes for n = 0 / 5 / 50 / 100", "—")])
    return out


# ------------------------------------------------------------ random start

def random_start(ctx: StudyContext) -> dict[str, Any]:
    """Dyna-Q(100) starting each episode in a random free cell (thesis 4.2.1)."""
    episodes = ctx.pick(1000, 10)
    every = ctx.pick(50, 5)
    rep = ctx.report
    world = maze(0, random_start=True)
    mdp = world.mdp()
    dist = goal_distances(mdp, world.is_goal)
    starts = [s for s in world.start_states() if dist[s] >= 0]
    q_star_fraction = greedy_optimal_fraction(mdp, value_iteration(mdp, GAMMA)[1], starts, world.is_goal, dist)
    rep.text(f"Dyna-Q (n = 100), thesis parameters, fixed 500-step limit, random start cell each "
             f"episode, {episodes} episodes, {len(ctx.seeds)} seeds.  *Excess steps* = steps − the "
             f"BFS distance from that episode's start (successful episodes); *all-starts optimal* = "
             f"fraction of the {len(starts)} reachable start cells from which the greedy path is a "
             f"shortest path (every {every} episodes).  The thesis's shaping (−0.1 × distance to the "
             f"goal per step) is not potential-based: from some cells the reward-optimal path Q* "
             f"follows is longer than the shortest one, so even Q* scores {q_star_fraction:.3f} here.")
    runs = []
    for seed in ctx.seeds:
        w = maze(seed, random_start=True)
        runs.append(train_run(w, thesis_agent(w, seed), episodes, eval_every=every,
                              evaluate=lambda a: greedy_optimal_fraction(mdp, a.Q, starts, w.is_goal, dist)))
    excess = np.vstack([[rec.steps - dist[s] if rec.success else np.nan for rec, s in zip(r.records, r.starts)]
                        for r in runs])
    succ = stack(runs, "success", episodes)
    evals = np.array([[r.evals[k] for k in sorted(r.evals)] for r in runs])
    xs = np.array(sorted(runs[0].evals))
    after = min(100, episodes // 2)
    out = {"success_rate": mean_or_none([success_rate(r) for r in runs]),
           "success_after_100": mean_or_none(window_mean(succ, after)),
           "excess_after_100": mean_or_none(window_mean(excess, after)),
           "all_starts_optimal_end": float(evals[:, -1].mean()), "q_star_all_starts": q_star_fraction}
    rep.table(["measure", "value (mean ± std)"], [
        ["success rate, all episodes", mean_std([success_rate(r) for r in runs])],
        [f"success rate after episode {after}", mean_std(window_mean(succ, after))],
        [f"mean excess steps after episode {after}", mean_std(window_mean(excess, after))],
        ["all-starts optimal at the end", mean_std(evals[:, -1])],
        ["all-starts optimal of Q* (value iteration)", fmt(q_star_fraction)]])
    rep.plot_curves("success_random_start.png", {"success": succ}, ylabel="success",
                    window=ctx.pick(20, 1), title="random start: success per episode")
    rep.plot_curves("all_starts_optimal.png", {"all-starts optimal": evals}, x=xs, ylabel="fraction",
                    title="start cells with a shortest greedy path", hlines={"Q*": q_star_fraction})
    ctx.claim([("reaches the goal in almost all episodes; short paths after ~100 episodes", "yes (fig. 4.12)",
                f"success after episode {after}: {fmt(out['success_after_100'])}; excess steps "
                f"{fmt(out['excess_after_100'])}; all-starts optimal {fmt(out['all_starts_optimal_end'])}",
                f"1; 0; {fmt(q_star_fraction)} (Q*)")])
    return out


# ------------------------------------------------------------ map invariance

MAP_SEEDS = (1, 2, 3)
THESIS_MAPS = {"(a)": (0.88, 29, 0.892, 13), "(b)": (0.78, 23, 0.913, 23), "(c)": (0.769, 24, 0.831, 24)}


def map_invariance(ctx: StudyContext) -> dict[str, Any]:
    """Dyna-Q(100) on three other seeded 25x25 mazes (thesis tables 4.5-4.7)."""
    episodes = ctx.pick(1000, 6)
    rep = ctx.report
    rep.text(f"Dyna-Q (n = 100), thesis parameters, {episodes} episodes, {len(ctx.seeds)} seeds, on "
             f"`generate_maze(25, {MAZE25_DENSITY}, seed)` for seeds {list(MAP_SEEDS)} (the thesis's "
             f"envs (a)-(c) are other gym-path-finding maps).  Both step-limit protocols.")
    rows, out, curves = [], {}, {}
    for label, mseed in zip(THESIS_MAPS, MAP_SEEDS):
        world = maze(0, maze_seed=mseed)
        scorer = PolicyScorer(world, GAMMA)
        rep.text(f"Env {label} = maze seed {mseed}, start {world.grid.start}, goal {world.grid.goal}, "
                 f"optimum {scorer.optimal_steps} actions:")
        rep.code(str(world.grid))
        for proto, kind in PROTOCOLS.items():
            runs = _train(ctx, lambda s: maze(s, maze_seed=mseed), lambda w, s: thesis_agent(w, s),
                          episodes, kind, scorer)
            m = _measures(runs, scorer)
            if kind is None:
                curves[f"env {label}"] = stack(runs, "steps", episodes) / scorer.optimal_steps
            th = THESIS_MAPS[label]
            rows.append([label, proto, mean_std(m["max_return"]), mean_std(m["conv"]),
                         mean_std(m["thesis_conv"]), mean_std(m["success"]), mean_std(m["greedy_steps"]),
                         scorer.optimal_steps, f"{th[1]} ep., {th[2]:.1%}, {th[3]} actions"])
            key = f"{label.strip('()')}_{'thesis' if kind else 'fixed'}"
            out[f"{key}_conv"] = mean_or_none(m["conv"])
            out[f"{key}_thesis_conv"] = mean_or_none(m["thesis_conv"])
            out[f"{key}_success"] = mean_or_none(m["success"])
            out[f"{key}_optimal_found"] = sum(g == scorer.optimal_steps for g in m["greedy_steps"])
    rep.table(["env", "step limit", "max return", "conv.", "thesis conv.", "success rate",
               "learned actions", "optimal actions", "thesis (conv., success, actions)"], rows)
    rep.plot_curves("maps_steps.png", curves, ylabel="steps / optimal steps", window=ctx.pick(5, 1),
                    logy=True, title="steps per episode on three other mazes (figs. 4.17, 4.20, 4.23)",
                    hlines={"optimal": 1.0})
    n = len(ctx.seeds)
    ctx.claim([("Dyna-Q is map invariant: fast convergence, high success on every map",
                "23-29 episodes, 83-91 % success",
                "thesis conv. " + ", ".join(fmt(out[f"{k}_thesis_thesis_conv"]) for k in "abc")
                + "; success (thesis limit) " + ", ".join(fmt(out[f"{k}_thesis_success"]) for k in "abc")
                + "; optimal path found in " + ", ".join(f"{out[f'{k}_fixed_optimal_found']}/{n}" for k in "abc")
                + " runs", "—")])
    return out


# ------------------------------------------------------------ the SSMR robot

def ssmr_robot(ctx: StudyContext) -> dict[str, Any]:
    """The skid-steer robot (state = cell × heading) with Dyna-Q and Q-learning (table 4.8)."""
    episodes = ctx.pick(2500, 6)
    seeds = ctx.seeds[:ctx.pick(3, 1)]
    schedule = EpsilonSchedule("exponential", 0.7, 1e-5, 0.99)
    rep = ctx.report
    world = make_world("ssmr_maze25", seed=0)
    scorer = PolicyScorer(world, GAMMA)
    rep.text(f"`ssmr_maze25`: maze25 driven by the skid-steer kinematics (forward, backward, spin "
             f"left, spin right; 8 heading bins, {world.n_states} states).  Table 3.3's parameters: "
             f"α = 0.8, γ = 0.9, ε 0.7 ×0.99 per episode (floor 0.001 %), n = 100; {episodes} "
             f"episodes, {len(seeds)} seeds.  Step limits: the thesis's (500, then "
             f"the mean of the shortest and the latest successful episode) and a fixed 500.  "
             f"Optimum: {scorer.optimal_steps} actions (BFS over the robot's state graph).")
    results, curves, out = {}, {}, {"optimal_steps": scorer.optimal_steps}
    for label, algo, n, kind in (("Dyna-Q robot, thesis limit", "dyna_q", N_PLANNING, "average"),
                                 ("Q-learning robot, thesis limit", "q_learning", 0, "average"),
                                 ("Dyna-Q robot, fixed 500", "dyna_q", N_PLANNING, None)):
        runs = _train(ctx, lambda s: make_world("ssmr_maze25", seed=s),
                      lambda w, s: thesis_agent(w, s, algo, n, epsilon=schedule), episodes, kind,
                      scorer, seeds=seeds)
        results[label] = m = _measures(runs, scorer)
        curves[label] = stack(runs, "return", episodes)
        key = f"{algo}_{'thesis' if kind else 'fixed'}"
        for k in ("max_return", "conv", "thesis_conv", "success", "greedy_steps"):
            out[f"{key}_{k}"] = mean_or_none(m[k])
    headers, rows = _columns(results, scorer.optimal_steps)
    rep.table(headers, rows)
    rep.table(["measure", "thesis, table 4.8 (Dyna-Q robot)"],
              [["maximum cumulative reward", "0.85"], ["convergence speed", "440 episodes"],
               ["success rate", "88 %"], ["actions of the optimal policy", "16"]])
    rep.plot_curves("robot_return.png", curves, ylabel="cumulative reward", window=ctx.pick(20, 1),
                    title="SSMR robot: cumulative reward per episode (figs. 4.25, 4.26)")
    ctx.claim([("Dyna-Q robot converges (table 4.8)", "440 episodes, 88 % success, 16 actions",
                f"thesis conv. {fmt(out['dyna_q_thesis_thesis_conv'])}, success {fmt(out['dyna_q_thesis_success'])}, "
                f"{fmt(out['dyna_q_thesis_greedy_steps'])} actions", f"{scorer.optimal_steps} actions"),
               ("Dyna-Q robot settles in about half the episodes of the Q-learning robot", "yes (figs. 4.25, 4.26)",
                f"conv. {fmt(out['dyna_q_fixed_conv'])} (fixed limit) / {fmt(out['dyna_q_thesis_conv'])} vs "
                f"{fmt(out['q_learning_thesis_conv'])} (thesis limit)", "—")])
    return out
