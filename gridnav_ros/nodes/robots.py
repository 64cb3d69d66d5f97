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

"""Robot models: how a Twist becomes a grid action, and a grid state a pose (no rclpy).

Frames and units REP-103 / REP-105 (metres, radians, ``x`` east, ``y`` north, yaw counter-clockwise
from ``+x``); the map frame's origin is the lower-left corner, grid row 0 the TOP row, so cell
``(row, col)`` has its centre at ``x = origin_x + (col + 0.5)·res``, ``y = origin_y + (rows − 1 − row +
0.5)·res``.  ``holonomic`` (the thesis's grid moves, yaw 0): the dominant axis of the velocity held one
control period gives one cell; ``ssmr`` (skid-steer, :mod:`gridnav_ros.core.robots.ssmr`): forward,
backward or a spin by ``linear.x`` against ``angular.z``.  The mapping in full: ``docs/ros.md``,
"Twist → action".
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from ..core.worlds.grid import WALL
from ..core.robots.ssmr import SSMRAction, bin_heading, heading_bin, wrap_angle

Pose = tuple[float, float, float]
Velocity = tuple[float, float, float]
"""``(linear.x, linear.y, angular.z)`` in the body frame."""

ZERO: Velocity = (0.0, 0.0, 0.0)


class RobotKind(str, enum.Enum):
    HOLONOMIC = "holonomic"
    SSMR = "ssmr"


class CommandKind(enum.Enum):
    """What one velocity command asks for."""

    MOVE = "move"            # one of the world's actions
    STOP = "stop"            # too slow to be a move: stand still
    INVALID = "invalid"      # NaN or infinite
    UNAVAILABLE = "unavailable"   # a move this world does not offer


@dataclass(frozen=True)
class Command:
    kind: CommandKind
    action: int = -1


STOP = Command(CommandKind.STOP)
INVALID = Command(CommandKind.INVALID)
UNAVAILABLE = Command(CommandKind.UNAVAILABLE)


@dataclass(frozen=True)
class MapFrame:
    """Where the grid lies in the map frame."""

    rows: int
    cols: int
    resolution: float
    origin_x: float = 0.0
    origin_y: float = 0.0

    def centre(self, row: int, col: int) -> tuple[float, float]:
        """Map coordinates of the centre of cell ``(row, col)``."""
        return (self.origin_x + (col + 0.5) * self.resolution,
                self.origin_y + (self.rows - 1 - row + 0.5) * self.resolution)

    def cell(self, x: float, y: float) -> tuple[int, int] | None:
        """The cell containing ``(x, y)``, or None outside the map."""
        fc = math.floor((x - self.origin_x) / self.resolution)
        fr = math.floor((y - self.origin_y) / self.resolution)
        if not (0 <= fc < self.cols and 0 <= fr < self.rows):
            return None
        return self.rows - 1 - fr, fc


def cap_velocity(vx: float, vy: float, wz: float, v_max: float, w_max: float) -> Velocity:
    """``(vx, vy)`` scaled down to at most ``v_max`` m/s, ``wz`` to ``w_max`` rad/s (0: no cap)."""
    speed = math.hypot(vx, vy)
    if speed > v_max > 0.0:
        vx, vy = vx * v_max / speed, vy * v_max / speed
    if abs(wz) > w_max > 0.0:
        wz = math.copysign(w_max, wz)
    return vx, vy, wz


class RobotModel:
    """The link between a world's states/actions and poses/velocities (see the module docstring)."""

    kind: RobotKind

    def __init__(self, world, frame: MapFrame, period: float) -> None:
        self.world = world
        self.frame = frame
        self.period = float(period)
        self.n_actions = world.n_actions
        n = world.n_states
        self._poses = [self._compute_pose(s) for s in range(n)]
        self.v_nominal = frame.resolution / self.period

    # -- poses
    def pose(self, state: int) -> Pose:
        """The pose that discrete ``state`` stands for (precomputed)."""
        return self._poses[state]

    def _compute_pose(self, state: int) -> Pose:
        raise NotImplementedError

    def state_at(self, x: float, y: float, yaw: float) -> int | None:
        """The discrete state of a pose, or None off the map."""
        raise NotImplementedError

    # -- commands
    def command(self, action: int) -> Velocity:
        """The velocity that performs ``action`` in one control period."""
        raise NotImplementedError

    def decode(self, vx: float, vy: float, wz: float) -> Command:
        """The action a velocity command asks for (see the module docstring)."""
        raise NotImplementedError

    def cap(self, vx: float, vy: float, wz: float, v_max: float, w_max: float) -> Velocity:
        return cap_velocity(vx, vy, wz, v_max, w_max)

    def target(self, state: int, action: int) -> int | None:
        """The state ``action`` aims for from ``state`` (no noise), None if a wall blocks it."""
        raise NotImplementedError

    def motion(self, state: int, action: int, next_state: int) -> Velocity:
        """Body velocity of the motion from ``state`` to ``next_state`` (zero if it did not move)."""
        raise NotImplementedError

    def displacement(self, action: int) -> tuple[float, float]:
        """Map-frame displacement ``action`` aims for (holonomic), unwrapped."""
        return 0.0, 0.0


