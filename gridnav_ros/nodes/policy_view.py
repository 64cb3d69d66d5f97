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

"""What the agent has learned, as geometry in the map frame (pure: no rclpy).

:class:`PolicyViewer` turns an agent's ``(n_states, n_actions)`` table (and a critic's
state values) into a :class:`PolicyView`: one :class:`CellArrow` per free cell, the cells'
values as costmap ``costs`` and the greedy ``path``; :class:`AgentView` keeps the running
episode's poses and publishes the views, throttled to ``viz_period``, through the agent's
port.  What is drawn and why: docs/rviz.md; the messages: :mod:`gridnav_ros.nodes.viz`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.base.optional import OptionalPart
from ..core.worlds.grid import CLIFF, FREE, HOLE, WALL
from .robots import MapFrame, Pose, RobotModel

MOVE, TURN, STAY = "move", "turn", "stay"
UNWATCHED_VIEW_FACTOR = 10  # nothing subscribes to the RViz topics: a view every this many viz_periods


@dataclass(frozen=True)
class CellArrow:
    """The greedy action of one cell: where it points, and the cell's value."""

    row: int
    col: int
    x: float
    y: float
    yaw: float
    kind: str           # MOVE | TURN | STAY
    value: float


@dataclass
class PolicyView:
    """One snapshot of the policy (see the module docstring)."""

    arrows: list[CellArrow]
    costs: np.ndarray           # (rows, cols) int8, top row first: 0 best .. 100 worst, -1 a wall
    value_range: tuple[float, float]    # (v_min, v_max): the values drawn 100 and 0
    path: list[Pose]
    reached: bool

    def scale_line(self) -> str:
        v_min, v_max = self.value_range
        return f"/value_map: 0 = value {v_max:.4g} (the best cell), 100 = value {v_min:.4g} (the worst), -1 = wall"


