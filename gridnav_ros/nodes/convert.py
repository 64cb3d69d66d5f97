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

"""Conversions between ROS messages and the core's grids, cells and poses.

Only message packages are imported here (no rclpy node API).  Poses are
``(x, y, yaw)`` in the map frame; a quaternion is ``(x, y, z, w)``.
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid

from ..core.base.errors import ConfigError
from ..core.worlds.grid import GridMap
from .robots import MapFrame, Pose
from .worlds import occupancy_values, values_from_occupancy

NS_PER_S = 1_000_000_000


def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """The quaternion of a rotation by ``yaw`` about ``z``."""
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def quaternion_to_yaw(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rotation about ``z``) of a quaternion, in (-pi, pi]."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def stamp(ns: int) -> Time:
    """A ``builtin_interfaces/Time`` for ``ns`` nanoseconds."""
    return Time(sec=int(ns // NS_PER_S), nanosec=int(ns % NS_PER_S))


def stamp_seconds(t: Time) -> float:
    return t.sec + t.nanosec * 1e-9


def occupancy_grid(grid: GridMap, frame_id: str, time_ns: int = 0) -> OccupancyGrid:
    """``grid`` as a nav_msgs/OccupancyGrid: 0 free, 100 occupied, row 0 at the origin (bottom).

    Holes and cliffs are free (0): they are not obstacles, and an
    OccupancyGrid has no value for them.
    """
    msg = OccupancyGrid()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp(time_ns)
    msg.info.map_load_time = stamp(time_ns)
    msg.info.resolution = float(grid.resolution)
    msg.info.width = grid.cols
    msg.info.height = grid.rows
    msg.info.origin.position.x = float(grid.origin[0])
    msg.info.origin.position.y = float(grid.origin[1])
    msg.info.origin.orientation.w = 1.0
    msg.data = occupancy_values(grid).tolist()
    return msg


def occupancy_from_message(msg: OccupancyGrid):
    """``(values, MapFrame)`` of an OccupancyGrid: its occupancy values top row first (int16)."""
    info = msg.info
    q = info.origin.orientation
    if abs(quaternion_to_yaw(q.x, q.y, q.z, q.w)) > 1e-6:
        raise ConfigError("/map has a rotated origin, which gridnav does not support")
    rows, cols = int(info.height), int(info.width)
    res, ox, oy = float(info.resolution), float(info.origin.position.x), float(info.origin.position.y)
    if not (math.isfinite(res) and res > 0.0):
        raise ConfigError(f"/map has resolution {res!r}: it must be a positive number of metres per cell")
    if not (math.isfinite(ox) and math.isfinite(oy)):
        raise ConfigError(f"/map has origin ({ox!r}, {oy!r}): it must be finite")
    if rows < 1 or cols < 1:
        raise ConfigError(f"/map is {rows}x{cols} cells: it must have at least one")
    frame = MapFrame(rows, cols, res, ox, oy)
    return values_from_occupancy(msg.data, rows, cols), frame


def pose_stamped(frame_id: str, pose: Pose, time_ns: int = 0) -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp(time_ns)
    msg.pose.position.x, msg.pose.position.y = float(pose[0]), float(pose[1])
    _, _, qz, qw = yaw_to_quaternion(pose[2])
    msg.pose.orientation.z, msg.pose.orientation.w = qz, qw
    return msg


def pose_of(pose_msg) -> Pose:
    """``(x, y, yaw)`` of a geometry_msgs/Pose."""
    p, q = pose_msg.position, pose_msg.orientation
    return p.x, p.y, quaternion_to_yaw(q.x, q.y, q.z, q.w)


def twist_message(vx: float, vy: float, wz: float, stamped: bool, frame_id: str):
    """A Twist (or TwistStamped with ``frame_id``) commanding body velocities."""
    if stamped:
        msg = TwistStamped()
        msg.header.frame_id = frame_id
        twist = msg.twist
    else:
        msg = twist = Twist()
    twist.linear.x, twist.linear.y, twist.angular.z = float(vx), float(vy), float(wz)
    return msg
