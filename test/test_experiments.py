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

"""The seeds' studies: each one's figures against answers known without the code under test.

Every study runs once at smoke size (the ``smoke`` fixture: what ``gridnav
experiment run all --smoke`` does).  Its test reads the figures from the
dataclass the study's compute returned -- not from a report -- and checks
them against what is known independently: optima worked out by hand or by a
breadth-first search written here (not the core's), facts of the exact model
(a learned value never beats the optimum, a rate lies in [0, 1]) and, where
the smoke size is enough to show it, the claim the study exists to make.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import pkgutil
import re
from collections import deque
from dataclasses import fields, replace

import numpy as np
import pytest

from gridnav_ros.core.base.errors import ConfigError
from gridnav_ros.core.worlds.grid import generate_maze
from gridnav_ros.core.worlds.mdp import value_iteration
from gridnav_ros.core.records.metrics import EpisodeRecord
from gridnav_ros.core.worlds.registry import MAZE25_DENSITY, make_world
from gridnav_ros.experiments import get_study, list_studies, run_all, run_study
from gridnav_ros.experiments import common, dyna_maze
from gridnav_ros.experiments.cli import add_arguments, run_cli
from gridnav_ros.experiments.common import (BFS_PATH, Run, ThesisCap, convergence_episode, goal_distances,
                                            greedy_optimal_fraction, optimum, rollout, tabular_agent, train_run)
from gridnav_ros.core.records.report import Report, fmt, mean_std, smooth
from gridnav_ros.experiments.study import available
from gridnav_ros.experiments.seed000 import actor_critic, lecture, parameters, random_start
from gridnav_ros.experiments.seed002 import cartpole
from gridnav_ros.experiments.common import success_probability
from gridnav_ros.experiments.seed003 import maps, planning, table43, thesis

NAMES = tuple(s.name for s in list_studies())


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    """Every study, once, at smoke size (what `gridnav experiment run all --smoke` does)."""
    out = tmp_path_factory.mktemp("studies")
    return out, {r.name: r for r in run_all(out, smoke=True)}


def figures(smoke, name):
    """The headline dataclass study ``name``'s compute returned (skips if it could not run)."""
    res = smoke[1][name]
    if res.skipped:
        pytest.skip(res.skipped)
    return res.computed.headline


# ------------------------------------------------------------ independent answers

def bfs(start, is_goal, neighbours) -> int | None:
    """Fewest moves from ``start`` to a state where ``is_goal`` holds (a plain BFS, written here)."""
    dist, frontier = {start: 0}, deque([start])
    while frontier:
        s = frontier.popleft()
        if is_goal(s):
            return dist[s]
        for n in neighbours(s):
            if n not in dist:
                dist[n] = dist[s] + 1
                frontier.append(n)
    return None


def walk_hits(rows: int, cols: int, horizon: int) -> float:
    """P(a uniform random walk from (0, 0) on a bounded grid -- a move off the edge stays put -- enters the
    far corner within ``horizon`` moves): the walk's distribution stepped by hand.
    """
    p, hit = np.zeros((rows, cols)), 0.0
    p[0, 0] = 1.0
    for _ in range(horizon):
        moved = np.zeros_like(p)
        moved[1:] += p[:-1]                  # down
        moved[:-1] += p[1:]                  # up
        moved[:, 1:] += p[:, :-1]            # right
        moved[:, :-1] += p[:, 1:]            # left
        moved[-1] += p[-1]                   # the moves off an edge stay put
        moved[0] += p[0]
        moved[:, -1] += p[:, -1]
        moved[:, 0] += p[:, 0]
        p = moved / 4
        hit += p[-1, -1]
        p[-1, -1] = 0.0
    return hit


def _cells(rows: list[str], char: str) -> tuple[int, int]:
    return next((r, line.index(char)) for r, line in enumerate(rows) if char in line)


def grid_steps(rows: list[str], wrap: bool = False) -> int | None:
    """Shortest S→G path on a text map, 4-neighbour moves, '#' blocked."""
    h, w = len(rows), len(rows[0])

    def neighbours(cell):
        r, c = cell
        for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            r2, c2 = r + dr, c + dc
            if wrap:
                r2, c2 = r2 % h, c2 % w
            if 0 <= r2 < h and 0 <= c2 < w and rows[r2][c2] != "#":
                yield r2, c2

    goal = _cells(rows, "G")
    return bfs(_cells(rows, "S"), lambda cell: cell == goal, neighbours)


def reachable_cells(rows: list[str]) -> int:
    """Free cells from which G can be reached (G included)."""
    h, w = len(rows), len(rows[0])
    seen, frontier = {_cells(rows, "G")}, deque([_cells(rows, "G")])
    while frontier:
        r, c = frontier.popleft()
        for r2, c2 in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
            if 0 <= r2 < h and 0 <= c2 < w and rows[r2][c2] != "#" and (r2, c2) not in seen:
                seen.add((r2, c2))
                frontier.append((r2, c2))
    return len(seen)


def robot_steps(rows: list[str], bins: int = 8) -> int | None:
    """Seed 003's robot: forward/backward one cell along the heading (bin k at k·360°/bins,
    counter-clockwise from east), spin one bin either way; blocked moves stay put, and a diagonal
    move is blocked when either cell it cuts past is an obstacle.  Heading 0 at the start.
    """
    h, w = len(rows), len(rows[0])
    goal = _cells(rows, "G")

    def neighbours(state):
        r, c, k = state
        a = 2 * math.pi * k / bins
        dr, dc = -round(math.sin(a)), round(math.cos(a))
        for r2, c2 in ((r + dr, c + dc), (r - dr, c - dc)):
            if 0 <= r2 < h and 0 <= c2 < w and rows[r2][c2] != "#" and rows[r][c2] != "#" \
                    and rows[r2][c] != "#":
                yield r2, c2, k
        yield r, c, (k + 1) % bins
        yield r, c, (k - 1) % bins

    return bfs((*_cells(rows, "S"), 0), lambda state: state[:2] == goal, neighbours)


