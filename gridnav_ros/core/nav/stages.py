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

"""The navigation worlds' stages: TB3's four (turtlebot3_machine_learning's stages 1-4) and any map file.

A :class:`Stage` is data: its walls as segments, its static and moving cylinders, the robot's start, the
candidate goals and the rule that draws from them, and TB3's rewards of the stage.  The numbers are those of
ROBOTIS's ROS 1 packages (turtlebot3_simulations ``turtlebot3_square`` / ``turtlebot3_plaza`` and the stage
worlds; turtlebot3_machine_learning ``respawnGoal.py``, ``moving_obstacle.py``, ``combination_obstacle_*.py``),
tabled with their sources and where we differ in docs/nav.md.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..base.errors import ConfigError
from ..worlds.grid import FREE, MAX_CELLS, WALL, GridMap, bfs_distances, cells_from_values, load_map, read_map_server
from .geometry import box_segments, clear_cells, grid_segments


@dataclass(frozen=True)
class Route:
    """A cylinder of ``radius`` looping through ``waypoints`` (closed: back to the first), leg ``i`` taking
    ``durations[i]`` seconds at a constant speed.
    """

    waypoints: tuple[tuple[float, float], ...]
    durations: tuple[float, ...]
    radius: float


@dataclass(frozen=True)
class Stage:
    """One navigation world (see the module docstring); lengths in metres, angles in radians, REP-103."""

    name: str
    segments: np.ndarray                                # (S, 4) wall segments
    bounds: tuple[float, float, float, float]           # xmin, ymin, xmax, ymax: what the walls enclose
    start: tuple[float, float, float]                   # x, y, yaw
    goals: np.ndarray                                   # (G, 2) candidate goals
    goal_rule: str                                      # tb3_grid | tb3_list | free (see VecNav's docstring)
    first_last_goal: tuple[float, float] | int = 0      # tb3_grid: the goal before the first; tb3_list: its index
    boxes: tuple[tuple[float, ...], ...] = ()           # the walls as SDF boxes (cx, cy, length, thickness, yaw)
    blocked: np.ndarray | None = None                   # a map's blocked cells (row 0 on top), for the images
    cylinders: tuple[tuple[float, float, float], ...] = ()                       # static: x, y, radius
    orbits: tuple[tuple[float, float, float, float, float, float], ...] = ()     # cx, cy, R, phase, rate, radius
    routes: tuple[Route, ...] = ()
    loop_s: float = 0.0                                 # the moving cylinders' common period (random_phase)
    goal_reward: float = 200.0                          # TB3's reward terms of the stage
    collision_reward: float = -200.0
    near_distance: float = 0.0                          # a laser range below this costs near_penalty (stage 4)
    near_penalty: float = 0.0

    @property
    def n_circles(self) -> int:
        return len(self.cylinders) + len(self.orbits) + len(self.routes)


# ------------------------------------------------------------------------------------------ TB3's numbers
Q = 1.5708                      # the SDF files' quarter turn, as written there
#: turtlebot3_square (stages 1-3): four 4 x 0.15 m walls, the room inside them 3.7 m across
SQUARE = ((0.0, 1.925, 4.0, 0.15, 0.0), (-1.925, 0.0, 4.0, 0.15, -Q), (0.0, -1.925, 4.0, 0.15, 0.0),
          (1.925, 0.0, 4.0, 0.15, Q))
#: turtlebot3_plaza (stage 4): four 5 x 0.15 m walls and eight 1 x 0.15 m inner walls
PLAZA = ((-2.425, 0.0, 5.0, 0.15, Q), (0.0, 2.425, 5.0, 0.15, 0.0), (2.425, 0.0, 5.0, 0.15, -Q),
         (0.0, -2.425, 5.0, 0.15, 3.14159),
         (-1.937, -1.467, 1.0, 0.15, 0.0), (-0.22, -1.866, 1.0, 0.15, -Q), (1.195, -1.002, 1.0, 0.15, Q),
         (1.288, 1.93, 1.0, 0.15, -Q), (1.91128, 0.4632, 1.0, 0.15, 0.0), (0.204, 0.215, 1.0, 0.15, -Q),
         (-1.064, 1.548, 1.0, 0.15, 0.0), (-1.502, 0.092, 1.0, 0.15, -Q))
#: stages 2 and 3: four cylinders of radius 0.15 m
CYLINDERS = ((-0.6, -0.6, 0.15), (-0.6, 0.6, 0.15), (0.6, -0.6, 0.15), (0.6, 0.6, 0.15))
#: stage 3 (moving_obstacle.py): the four turn about the origin at 0.5 rad/s
ORBIT_RATE = 0.5
#: stage 4 (combination_obstacle_1.py / _2.py): two cylinders of radius 0.12 m step 1/100 of a leg every 0.1 s
PATH_1 = ((2.0, 2.0), (1.5, 0.8), (0.5, 1.5), (-0.3, 1.3), (-1.0, 0.8), (-2.0, 1.5), (-2.2, 0.8), (-1.8, -0.3),
          (-1.5, -1.0), (-0.6, -0.3), (0.5, -1.4), (1.1, -2.0), (2.0, -1.0), (1.2, 0.0), (0.5, 0.5), (2.2, 1.3))
PATH_2 = ((-2.0, -2.0), (-1.3, -2.1), (-0.4, -1.2), (-1.0, -0.6), (-0.2, -0.7), (1.1, -2.0), (2.0, -1.0),
          (1.2, 0.0), (0.5, 2.0), (-2.1, 1.8), (-0.5, 0.2), (-0.9, -2.1))
PATH_2_LEGS = (10.0,) * 8 + (20.0,) * 3 + (10.0,)    # legs 8-10 step half as far a tick: 200 ticks
#: respawnGoal.py: stages 1-3 draw x, y from randrange(-12, 13) / 10 away from these points (0.4 m boxes)
GOAL_GRID = tuple(k / 10.0 for k in range(-12, 13))
GOAL_KEEP_OFF = ((0.6, 0.6), (0.6, -0.6), (-0.6, 0.6), (-0.6, -0.6), (0.0, 0.0))
#: ... stage 4 from these thirteen
STAGE4_GOALS = ((0.6, 0.0), (1.9, -0.5), (0.5, -1.9), (0.2, 1.5), (-0.8, -0.9), (-1.0, 1.0), (-1.9, 1.1),
                (0.5, -1.5), (2.0, 1.5), (0.5, 1.8), (0.0, -1.0), (-0.1, 1.6), (-2.0, -0.8))


def _grid_goals() -> np.ndarray:
    g = np.array([(x, y) for x in GOAL_GRID for y in GOAL_GRID])
    keep = np.ones(len(g), dtype=bool)
    for px, py in GOAL_KEEP_OFF:
        keep &= ~((np.abs(g[:, 0] - px) <= 0.4) & (np.abs(g[:, 1] - py) <= 0.4))
    return g[keep]


def _tb3_stage(n: int) -> Stage:
    boxes = PLAZA if n == 4 else SQUARE
    half = 2.35 if n == 4 else 1.85                     # the walls' inner faces
    common = dict(name=f"nav_stage{n}", segments=box_segments(boxes), bounds=(-half, -half, half, half),
                  boxes=boxes)
    if n == 4:
        return Stage(**common, start=(-0.7, 0.0, 0.0), goals=np.array(STAGE4_GOALS), goal_rule="tb3_list",
                     first_last_goal=0, routes=(Route(PATH_1, (10.0,) * 16, 0.12), Route(PATH_2, PATH_2_LEGS, 0.12)),
                     loop_s=float(np.lcm(160, 150)), goal_reward=1000.0, collision_reward=-500.0,
                     near_distance=0.5, near_penalty=-5.0)
    moving = dict(orbits=tuple((0.0, 0.0, math.hypot(x, y), math.atan2(y, x), ORBIT_RATE, r) for x, y, r in CYLINDERS),
                  loop_s=2.0 * math.pi / ORBIT_RATE) if n == 3 else dict(cylinders=CYLINDERS if n == 2 else ())
    return Stage(**common, start=(0.0, 0.0, 0.0), goals=_grid_goals(), goal_rule="tb3_grid",
                 first_last_goal=(0.6, 0.0), **moving)


STAGES = {f"nav_stage{n}": n for n in (1, 2, 3, 4)}


def make_stage(name: str, robot_radius: float, start: tuple[float, float] | None = None) -> Stage:
    """The stage ``name`` (``nav_stage1`` .. ``nav_stage4``, or a map file); ``start`` (x, y) replaces its start."""
    stage = _tb3_stage(STAGES[name]) if name in STAGES else map_stage(name, robot_radius, start)
    if start is not None and name in STAGES:
        stage = dataclasses.replace(stage, start=(float(start[0]), float(start[1]), stage.start[2]))
    return stage


def map_stage(path: str, robot_radius: float, start: tuple[float, float] | None = None) -> Stage:
    """A stage from a map file (a map_server YAML + PGM, or a text map; ``start``: its start cell's centre
    unless given): walls on its occupied cells, goals on the centres of the cells a disc of ``robot_radius``
    fits on that it can reach from the start.
    """
    p = Path(path)
    if p.suffix in (".yaml", ".yml"):
        if not p.is_file():
            raise ConfigError(f"nav stage {path!r} is neither a TB3 stage ({', '.join(STAGES)}) nor a map file")
        values, meta = read_map_server(p)
        blocked = cells_from_values(values) == WALL
        res, origin, cell = float(meta["resolution"]), tuple(float(v) for v in meta["origin"][:2]), meta.get("start")
    else:
        try:
            grid = load_map(p)
        except ConfigError as exc:
            raise ConfigError(f"nav stage {path!r} is neither a TB3 stage ({', '.join(STAGES)}) nor a map "
                              f"({exc})") from None
        blocked, res, origin, cell = grid.cells == WALL, grid.resolution, grid.origin, grid.start
    rows, cols = blocked.shape
    if rows * cols > MAX_CELLS:
        raise ConfigError(f"nav map {path!r} has {rows * cols:,} cells, more than {MAX_CELLS:,}")
    bounds = (origin[0], origin[1], origin[0] + cols * res, origin[1] + rows * res)
    if start is None:
        if cell is None:
            raise ConfigError(f"nav map {path!r} names no start cell (YAML key start: [row, col]) and no start "
                              "(x, y) was given: its goals are drawn where the robot can reach from it")
        x, y = origin[0] + (cell[1] + 0.5) * res, origin[1] + (rows - cell[0] - 0.5) * res
    else:
        x, y = float(start[0]), float(start[1])
    r, c = rows - 1 - int(math.floor((y - origin[1]) / res)), int(math.floor((x - origin[0]) / res))
    clear = clear_cells(blocked, res, robot_radius)
    if not (0 <= r < rows and 0 <= c < cols and clear[r, c]):
        raise ConfigError(f"nav map {path!r}: the start ({x:g}, {y:g}) is not {robot_radius:g} m clear of its walls "
                          "(robot_radius)")
    cells = np.where(clear, FREE, WALL).astype(np.uint8)
    reach = bfs_distances(GridMap(cells, (r, c), (r, c), name=p.stem), (r, c)) >= 0
    rr, cc = np.nonzero(reach)
    goals = np.stack([origin[0] + (cc + 0.5) * res, origin[1] + (rows - rr - 0.5) * res], axis=1)
    return Stage(name=p.stem, segments=grid_segments(blocked, res, origin), bounds=bounds, start=(x, y, 0.0),
                 goals=goals, goal_rule="free", blocked=blocked, goal_reward=200.0, collision_reward=-200.0)


__all__ = ["STAGES", "Route", "Stage", "make_stage", "map_stage"]
