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

"""What seed 003's studies share: the thesis's parameters, its step-limit protocols, the maze and the measures.

Parameters are the thesis's table 3.1 (tabular agents): α = 0.8, γ = 0.9,
ε from 0.7 by ×0.9 per episode down to 0.01, n = 100 planning steps,
episodes of at most 500 steps, 1000 episodes; table 3.3 for the robot
(ε decay 0.99, floor 0.001 %, 4000 episodes; table 4.8's text: 2500; the
robot's random start: at most 800 steps, the step limit of every robot run here).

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
path.  Our reward is the thesis's stated shaping (−0.1 × distance to the goal
per step, −10 for a collision, +10 at the goal).  The thesis's returns are
not on that scale: each equals 1 − 0.01·(actions − 1) (21 actions → 0.80,
13 → 0.88, 23 → 0.78, 24 → 0.77, 16 → 0.85, 6 → 0.95), gym-pathfinding's +1
at the goal and −0.01 per step (reward ``goal_step``).  Each table gives the
learned path's return on that reward (:func:`path_return`) beside the shaped
maximum, and the exact optimum's.

Convergence.  *conv.* is the first episode from which the greedy policy is
optimal (shortest path) after every episode; *thesis conv.* is the thesis's
own measure (its appendix code): the first episode whose length equals the
shortest successful episode of the run.  A run can settle on a longer path
for good: ε is down to 0.01 by episode ~40, and near the goal Q* is
positive, above Q₀ = 0, so an action never tried there never looks
attractive (e.g. table 4.3's Dyna-Q seed 3 keeps a 32-step path; the textbook
planning order, ``planning: sequential``, finds the optimum there).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any, Callable

from ...core.agents.tabular import EpsilonSchedule, thesis_epsilon
from ...core.records.metrics import PolicyScorer
from ...core.records.report import mean_or_none
from ...core.worlds.rewards import make_reward
from ...core.worlds.grid import generate_maze
from ...core.worlds.gridworld import GridWorld
from ...core.worlds.kinematic import KinematicGridWorld
from ...core.worlds.registry import BUILTIN_WORLDS, MAZE25_DENSITY, MAZE25_SEED, make_world
from ..common import Run, ThesisCap, convergence_episodes, tabular_agent, train_run

ALPHA, GAMMA, N_PLANNING, MAX_STEPS = 0.8, 0.9, 100, 500
PROTOCOLS = {"fixed": "fixed 500-step limit", "thesis": "thesis's shrinking limit"}
CAPS = {"fixed": None, "thesis": "shortest"}
ROBOT_CAPS = {"fixed": None, "thesis": "average"}
#: Table 3.3's ε for the robot: from 0.7 by ×0.99 per episode down to 0.001 %.
ROBOT_SCHEDULE = EpsilonSchedule("exponential", 0.7, 1e-5, 0.99)


@dataclass(frozen=True)
class ThesisFigures:
    """One column of the thesis's results tables, as the thesis gives it."""

    max_return: float
    conv: int                            # convergence speed, episodes
    success: float
    actions: int                         # actions of the optimal (learned) policy
    time_min: float | None = None        # training time
    episodes: int | None = None          # episodes trained


#: The reward of the thesis's returns: gym-pathfinding's +1 at the goal, −0.01 per other step.
PATH_REWARD = make_reward("goal_step")


def path_return(actions: int | None) -> float | None:
    """The return of a path of ``actions`` moves to the goal on :data:`PATH_REWARD` (None: no path):
    ``1 − 0.01·(actions − 1)``, the thesis's returns column (a greedy path that reaches the goal in a
    deterministic maze never bumps a wall).
    """
    return None if actions is None else round(PATH_REWARD.goal + PATH_REWARD.step * (actions - 1), 6)


def percent(x: float) -> str:
    """A rate as the thesis prints it (``0.862`` -> ``86.2 %``)."""
    return f"{100 * x:.3g} %"


def maze(seed: int | None, *, maze_seed: int = MAZE25_SEED, random_start: bool = False,
         max_steps: int | None = None, robot: bool = False) -> GridWorld:
    """maze25, or another seeded 25x25 maze of the same density, with the thesis's reward; ``robot``: driven
    by the skid-steer robot (``ssmr_maze25``'s world, state = cell × heading, its step limit).
    """
    name = "ssmr_maze25" if robot else "maze25"
    max_steps = max_steps or (BUILTIN_WORLDS[name].options["max_steps"] if robot else MAX_STEPS)
    if maze_seed == MAZE25_SEED:
        return make_world(name, seed=seed, random_start=random_start, max_steps=max_steps)
    grid = generate_maze(25, MAZE25_DENSITY, maze_seed, name=f"maze25-s{maze_seed}")
    return (KinematicGridWorld if robot else GridWorld)(grid, "thesis", random_start=random_start,
                                                        max_steps=max_steps, seed=seed,
                                                        name=("ssmr_" if robot else "") + grid.name)