def open_grid(n: int) -> list[str]:
    return ["S" + "." * (n - 1)] + ["." * n] * (n - 2) + ["." * (n - 1) + "G"]


def maze_rows(seed: int = 7) -> list[str]:
    return str(generate_maze(25, MAZE25_DENSITY, seed)).splitlines()


def test_the_independent_answers_themselves():
    """The BFS of this file, on maps whose answers are known by hand."""
    assert grid_steps(open_grid(3)) == 4 and grid_steps(open_grid(20)) == 38
    assert grid_steps(open_grid(5)) == 8 and grid_steps(open_grid(5), wrap=True) == 2
    assert grid_steps(make_world("maze25").grid.to_strings()) == 28           # maze25's optimum
    assert grid_steps(make_world("dyna_maze").grid.to_strings()) == 14        # Sutton & Barto: 14 steps
    assert grid_steps(["S#G"]) is None
    assert robot_steps(["S.G"]) == 2 and robot_steps(["G.S"]) == 2            # forward; backward
    assert robot_steps(["S.", ".G"]) == 2 and robot_steps(["S", ".", "G"]) == 4  # spin + diagonal; 2 spins
    assert reachable_cells(["S#G"]) == 1


def rate(x) -> bool:
    return x is None or 0.0 <= x <= 1.0


def at_least(x, low) -> bool:
    """``x`` (None: no value) is not below ``low``."""
    return x is None or x >= low - 1e-9


def at_most(x, high) -> bool:
    return x is None or x <= high + 1e-9


# ------------------------------------------------------------ seed 000

@pytest.mark.slow
def test_random_vs_q(smoke):
    h = figures(smoke, "s000_random_vs_q")
    assert (h.grid3.optimal_steps, h.grid3.optimal_return) == (4, 100 - 3)      # −1 per move, +100 entering G
    assert (h.grid20.optimal_steps, h.grid20.optimal_return) == (38, 100 - 37)
    for g in (h.grid3, h.grid20):
        assert all(rate(x) for x in (g.random_success, g.q_success))
        assert at_most(g.q_final_return, g.optimal_return) and at_most(g.random_final_return, g.optimal_return)
    assert h.grid3.q_converged_runs == h.grid3.runs and h.grid3.q_greedy_steps == 4   # settles on a shortest path
    assert h.grid3.q_final_return > h.grid3.random_final_return
    # the seed: "not able ... anymore" in 1000 steps; a uniform random walk gets there in 22 % of its episodes
    assert h.grid20.random_success_exact == pytest.approx(walk_hits(20, 20, 1000), abs=1e-9)
    assert h.grid3.random_success_exact == pytest.approx(1.0)


def test_random_start(smoke):
    h = figures(smoke, "s000_random_start")
    assert h.optimal_steps == 8 and h.n_starts == 5 * 5 - 1
    assert h.q_star_all_starts == 1.0        # −1 per move, +100 at the goal: Q* takes a shortest path from anywhere
    for f in (h.fixed, h.random):
        assert rate(f.all_starts_optimal) and at_least(f.excess_first50, 0)      # no episode beats the BFS
    assert h.fixed.settled is not None                                          # a fixed start settles ...
    assert h.random.settled is None or h.random.settled > h.fixed.settled      # ... a random one later


def test_learning_rate(smoke):
    h = figures(smoke, "s000_learning_rate")
    assert (h.optimal_steps, h.optimal_return) == (8, 93)
    assert tuple(r.alpha for r in h.rates) == parameters.LEARNING_RATES
    for r in h.rates:
        assert at_most(r.mean_return, 93) and at_most(r.final_return, 93) and rate(r.success_rate)
        assert r.converged_runs <= r.runs and at_most(r.convergence, r.episodes)
    assert h.at(0.01).converged_runs == 0                                 # seed: no improvement for ~100 episodes
    assert h.at(0.01).mean_return < h.at(0.9).mean_return


def test_discount(smoke):
    h = figures(smoke, "s000_discount")
    g = 0.95
    assert h.low.optimal_steps == h.high.optimal_steps == 38 and h.optimal_return == 63
    assert h.high.q_star_return == 63 and h.high.q_star_reach == 38 and h.high.q_star_all_starts == 1.0
    # V*(start): 37 moves at −1, then +100, discounted
    assert h.high.v_star_start == pytest.approx(-(1 - g ** 37) / (1 - g) + 100 * g ** 37, abs=1e-6)
    assert h.low.v_star_start == pytest.approx(-1 / 0.9, abs=1e-6)           # 100·0.1^37 is nothing
    # γ = 0.1: one step nearer the goal is worth ~91·0.1^(d−1) at distance d, below float64's
    # resolution of values near −1.1 (2.2e-16) beyond d = 18: Q* cannot follow a path from farther
    assert 1 <= h.low.q_star_reach <= 18 and h.low.q_star_return is None
    for f in (h.low, h.high):
        assert at_least(f.mean_return, -1000) and at_most(f.mean_return, 63)   # −1000: the 1000-step limit
    assert h.high.mean_return > h.low.mean_return


def test_epsilon(smoke):
    h = figures(smoke, "s000_epsilon")
    assert (h.optimal_steps, h.optimal_return) == (8, 93)
    settings = (h.greedy, h.eps_0_1, h.eps_0_5, h.eps_0_9, h.eps_0_9_decaying)
    for f in settings:
        assert at_most(f.first_half, 93) and at_most(f.second_half, 93) and at_least(f.greedy_steps, 8)
        assert f.greedy_optimal_runs <= f.runs
    assert h.eps_0_9.second_half < h.greedy.second_half                   # ε = 0.9 is mostly random
    assert h.eps_0_9_decaying.second_half > h.eps_0_9.second_half          # decayed: much better


