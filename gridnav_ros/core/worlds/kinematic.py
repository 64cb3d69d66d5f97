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

"""The kinematic grid world: the skid-steer robot of seed 003 on a grid map.

State = (cell, heading bin), flattened as ``cell_index * heading_bins + bin``.
Actions are the thesis's four wheel-speed commands
(:class:`~gridnav_ros.core.robots.ssmr.SSMRAction`: forward, backward, spin left,
spin right), each held for one control period chosen by
:func:`~gridnav_ros.core.robots.ssmr.default_control` so that forward/backward move
exactly one cell along the heading and a spin turns exactly one bin.  After
each action the pose is snapped to the cell and bin centres, so the discrete
state is a deterministic function of the last state and action (the
continuous pose, lateral slip included, is what the ROS ``sim_node``
integrates; see :mod:`gridnav_ros.core.robots.ssmr`).

Moving into an obstacle or off the map is blocked: the robot keeps its cell
and heading and the step counts as a collision; so is a diagonal move past an
obstacle's corner (:meth:`KinematicGridWorld.target`).  Rewards, goal, holes and
cliffs work as in :class:`~gridnav_ros.core.worlds.gridworld.GridWorld`, by cell.
"""

from __future__ import annotations

from .gridworld import GridWorld
from .grid import WALL, Cell, GridMap
from ..base.errors import ConfigError
from ..robots.ssmr import DriveArea, KinematicModel, SSMRAction, SSMRParams

#: The most headings a skid-steer robot's state tells apart.
MAX_HEADING_BINS = 360


class KinematicGridWorld(GridWorld):
    """A :class:`GridWorld` whose robot is a skid-steer vehicle with a heading."""

    def __init__(self, grid: GridMap, reward="thesis", *, heading_bins: int = 8,
                 start_heading: int = 0, area_m: float = 4.0,
                 params: SSMRParams | None = None, **kwargs) -> None:
        if not 2 <= int(heading_bins) <= MAX_HEADING_BINS:
            raise ConfigError(f"heading_bins={heading_bins!r} must lie in 2..{MAX_HEADING_BINS} (1 degree apart)")
        self.heading_bins = int(heading_bins)
        self.start_heading = int(start_heading) % self.heading_bins
        self.area = DriveArea(area_m * grid.cols / max(grid.shape), area_m * grid.rows / max(grid.shape),
                              grid.rows, grid.cols, self.heading_bins)
        self.kinematics = KinematicModel(self.area, params or SSMRParams())
        kwargs["actions"] = ("up", "down", "left", "right")   # placeholders: 4 commands
        super().__init__(grid, reward, **kwargs)
        self.action_names = tuple(a.name.lower() for a in SSMRAction)

    @property
    def n_states(self) -> int:
        return self.grid.rows * self.grid.cols * self.heading_bins

    def state_of(self, cell: Cell, heading: int | None = None) -> int:
        h = self.start_heading if heading is None else int(heading)
        return self.grid.index(cell) * self.heading_bins + h

    def cell_of(self, state: int) -> Cell:
        return self.grid.cell(int(state) // self.heading_bins)

    def heading_of(self, state: int) -> int:
        return int(state) % self.heading_bins

    def start_states(self) -> list[int]:
        return [self.state_of(c, h) for c in self.grid.free_cells() for h in range(self.heading_bins)]

    def free(self, r: int, c: int) -> bool:
        """Whether cell ``(r, c)`` is on the map and not an obstacle."""
        return self.area.contains(r, c) and self.grid.cells[r, c] != WALL

    def target(self, s: int, a: int) -> int | None:
        """The state action ``a`` leads to from ``s``, or None if it is blocked.

        A move is blocked when its target cell is off the map or an obstacle,
        and a diagonal move (heading 45°, 135°, ...) also when either cell it
        cuts past is: a robot cannot squeeze between two obstacles that touch
        at a corner, nor graze one.  The simulator (:meth:`step`, via the
        outcome table) and the agent's model (``nodes.robots``) both ask here.
        """
        r, c = self.cell_of(s)
        r2, c2, h2 = self.kinematics.step_discrete(r, c, self.heading_of(s), SSMRAction(a))
        if not self.free(r2, c2):
            return None
        if r2 != r and c2 != c and not (self.free(r, c2) and self.free(r2, c)):
            return None
        return self.state_of((r2, c2), h2)

    def _successors(self, s: int, a: int) -> list[tuple[float, int, bool]]:
        s2 = self.target(s, a)
        return [(1.0, s, True)] if s2 is None else [(1.0, s2, False)]