class PolicyViewer:
    """Views of one world's policies (``world`` and ``model`` as the agent node builds them)."""

    def __init__(self, world, model: RobotModel, frame: MapFrame) -> None:
        self.world, self.model, self.frame = world, model, frame
        grid = world.grid
        n = world.n_states
        cells = [world.cell_of(s) for s in range(n)]
        self.rows = np.array([c[0] for c in cells], dtype=np.intp)
        self.cols = np.array([c[1] for c in cells], dtype=np.intp)
        self.flat = self.rows * frame.cols + self.cols
        self.free = grid.cells[self.rows, self.cols] == FREE
        self.goal = np.array([bool(world.is_goal(s)) for s in range(n)])
        self.walls = grid.cells == WALL
        self.hazards = (grid.cells == HOLE) | (grid.cells == CLIFF)
        self.period = float(model.period)
        self.commands = [model.command(a) for a in range(world.n_actions)]
        self.centres = [frame.centre(int(r), int(c)) for r, c in zip(self.rows, self.cols)]
        self._arrows: tuple | None = None

    def direction(self, state: int, action: int) -> tuple[float, str]:
        """``(yaw, kind)`` of the arrow of ``action`` in ``state``."""
        vx, vy, wz = self.commands[action]
        yaw = self.model.pose(state)[2]
        if vx or vy:
            return math.atan2(math.sin(yaw) * vx + math.cos(yaw) * vy,
                              math.cos(yaw) * vx - math.sin(yaw) * vy), MOVE
        if wz:
            return yaw + wz * self.period, TURN
        return yaw, STAY

    def _directions(self) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`direction` of every (state, action), once (after a change of ``commands``, again)."""
        key = tuple(self.commands)
        if self._arrows is None or self._arrows[0] != key:
            n, m = self.world.n_states, self.world.n_actions
            yaw = np.zeros((n, m))
            kind = np.empty((n, m), dtype=object)
            for s in range(n):
                for a in range(m):
                    yaw[s, a], kind[s, a] = self.direction(s, a)
            self._arrows = (key, yaw, kind)
        return self._arrows[1], self._arrows[2]

    def view(self, Q: np.ndarray, V: np.ndarray | None = None, path_states=(), reached: bool = False) -> PolicyView:
        """The view of ``Q`` (``V``: the critic's state values, else ``max_a Q``), with the greedy
        path ``path_states`` (states, start first).
        """
        Q = np.asarray(Q, dtype=np.float64)
        values = np.asarray(V, dtype=np.float64).reshape(-1) if V is not None else Q.max(axis=1)
        rows, cols = self.frame.rows, self.frame.cols
        states = np.flatnonzero(self.free & ~self.goal & np.isfinite(values))
        # each cell's best state: the first of its states in order of falling value (ties: the lowest)
        order = states[np.argsort(-values[states], kind="stable")]
        _, first = np.unique(self.flat[order], return_index=True)
        best = order[first]
        costs = np.zeros(rows * cols, dtype=np.int8)
        v_min, v_max = (float(values[best].min()), float(values[best].max())) if best.size else (0.0, 0.0)
        if v_max > v_min:
            costs[self.flat[best]] = np.rint(100.0 * (v_max - values[best]) / (v_max - v_min)).astype(np.int8)
        costs = costs.reshape(rows, cols)
        costs[self.walls] = -1
        costs[self.hazards] = 100
        yaw, kind = self._directions()
        greedy = np.argmax(Q[best], axis=1)
        arrows = [CellArrow(int(self.rows[s]), int(self.cols[s]), *self.centres[s], float(y), k, float(values[s]))
                  for s, y, k in zip(best, yaw[best, greedy], kind[best, greedy])]
        path = [self.model.pose(int(s)) for s in path_states]
        return PolicyView(arrows, costs, (v_min, v_max), path, bool(reached))


class AgentView:
    """The policy view and the trajectory of the agent's episodes (see the module docstring); an optional
    part (:class:`~gridnav_ros.core.base.optional.OptionalPart`): one that fails is switched off.
    """

    def __init__(self, params: dict[str, Any], port) -> None:
        self.p, self.port = params, port
        self.part = OptionalPart("the RViz view", lambda text: port.log("warning", text))
        self.viewer = None
        self.trajectory: list[tuple[float, float, float]] = []
        self.view_due = self.trajectory_due = -math.inf

    @property
    def on(self) -> bool:
        return self.p["visualize"] and self.part.off is None

    def begin(self, pose: tuple[float, float, float]) -> None:
        """An episode begins at ``pose`` (x, y, yaw in the map frame)."""
        self.trajectory = [pose]

    def moved(self, pose, resolution: float) -> None:
        """The robot is at ``pose``: a /trajectory point if it moved a twentieth of a cell or 0.1 rad
        (a robot's 50 Hz odometry of a standing robot adds nothing).
        """
        if not self.on:
            return
        last = self.trajectory[-1]
        if math.hypot(pose.x - last[0], pose.y - last[1]) > 0.05 * resolution \
                or abs(math.remainder(pose.yaw - last[2], math.tau)) > 0.1:
            self.trajectory.append((pose.x, pose.y, pose.yaw))

    def tick(self, now: float) -> None:
        """While an episode runs: the trajectory so far, live for a viewer (the episode's end publishes it anyway)."""
        if self.on and now >= self.trajectory_due:
            self.trajectory_due = now + self.p["viz_period"]
            self.part.call(self._live_trajectory)

    def _live_trajectory(self) -> None:
        if self.port.viz_watched()[1]:
            self.port.publish_trajectory(self.trajectory)

    def due(self, now: float, last: bool) -> bool:
        """Whether the episode ending now gets a view (``last``: the run's last episode always does)."""
        return self.on and (now >= self.view_due or last)

    def publish(self, ctrl, Q, start: int, now: float, last: bool) -> None:
        """The view of ``Q`` (greedy path from ``start``) of ``ctrl``'s learner, and the episode's trajectory."""
        self.part.call(self._publish, ctrl, Q, start, now, last)

    def _publish(self, ctrl, Q, start: int, now: float, last: bool) -> None:
        watched, _ = self.port.viz_watched()
        self.view_due = now + self.p["viz_period"] * (1 if watched else UNWATCHED_VIEW_FACTOR)
        self.port.publish_trajectory(self.trajectory)
        if Q is None:
            return              # a continuous policy: no table of actions to draw
        if self.viewer is None or self.viewer.model is not ctrl.model:
            self.viewer = PolicyViewer(ctrl.world, ctrl.model, ctrl.frame)
        values = getattr(ctrl.agent, "values", None)
        V = values() if values is not None else None
        path, reached = ctrl.scorer.greedy_path(Q, start) if ctrl.scorer is not None else ([], False)
        view = self.viewer.view(Q, V, path, reached)
        self.port.publish_view(view, ctrl.frame)
        self.port.log("info", view.scale_line(), 0.0 if last else 60.0)