def test_transfer(smoke):
    h = figures(smoke, "s000_transfer")
    assert (h.static_to_wrap.optimal_steps, h.static_to_wrap.optimal_return) == (2, 99)    # two wrapping moves
    assert (h.wrap_to_static.optimal_steps, h.wrap_to_static.optimal_return) == (8, 93)
    for f in (h.static_to_wrap, h.wrap_to_static):
        assert all(at_most(x, f.optimal_return) for x in (f.moved_early, f.fresh_early, f.moved_mean, f.fresh_mean))
    assert h.static_to_wrap.moved_early > h.static_to_wrap.fresh_early     # static → wrap: fine at once
    assert h.wrap_to_static.moved_early < h.wrap_to_static.moved_mean      # wrap → static: struggles first


def test_cliff_sarsa_is_safer_than_q_learning(smoke):
    """Seed 000 / S&B 6.6: SARSA earns more online; Q-learning's greedy path hugs the cliff."""
    h = figures(smoke, "s000_cliff")
    assert (h.optimal_steps, h.optimal_return) == (13, -12)         # up, 11 right, down; −1 a move, 0 into G
    assert h.sarsa.online_return > h.q_learning.online_return + 5
    assert h.q_learning.path_steps == 13 and h.q_learning.cliff_margin == 0
    assert h.sarsa.cliff_margin is not None and h.sarsa.cliff_margin >= 1
    for f in (h.sarsa, h.q_learning):
        assert at_most(f.path_return, -12) and f.paths_reaching_goal <= f.runs


def test_sarsa_vs_q(smoke):
    h = figures(smoke, "s000_sarsa_vs_q")
    wrap, static = (h.wrap_sarsa, h.wrap_q_learning), (h.static_sarsa, h.static_q_learning)
    assert all((f.optimal_steps, f.optimal_return) == (2, 99) for f in wrap)       # two wrapping moves
    assert all((f.optimal_steps, f.optimal_return) == (8, 93) for f in static)
    for f in wrap + static:
        assert at_least(f.final_greedy_steps, f.optimal_steps) and at_most(f.final_return, f.optimal_return)
        assert f.optimal_paths <= f.runs and f.converged_runs <= f.runs
    assert all(f.converged_runs == f.runs and f.optimal_paths == f.runs for f in static)    # both find the path


def test_goal_centre_q(smoke):
    h = figures(smoke, "s000_goal_centre_q")
    assert (h.corner.optimal_steps, h.corner.optimal_return) == (2, 99)
    assert (h.centre.optimal_steps, h.centre.optimal_return) == (4, 97)    # 2 + 2 moves, wrapping no shorter
    for f in (h.corner, h.centre):
        assert at_least(f.excess_steps, 0) and at_least(f.excess_first20, 0) and f.converged_runs <= f.runs


def test_goal_centre_actor_critic(smoke):
    h = figures(smoke, "s000_goal_centre")
    assert (h.corner.goal, h.centre.goal) == ((19, 19), (10, 10))
    assert (h.corner.optimal_steps, h.corner.optimal_return) == (2, 99)    # two wrapping moves
    assert (h.centre.optimal_steps, h.centre.optimal_return) == (20, 81)   # 10 + 10: wrapping is no shorter
    for f in (h.corner, h.centre):
        assert at_least(f.excess_steps, 0) and at_least(f.excess_first20, 0) and f.converged_runs <= f.runs


def test_actor_critic_learning_rates(smoke):
    h = figures(smoke, "s000_actor_critic")
    assert (h.optimal_steps, h.optimal_return) == (38, 63)                 # 19 + 19 moves on the open 20x20
    rates = {f.label: (f.lr, f.gamma) for f in (h.low, h.base, h.high, h.very_high, h.gamma_half)}
    base = h.base.lr
    assert rates == {"×0.1": (base / 10, 0.95), "base": (base, 0.95), "×10": (base * 10, 0.95),
                     "×100": (base * 100, 0.95), "base, γ 0.5": (base, 0.5)}
    for f in (h.low, h.base, h.high, h.very_high, h.gamma_half):
        assert rate(f.success_rate) and f.converged_runs <= f.runs and at_least(f.final_greedy_steps, 38)
        assert f.episodes_run == 15 and 0 <= f.entropy <= math.log(4) + 1e-9


def test_actor_critic_network_learning_rates(smoke):
    """The seed's own actor-critic: a network on the wrapping 20x20 grid, the goal in the last cell."""
    h = figures(smoke, "s000_actor_critic_net")
    rows = ["S" + "." * 19] + ["." * 20] * 18 + ["." * 19 + "G"]
    assert (h.optimal_steps, h.optimal_return) == (grid_steps(rows, wrap=True), 99) == (2, 99)   # up, left
    ladder = (h.low, h.base, h.high, h.very_high, h.gamma_half)
    assert [f.lr for f in ladder] == pytest.approx([1e-4, 1e-3, 1e-2, 1e-1, 1e-3])     # the grid preset's 1e-3
    assert [f.gamma for f in ladder] == [0.95] * 4 + [0.5]
    for f in ladder:
        assert rate(f.success_rate) and f.converged_runs <= f.runs and at_least(f.final_greedy_steps, 2)
        assert 1 <= f.episodes_run <= 5 and 0 <= f.entropy <= math.log(4) + 1e-9
    assert h.very_high.entropy < 0.1 < h.base.entropy        # one-step Adam steps of 0.1 collapse the softmax


def test_policy_entropy_and_step_budget():
    assert actor_critic.policy_entropy(np.zeros((3, 4))) == pytest.approx(math.log(4))
    assert actor_critic.policy_entropy(np.array([[0.0, 0.0, -1e9, -1e9]])) == pytest.approx(math.log(2))
    world = make_world("grid20", seed=1)
    for agent in (lecture.lecture_agent(world, 1, algo="random"), actor_critic.actor_critic(world, 1, 0.01)):
        run = train_run(world, agent, 50, step_budget=1500)               # whole episodes compiled; step by step
        steps = [rec.steps for rec in run.records]
        assert len(steps) < 50 and sum(steps[:-1]) < 1500 <= sum(steps)   # ends with the episode crossing it


