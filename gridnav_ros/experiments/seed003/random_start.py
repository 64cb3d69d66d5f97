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

"""``s003_random_start``: Dyna-Q(100) on maze25 starting each episode in a random free cell (thesis 4.2.1), and
the skid-steer robot likewise (its figs. 4.30, 4.31).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ...core.records.metrics import PolicyScorer
from ...core.records.report import Report, fmt, mean_or_none
from ..common import all_starts, greedy_paths, stack, success_rate, train_run, window_mean
from ..study import StudyContext
from .thesis import GAMMA, MAX_STEPS, N_PLANNING, ROBOT_SCHEDULE, maze, percent, thesis_agent

THESIS_ROBOT_EPISODES, THESIS_ROBOT_MAX_STEPS, THESIS_ROBOT_SUCCESS = 4000, 800, 0.80
"""The thesis's robot with a random start (section 4.2.3): its episodes, its step limit and its success rate."""


@dataclass(frozen=True)
class RandomStartFigures:
    success_rate: float | None           # all episodes
    after: int                           # the episode the next two figures start after
    success_after: float | None
    excess_after: float | None           # mean steps − BFS distance from the start (successful episodes)
    all_starts_optimal_end: float        # start cells with a shortest greedy path, at the end
    n_starts: int                        # reachable start cells
    q_star_all_starts: float             # the same three figures for Q* (value iteration), over every start
    q_star_success: float
    q_star_excess: float | None


@dataclass(frozen=True)
class MazeRandomStartHeadline(RandomStartFigures):
    """The grid agent's figures, and the robot's."""

    robot: RandomStartFigures            # start states: a free cell and a heading


@dataclass
class RandomStartRuns:
    """One agent's random-start runs, as the report shows them."""

    episodes: int
    every: int                           # episodes between evaluations
    max_steps: int
    success: np.ndarray                  # (seeds, episodes)
    steps: np.ndarray
    returns: np.ndarray
    evals: np.ndarray                    # (seeds, evaluations): all-starts optimal
    eval_episodes: np.ndarray
    rows: list[list]


@dataclass
class MazeRandomStartResult:
    headline: MazeRandomStartHeadline
    ctx: StudyContext
    grid: RandomStartRuns
    robot: RandomStartRuns
    world: Any                           # maze25 (random start), for the paths
    paths: dict[str, tuple[list[int], bool]]   # seed 0's greedy path and BFS's, from the maze's start cell


def compute_random_start(ctx: StudyContext) -> MazeRandomStartResult:
    """Dyna-Q(100) starting each episode in a random free cell (thesis 4.2.1); the robot likewise (4.30, 4.31)."""
    figures, grid, world, first = _random_start(ctx, ctx.pick(1000, 10), ctx.pick(50, 5), robot=False)
    robot_figures, robot, _, _ = _random_start(ctx, ctx.pick(THESIS_ROBOT_EPISODES, 10), ctx.pick(200, 10),
                                               robot=True)
    return MazeRandomStartResult(MazeRandomStartHeadline(**asdict(figures), robot=robot_figures), ctx, grid, robot,
                                 world, greedy_paths(PolicyScorer(world, GAMMA), {"Dyna-Q": first}))


def _random_start(ctx: StudyContext, episodes: int, every: int, robot: bool):
    """Dyna-Q(100) (``robot``: the robot, table 3.3's ε) from a random start: its figures, its runs as the
    report shows them, the world and the first seed's run.
    """
    world = maze(0, random_start=True, robot=robot)
    starts = all_starts(world, GAMMA)
    runs = []
    for seed in ctx.seeds:
        w = maze(seed, random_start=True, robot=robot)
        runs.append(train_run(w, thesis_agent(w, seed, epsilon=ROBOT_SCHEDULE if robot else None), episodes,
                              eval_every=every, evaluate=lambda a: starts.fraction(a.Q)))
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
    q_fraction = starts.q_star_fraction
    figures = RandomStartFigures(mean_or_none(rates), after, mean_or_none(succ_after), mean_or_none(excess_after),
                                 float(evals[:, -1].mean()), len(starts.starts), q_fraction, q_success, q_excess)
    rows = [["success rate, all episodes", rates, q_success],
            [f"success rate after episode {after}", succ_after, q_success],
            [f"mean excess steps after episode {after}", excess_after, q_excess],
            ["all-starts optimal at the end", evals[:, -1], q_fraction]]
    return figures, RandomStartRuns(episodes, every, world.max_steps, succ, stack(runs, "steps", episodes),
                                    stack(runs, "return", episodes), evals, np.array(sorted(runs[0].evals)),
                                    rows), world, runs[0]