def thesis_agent(world, seed: int, algo: str = "dyna_q", n: int = N_PLANNING,
                 epsilon: EpsilonSchedule | None = None):
    """The thesis's tabular agent (table 3.1): ``algo`` with ``n`` planning steps, ε ``epsilon`` or table 3.1's."""
    return tabular_agent(world, algo, seed=seed, alpha=ALPHA, gamma=GAMMA, n_planning=n,
                         epsilon=epsilon or thesis_epsilon())


def floor_episode(schedule: EpsilonSchedule) -> int:
    """The first (1-based) episode at which ``schedule`` has reached its floor."""
    return next(k + 1 for k in itertools.count() if schedule(k) <= schedule.end)


def train_seeds(seeds, make_world: Callable[[int], Any], make_agent, episodes: int,
                cap_kind: str | None, scorer: PolicyScorer | None) -> list[Run]:
    """One run per seed, each with its own :class:`ThesisCap` of ``cap_kind`` (None: the fixed limit)."""
    runs = []
    for seed in seeds:
        world = make_world(seed)
        runs.append(train_run(world, make_agent(world, seed), episodes, scorer=scorer,
                              cap=ThesisCap(cap_kind) if cap_kind else None))
    return runs


@dataclass(frozen=True)
class AgentFigures:
    """Table 4.3's measures of one agent, means over its runs."""

    max_return: float | None
    conv: float | None                   # mean over the runs that converged
    thesis_conv: float | None
    success: float | None
    greedy_steps: float | None           # learned greedy path (runs that have one)
    optimal_runs: int                    # runs whose greedy path is a shortest one
    runs: int
    time_s: float | None
    path_return: float | None = None     # the learned path's return on PATH_REWARD (runs that have one)


@dataclass
class Measures:
    """Table 4.3's measures of a set of runs, one value per run."""

    max_return: list[float]
    conv: list[int | None]
    thesis_conv: list[int | None]
    success: list[float]
    greedy_steps: list[int | None]
    time: list[float]

    @classmethod
    def of(cls, runs: list[Run], scorer: PolicyScorer) -> "Measures":
        summaries = [r.summary(scorer) for r in runs]
        return cls([s["max_return"] for s in summaries], convergence_episodes(runs),
                   [s["thesis_convergence_episode"] for s in summaries], [s["success_rate"] for s in summaries],
                   [s["greedy_steps"] for s in summaries], [s["wall_time_s"] for s in summaries])

    def figures(self, optimal_steps: int | None) -> AgentFigures:
        return AgentFigures(mean_or_none(self.max_return), mean_or_none(self.conv), mean_or_none(self.thesis_conv),
                            mean_or_none(self.success), mean_or_none(self.greedy_steps),
                            sum(g is not None and g == optimal_steps for g in self.greedy_steps),
                            len(self.success), mean_or_none(self.time),
                            mean_or_none([path_return(g) for g in self.greedy_steps]))

    def rows(self, optimal_steps: int | None) -> list[list]:
        return [["maximum cumulative reward (the stated shaping)", self.max_return],
                [f"return of the learned path, +1 at the goal −0.01 a step (optimal: "
                 f"{path_return(optimal_steps)})", [path_return(g) for g in self.greedy_steps]],
                ["convergence (conv.), episodes", self.conv],
                ["convergence (thesis conv.), episodes", self.thesis_conv],
                ["success rate", self.success],
                [f"actions of the learned policy (optimal: {optimal_steps})", self.greedy_steps],
                ["training time, s", self.time]]


def measure_table(results: dict[str, Measures], optimal_steps: int | None) -> tuple[list, list]:
    """One table, a column per agent: its :meth:`Measures.rows`."""
    headers = ["measure"] + list(results)
    rows = None
    for m in results.values():
        col = m.rows(optimal_steps)
        rows = [[r[0]] for r in col] if rows is None else rows
        for row, c in zip(rows, col):
            row.append(c[1])
    return headers, rows