def test_compare_every_family(smoke):
    h = figures(smoke, "s000_compare")
    assert (h.optimal_steps, h.optimal_return) == (8, 93)
    names = [f.agent for f in h.agents]
    for family in ("Q-learning", "DQN", "REINFORCE", "actor-critic (neural", "actor-critic (tabular", "A2C", "PPO"):
        assert any(n.startswith(family) for n in names), family
    for f in h.agents:
        assert rate(f.success_rate) and at_least(f.final_greedy_steps, 8) and at_most(f.final_return, 93)


def test_policy_gradient_cartpole(smoke):
    h = figures(smoke, "s002_policy_gradient")
    assert h.max_steps == 200
    for f in (h.reinforce, h.ppo, h.dqn):
        assert at_most(f.max_return, 200) and at_least(f.final, 8) and rate(f.at_limit) and f.env_steps > 0


def test_dqn_encoding(smoke):
    h = figures(smoke, "s000_dqn_encoding")
    assert (h.optimal_steps, h.optimal_return) == (8, 93)
    assert (h.onehot.inputs, h.coords.inputs) == (25, 2)                    # a cell each; (row, col)
    assert h.q_star_all_starts == 1.0 and h.n_starts == 24
    assert (h.coords_100_50.inputs, h.coords_random_start.inputs) == (2, 2)
    # run (c) starts in any of the 24 cells; from (r, c) the goal (4, 4) is 8 − r − c moves, worth 101 − moves
    assert h.random_start_optimal_return == pytest.approx(101 - sum(8 - r - c for r in range(5) for c in range(5)) / 24)
    for f in (h.onehot, h.coords, h.coords_100_50, h.coords_random_start):
        assert rate(f.success_rate) and rate(f.all_starts_optimal) and at_least(f.greedy_steps, 8)
    for f in (h.onehot, h.coords, h.coords_100_50):
        assert at_most(f.final_return, 93)
    assert at_most(h.coords_random_start.final_return, 99)                   # one move from the goal at best


# ------------------------------------------------------------ seeds 001, 002

def test_grid4(smoke):
    h = figures(smoke, "s001_grid4")
    g = 0.9
    assert (h.optimal_steps, h.optimal_return, h.optimal_success) == (6, 6, True)   # 6 moves closer, +1 each
    assert h.v_star_start == pytest.approx((1 - g ** 6) / (1 - g), abs=1e-9)
    assert at_most(h.max_q_start, h.v_star_start)       # Q₀ = 0 ≤ V*: a learned max never exceeds V*
    assert at_most(h.final_return, 6) and rate(h.success_rate) and rate(h.policy_match)
    assert h.greedy_optimal_runs == h.runs and h.greedy_steps == 6 and h.greedy_return == 6     # learned
    assert h.seed_q_error < 5e-4            # the seed's printed Q-table is V* of a 5x5 grid, to its rounding
    assert 0 <= h.q5_error < 5.695


def test_frozenlake(smoke):
    h = figures(smoke, "s002_frozenlake")
    assert h.optimal_p == pytest.approx(0.8235, abs=2e-3)       # the slippery 4x4 lake's known optimum
    assert h.optimal_p100 == pytest.approx(0.7442, abs=2e-3)    # ... within 100 steps
    lakes = [h.frozenlake4] + ([h.gym] if h.gym else [])
    for f in lakes:
        assert 0 <= f.p100 <= f.p + 1e-9 and f.p <= h.optimal_p + 1e-9 and f.p100 <= h.optimal_p100 + 1e-9
        assert rate(f.greedy_episodes) and rate(f.success_while_learning)
    if available("gymnasium"):
        assert h.gym is not None and h.model_max_dT < 1e-12 and h.model_max_dR < 1e-12


def test_cartpole(smoke):
    h = figures(smoke, "s002_cartpole")
    seed = cartpole.SEED_BASIC
    assert h.max_steps == 200
    assert 1 <= h.basic_min <= h.basic_mean <= h.basic_max <= 200
    # the seed's hard-coded policy: mean 41.7, std 8.9 over its episodes; ours within 4 standard errors
    assert abs(h.basic_mean - seed["mean"]) < 4 * seed["std"] / math.sqrt(h.basic_episodes)
    for d in (h.seed_dqn, h.step_dqn):
        assert 1 <= d.max_return <= 200 and at_most(d.best_window, d.max_return) and rate(d.at_limit)


# ------------------------------------------------------------ seed 003

def shown_pngs(smoke, name, pngs) -> str:
    """Study ``name`` wrote each of ``pngs`` (a PNG file, not empty) and its report shows it; the report."""
    folder = smoke[0] / name
    report = (folder / "report.md").read_text()
    for png in pngs:
        data = (folder / png).read_bytes()
        assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 1000, png
        assert f"]({png})" in report, png
    return report


def check_paths(report, png, world, paths, optimal, greedy=None, robot=False):
    """Figure ``png`` of ``report`` draws ``paths``: each from S through free cells one move apart (a blocked
    move stays put; a robot's may also spin in place or move diagonally), and one that reaches G at least
    ``optimal`` moves long (the BFS of this file); the BFS one, last, reaches G in ``optimal`` moves, as its
    caption says; each greedy one as long as the headline's ``greedy[label]`` says (None: no path to G).
    """
    rows = world.grid.to_strings()
    assert list(paths)[-1] == BFS_PATH and paths[BFS_PATH][1] and len(paths[BFS_PATH][0]) - 1 == optimal
    for label, (states, reached) in paths.items():
        cells = [tuple(int(x) for x in world.cell_of(s)) for s in states]
        assert cells[0] == world.grid.start and (not reached or cells[-1] == world.grid.goal)
        assert not reached or len(states) - 1 >= optimal
        for (r, c), (r2, c2) in zip(cells, cells[1:]):
            assert rows[r2][c2] != "#"
            assert (max if robot else sum)((abs(r2 - r), abs(c2 - c))) <= 1
    if greedy is not None:
        assert list(paths)[:-1] == list(greedy)
        assert all((len(paths[k][0]) - 1 if paths[k][1] else None) == steps for k, steps in greedy.items())
    caption = report[report.index(f"]({png})"):].split("\n\n")[1]
    assert re.search(f"{re.escape(BFS_PATH)}: (\\d+) actions", caption).group(1) == str(optimal)


