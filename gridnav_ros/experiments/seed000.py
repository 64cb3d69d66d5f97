"""Seed 000 (the co-op lecture notes): tabular worlds, random vs Q-learning, and the parameter studies.

The lecture's agent (its ``agent`` class): a Q-table drawn uniformly from
[-2, 0], learning rate 0.1, discount 0.95, the greedy ("max value") policy
with no ε -- the pessimistic random start of the table is its only
exploration -- and episodes of at most 1000 steps from state 0.  Rewards:
-1 per move, +100 for entering the goal.  Every study below uses that
agent unless it says otherwise.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core.agents import EpsilonSchedule
from ..core.metrics import PolicyScorer
from ..core.worlds import make_world
from .common import (Run, convergence_episodes, goal_distances, greedy_optimal_fraction, optimum,
                     rollout, run_seeds, stack, success_rate, tabular_agent, train_run, window_mean)
from .report import fmt, mean_or_none, mean_std
from .study import StudyContext

ALPHA, GAMMA, Q_INIT = 0.1, 0.95, (-2.0, 0.0)


def lecture_agent(world, seed: int, *, algo: str = "q_learning", alpha: float = ALPHA,
                  gamma: float = GAMMA, epsilon: EpsilonSchedule | float = 0.0, check: bool = True):
    """Seed 000's agent (see the module docstring)."""
    return tabular_agent(world, algo, seed=seed, alpha=alpha, gamma=gamma, epsilon=epsilon,
                         q_init=Q_INIT, check=check)


def static5(seed: int | None = None, **kwargs):
    """The lecture's 5x5 "static" grid: wrap5's map with bounded edges (same state indices)."""
    return make_world("wrap5", edges="bounded", seed=seed, **kwargs)


