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

"""The RViz messages of a :class:`~gridnav_ros.nodes.policy_view.PolicyView` and of a trajectory.

* ``/policy_markers`` (visualization_msgs/MarkerArray): a ``DELETEALL`` first (a
  new map or goal leaves no stale arrows), then one marker per cell in namespace
  ``greedy_action`` with id ``row * cols + col``: an ARROW centred on the cell
  for a move (0.6 cell long, coloured from red, the worst value, to green, the
  best) or a turn (0.4 cell, orange), a SPHERE for "stay".
* ``/value_map`` (nav_msgs/OccupancyGrid): the view's costs (0..100, -1 walls)
  on the agent's cells, bottom row first as in ``/map``; RViz's ``costmap``
  colour scheme draws it.
* ``/greedy_path`` and ``/trajectory`` (nav_msgs/Path).
"""

from __future__ import annotations

import math

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Path

from .convert import yaw_to_quaternion
from .policy_view import MOVE, STAY, TURN, PolicyView
from .robots import MapFrame

NS = "greedy_action"
TRAJECTORY_POSES = 1000     # /trajectory holds the episode's last this many poses
ORANGE = (1.0, 0.55, 0.0)
LENGTH = {MOVE: 0.6, TURN: 0.4, STAY: 0.3}     # in cells (a sphere's diameter for STAY)


def _value_colour(value: float, v_min: float, v_max: float) -> tuple[float, float, float]:
    t = 1.0 if v_max <= v_min else (value - v_min) / (v_max - v_min)
    return 1.0 - t, t, 0.2


def policy_markers(view: PolicyView, frame: MapFrame, frame_id: str, stamp,
                   cache: dict | None = None):
    """The greedy action of every cell of ``view`` as a MarkerArray in ``frame_id``.

    The cell markers are stamped 0 (RViz draws them with the latest transform, as
    static map-frame markers are); the DELETEALL in front carries ``stamp``.
    ``cache`` (a dict the caller keeps) holds each cell's Marker across calls,
    with what it shows: a Marker's constructor and its field setters cost most
    of a view's time (hundreds of markers per map), so a kept marker is only
    rewritten when its arrow changed (its colour is quantised to twentieths of
    the value range).  A message is serialised when it is published, so the
    next call may change the markers.
    """
    from visualization_msgs.msg import Marker, MarkerArray      # (not in every install: only this needs it)

    cache = {} if cache is None else cache
    out = MarkerArray()
    clear = Marker()
    clear.header.frame_id = frame_id
    clear.header.stamp = stamp
    clear.action = Marker.DELETEALL
    out.markers.append(clear)
    res = frame.resolution
    v_min, v_max = view.value_range
    for arrow in view.arrows:
        key = arrow.row * frame.cols + arrow.col
        colour = ORANGE if arrow.kind == TURN else _value_colour(arrow.value, v_min, v_max)
        shown = (frame_id, arrow.kind, round(arrow.yaw, 3), tuple(round(c * 20) for c in colour))
        kept = cache.get(key)
        if kept is not None and kept[1] == shown:
            out.markers.append(kept[0])
            continue
        m = kept[0] if kept is not None else Marker()
        cache[key] = (m, shown)
        m.header.frame_id = frame_id
        m.ns, m.id, m.action = NS, key, Marker.ADD
        length = LENGTH[arrow.kind] * res
        _, _, qz, qw = yaw_to_quaternion(arrow.yaw)
        m.pose.orientation.z, m.pose.orientation.w = qz, qw
        if arrow.kind == STAY:
            m.type = Marker.SPHERE
            m.pose.position.x, m.pose.position.y = arrow.x, arrow.y
            m.scale.x = m.scale.y = m.scale.z = length
        else:
            m.type = Marker.ARROW        # an arrow starts at its pose: centre it on the cell
            m.pose.position.x = arrow.x - 0.5 * length * math.cos(arrow.yaw)
            m.pose.position.y = arrow.y - 0.5 * length * math.sin(arrow.yaw)
            m.scale.x, m.scale.y, m.scale.z = length, 0.12 * res, 0.12 * res
        m.pose.position.z = 0.02
        m.color.r, m.color.g, m.color.b, m.color.a = (float(c) for c in (*colour, 1.0))
        out.markers.append(m)
    return out


def value_map(view: PolicyView, frame: MapFrame, frame_id: str, stamp) -> OccupancyGrid:
    """``view``'s costs as an OccupancyGrid over the agent's cells."""
    msg = OccupancyGrid()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.info.map_load_time = stamp
    msg.info.resolution = float(frame.resolution)
    msg.info.width, msg.info.height = frame.cols, frame.rows
    msg.info.origin.position.x, msg.info.origin.position.y = float(frame.origin_x), float(frame.origin_y)
    msg.info.origin.orientation.w = 1.0
    msg.data = view.costs[::-1].reshape(-1).tolist()
    return msg


def path_message(poses, frame_id: str, stamp) -> Path:
    """A nav_msgs/Path through ``poses`` (``(x, y, yaw)``), every pose stamped ``stamp``."""
    msg = Path()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    for x, y, yaw in poses:
        p = PoseStamped()
        p.header = msg.header
        p.pose.position.x, p.pose.position.y = float(x), float(y)
        _, _, qz, qw = yaw_to_quaternion(yaw)
        p.pose.orientation.z, p.pose.orientation.w = qz, qw
        msg.poses.append(p)
    return msg


class TrajectoryPath:
    """/trajectory's Path of a growing list of poses, each pose converted once (22 us apiece), the
    last :data:`TRAJECTORY_POSES` kept; a new list (a new episode) starts a new path.
    """

    def __init__(self) -> None:
        self._poses = None
        self._done = 0
        self.msg = Path()

    def update(self, poses, frame_id: str, stamp) -> Path:
        """The Path of ``poses`` (the same list object as before, grown; or a new one)."""
        if poses is not self._poses or len(poses) < self._done:
            self._poses, self._done, self.msg = poses, 0, Path()
        new = poses[max(self._done, len(poses) - TRAJECTORY_POSES):]
        self._done = len(poses)
        header = self.msg.header
        header.frame_id, header.stamp = frame_id, stamp
        if new:
            added = path_message(new, frame_id, stamp).poses
            self.msg.poses = (self.msg.poses + added)[-TRAJECTORY_POSES:]
        return self.msg