def test_table43(smoke):
    h = figures(smoke, "s003_table43")
    assert h.optimal_steps == 28 and h.optimal_success == 1.0
    agents = (h.fixed_q_learning, h.fixed_dyna_q, h.thesis_q_learning, h.thesis_dyna_q)
    for a in agents + ((h.fixed_dqn,) if h.fixed_dqn else ()):
        assert rate(a.success) and at_least(a.greedy_steps, 28) and a.optimal_runs <= a.runs
    # Dyna-Q converges much faster than Q-learning: within the smoke size, onto the 28-step path
    for q, d in ((h.fixed_q_learning, h.fixed_dyna_q), (h.thesis_q_learning, h.thesis_dyna_q)):
        assert d.conv is not None and (q.conv is None or q.conv > d.conv)
        assert d.optimal_runs == d.runs and d.greedy_steps == 28


def test_table43_draws_its_curves_and_paths(smoke):
    """Steps and cumulative reward per episode of each agent (DQN's too), and seed 1's greedy paths beside BFS's."""
    res = smoke[1]["s003_table43"].computed
    h = res.headline
    dqn = ("dqn",) if h.fixed_dqn else ()
    pngs = [f"{kind}_{proto}.png" for kind in ("steps", "return", "paths") for proto in ("fixed", "thesis")]
    report = shown_pngs(smoke, "s003_table43", pngs)
    assert tuple(res.returns["fixed"]) == tuple(res.curves["fixed"]) == ("q_learning", "dyna_q") + dqn
    assert res.curves["fixed"]["q_learning"].shape == res.returns["thesis"]["dyna_q"].shape == (1, res.episodes)
    if dqn:
        assert res.curves["fixed"]["dqn"].shape == res.returns["fixed"]["dqn"].shape == (1, res.dqn_episodes)
    for proto in ("fixed", "thesis"):
        greedy = {"Q-learning": getattr(h, f"{proto}_q_learning").greedy_steps,
                  "Dyna-Q (n=100)": getattr(h, f"{proto}_dyna_q").greedy_steps}
        if proto == "fixed" and dqn:
            greedy["DQN"] = h.fixed_dqn.greedy_steps
        check_paths(report, f"paths_{proto}.png", res.world, res.paths[proto], grid_steps(maze_rows()), greedy)


def test_the_thesis_returns_are_gym_pathfindings_reward_of_its_paths(smoke):
    """Every return the thesis reports is 1 − 0.01·(actions − 1) (+1 at the goal, −0.01 a step: reward
    goal_step) to its rounding; the learned 28-step path of maze25 earns 0.73 on it.
    """
    from gridnav_ros.experiments.seed003.robot import THESIS_48

    quoted = [*table43.THESIS_43.values(), *maps.THESIS_MAPS.values(), THESIS_48, *maps.THESIS_ROBOT_MAPS.values()]
    assert all(abs(t.max_return - thesis.path_return(t.actions)) <= 0.0015 for t in quoted)
    h = figures(smoke, "s003_table43")
    assert h.fixed_dyna_q.path_return == thesis.path_return(28) == 0.73


def _render(name, computed, tmp_path) -> str:
    rep = Report(tmp_path, "again")
    get_study(name).render(computed, rep)
    return rep.write().read_text()


def test_table43_quotes_the_thesis_from_one_place(smoke, tmp_path, monkeypatch):
    """THESIS_43 is the single source of the seed column: change it and the report follows."""
    res = smoke[1]["s003_table43"]
    figures43 = dict(table43.THESIS_43, dyna_q=replace(table43.THESIS_43["dyna_q"], conv=987, success=0.123))
    monkeypatch.setattr(table43, "THESIS_43", figures43)
    text = _render("s003_table43", res.computed, tmp_path)
    assert "| 987 vs 170 episodes |" in text and "| 12.3 % vs 65.8 % |" in text
    assert "| convergence speed | 170 episodes | 987 episodes | 600 episodes |" in text


def test_transfer_claims_the_computed_optimum(smoke, tmp_path):
    """The claim rows' optimum column is the computed optimum, not a number written into render."""
    res = smoke[1]["s000_transfer"]
    h = res.computed.headline
    moved = replace(res.computed, headline=replace(
        h, static_to_wrap=replace(h.static_to_wrap, optimal_return=1234.0),
        wrap_to_static=replace(h.wrap_to_static, optimal_return=4321.0)))
    text = _render("s000_transfer", moved, tmp_path)
    claims = text[text.index("## Headline"):]
    assert f"| {fmt(1234.0)} |" in claims and f"| {fmt(4321.0)} |" in claims
    assert "| 99 |" not in claims and "| 93 |" not in claims


def test_planning(smoke):
    h = figures(smoke, "s003_planning")
    assert h.optimal_steps == 28 and tuple(p.n for p in h.by_n) == planning.PLANNING_STEPS
    for p in h.by_n:
        assert rate(p.success) and at_least(p.first10_steps, 28) and at_most(p.first10_steps, thesis.MAX_STEPS)
    assert h.at(100).conv is not None and (h.at(0).conv is None or h.at(0).conv > h.at(100).conv)


def test_s003_random_start(smoke):
    h = figures(smoke, "s003_random_start")
    assert h.n_starts == reachable_cells(maze_rows()) - 1                  # every cell that can reach G, less G
    assert h.q_star_success == 1.0           # every step costs, the goal pays: Q* reaches it from every start
    assert 0.9 < h.q_star_all_starts < 1.0   # the thesis's shaping is not potential-based: not always shortest
    r = h.robot                              # the skid-steer robot: every heading of those cells
    assert r.n_starts == 8 * h.n_starts
    # a spin on the spot costs −0.1 × distance like any move: from some states Q* spins for ever
    assert 0.5 < r.q_star_success < 1.0 and 0.5 < r.q_star_all_starts < h.q_star_all_starts
    for f in (h, r):
        assert at_least(f.q_star_excess, 0) and at_least(f.excess_after, 0)
        assert rate(f.success_rate) and rate(f.success_after) and rate(f.all_starts_optimal_end)
    res = smoke[1]["s003_random_start"].computed
    report = shown_pngs(smoke, "s003_random_start", ["paths_random_start.png", "robot_random_start_steps.png",
                                                     "robot_random_start_reward.png"])
    assert list(res.paths) == ["Dyna-Q", BFS_PATH]
    check_paths(report, "paths_random_start.png", res.world, res.paths, grid_steps(maze_rows()))
    assert res.robot.steps.shape == res.robot.returns.shape == (1, res.robot.episodes)


