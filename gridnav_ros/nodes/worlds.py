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

"""The core worlds the nodes run: the simulator's, and the agent's model of what it observes.

No rclpy here.  ``sim_node`` and ``gridnav train`` build the same world from
the same settings (:func:`gridnav_ros.core.training.factory.build_world`), which is why
a lock-step ROS run reproduces a headless one.  ``agent_node`` rebuilds a world from what a robot
offers -- the /map walls and the /goal_pose cell (:func:`model_world`) -- and
reads rewards and episode ends off that world's outcome table
(:class:`OutcomeTable`), so it never needs the simulator's internals.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..core.worlds.coarse import coarse_factor, coarsen
from ..core.worlds.grid import cells_from_values, grid_values
from ..core.training.config import TrainConfig
from ..core.worlds.gridworld import GridWorld
from ..core.base.errors import ConfigError
from ..core.training.factory import build_world
from ..core.worlds.grid import CLIFF, HOLE, WALL, GridMap
from ..core.worlds.kinematic import KinematicGridWorld
from ..core.worlds.rewards import Event
from .robots import MapFrame, RobotKind


def map_frame(grid: GridMap) -> MapFrame:
    """Where ``grid`` lies in the map frame."""
    return MapFrame(grid.rows, grid.cols, float(grid.resolution), float(grid.origin[0]),
                    float(grid.origin[1]))


def occupancy_values(grid: GridMap) -> np.ndarray:
    """The OccupancyGrid data of ``grid``: 100 for walls, 0 otherwise, BOTTOM row first."""
    return grid_values(grid)[::-1].reshape(-1)


def values_from_occupancy(data, rows: int, cols: int) -> np.ndarray:
    """Occupancy values (top row first, int16) of OccupancyGrid data (bottom row first)."""
    values = np.asarray(data, dtype=np.int16)
    if values.size != rows * cols:
        raise ConfigError(f"/map has {values.size} cells, its info says {rows}x{cols}")
    return values.reshape(rows, cols)[::-1].copy()


def agent_map(values: np.ndarray, frame: MapFrame, cell_size: float = 0.0, robot_radius: float = 0.0,
              unknown_blocked: bool = True) -> tuple[np.ndarray, MapFrame]:
    """The agent's cells and their frame over a map's occupancy ``values`` (top row first).

    ``cell_size`` 0 and ``robot_radius`` 0: the map's own cells.  Otherwise the
    coarse cells of :func:`gridnav_ros.core.worlds.coarse.coarsen` -- the same grid
    ``gridnav train --world MAP.yaml --cell-size ... --robot-radius ...`` learns on.
    """
    if not cell_size and not robot_radius:
        return cells_from_values(values, unknown_blocked), frame
    size = cell_size or frame.resolution
    k = coarse_factor(frame.resolution, size)
    walls = coarsen(values, frame.resolution, size, robot_radius, unknown_blocked)
    return walls, MapFrame(walls.shape[0], walls.shape[1], frame.resolution * k, frame.origin_x, frame.origin_y)


def model_world(cfg: TrainConfig, walls: np.ndarray, frame: MapFrame, goal: tuple[int, int],
                start: tuple[int, int], use_world: bool = True) -> tuple[GridWorld, str]:
    """The agent's world model for an observed map and goal, and where it came from.

    The second item says ``world <name>`` or ``/map`` (with the reason the
    named world was not used, if one was named).

    With ``use_world`` and a world named in ``cfg`` whose walls and goal match
    the observation, that world itself (holes, cliffs, noise, reward and step
    limit included: an OccupancyGrid cannot carry them).  Otherwise a world
    built from the map alone: bounded edges, no noise, ``cfg.reward`` (default
    thesis) and ``cfg.max_steps`` (default 500).  The robot model and its heading
    bins are ``cfg``'s (holonomic where it names none).
    """
    robot = RobotKind(cfg.robot or RobotKind.HOLONOMIC.value)
    heading_bins = cfg.heading_bins
    if use_world and cfg.world:
        try:
            ref = build_world(dataclasses.replace(cfg, robot=robot.value))
        except ConfigError as exc:
            ref, why = None, str(exc)
        else:
            why = _mismatch(ref.grid, walls, frame, goal)
        if ref is not None and not why:
            return ref, f"world {cfg.world}"
        source = f"/map (not world {cfg.world}: {why})"
    else:
        source = "/map"
    cells = np.asarray(walls, dtype=np.uint8)
    if cells[goal] == WALL:
        raise ConfigError(f"the goal {goal} is inside an obstacle of /map")
    if cells[start] == WALL:
        raise ConfigError(f"the robot stands in an obstacle of /map at {start}")
    grid = GridMap(cells, start, goal, resolution=frame.resolution,
                   origin=(frame.origin_x, frame.origin_y), name="map")
    reward = cfg.reward or "thesis"
    max_steps = cfg.max_steps or 500
    if robot is RobotKind.SSMR:
        world = KinematicGridWorld(grid, reward, heading_bins=heading_bins,
                                   area_m=frame.resolution * max(grid.shape), max_steps=max_steps)
    else:
        world = GridWorld(grid, reward, max_steps=max_steps)
    return world, source


def _mismatch(grid: GridMap, walls: np.ndarray, frame: MapFrame, goal) -> str:
    if grid.shape != tuple(walls.shape):
        return f"its map is {grid.rows}x{grid.cols}, /map is {walls.shape[0]}x{walls.shape[1]}"
    if not np.array_equal(grid.cells == WALL, np.asarray(walls) == WALL):
        return "its walls differ from /map"
    if tuple(grid.goal) != tuple(goal):
        return f"its goal is {grid.goal}, /goal_pose is {tuple(goal)}"
    if abs(grid.resolution - frame.resolution) > 1e-6 * grid.resolution:   # float32 in the message
        return f"its resolution is {grid.resolution}, /map's is {frame.resolution}"
    return ""


class OutcomeTable:
    """Reward, termination and event of an observed transition, from the world's own outcomes.

    For ``(s, a)`` and the state ``s2`` the robot was seen in afterwards, the
    world's enumerated outcome that leads to ``s2`` (the most probable one if
    several do).  A transition the world cannot produce (a real robot pushed
    aside, a realtime double move) is scored by the cell it ended in: goal,
    hole or cliff, a collision if the state did not change, else a move -- with
    the world's reward function.
    """

    def __init__(self, world: GridWorld) -> None:
        self.world = world
        grid = world.grid
        rr, cc = np.indices(grid.shape)
        self._dist = np.hypot(rr - grid.goal[0], cc - grid.goal[1])
        self._table: list[list[dict[int, tuple[float, bool, Event]]]] = []
        for s in range(world.n_states):
            row = []
            for a in range(world.n_actions):
                best: dict[int, tuple[float, float, bool, Event]] = {}
                for o in world.outcomes(s, a):
                    if o.state not in best or o.prob > best[o.state][0]:
                        best[o.state] = (o.prob, o.reward, o.terminated, o.event)
                row.append({s2: v[1:] for s2, v in best.items()})
            self._table.append(row)

    def lookup(self, s: int, a: int, s2: int) -> tuple[float, bool, Event]:
        """``(reward, terminated, event)`` of having gone from ``s`` to ``s2`` by ``a``."""
        hit = self._table[s][a].get(s2)
        return hit if hit is not None else self.infer(s, s2)

    def infer(self, s: int, s2: int) -> tuple[float, bool, Event]:
        w = self.world
        c, c2 = w.cell_of(s), w.cell_of(s2)
        code = w.grid.cells[c2]
        if c2 == w.grid.goal:
            event = Event.GOAL
        elif code == HOLE:
            event = Event.HOLE
        elif code == CLIFF:
            return w.cliff_penalty, False, Event.CLIFF
        elif s2 == s:
            event = Event.COLLISION
        else:
            event = Event.MOVE
        return float(w.reward_fn(event, self._dist[c], self._dist[c2])), event in (Event.GOAL, Event.HOLE), event
