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

"""Discrete grid worlds with a Gymnasium-style interface.

:class:`GridWorld` turns a :class:`~gridnav_ros.core.worlds.grid.GridMap` into an
episodic MDP: integer states (flat cell index), integer actions (moves),
``reset(seed=...) -> (state, info)`` and
``step(action) -> (state, reward, terminated, truncated, info)``.

Dynamics, in the order they apply to one step:

1. *Slip* (``slip``): the intended move happens with probability 1 − slip,
   each perpendicular move with slip/2 (FrozenLake: slip = 2/3, so 1/3 each).
2. *Edges*: ``bounded`` -- a move off the map or into an obstacle leaves the
   robot in place (a collision); ``wrap`` -- moves off one edge enter on the
   opposite edge (seed 000's "pacman" grid; obstacles still block).
3. *Wind* (``wind``, a scalar or per-cell array): after moving to a cell that
   is not terminal, the robot is pushed one more cell to the right (east)
   with that cell's probability, if the cell to its right is free.
4. *Cells*: entering the goal ends the episode (success); a hole ends it
   (failure); a cliff costs ``cliff_penalty`` and sends the robot back to
   the start.

Every step's outcomes are enumerated once, at construction: the same table
drives :meth:`GridWorld.step` (sampled with the world's seeded generator) and
:meth:`GridWorld.mdp` (the exact model that value iteration solves), so the
simulator and the optimum it is scored against can never disagree.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..base.errors import ConfigError
from .grid import CLIFF, HOLE, WALL, Cell, GridMap, MOVES, bfs_distances
from .mdp import TabularMDP, optimal_steps
from .rewards import Event, Reward, make_reward

EDGE_MODES = ("bounded", "wrap")


@dataclass(frozen=True)
class Outcome:
    prob: float
    state: int
    reward: float
    terminated: bool
    event: Event


class GridWorld:
    """A seeded, episodic grid world.  See the module docstring for the dynamics."""

    metadata = {"render_modes": ["ansi"]}

    def __init__(self, grid: GridMap, reward: str | Reward = "thesis", *,
                 edges: str = "bounded", slip: float = 0.0,
                 wind: float | np.ndarray | None = None,
                 actions: Sequence[str] = ("up", "down", "left", "right"),
                 random_start: bool = False, cliff_penalty: float = -100.0,
                 max_steps: int | None = 500, seed: int | None = None,
                 name: str | None = None) -> None:
        if edges not in EDGE_MODES:
            raise ConfigError(f"unknown edge mode {edges!r} (choose from {', '.join(EDGE_MODES)})")
        if not 0.0 <= slip <= 1.0:
            raise ConfigError(f"slip={slip!r} is outside [0, 1]")
        for a in actions:
            if a not in MOVES:
                raise ConfigError(f"unknown action {a!r} (choose from {', '.join(MOVES)})")
        if max_steps is not None and int(max_steps) < 1:
            raise ConfigError(f"max_steps={max_steps!r} must be at least 1")
        self.grid = grid
        self.name = name or grid.name
        self.reward_fn = make_reward(reward)
        self.edges = edges
        self.slip = float(slip)
        self.wind = self._wind_array(wind)
        self.action_names = tuple(actions)
        self.moves = tuple(MOVES[a] for a in actions)
        self.random_start = bool(random_start)
        self.cliff_penalty = float(cliff_penalty)
        self.max_steps = None if max_steps is None else int(max_steps)
        self.np_random = np.random.default_rng(seed)
        if bfs_distances(grid, grid.goal, self.wrap, self.moves)[grid.start] < 0:
            raise ConfigError(f"goal {grid.goal} is unreachable from the start {grid.start} "
                              f"in map {grid.name!r}")
        self._goal_dist = self._euclid_to_goal()
        self._kinds = grid.cells.tolist()       # each cell's kind and distance, as Python numbers (indexed
        self._dists = self._goal_dist.tolist()  # faster than numpy; the same values)
        self._outcomes = [[self._enumerate(s, a) for a in range(self.n_actions)]
                          for s in range(self.n_states)]
        self._fast = [[self._pack(o) for o in row] for row in self._outcomes]
        self._mdp: TabularMDP | None = None
        self.state = self.start_state
        self.steps = 0

    # ----------------------------------------------------------------- layout
    @property
    def n_states(self) -> int:
        return self.grid.rows * self.grid.cols

    @property
    def n_actions(self) -> int:
        return len(self.moves)

    @property
    def start_state(self) -> int:
        return self.state_of(self.grid.start)

    @property
    def wrap(self) -> bool:
        return self.edges == "wrap"

    @property
    def stochastic(self) -> bool:
        return any(len(o) > 1 for row in self._outcomes for o in row)

    def state_of(self, cell: Cell) -> int:
        return self.grid.index(cell)

    def cell_of(self, state: int) -> Cell:
        return self.grid.cell(state)

    def is_goal(self, state: int) -> bool:
        return self.cell_of(state) == self.grid.goal

    def start_states(self) -> list[int]:
        """States an episode may start in (all free cells when ``random_start``)."""
        return [self.state_of(c) for c in self.grid.free_cells()]

    def optimal_steps(self, start: int | None = None) -> int | None:
        """The fewest steps from ``start`` (default: the start state) to the goal, or None.

        Computed on the exact model (:meth:`mdp`), so noise counts: breadth-first
        search over every transition of positive probability.  In a
        deterministic world this is the shortest path on the map; where wind or
        slip can help (``windy5``) it is the fewest steps any run can take.
        This is the one definition of ``optimal_steps`` (see
        :mod:`gridnav_ros.core.records.metrics`).
        """
        return optimal_steps(self, start)

    # --------------------------------------------------------------- dynamics
    def _wind_array(self, wind) -> np.ndarray | None:
        if wind is None:
            return None
        w = np.broadcast_to(np.asarray(wind, dtype=np.float64), self.grid.shape).copy()
        if np.any((w < 0) | (w > 1)):
            raise ConfigError("wind probabilities must lie in [0, 1]")
        return w if np.any(w > 0) else None

    def _euclid_to_goal(self) -> np.ndarray:
        rr, cc = np.indices(self.grid.shape)
        gr, gc = self.grid.goal
        return np.hypot(rr - gr, cc - gc)

    def _try_move(self, cell: Cell, move: tuple[int, int]) -> tuple[Cell, bool]:
        """Apply one move with the edge rule; returns (new cell, collided)."""
        r, c = cell[0] + move[0], cell[1] + move[1]
        rows, cols = self.grid.shape
        if self.wrap:
            r, c = r % rows, c % cols
        elif not (0 <= r < rows and 0 <= c < cols):
            return cell, True
        if self._kinds[r][c] == WALL:
            return cell, True
        return (r, c), False

    def _directions(self, a: int) -> list[tuple[float, tuple[int, int]]]:
        move = self.moves[a]
        if self.slip == 0.0:
            return [(1.0, move)]
        perp = [(move[1], move[0]), (-move[1], -move[0])]
        return [(1.0 - self.slip, move)] + [(self.slip / 2.0, p) for p in perp]

    def _cell_successors(self, cell: Cell, a: int) -> list[tuple[float, Cell, bool]]:
        """(probability, cell, collided) after slip, edges and wind."""
        out = []
        for p, move in self._directions(a):
            if p == 0.0:
                continue
            nxt, hit = self._try_move(cell, move)
            w = 0.0 if self.wind is None else float(self.wind[nxt])
            if w > 0.0 and self._kinds[nxt[0]][nxt[1]] == 0 and nxt != self.grid.goal:
                pushed, _ = self._try_move(nxt, (0, 1))
                out.append((p * w, pushed, hit))
                p *= 1.0 - w
            out.append((p, nxt, hit))
        return out

    def _successors(self, s: int, a: int) -> list[tuple[float, int, bool]]:
        """(probability, raw next state, collided) -- overridden by the kinematic world."""
        return [(p, self.state_of(c), hit) for p, c, hit in self._cell_successors(self.cell_of(s), a)]

    def _enumerate(self, s: int, a: int) -> list[Outcome]:
        cell, goal, kinds = self.cell_of(s), self.grid.goal, self._kinds
        if cell == goal or kinds[cell[0]][cell[1]] == HOLE:
            return [Outcome(1.0, s, 0.0, True, Event.GOAL if cell == goal else Event.HOLE)]
        merged: dict[tuple[int, Event], float] = {}
        for p, s2, hit in self._successors(s, a):
            c2 = self.cell_of(s2)
            kind = kinds[c2[0]][c2[1]]
            if c2 == goal:
                event = Event.GOAL
            elif kind == HOLE:
                event = Event.HOLE
            elif kind == CLIFF:
                event, s2 = Event.CLIFF, self.start_state
            else:
                event = Event.COLLISION if hit else Event.MOVE
            merged[(s2, event)] = merged.get((s2, event), 0.0) + p
        out = []
        for (s2, event), p in merged.items():
            if event == Event.CLIFF:
                r = self.cliff_penalty
            else:
                row, col = self.cell_of(s2)
                r = self.reward_fn(event, self._dists[cell[0]][cell[1]], self._dists[row][col])
            out.append(Outcome(p, s2, float(r), event in (Event.GOAL, Event.HOLE), event))
        return out

    @staticmethod
    def _pack(outcomes: list[Outcome]):
        if len(outcomes) == 1:
            o = outcomes[0]
            return None, [(o.state, o.reward, o.terminated, o.event)]
        cum = np.cumsum([o.prob for o in outcomes])
        cum[-1] = 1.0
        return cum, [(o.state, o.reward, o.terminated, o.event) for o in outcomes]

    def outcomes(self, s: int, a: int) -> list[Outcome]:
        """Every possible result of action ``a`` in state ``s``, with its probability."""
        return list(self._outcomes[s][a])

    def mdp(self) -> TabularMDP:
        """The exact tabular model (checked: every T[s, :, a] sums to 1; built once)."""
        if self._mdp is None:
            self._mdp = TabularMDP.from_outcomes(
                [[[(o.prob, o.state, o.reward, o.terminated) for o in outs] for outs in row]
                 for row in self._outcomes])
        return self._mdp

    # ------------------------------------------------------------ gym-ish API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        options = options or {}
        if "state" in options:
            self.state = int(options["state"])
        elif options.get("random_start", self.random_start):
            starts = self.start_states()
            self.state = starts[int(self.np_random.integers(len(starts)))]
        else:
            self.state = self.start_state
        self.steps = 0
        return self.state, {"cell": self.cell_of(self.state)}

    def step(self, action: int):
        cum, outs = self._fast[self.state][action]
        if cum is None:
            s2, r, term, event = outs[0]
        else:
            s2, r, term, event = outs[int(np.searchsorted(cum, self.np_random.random(), side="right"))]
        self.state = s2
        self.steps += 1
        truncated = (not term) and self.max_steps is not None and self.steps >= self.max_steps
        return s2, r, term, truncated, {"event": event, "cell": self.cell_of(s2)}

    def render(self) -> str:
        rows = [list(line) for line in self.grid.to_strings()]
        r, c = self.cell_of(self.state)
        rows[r][c] = "@"
        return "\n".join("".join(line) for line in rows)