class HolonomicModel(RobotModel):
    """Grid moves with a constant heading (the thesis's grid worlds)."""

    kind = RobotKind.HOLONOMIC

    def __init__(self, world, frame: MapFrame, period: float) -> None:
        super().__init__(world, frame, period)
        self._dir = {name: i for i, name in enumerate(world.action_names)}
        self._commands = [self._velocity_of(move) for move in world.moves]
        self._decoded = {name: Command(CommandKind.MOVE, i) for name, i in self._dir.items()}

    def _velocity_of(self, move: tuple[int, int]) -> Velocity:
        dr, dc = move
        return dc * self.v_nominal, -dr * self.v_nominal, 0.0

    def _compute_pose(self, state: int) -> Pose:
        x, y = self.frame.centre(*self.world.cell_of(state))
        return x, y, 0.0

    def state_at(self, x: float, y: float, yaw: float) -> int | None:
        cell = self.frame.cell(x, y)
        return None if cell is None else self.world.state_of(cell)

    def command(self, action: int) -> Velocity:
        return self._commands[action]

    def decode(self, vx: float, vy: float, wz: float) -> Command:
        if not (math.isfinite(vx) and math.isfinite(vy) and math.isfinite(wz)):
            return INVALID
        scale = self.period / self.frame.resolution
        ux, uy = vx * scale, vy * scale
        if max(abs(ux), abs(uy)) < 0.5:
            return STOP
        if abs(ux) >= abs(uy):
            name = "right" if ux > 0 else "left"
        else:
            name = "up" if uy > 0 else "down"
        return self._decoded.get(name, UNAVAILABLE)

    def target(self, state: int, action: int) -> int | None:
        grid = self.world.grid
        r, c = self.world.cell_of(state)
        dr, dc = self.world.moves[action]
        r2, c2 = r + dr, c + dc
        if self.world.wrap:
            r2, c2 = r2 % grid.rows, c2 % grid.cols
        elif not (0 <= r2 < grid.rows and 0 <= c2 < grid.cols):
            return None
        if grid.cells[r2, c2] == WALL:
            return None
        return self.world.state_of((r2, c2))

    def motion(self, state: int, action: int, next_state: int) -> Velocity:
        if next_state == state:
            return ZERO
        x0, y0, _ = self._poses[state]
        x1, y1, _ = self._poses[next_state]
        if abs(x1 - x0) > 1.5 * self.frame.resolution or abs(y1 - y0) > 1.5 * self.frame.resolution:
            return ZERO             # wrapped around, or sent back to the start: not a velocity
        return (x1 - x0) / self.period, (y1 - y0) / self.period, 0.0

    def displacement(self, action: int) -> tuple[float, float]:
        vx, vy, _ = self._commands[action]
        return vx * self.period, vy * self.period


class SkidSteerModel(RobotModel):
    """The skid-steer robot of :class:`~gridnav_ros.core.worlds.kinematic.KinematicGridWorld`."""

    kind = RobotKind.SSMR

    def __init__(self, world, frame: MapFrame, period: float) -> None:
        self.bins = int(world.heading_bins)
        super().__init__(world, frame, period)
        self.w_nominal = (2.0 * math.pi / self.bins) / self.period
        v, w = self.v_nominal, self.w_nominal
        self._commands = {SSMRAction.FORWARD: (v, 0.0, 0.0), SSMRAction.BACKWARD: (-v, 0.0, 0.0),
                          SSMRAction.SPIN_LEFT: (0.0, 0.0, w), SSMRAction.SPIN_RIGHT: (0.0, 0.0, -w)}
        self._decoded = {a: Command(CommandKind.MOVE, int(a)) for a in SSMRAction}

    def _compute_pose(self, state: int) -> Pose:
        x, y = self.frame.centre(*self.world.cell_of(state))
        return x, y, bin_heading(self.world.heading_of(state), self.bins)

    def state_at(self, x: float, y: float, yaw: float) -> int | None:
        cell = self.frame.cell(x, y)
        if cell is None or not math.isfinite(yaw):
            return None
        return self.world.state_of(cell, heading_bin(yaw, self.bins))

    def command(self, action: int) -> Velocity:
        return self._commands[SSMRAction(action)]

    def decode(self, vx: float, vy: float, wz: float) -> Command:
        if not (math.isfinite(vx) and math.isfinite(vy) and math.isfinite(wz)):
            return INVALID
        u, w = vx / self.v_nominal, wz / self.w_nominal
        if max(abs(u), abs(w)) < 0.5:
            return STOP
        if abs(u) >= abs(w):
            return self._decoded[SSMRAction.FORWARD if u > 0 else SSMRAction.BACKWARD]
        return self._decoded[SSMRAction.SPIN_LEFT if w > 0 else SSMRAction.SPIN_RIGHT]

    def cap(self, vx: float, vy: float, wz: float, v_max: float, w_max: float) -> Velocity:
        return cap_velocity(vx, 0.0, wz, v_max, w_max)

    def target(self, state: int, action: int) -> int | None:
        return self.world.target(state, action)     # the world's rule (corners included)

    def motion(self, state: int, action: int, next_state: int) -> Velocity:
        if next_state == state:
            return ZERO
        x0, y0, t0 = self._poses[state]
        x1, y1, t1 = self._poses[next_state]
        dist = math.hypot(x1 - x0, y1 - y0)
        if dist > 1.5 * math.sqrt(2.0) * self.frame.resolution:
            return ZERO             # sent back to the start: not a velocity
        sign = -1.0 if action == SSMRAction.BACKWARD else 1.0
        return sign * dist / self.period, 0.0, wrap_angle(t1 - t0) / self.period


def make_model(world, frame: MapFrame, period: float) -> RobotModel:
    """The robot model matching ``world`` (kinematic worlds have a heading)."""
    if hasattr(world, "heading_bins"):
        return SkidSteerModel(world, frame, period)
    return HolonomicModel(world, frame, period)