def render_random_start(res: MazeRandomStartResult, rep: Report) -> None:
    """The random-start table and curves, the robot's likewise, and the claims."""
    h, g, r, s = res.headline, res.grid, res.robot, ROBOT_SCHEDULE
    headers = ["measure", "value (mean ± std)", "Q* (value iteration), all starts"]
    rep.text(f"Dyna-Q (n = {N_PLANNING}), thesis parameters, fixed {MAX_STEPS}-step limit, random start cell "
             f"each episode, {g.episodes} episodes, {len(res.ctx.seeds)} seeds.  *Excess steps* = steps − the "
             f"BFS distance from that episode's start (successful episodes); *all-starts optimal* = "
             f"fraction of the {h.n_starts} reachable start cells from which the greedy path is a "
             f"shortest path (every {g.every} episodes).  The thesis's shaping (−0.1 × distance to the "
             f"goal per step) is not potential-based: from some cells the reward-optimal path Q* "
             f"follows is longer than the shortest one, so even Q* scores {h.q_star_all_starts:.3f} here.  "
             f"The Q* column gives its greedy path from every start cell.")
    rep.table(headers, g.rows)
    rep.plot_curves("success_random_start.png", {"success": g.success}, ylabel="success",
                    window=res.ctx.pick(20, 1), title="random start: success per episode")
    rep.plot_curves("all_starts_optimal.png", {"all-starts optimal": g.evals}, x=g.eval_episodes,
                    ylabel="fraction", title="start cells with a shortest greedy path",
                    hlines={"Q*": h.q_star_all_starts})
    rep.plot_paths("paths_random_start.png", res.world, res.paths, title="random start: greedy path from S",
                   caption=f"The greedy path of Dyna-Q trained with seed {res.ctx.seeds[0]} (random starts) after "
                           f"its last episode, from the maze's start cell, beside a BFS shortest path over the "
                           f"exact model.")
    rep.heading("The skid-steer robot with a random start (figs. 4.30, 4.31)")
    rep.text(f"The robot of `s003_ssmr` on maze25, Dyna-Q (n = {N_PLANNING}), table 3.3's parameters (ε {s.start} "
             f"×{s.decay} per episode, floor {100 * s.end:g} %), fixed {r.max_steps}-step limit, a random start "
             f"state each episode (a free cell and a heading), {r.episodes} episodes, {len(res.ctx.seeds)} seeds "
             f"(the thesis: {THESIS_ROBOT_EPISODES} episodes of at most {THESIS_ROBOT_MAX_STEPS} steps).  The "
             f"measures as above, over the {h.robot.n_starts} reachable start states (every {r.every} episodes).  "
             f"The shaping charges a spin on the spot −0.1 × the distance to the goal like any move: from some "
             f"states spinning for ever is worth more at γ = {GAMMA} than any path to the goal, so Q* reaches "
             f"the goal from {fmt(h.robot.q_star_success)} of the start states only.")
    rep.table(headers, r.rows)
    w = res.ctx.pick(50, 1)
    rep.plot_curves("robot_random_start_steps.png", {"steps": r.steps}, ylabel="steps", window=w, logy=True,
                    title="the robot, random start: steps per episode (fig. 4.30)")
    rep.plot_curves("robot_random_start_reward.png", {"return": r.returns}, ylabel="cumulative reward", window=w,
                    title="the robot, random start: cumulative reward per episode (fig. 4.31)")
    rep.plot_curves("robot_all_starts_optimal.png", {"all-starts optimal": r.evals}, x=r.eval_episodes,
                    ylabel="fraction", title="the robot: start states with a shortest greedy path",
                    hlines={"Q*": h.robot.q_star_all_starts})
    hr = h.robot
    rep.claim([("reaches the goal in almost all episodes; short paths after ~100 episodes", "yes (fig. 4.12)",
                f"success after episode {h.after}: {fmt(h.success_after)}; excess steps "
                f"{fmt(h.excess_after)}; all-starts optimal {fmt(h.all_starts_optimal_end)}",
                f"{fmt(h.q_star_success)}; {fmt(h.q_star_excess)}; {fmt(h.q_star_all_starts)} (Q*)"),
               ("the Dyna-Q robot with a random start succeeds in most episodes and reaches the target from any "
                "location", f"{percent(THESIS_ROBOT_SUCCESS)} success ({THESIS_ROBOT_EPISODES} episodes)",
                f"success {fmt(hr.success_rate)} ({r.episodes} episodes), after episode {hr.after}: "
                f"{fmt(hr.success_after)}; all-starts optimal {fmt(hr.all_starts_optimal_end)}: Q* itself reaches the "
                f"goal from only {fmt(hr.q_star_success)} of the start states (from the rest it spins on the spot "
                f"for ever), so this reward does not ask for the goal from everywhere, and the thesis's "
                f"{percent(THESIS_ROBOT_SUCCESS)} is on its own map (its env 3.1; ours is maze25)",
                f"{fmt(hr.q_star_success)}; {fmt(hr.q_star_all_starts)} (Q*)")])
