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

"""Occupancy values, and coarse agent cells over a fine (SLAM) map.

Occupancy values follow nav_msgs/OccupancyGrid: ``-1`` unknown, ``0..100``
the probability of occupancy; ``>= OCCUPIED_THRESHOLD`` is an obstacle.
Arrays here are TOP row first (as the core's grids are printed); an
OccupancyGrid message is bottom row first.

A SLAM map is typically 0.05 m per cell and hundreds of cells wide: learning
over every map cell is the wrong scale for a grid policy.  :func:`coarsen`
builds the agent's grid of ``cell_size`` metres from such a map, the way a
costmap inflates obstacles:

* a fine cell is *blocked* if it is occupied, or unknown and
  ``unknown_blocked`` (the default: the robot does not drive where the map
  has never seen);
* a coarse cell is blocked if any fine cell inside it lies within
  ``robot_radius`` (centre to centre) of a blocked fine cell -- the robot's
  centre, anywhere in the cell, keeps its radius clear of obstacles;
* the coarse grid keeps the map's origin (its lower-left corner); where the
  map's size is not a whole number of coarse cells, the last row and column
  reach past the map's edge and are blocked (nothing is known there).

``cell_size`` must be a whole multiple of the map's resolution, so every fine
cell lies in exactly one coarse cell.
"""

from __future__ import annotations

import math

import numpy as np

from ..base.errors import ConfigError, MissingEndpoint
from .grid import CLIFF, FREE, HOLE, WALL, GridMap, blocked_cells, grid_values


def coarse_factor(resolution: float, cell_size: float) -> int:
    """How many map cells one agent cell spans per side (ConfigError when not a whole number)."""
    if not (math.isfinite(cell_size) and cell_size > 0.0):
        raise ConfigError(f"cell_size={cell_size!r} must be a positive number of metres")
    ratio = cell_size / resolution
    k = round(ratio)
    if k < 1 or abs(ratio - k) > 1e-4 * ratio:
        lower, upper = max(1, math.floor(ratio)), max(1, math.ceil(ratio))
        raise ConfigError(f"cell_size={cell_size:g} m is not a whole multiple of the map's resolution "
                          f"{resolution:g} m (try {lower * resolution:g} or {upper * resolution:g})")
    return k


def inflate(blocked: np.ndarray, radius_cells: float) -> np.ndarray:
    """``blocked`` grown by a disc of ``radius_cells`` (centre-to-centre distance, in cells)."""
    if radius_cells <= 0.0:
        return blocked
    r = int(math.floor(radius_cells + 1e-9))
    out = blocked.copy()
    rows, cols = blocked.shape
    padded = np.zeros((rows + 2 * r, cols + 2 * r), dtype=bool)
    padded[r:r + rows, r:r + cols] = blocked
    for di in range(-r, r + 1):
        for dj in range(-r, r + 1):
            if (di or dj) and di * di + dj * dj <= radius_cells * radius_cells + 1e-9:
                out |= padded[r + di:r + di + rows, r + dj:r + dj + cols]
    return out


def coarsen(values: np.ndarray, resolution: float, cell_size: float, robot_radius: float = 0.0,
            unknown_blocked: bool = True) -> np.ndarray:
    """The agent's cells (WALL/FREE, top row first) of cell_size metres over fine occupancy ``values``.

    See the module docstring for the rule; ``values`` is top row first.
    """
    if not (math.isfinite(robot_radius) and robot_radius >= 0.0):
        raise ConfigError(f"robot_radius={robot_radius!r} must be a non-negative number of metres")
    k = coarse_factor(resolution, cell_size)
    blocked = inflate(blocked_cells(values, unknown_blocked), robot_radius / resolution)
    rows, cols = blocked.shape
    rows_c, cols_c = -(-rows // k), -(-cols // k)
    bottom_first = np.ones((rows_c * k, cols_c * k), dtype=bool)     # past the map's edge: blocked
    bottom_first[:rows, :cols] = blocked[::-1]
    coarse = bottom_first.reshape(rows_c, k, cols_c, k).any(axis=(1, 3))[::-1]
    return np.where(coarse, WALL, FREE).astype(np.uint8)


def coarse_cell(cell: tuple[int, int], fine_rows: int, k: int) -> tuple[int, int]:
    """The coarse cell (top row first) holding fine ``cell`` of a map ``fine_rows`` tall."""
    rows_c = -(-fine_rows // k)
    row_from_bottom = (fine_rows - 1 - int(cell[0])) // k
    return rows_c - 1 - row_from_bottom, int(cell[1]) // k


def coarse_grid(values: np.ndarray, resolution: float, origin: tuple[float, float], cell_size: float,
                robot_radius: float = 0.0, unknown_blocked: bool = True, *, fine_start=None, fine_goal=None,
                start=None, goal=None, name: str = "map") -> GridMap:
    """The coarse agent grid of fine occupancy ``values`` (top row first) at ``cell_size`` metres.

    Its start and goal: ``start``/``goal`` (cells of the coarse grid), else the
    coarse cells holding ``fine_start``/``fine_goal`` (cells of the fine map).
    Either one blocked in the coarse grid is a ConfigError naming it.
    """
    k = coarse_factor(resolution, cell_size)
    cells = coarsen(values, resolution, cell_size, robot_radius, unknown_blocked)
    rows = np.asarray(values).shape[0]
    ends = {}
    for what, coarse, fine in (("start", start, fine_start), ("goal", goal, fine_goal)):
        if coarse is not None:
            ends[what] = tuple(int(v) for v in coarse)
        elif fine is not None:
            ends[what] = coarse_cell(fine, rows, k)
        else:
            raise MissingEndpoint(f"map {name!r} has no {what}: give one (a cell of the {cells.shape[0]}x"
                                  f"{cells.shape[1]} agent grid at cell_size {cell_size:g} m)")
        cell = ends[what]
        if not (0 <= cell[0] < cells.shape[0] and 0 <= cell[1] < cells.shape[1]):
            raise ConfigError(f"the {what} {cell} is outside the {cells.shape[0]}x{cells.shape[1]} agent grid")
        if cells[cell] == WALL:
            source = f"{cell}" if coarse is not None else f"{tuple(fine)} (agent cell {cell})"
            raise ConfigError(f"the {what} {source} is blocked in the agent grid at cell_size "
                              f"{cell_size:g} m, robot_radius {robot_radius:g} m")
    if ends["start"] == ends["goal"]:
        raise ConfigError(f"start and goal fall in the same agent cell {ends['start']} at cell_size {cell_size:g} m")
    return GridMap(cells, ends["start"], ends["goal"], resolution=float(k * resolution),
                   origin=(float(origin[0]), float(origin[1])), name=name)


def coarse_world_grid(grid: GridMap, cell_size: float, robot_radius: float = 0.0,
                      unknown_blocked: bool = True, start=None, goal=None) -> GridMap:
    """:func:`coarse_grid` of a world's grid (no unknown cells; holes and cliffs refused)."""
    if np.isin(grid.cells, (HOLE, CLIFF)).any():
        raise ConfigError(f"cell_size applies to occupancy maps; {grid.name!r} has holes or cliffs")
    return coarse_grid(grid_values(grid), grid.resolution, grid.origin, cell_size, robot_radius,
                       unknown_blocked, fine_start=grid.start, fine_goal=grid.goal, start=start, goal=goal,
                       name=grid.name)