def test_maps(smoke):
    h = figures(smoke, "s003_maps")
    assert {(m.env, m.protocol) for m in h.maps} == {(e, p) for e in maps.THESIS_MAPS for p in ("fixed", "thesis")}
    assert {(m.env, m.protocol, m.maze_seed) for m in h.robot_maps} == {
        (e, p, m.maze_seed) for e in maps.THESIS_ROBOT_MAPS for p in ("fixed", "thesis") for m in [h.at(e, p)]}
    for m, bfs_steps in [(m, grid_steps) for m in h.maps] + [(m, robot_steps) for m in h.robot_maps]:
        assert m.optimal_steps == bfs_steps(maze_rows(m.maze_seed))
        assert rate(m.dyna_q.success) and at_least(m.dyna_q.greedy_steps, m.optimal_steps)
        assert at_most(m.dyna_q.path_return, thesis.path_return(m.optimal_steps))
        assert m.dyna_q.optimal_runs <= m.dyna_q.runs
    assert all(m.dyna_q.greedy_steps is not None for m in h.robot_maps)     # the robot finds the goal on each
    res = smoke[1]["s003_maps"].computed
    report = shown_pngs(smoke, "s003_maps", ["maps_steps.png", "maps_reward.png", "paths_a.png", "paths_b.png",
                                             "paths_c.png", "robot_maps_steps.png", "robot_maps_reward.png",
                                             "robot_paths_a.png", "robot_paths_b.png"])
    for runs, envs, robot in ((res.grid, maps.THESIS_MAPS, False), (res.robot, maps.THESIS_ROBOT_MAPS, True)):
        assert set(runs.returns) == set(runs.curves) == {f"env {e}" for e in envs}
        for env, (world, paths) in runs.paths.items():
            labels = {"fixed": f"fixed {world.max_steps}-step limit", "thesis": thesis.PROTOCOLS["thesis"]}
            greedy = {f"Dyna-Q, {labels[p]}": h.at(env, p, robot).dyna_q.greedy_steps for p in ("fixed", "thesis")}
            check_paths(report, f"{'robot_' if robot else ''}paths_{env.strip('()')}.png", world, paths,
                        (robot_steps if robot else grid_steps)(world.grid.to_strings()), greedy, robot=robot)


def test_ssmr(smoke):
    h = figures(smoke, "s003_ssmr")
    assert h.heading_bins == 8 and h.n_states == 25 * 25 * 8
    assert h.optimal_steps == robot_steps(make_world("maze25").grid.to_strings())
    for a in (h.dyna_q_thesis, h.q_learning_thesis, h.dyna_q_fixed):
        assert rate(a.success) and at_least(a.greedy_steps, h.optimal_steps)
    res = smoke[1]["s003_ssmr"].computed
    report = shown_pngs(smoke, "s003_ssmr", ["robot_return.png", "robot_steps.png", "robot_paths.png"])
    assert list(res.steps) == list(res.curves) and all(v.shape == (1, res.episodes) for v in res.steps.values())
    greedy = dict(zip(res.tables, (a.greedy_steps for a in (h.dyna_q_thesis, h.q_learning_thesis, h.dyna_q_fixed))))
    check_paths(report, "robot_paths.png", res.world, res.paths, robot_steps(res.world.grid.to_strings()), greedy,
                robot=True)


def test_dyna_maze(smoke):
    """Sutton & Barto fig. 8.2: 14-step optimum; more planning, fewer episodes (and a shorter 2nd one)."""
    h = figures(smoke, "sb_dyna_maze")
    assert h.optimal_steps == 14
    for a in h.agents:
        assert a.episode1 >= 14 and at_least(a.episode2, 14) and a.last10 >= 14
    n0, n5, n50 = (h.at("vectorized", n) for n in (0, 5, 50))
    assert n5.near_optimal is not None and n50.near_optimal is not None and n50.near_optimal <= n5.near_optimal
    assert n0.near_optimal is None or n0.near_optimal > n5.near_optimal
    assert n0.episode2 > n5.episode2 > n50.episode2


def test_avoidance(smoke):
    out, results = smoke
    res = results["s004_avoidance"].computed
    h = res.headline
    assert {(r.model, r.arena) for r in res.rows} >= {("trained here", "arena"), ("random", "arena"),
                                                      ("heuristic", "arena"), ("trained here", "arena_random"),
                                                      ("random", "arena_random"), ("PPO trained here", "arena"),
                                                      ("PPO trained here", "arena_random")}
    for r in res.rows:
        assert 1 <= r.min_steps <= r.mean_steps <= r.max_steps <= 1200
    assert 5 < h.random_mean < 60                 # the seed's random row: 21.64 on average
    assert h.ratio_to_random == pytest.approx(h.random_arena_trained_mean / h.random_arena_random_mean)
    assert res.curves["arena"].shape == (1, h.train_episodes)
    assert h.ppo_ratio_to_random == pytest.approx(h.ppo_random_arena_mean / h.random_arena_random_mean)
    ppo_curve = res.curves["ppo arena"]
    assert ppo_curve.shape[0] == 1 and ppo_curve.size and 1 <= ppo_curve.min() <= ppo_curve.max() <= 1200
    folder = out / "s004_avoidance"
    for name in ("figure_4_2.png", "figure_4_3.png", "figure_4_3_ppo.png", "report.md", "results.json"):
        assert (folder / name).is_file()
    assert "82" in (folder / "report.md").read_text()          # the seed's table as printed