def _tail(ctx: StudyContext, episodes: int) -> int:
    return max(1, min(20, episodes // 5))


def _optimum_row(world) -> tuple[int | None, float | None]:
    opt = optimum(world, GAMMA)
    return opt.steps, opt.return_


# ------------------------------------------------------------ random vs Q

def random_vs_q(ctx: StudyContext) -> dict[str, Any]:
    """Random and Q-learning agents on the 3x3 and the 20x20 grid."""
    episodes = ctx.pick(300, 15)
    random_episodes = ctx.pick(100, 10)
    tail = _tail(ctx, random_episodes)
    rep = ctx.report
    rep.text(f"Agents: random ({random_episodes} episodes), and the lecture's Q-learning agent "
             f"(α={ALPHA}, γ={GAMMA}, greedy, Q₀ ~ U[-2, 0]; {episodes} episodes); episodes of at most "
             f"1000 steps from the top-left corner; {len(ctx.seeds)} seeds.  'final return' is the "
             f"mean over the last {tail} episodes.")
    rows, out = [], {}
    for name in ("grid3", "grid20"):
        world = make_world(name, seed=0)
        opt_steps, opt_ret = _optimum_row(world)
        curves = {}
        for algo in ("random", "q_learning"):
            runs = run_seeds(ctx.seeds, lambda s: make_world(name, seed=s),
                             lambda w, s: lecture_agent(w, s, algo=algo),
                             random_episodes if algo == "random" else episodes, gamma=GAMMA)
            ret = stack(runs, "return")
            curves[algo] = ret
            conv = convergence_episodes(runs) if algo != "random" else [None] * len(runs)
            succ = [success_rate(r) for r in runs]
            final = window_mean(ret, -tail)
            rows.append([name, algo, mean_std(succ), mean_std(final), fmt(opt_ret),
                         mean_std(conv) if algo != "random" else "—", fmt(opt_steps)])
            out[f"{name}_{algo}_success"] = mean_or_none(succ)
            out[f"{name}_{algo}_final_return"] = mean_or_none(final)
            if algo != "random":
                out[f"{name}_{algo}_convergence"] = mean_or_none(conv)
        out[f"{name}_optimal_return"] = opt_ret
        rep.plot_curves(f"return_{name}.png", curves, ylabel="return", window=ctx.pick(5, 1),
                        title=f"{name}: return per episode", hlines={"optimal": opt_ret})
    rep.table(["world", "agent", "success rate", "final return", "optimal return",
               "convergence episode", "optimal steps"], rows)
    ctx.claim([
        ("3x3: Q-learning settles on the shortest path", "after a short exploration phase",
         f"return {fmt(out['grid3_q_learning_final_return'])}, converged at episode "
         f"{fmt(out['grid3_q_learning_convergence'])}", f"return {fmt(out['grid3_optimal_return'])}"),
        ("20x20: random agent reaches the goal in 1000 steps", "no longer (rarely)",
         f"success rate {fmt(out['grid20_random_success'])}", "—"),
        ("20x20: Q-learning", "consistently reaches the goal once the path is found",
         f"success rate {fmt(out['grid20_q_learning_success'])}, final return "
         f"{fmt(out['grid20_q_learning_final_return'])}", f"return {fmt(out['grid20_optimal_return'])}"),
    ])
    return out


# ------------------------------------------------------------ random start

def _settled_episode(run: Run, dist: np.ndarray) -> int | None:
    """First episode from which every episode took a shortest path from its start."""
    idx = None
    for rec, s in zip(run.records, run.starts):
        ok = rec.success and rec.steps == dist[s]
        idx = (idx or rec.episode) if ok else None
    return idx


def random_start(ctx: StudyContext) -> dict[str, Any]:
    """Fixed start versus a random start each episode (static 5x5 grid)."""
    episodes = ctx.pick(300, 20)
    rep = ctx.report
    world = static5(0)
    mdp = world.mdp()
    dist = goal_distances(mdp, world.is_goal)
    starts = world.start_states()
    rep.text(f"The lecture's Q-learning agent on the static 5x5 grid, {episodes} episodes, "
             f"{len(ctx.seeds)} seeds; either always from the corner (0, 0) or from a uniformly "
             f"random free cell.  *Excess steps* = steps taken − the BFS distance from that "
             f"episode's start; *settled* = the episode from which every episode took a shortest path; "
             f"*all-starts optimal* = fraction of the {len(starts)} start cells whose greedy path is shortest "
             f"(at the end).")
    rows, curves, out = [], {}, {}
    for label, rnd in (("fixed start", False), ("random start", True)):
        runs = run_seeds(ctx.seeds, lambda s: static5(s, random_start=rnd),
                         lambda w, s: lecture_agent(w, s), episodes, gamma=GAMMA)
        excess = np.vstack([[rec.steps - dist[s] for rec, s in zip(r.records, r.starts)] for r in runs])
        curves[label] = excess
        settled = [_settled_episode(r, dist) for r in runs]
        conv = convergence_episodes(runs)
        allopt = [greedy_optimal_fraction(mdp, r.agent.Q, starts, world.is_goal, dist) for r in runs]
        rows.append([label, mean_std(settled), mean_std(conv), mean_std(allopt),
                     mean_std(window_mean(excess, 0, 50))])
        key = label.split()[0]
        out[f"{key}_settled"] = mean_or_none(settled)
        out[f"{key}_all_starts_optimal"] = mean_or_none(allopt)
        out[f"{key}_excess_first50"] = mean_or_none(window_mean(excess, 0, 50))
    rep.table(["start", "settled episode", "greedy optimal from (0,0) since", "all-starts optimal",
               "mean excess steps, episodes 1-50"], rows)
    rep.plot_curves("excess_steps.png", curves, ylabel="excess steps", window=ctx.pick(10, 1),
                    title="steps beyond the shortest path from the episode's start", logy=False)
    ctx.claim([("random start: learning takes longer", "yes (it no longer follows one path)",
                f"settled at episode {fmt(out['random_settled'])} vs {fmt(out['fixed_settled'])} fixed",
                "—"),
               ("greedy policy optimal from every start", "(not measured)",
                f"{fmt(out['random_all_starts_optimal'])} random vs {fmt(out['fixed_all_starts_optimal'])} fixed",
                "1")])
    return out


# ------------------------------------------------------------ learning rate

LEARNING_RATES = (0.01, 0.1, 0.2, 0.5, 0.9, 1.8, 1.9)


def learning_rate(ctx: StudyContext) -> dict[str, Any]:
    """The learning-rate sweep, α from 0.01 to 1.9, on the static 5x5 grid."""
    episodes = ctx.pick(200, 15)
    over_one = ctx.pick(60, 5)
    tail = _tail(ctx, over_one)
    rep = ctx.report
    world = static5(0)
    opt_steps, opt_ret = _optimum_row(world)
    rep.text(f"The lecture's agent with α ∈ {list(LEARNING_RATES)} on the static 5x5 grid, "
             f"{episodes} episodes ({over_one} for α > 1, where every episode runs into the 1000-step "
             f"limit), {len(ctx.seeds)} seeds.  **α > 1 is outside the convergent range "
             f"(0, 1] of the Q-learning update**: `TabularAgent` refuses it unless built with "
             f"`check=False`, which this study does to reproduce the lecture's plots.  An α > 1 "
             f"update overshoots its target, Q-values flip sign and the greedy agent loops until "
             f"the 1000-step limit.")
    rows, curves, out = [], {}, {}
    for alpha in LEARNING_RATES:
        n = episodes if alpha <= 1 else over_one
        runs = run_seeds(ctx.seeds, static5, lambda w, s: lecture_agent(w, s, alpha=alpha, check=False),
                         n, gamma=GAMMA)
        ret = stack(runs, "return", n)
        curves[f"α={alpha}"] = ret
        conv = convergence_episodes(runs)
        converged = sum(c is not None for c in conv)
        rows.append([alpha, mean_std(conv), f"{converged}/{len(runs)}", mean_std(window_mean(ret, 0)),
                     mean_std(window_mean(ret, -tail)), mean_std([success_rate(r) for r in runs])])
        out[f"alpha_{alpha}_convergence"] = mean_or_none(conv)
        out[f"alpha_{alpha}_converged_runs"] = converged
        out[f"alpha_{alpha}_mean_return"] = mean_or_none(window_mean(ret, 0))
    rep.table(["α", "convergence episode", "runs converged", "mean return", "final return",
               "success rate"], rows, caption=f"optimal: {opt_steps} steps, return {fmt(opt_ret)}")
    w = ctx.pick(5, 1)
    rep.plot_curves("return_small_alpha.png", {k: v for k, v in curves.items() if float(k[2:]) <= 0.2},
                    ylabel="return", title="α = 0.01, 0.1, 0.2", window=w, hlines={"optimal": opt_ret})
    rep.plot_curves("return_mid_alpha.png", {k: v for k, v in curves.items() if 0.1 <= float(k[2:]) <= 0.9},
                    ylabel="return", title="α = 0.1, 0.2, 0.5, 0.9", window=w, hlines={"optimal": opt_ret})
    rep.plot_curves("return_high_alpha.png", {k: v for k, v in curves.items() if float(k[2:]) >= 0.9},
                    ylabel="return", title="α = 0.9, 1.8, 1.9 (α > 1: outside the convergent range)",
                    window=w, hlines={"optimal": opt_ret})
    ctx.claim([("larger α learns faster (0.01 → 0.9)", "yes; 0.01 shows no improvement for ~100 episodes",
                f"convergence episode {fmt(out['alpha_0.01_convergence'])} (α=0.01), "
                f"{fmt(out['alpha_0.1_convergence'])} (0.1), {fmt(out['alpha_0.9_convergence'])} (0.9)", "—"),
               ("α = 1.8, 1.9", "worse; 1.9 much worse",
                f"runs converged: {out['alpha_1.8_converged_runs']}/{len(ctx.seeds)} and "
                f"{out['alpha_1.9_converged_runs']}/{len(ctx.seeds)}; mean return "
                f"{fmt(out['alpha_1.8_mean_return'])} and {fmt(out['alpha_1.9_mean_return'])}",
                f"return {fmt(opt_ret)}")])
    return out


# ------------------------------------------------------------ discount

def discount(ctx: StudyContext) -> dict[str, Any]:
    """Discount 0.1 versus 0.95 on the 20x20 grid."""
    episodes = ctx.pick(200, 10)
    tail = _tail(ctx, episodes)
    rep = ctx.report
    world = make_world("grid20", seed=0)
    rep.text(f"The lecture's agent with γ = 0.1 or 0.95 on the 20x20 grid (α={ALPHA}), {episodes} "
             f"episodes, {len(ctx.seeds)} seeds.  With γ = 0.1 the goal's +100 is worth "
             f"100·0.1^k after k steps: beyond ~15 steps it is below the rounding error of the "
             f"−1/(1−γ) step costs, so far from the goal the greedy policy has nothing to follow.")
    rows, curves, out = [], {}, {}
    for gamma in (0.1, 0.95):
        opt = optimum(world, gamma)
        runs = run_seeds(ctx.seeds, lambda s: make_world("grid20", seed=s),
                         lambda w, s: lecture_agent(w, s, gamma=gamma), episodes, gamma=gamma)
        ret = stack(runs, "return", episodes)
        curves[f"γ={gamma}"] = ret
        conv = convergence_episodes(runs)
        final = window_mean(ret, -tail)
        greedy = [rollout(world.mdp(), r.agent.Q, world.start_state, world.is_goal).steps
                  if rollout(world.mdp(), r.agent.Q, world.start_state, world.is_goal).success else None
                  for r in runs]
        rows.append([gamma, mean_std(window_mean(ret, 0)), mean_std(final), mean_std(conv),
                     mean_std(greedy), opt.steps, fmt(opt.return_), fmt(opt.value)])
        out[f"gamma_{gamma}_mean_return"] = mean_or_none(window_mean(ret, 0))
        out[f"gamma_{gamma}_final_return"] = mean_or_none(final)
        out[f"gamma_{gamma}_convergence"] = mean_or_none(conv)
        out["optimal_return"] = opt.return_
    rep.table(["γ", "mean return", "final return", "convergence episode", "greedy path steps",
               "optimal steps", "optimal return", "V*(start)"], rows)
    rep.plot_curves("return_discount.png", curves, ylabel="return", window=ctx.pick(5, 1),
                    title="20x20 grid: discount 0.1 vs 0.95", hlines={"optimal": out["optimal_return"]})
    ctx.claim([("greater discount, better results", "yes (γ=0.95 over 0.1)",
                f"mean return {fmt(out['gamma_0.95_mean_return'])} (0.95) vs "
                f"{fmt(out['gamma_0.1_mean_return'])} (0.1)", f"return {fmt(out['optimal_return'])}")])
    return out


# ------------------------------------------------------------ epsilon

def epsilon(ctx: StudyContext) -> dict[str, Any]:
    """ε-greedy exploration: 0 (the normal agent), 0.1, 0.5, 0.9 and 0.9 decaying over the first half."""
    episodes = ctx.pick(300, 20)
    half = episodes // 2
    rep = ctx.report
    world = static5(0)
    opt_steps, opt_ret = _optimum_row(world)
    settings = {
        "normal (ε=0)": 0.0,
        "ε=0.1": 0.1,
        "ε=0.5": 0.5,
        "ε=0.9": 0.9,
        "ε=0.9 → 0 over the first half": EpsilonSchedule("linear", 0.9, 0.0, decay_episodes=max(1, half)),
    }
    rep.text(f"The lecture's agent on the static 5x5 grid with ε-greedy exploration, {episodes} "
             f"episodes, {len(ctx.seeds)} seeds.  The decaying schedule falls linearly from 0.9 to 0 "
             f"over the first {half} episodes, then the agent is greedy.")
    rows, curves, out = [], {}, {}
    for label, eps in settings.items():
        runs = run_seeds(ctx.seeds, static5, lambda w, s: lecture_agent(w, s, epsilon=eps), episodes,
                         gamma=GAMMA)
        ret = stack(runs, "return", episodes)
        curves[label] = ret
        greedy = [rollout(world.mdp(), r.agent.Q, world.start_state, world.is_goal) for r in runs]
        first, second = window_mean(ret, 0, half), window_mean(ret, half)
        rows.append([label, mean_std(first), mean_std(second),
                     mean_std([g.steps if g.success else None for g in greedy]),
                     f"{sum(g.success and g.steps == opt_steps for g in greedy)}/{len(runs)}"])
        key = label.split()[0] if label.startswith("normal") else label
        out[f"{key}_first_half"] = mean_or_none(first)
        out[f"{key}_second_half"] = mean_or_none(second)
    rep.table(["agent", "mean return, first half", "mean return, second half",
               "greedy path steps (end)", "greedy path optimal"], rows,
              caption=f"optimal: {opt_steps} steps, return {fmt(opt_ret)}")
    rep.plot_curves("return_epsilon.png", curves, ylabel="return", window=ctx.pick(10, 1),
                    title="static 5x5: ε-greedy exploration", hlines={"optimal": opt_ret})
    dec = "ε=0.9 → 0 over the first half"
    ctx.claim([("ε = 0.1: slightly worse than ε = 0 (random spikes)", "yes",
                f"2nd-half return {fmt(out['ε=0.1_second_half'])} vs {fmt(out['normal_second_half'])}",
                fmt(opt_ret)),
               ("ε = 0.9: not beneficial", "yes (mostly random)",
                f"2nd-half return {fmt(out['ε=0.9_second_half'])}", fmt(opt_ret)),
               ("ε = 0.9 only over the first half: much better than constant 0.9", "yes",
                f"2nd-half return {fmt(out[dec + '_second_half'])}", fmt(opt_ret))])
    return out


# ------------------------------------------------------------ transfer

def transfer(ctx: StudyContext) -> dict[str, Any]:
    """A trained agent moved between the static and the wrapping 5x5 grid (same state indices)."""
    pre, post = ctx.pick(100, 10), ctx.pick(100, 10)
    early = max(1, min(10, post // 2))
    rep = ctx.report
    worlds = {"static": static5, "wrap": lambda s=None: make_world("wrap5", seed=s)}
    rep.text(f"The lecture's agent trains {pre} episodes in one 5x5 grid, then continues (same "
             f"Q-table) {post} episodes in the other; 'fresh' is a new agent trained only in the "
             f"target grid.  Both grids number cells the same way, so the Q-table carries over.  "
             f"{len(ctx.seeds)} seeds; 'early' = the first {early} episodes in the target.")
    rows, out = [], {}
    for src, dst in (("static", "wrap"), ("wrap", "static")):
        target = worlds[dst](0)
        opt_steps, opt_ret = _optimum_row(target)
        scorer = PolicyScorer(target, GAMMA)
        moved, fresh = [], []
        for seed in ctx.seeds:
            agent = lecture_agent(worlds[src](seed), seed)
            train_run(worlds[src](seed), agent, pre)
            moved.append(train_run(worlds[dst](seed), agent, post, scorer=scorer, start_episode=pre))
            fresh.append(train_run(worlds[dst](seed), lecture_agent(worlds[dst](seed), seed), post,
                                   scorer=scorer))
        curves = {}
        for label, runs in ((f"trained in {src}", moved), ("fresh", fresh)):
            ret = stack(runs, "return", post)
            curves[label] = ret
            conv = [None if c is None else c - (pre if runs is moved else 0) for c in convergence_episodes(runs)]
            rows.append([f"{src} → {dst}", label, mean_std(window_mean(ret, 0, early)),
                         mean_std(window_mean(ret, 0)), mean_std(conv), opt_steps, fmt(opt_ret)])
            out[f"{src}_to_{dst}_{'moved' if runs is moved else 'fresh'}_early"] = \
                mean_or_none(window_mean(ret, 0, early))
        rep.plot_curves(f"return_{src}_to_{dst}.png", curves, ylabel="return", window=ctx.pick(3, 1),
                        title=f"{src} → {dst}: return in the {dst} grid", hlines={"optimal": opt_ret})
    rep.table(["transfer", "agent", "early return", "mean return", "episodes to converge in target",
               "optimal steps", "optimal return"], rows)
    ctx.claim([("static → wrap: does fine at once", "yes",
                f"early return {fmt(out['static_to_wrap_moved_early'])} vs fresh "
                f"{fmt(out['static_to_wrap_fresh_early'])}", "99"),
               ("wrap → static: struggles at first, then adjusts", "yes",
                f"early return {fmt(out['wrap_to_static_moved_early'])} vs fresh "
                f"{fmt(out['wrap_to_static_fresh_early'])}", "93")])
    return out


# ------------------------------------------------------------ cliff

def _path_map(world, states) -> str:
    rows = [list(line) for line in world.grid.to_strings()]
    for s in states[1:-1]:
        r, c = world.cell_of(s)
        rows[r][c] = "*"
    return "\n".join("".join(r) for r in rows)


def _cliff_margin(world, states) -> int:
    """Free rows between the cliff (bottom row) and the path, over the cliff's columns."""
    inner = [world.cell_of(s) for s in states if 0 < world.cell_of(s)[1] < world.grid.cols - 1]
    return min(world.grid.rows - 2 - r for r, _ in inner) if inner else 0


def cliff(ctx: StudyContext) -> dict[str, Any]:
    """SARSA versus Q-learning on the cliff: return during learning and the paths they settle on."""
    episodes = ctx.pick(500, 150)
    seeds = ctx.seeds
    alpha, gamma, eps = 0.5, 1.0, 0.1
    rep = ctx.report
    world = make_world("cliff", seed=0)
    mdp = world.mdp()
    opt = optimum(world, gamma)
    rep.text(f"Sutton & Barto's cliff walk (example 6.6), as in the lecture: −1 per step, −100 and "
             f"back to the start for stepping on the cliff.  Both agents: α={alpha}, γ={gamma}, "
             f"constant ε={eps}, Q₀ = 0, {episodes} episodes, {len(seeds)} seeds.  *Online return* is "
             f"the return of the ε-greedy episodes while learning; the *path* is the greedy policy "
             f"at the end; *cliff margin* is how many rows above the cliff the path runs (0 = right "
             f"along its edge).")
    rows, curves, out, maps = [], {}, {}, {}
    tail = min(100, episodes // 2)
    for algo in ("sarsa", "q_learning"):
        runs = run_seeds(seeds, lambda s: make_world("cliff", seed=s),
                         lambda w, s: tabular_agent(w, algo, seed=s, alpha=alpha, gamma=gamma, epsilon=eps),
                         episodes)
        ret = stack(runs, "return", episodes)
        curves["SARSA" if algo == "sarsa" else "Q-learning"] = ret
        paths = [rollout(mdp, r.agent.Q, world.start_state, world.is_goal) for r in runs]
        margins = [_cliff_margin(world, p.states) if p.success else None for p in paths]
        online = window_mean(ret, -tail)
        rows.append([algo, mean_std(online), mean_std([p.steps if p.success else None for p in paths]),
                     mean_std([p.return_ if p.success else None for p in paths]), mean_std(margins),
                     f"{sum(p.success for p in paths)}/{len(paths)}"])
        out[f"{algo}_online_return"] = mean_or_none(online)
        out[f"{algo}_path_steps"] = mean_or_none([p.steps if p.success else None for p in paths])
        out[f"{algo}_cliff_margin"] = mean_or_none(margins)
        maps[algo] = _path_map(world, paths[0].states) if paths[0].success else "(no path)"
    out["optimal_steps"], out["optimal_return"] = opt.steps, opt.return_
    rep.table(["agent", f"online return (last {tail})", "greedy path steps", "greedy path return",
               "cliff margin (rows)", "paths reaching the goal"], rows,
              caption=f"optimal (greedy, no exploration): {opt.steps} steps, return {fmt(opt.return_)}")
    rep.plot_curves("return_cliff.png", curves, ylabel="online return", window=ctx.pick(10, 5),
                    title="cliff walk: return during learning (ε = 0.1)", ylim=(-100, 0),
                    hlines={"optimal path": opt.return_})
    for algo, text in maps.items():
        rep.text(f"Greedy path of {algo} (seed {seeds[0]}), `*` = path:")
        rep.code(text)
    ctx.claim([("SARSA earns more while learning", "yes (steady, higher reward)",
                f"online return {fmt(out['sarsa_online_return'])} (SARSA) vs "
                f"{fmt(out['q_learning_online_return'])} (Q)", "—"),
               ("Q-learning's path runs along the cliff; SARSA's is safer", "yes",
                f"paths {fmt(out['q_learning_path_steps'])} vs {fmt(out['sarsa_path_steps'])} steps, "
                f"margins {fmt(out['q_learning_cliff_margin'])} vs {fmt(out['sarsa_cliff_margin'])} rows",
                f"{opt.steps} steps")])
    return out


# ------------------------------------------------------------ goal in the centre

def wrap_goal_centre(ctx: StudyContext) -> dict[str, Any]:
    """The wrapping 5x5 grid with the goal in the corner versus the centre."""
    episodes = ctx.pick(200, 15)
    rep = ctx.report
    rep.text(f"The lecture's agent on the wrapping 5x5 grid, goal at the corner (4, 4) -- two "
             f"wrapping moves from the start -- or at the centre (2, 2); {episodes} episodes, "
             f"{len(ctx.seeds)} seeds.  *Excess steps* = steps − the shortest path; *converged* = "
             f"the greedy path is a shortest path from then on (without ε the agent may keep a "
             f"longer path it found first, so not every run converges).")
    rows, curves, out = [], {}, {}
    for label, goal in (("corner (4, 4)", (4, 4)), ("centre (2, 2)", (2, 2))):
        world = make_world("wrap5", goal=goal, seed=0)
        opt_steps, opt_ret = _optimum_row(world)
        runs = run_seeds(ctx.seeds, lambda s: make_world("wrap5", goal=goal, seed=s),
                         lambda w, s: lecture_agent(w, s), episodes, gamma=GAMMA)
        excess = stack(runs, "steps", episodes) - opt_steps
        curves[label] = excess
        conv = convergence_episodes(runs)
        n_conv = sum(c is not None for c in conv)
        rows.append([label, opt_steps, fmt(opt_ret), f"{n_conv}/{len(runs)}", mean_std(conv),
                     mean_std(window_mean(excess, 0)), mean_std(window_mean(excess, 0, 20))])
        key = label.split()[0]
        out[f"{key}_converged_runs"] = n_conv
        out[f"{key}_excess_steps"] = mean_or_none(window_mean(excess, 0))
        out[f"{key}_optimal_steps"] = opt_steps
    rep.table(["goal", "optimal steps", "optimal return", "runs converged", "convergence episode",
               "mean excess steps", "mean excess steps, first 20"], rows)
    rep.plot_curves("excess_steps_goal.png", curves, ylabel="steps − shortest path", window=ctx.pick(5, 1),
                    title="wrapping 5x5: goal in the corner vs the centre", logy=False)
    ctx.claim([("goal at the centre: the optimal path takes longer to find", "yes",
                f"runs on the shortest path at the end: {out['centre_converged_runs']}/{len(ctx.seeds)} vs "
                f"{out['corner_converged_runs']}/{len(ctx.seeds)}; mean excess steps "
                f"{fmt(out['centre_excess_steps'])} vs {fmt(out['corner_excess_steps'])}",
                f"{out['centre_optimal_steps']} vs {out['corner_optimal_steps']} steps")])
    return out


# ------------------------------------------------------------ DQN encodings

DQN_LECTURE = dict(hidden=[50, 10], lr=0.002, gamma=0.99, epsilon=1.0, epsilon_min=0.05,
                   epsilon_decay=0.97, epsilon_schedule="exponential")
"""The lecture's "coordinate representation" runs: Env(5,5), learning rate 0.002, discount
0.99, hidden layers 50 and 10, ε down to 0.05 (the rest: the core's DQN defaults)."""


def dqn_encoding(ctx: StudyContext) -> dict[str, Any]:
    """DQN with a one-hot state versus (row, col) coordinates on the static 5x5 grid."""
    from ..core.dqn import DQNAgent, make_config

    episodes = ctx.pick(300, 8)
    max_steps = 300
    rep = ctx.report
    world = static5(0, max_steps=max_steps)
    mdp = world.mdp()
    dist = goal_distances(mdp, world.is_goal)
    starts = world.start_states()
    scorer = PolicyScorer(world, DQN_LECTURE["gamma"])
    opt_steps, opt_ret = _optimum_row(world)
    rep.text(f"The core's DQN on the static 5x5 grid (−1 per move, +100 at the goal), episodes of at "
             f"most {max_steps} steps from (0, 0), {episodes} episodes (the lecture: 2000), "
             f"{len(ctx.seeds)} seeds; options {DQN_LECTURE}.  Input: `onehot` (25 inputs, one per "
             f"cell) or `coords` (the lecture's (row, col) coordinates, 2 inputs).  *All-starts "
             f"optimal* = fraction of the {len(starts)} cells from which the greedy path is shortest.")
    rows, curves, out = [], {}, {}
    for enc in ("onehot", "coords"):
        config = make_config({**DQN_LECTURE, "encoding": enc})
        runs = []
        for seed in ctx.seeds:
            w = static5(seed, max_steps=max_steps)
            runs.append(train_run(w, DQNAgent(w.n_states, w.n_actions, config, world=w, seed=seed),
                                  episodes, scorer=scorer))
        ret = stack(runs, "return", episodes)
        curves[enc] = ret
        conv = convergence_episodes(runs)
        qs = [r.agent.q_values() for r in runs]
        greedy = [rollout(mdp, q, world.start_state, world.is_goal) for q in qs]
        allopt = [greedy_optimal_fraction(mdp, q, starts, world.is_goal, dist) for q in qs]
        tail = max(1, min(50, episodes // 5))
        rows.append([enc, mean_std(conv), mean_std([success_rate(r) for r in runs]),
                     mean_std(window_mean(ret, -tail)), mean_std([g.steps if g.success else None for g in greedy]),
                     mean_std(allopt), mean_std([r.elapsed_s for r in runs])])
        out[f"{enc}_convergence"] = mean_or_none(conv)
        out[f"{enc}_final_return"] = mean_or_none(window_mean(ret, -tail))
        out[f"{enc}_all_starts_optimal"] = mean_or_none(allopt)
    rep.table(["input", "convergence episode", "success rate", "final return", "greedy path steps",
               "all-starts optimal", "time (s)"], rows,
              caption=f"optimal: {opt_steps} steps, return {fmt(opt_ret)}")
    rep.plot_curves("return_dqn_encoding.png", curves, ylabel="return", window=ctx.pick(10, 1),
                    title="DQN on the static 5x5 grid: one-hot vs coordinates", hlines={"optimal": opt_ret})
    ctx.claim([("DQN learns the 5x5 grid from coordinates", "yes (parameter-tuning plots)",
                f"converged at episode {fmt(out['coords_convergence'])} (coords) vs "
                f"{fmt(out['onehot_convergence'])} (one-hot); final return {fmt(out['coords_final_return'])} "
                f"vs {fmt(out['onehot_final_return'])}", f"return {fmt(opt_ret)}"),
               ("coordinates let the network generalise across cells", "(not measured)",
                f"all-starts optimal {fmt(out['coords_all_starts_optimal'])} (coords) vs "
                f"{fmt(out['onehot_all_starts_optimal'])} (one-hot)", "1")])
    return out