# ------------------------------------------------------------ the protocol

def test_the_registry_covers_every_seed():
    assert len(set(NAMES)) == len(NAMES) == 25
    assert {s.seed_doc for s in list_studies()} == {"000", "001", "002", "003", "004", "S&B"}
    for needed in ("s000_cliff", "s000_sarsa_vs_q", "s000_actor_critic_net", "s000_learning_rate",
                   "s002_frozenlake", "s002_cartpole", "s003_table43", "s003_planning", "s003_ssmr",
                   "s004_avoidance", "sb_dyna_maze"):
        assert needed in NAMES
    for s in list_studies():
        assert s.compute.__doc__ and s.render.__doc__ and s.seeds and s.smoke_seeds


def test_unknown_study_and_bad_seeds_are_config_errors(tmp_path):
    with pytest.raises(ConfigError, match="'nope'"):
        get_study("nope")
    with pytest.raises(ConfigError, match="seeds=\\[\\]"):
        run_study("s000_cliff", tmp_path, smoke=True, seeds=[])
    with pytest.raises(ConfigError, match="-1"):
        run_study("s000_cliff", tmp_path, smoke=True, seeds=[-1])


@pytest.mark.parametrize("name", NAMES)
def test_each_study_writes_its_report(smoke, name):
    out, results = smoke
    res = results[name]
    folder = out / name
    report = (folder / "report.md").read_text()
    if res.skipped:
        pytest.skip(res.skipped)
    assert res.report == folder / "report.md"
    assert "## Headline: the seed's figures beside ours" in report
    assert "| measure | seed |" in report
    pngs = sorted(folder.glob("*.png"))
    assert pngs and all(p.stat().st_size > 1000 for p in pngs)
    for p in pngs:
        assert f"]({p.name})" in report
    data = json.loads((folder / "results.json").read_text())
    assert data["study"] == name and data["size"] == "smoke"
    assert data["seeds"] == list(get_study(name).smoke_seeds)
    assert set(data["headline"]) == {f.name for f in fields(res.computed.headline)}


_TRAINING = ("train_run", "run_seeds", "run", "train", "evaluate", "train_seeds", "dqn_returns", "_dqn_runs",
             "basic_policy_returns", "_pg_cartpole", "optimum", "all_starts", "value_iteration", "rollout",
             "success_probability", "make_world", "make_gym_world", "maze", "static5", "PolicyScorer")


def _study_modules():
    """Every module of gridnav_ros.experiments (the studies and what they share)."""
    import gridnav_ros.experiments as package

    return [importlib.import_module(m.name) for m in pkgutil.walk_packages(package.__path__, package.__name__ + ".")]


@pytest.mark.parametrize("name", NAMES)
def test_render_reads_only_its_result(smoke, name, tmp_path, monkeypatch):
    """Render again with every training and model function made to fail: the same report comes out."""
    out, results = smoke
    res = results[name]
    if res.skipped:
        pytest.skip(res.skipped)

    def refuse(*args, **kwargs):
        raise AssertionError("render trained or recomputed")

    import gridnav_ros.core.training.loop as core_train
    for module in (core_train, *_study_modules()):
        for attr in _TRAINING:
            if hasattr(module, attr):
                monkeypatch.setattr(module, attr, refuse)
    rep = Report(tmp_path, "again")
    get_study(name).render(res.computed, rep)
    again = rep.write()
    body = again.read_text().split("\n", 2)[2]                 # less its own title
    assert body.strip() and body in (out / name / "report.md").read_text()
    assert sorted(p.name for p in rep.plots) == sorted(p.name for p in res.plots)


def test_run_all_writes_an_index(smoke):
    out, results = smoke
    index = (out / "index.md").read_text()
    for name in NAMES:
        assert f"[report]({name}/report.md)" in index
    studies = json.loads((out / "index.json").read_text())["studies"]
    assert set(studies) == set(NAMES)
    assert studies["s000_cliff"]["optimal_steps"] == 13                       # the headline, by name


# ------------------------------------------------------------ the CLI glue

def _parse(argv):
    p = argparse.ArgumentParser()
    add_arguments(p)
    return p.parse_args(argv)


def test_cli_lists_and_runs(tmp_path, capsys):
    assert run_cli(_parse(["list"])) == 0
    listed = capsys.readouterr().out
    assert all(name in listed for name in NAMES)
    assert run_cli(_parse(["run", "s000_goal_centre_q", "--smoke", "--seeds", "3", "--out", str(tmp_path)])) == 0
    assert (tmp_path / "s000_goal_centre_q" / "report.md").exists()
    data = json.loads((tmp_path / "s000_goal_centre_q" / "results.json").read_text())
    assert data["seeds"] == [3] and data["headline"]["centre"]["runs"] == 1
    with pytest.raises(ConfigError, match="study name"):
        run_cli(_parse(["run"]))


def test_run_name_reports_each_training_run_and_a_bar(tmp_path, capsys):
    """One line per finished run on stderr; the bar's total is the runs of the study's last run into --out."""
    argv = ["run", "s000_discount", "--smoke", "--out", str(tmp_path)]
    assert run_cli(_parse(argv)) == 0
    first = capsys.readouterr().err.splitlines()
    runs = json.loads((tmp_path / "s000_discount" / "results.json").read_text())["runs"]
    assert runs >= 2 and first == [line for line in first if line.startswith("s000_discount run ")]
    assert len(first) == runs and "episodes, success " in first[0]       # no total known yet: no bar
    assert run_cli(_parse(argv)) == 0
    second = capsys.readouterr().err.splitlines()
    assert [line.split(":")[0] for line in second if " run " in line] == [line.split(":")[0] for line in first]
    assert second[-1].startswith(f"[{'#' * 24}] {runs}/{runs} runs  ")
    assert run_cli(_parse(argv + ["--no-progress"])) == 0
    assert capsys.readouterr().err == ""


def test_every_study_reports_its_runs(smoke):
    """Each study trains through train_run or report_run, so `gridnav experiment run NAME` shows its progress."""
    out, results = smoke
    for name, res in results.items():
        if not res.skipped:
            assert json.loads((out / name / "results.json").read_text())["runs"] >= 1, name


# ------------------------------------------------------------ helpers, known answers

def _run(flags, episodes=None) -> Run:
    recs = [EpisodeRecord(e, 1, 0.0, True, 0, 0.0, 0.0, greedy_optimal=f)
            for e, f in zip(episodes or range(1, len(flags) + 1), flags)]
    return Run(recs, None, 0.0)


def test_convergence_episode_skips_unscored_episodes():
    assert convergence_episode(_run([False, True, None, True])) == 2
    assert convergence_episode(_run([True, True, False])) is None
    assert convergence_episode(_run([True, False, None, True, True], [11, 12, 13, 14, 15])) == 14
    diverged = _run([True, True])
    diverged.diverged_at = 2
    assert convergence_episode(diverged) is None


def test_settled_and_near_optimal_episodes():
    world = lecture.static5(0)
    dist = goal_distances(world.mdp(), world.is_goal)
    run = _run([None] * 4)
    run.starts = [world.start_state] * 4
    for rec, steps in zip(run.records, (12, 8, 9, 8)):           # (0, 0) is 8 steps from the goal
        rec.steps = steps
    assert random_start._settled_episode(run, dist) == 4
    assert dyna_maze._near_optimal_episode(np.array([100.0, 20.0, 30.0, 21.0, 14.0]), 14) == 4   # ≤ 1.5 × 14


def test_success_probability_known_answers():
    mdp = make_world("frozenlake4").mdp()
    best = success_probability(mdp, None)
    assert best[0] == pytest.approx(0.8235, abs=1e-3)
    always_left = np.full(mdp.n_states, 2)
    assert success_probability(mdp, always_left)[0] < best[0]
    assert success_probability(mdp, None, horizon=6)[0] < success_probability(mdp, None, horizon=100)[0]
    assert success_probability(mdp, None)[15] == 0.0          # the goal is terminal: nothing more to earn
    grid3 = make_world("grid3")
    uniform = np.full((grid3.n_states, grid3.n_actions), 0.25)
    walk = common.success_probability(common.goal_reward(grid3), uniform, horizon=4)
    assert walk[grid3.start_state] == pytest.approx(6 / 4 ** 4)      # the 6 shortest paths of 4 moves, (1/4)^4 each
    assert walk[grid3.start_state] == pytest.approx(walk_hits(3, 3, 4))


def test_rollout_and_optimum_on_the_cliff():
    world = make_world("cliff")
    opt = optimum(world, 1.0)
    assert (opt.steps, opt.return_, opt.success) == (13, -12.0, True)
    path = rollout(world.mdp(), opt.Q, world.start_state, world.is_goal)
    assert path.success and path.goal_steps == 13 and path.states[-1] == world.state_of((3, 11))
    loop = np.zeros((world.n_states, world.n_actions))
    loop[:, 0] = 1.0                                          # always up: bumps the top edge forever
    stuck = rollout(world.mdp(), loop, world.start_state, world.is_goal)
    assert not stuck.success and stuck.goal_steps is None and stuck.goal_return is None


def test_goal_distances_equal_bfs_and_greedy_fraction():
    world = make_world("maze25", reward="step")       # −1 per step: Q* follows shortest paths
    mdp = world.mdp()
    dist = goal_distances(mdp, world.is_goal)
    assert dist[world.start_state] == 28
    _, q_star, _ = value_iteration(mdp, 0.9)
    starts = [s for s in world.start_states() if dist[s] >= 0]
    assert len(starts) == reachable_cells(maze_rows()) - 1
    assert greedy_optimal_fraction(mdp, q_star, starts, world.is_goal, dist) == 1.0
    assert greedy_optimal_fraction(mdp, np.zeros_like(q_star), starts, world.is_goal, dist) < 0.5
    every = common.all_starts(world, 0.9)
    assert every.q_star_fraction == 1.0 and every.reach(every.q_star) == max(dist[s] for s in starts)
    shaped = make_world("maze25")                      # the thesis's shaping is not potential-based
    _, q_shaped, _ = value_iteration(shaped.mdp(), 0.9)
    assert 0.9 < greedy_optimal_fraction(shaped.mdp(), q_shaped, starts, shaped.is_goal, dist) < 1.0


def test_thesis_cap_shrinks_the_limit():
    world = make_world("grid3")
    cap = ThesisCap("shortest")

    def rec(steps, ok):
        return EpisodeRecord(1, steps, 0.0, ok, 0, 0.0, 0.0)

    cap.update(world, rec(40, False))
    assert world.max_steps == 1000
    cap.update(world, rec(40, True))
    cap.update(world, rec(60, True))
    assert world.max_steps == 40
    avg = ThesisCap("average")
    avg.update(world, rec(10, True))
    avg.update(world, rec(15, True))
    assert world.max_steps == 13                               # ceil((10 + 15) / 2)


def test_thesis_epsilon_floor_episode():
    assert thesis.floor_episode(thesis.thesis_epsilon()) == 42     # 0.7·0.9^41 = 0.0093 ≤ 0.01 < 0.7·0.9^40


def test_train_run_stops_a_diverging_table():
    world = make_world("grid3", seed=0)
    agent = tabular_agent(world, "q_learning", seed=0, alpha=1.9, gamma=0.95, check=False)
    agent.Q[:] = 1e308
    run = train_run(world, agent, 5)
    assert run.diverged_at == 1 and len(run.records) <= 1


def test_report_formatting():
    assert fmt(None) == "—" and fmt(True) == "yes" and fmt(3) == "3" and fmt(float("nan")) == "diverged"
    assert fmt(0.5) == "0.5" and fmt(12.3456) == "12.346"
    assert mean_std([1.0, 3.0]) == "2 ± 1"
    assert mean_std([1.0, None]) == "1 (1/2 none)"
    np.testing.assert_allclose(smooth(np.array([1.0, 3.0, 5.0]), 2), [1.0, 2.0, 4.0])
