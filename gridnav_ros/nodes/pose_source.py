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

"""Where agent_node's map-frame pose comes from: a pose topic of any of three types, and TF.

``pose_topic`` (default ``odom``) may carry nav_msgs/Odometry, geometry_msgs/PoseStamped
or geometry_msgs/PoseWithCovarianceStamped (amcl's ``/amcl_pose``); with
``pose_type: auto`` the type is the one its publishers have (from the ROS
graph), so the subscription is made once a publisher shows up.

Frames (REP-105): the agent drives in ``map_frame``.  A pose or goal stamped in
that frame (or in no frame) is used as is.  Another frame is transformed with
TF (``map_frame`` ← frame, the latest transform) where ``tf2_ros`` imports -- a
real ROS 2 install: amcl's map → odom turns /odom into a map pose.  Without
TF (the PyPI wheels have no tf2_ros), an Odometry pose is taken as a map pose
with a one-time note (sim_node's map → odom is the identity), and a goal or a
PoseStamped in a foreign frame is refused with a warning naming the frame.
"""

from __future__ import annotations

import math
from typing import Callable

from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rclpy.qos import ReliabilityPolicy

from . import qos
from .convert import pose_of, quaternion_to_yaw
from .robots import Pose

try:  # a real ROS 2 install; the PyPI wheels have no tf2_ros
    import tf2_ros  # type: ignore[import-not-found]
except ImportError:  # pragma: no cover - depends on the install
    tf2_ros = None

#: pose_type -> (message class, ROS type name)
POSE_TYPES = {
    "odometry": (Odometry, "nav_msgs/msg/Odometry"),
    "pose_with_covariance": (PoseWithCovarianceStamped, "geometry_msgs/msg/PoseWithCovarianceStamped"),
    "pose_stamped": (PoseStamped, "geometry_msgs/msg/PoseStamped"),
}
_BY_TYPE_NAME = {name: key for key, (_, name) in POSE_TYPES.items()}


def compose(a: Pose, b: Pose) -> Pose:
    """The 2-D pose ``b`` (given in frame ``a``) expressed in ``a``'s parent frame."""
    ax, ay, ayaw = a
    bx, by, byaw = b
    c, s = math.cos(ayaw), math.sin(ayaw)
    yaw = math.atan2(math.sin(ayaw + byaw), math.cos(ayaw + byaw))
    return ax + c * bx - s * by, ay + s * bx + c * by, yaw


def choose_pose_type(type_names: set[str]) -> tuple[str | None, bool]:
    """The pose_type of the publishers' types (Odometry first), and whether there were several."""
    known = [key for key in POSE_TYPES if POSE_TYPES[key][1] in type_names]
    return (known[0] if known else None), len(known) > 1


class FrameResolver:
    """Transforms poses into the map frame: TF where tf2_ros imports, else only what is safe."""

    def __init__(self, node, map_frame: str) -> None:
        self.node, self.map_frame = node, map_frame
        self.buffer = None
        self._noted: set[str] = set()
        if tf2_ros is not None:  # pragma: no cover - a real ROS 2 install
            self.buffer = tf2_ros.Buffer()
            self._listener = tf2_ros.TransformListener(self.buffer, node, spin_thread=False)

    def to_map(self, frame: str, pose: Pose, what: str, odometry: bool = False) -> Pose | None:
        """``pose`` (in ``frame``) in the map frame, or None (dropped, with a throttled warning)."""
        if not frame or frame == self.map_frame or frame.lstrip("/") == self.map_frame:
            return pose
        logger = self.node.get_logger()
        if self.buffer is not None:  # pragma: no cover - a real ROS 2 install
            try:
                from rclpy.time import Time

                t = self.buffer.lookup_transform(self.map_frame, frame, Time())
            except Exception as exc:  # noqa: BLE001 - tf2's Lookup/Connectivity/Extrapolation errors
                self.node.log("warning", f"ignoring {what} in frame '{frame}': no TF {self.map_frame} <- "
                                         f"{frame} ({type(exc).__name__})", 5.0)
                return None
            tr, q = t.transform.translation, t.transform.rotation
            return compose((tr.x, tr.y, quaternion_to_yaw(q.x, q.y, q.z, q.w)), pose)
        if odometry:
            if frame not in self._noted:
                self._noted.add(frame)
                logger.info(f"{what} is in frame '{frame}', not '{self.map_frame}': taken as a map pose "
                            f"(identity {self.map_frame} -> {frame}, as sim_node's; tf2_ros is not installed "
                            "here to transform it -- on a robot give pose_topic a map-frame pose, e.g. "
                            "amcl_pose)")
            return pose
        self.node.log("warning", f"ignoring {what} in frame '{frame}': it is not '{self.map_frame}' and tf2_ros "
                                 "is not installed to transform it", 5.0)
        return None


class PoseSource:
    """The subscription to ``pose_topic``, made for the type its publishers have (pose_type auto)."""

    def __init__(self, node, topic: str, pose_type: str, resolver: FrameResolver,
                 on_pose: Callable[[float, float, float, object], None], wrap=lambda f: f) -> None:
        self.node, self.topic, self.resolver = node, topic, resolver
        self.on_pose, self.wrap = on_pose, wrap
        self.pose_type: str | None = None if pose_type == "auto" else pose_type
        self.sub = None
        self._warned_many = False
        if self.pose_type is not None:
            self._subscribe(self.pose_type)

    def publisher_count(self) -> int:
        return self.sub.get_publisher_count() if self.sub is not None else 0

    def check(self) -> None:
        """pose_type auto: subscribe once a publisher of a known pose type shows up (a timer calls this)."""
        if self.sub is not None:
            return
        infos = self.node.get_publishers_info_by_topic(self.topic)
        names = {i.topic_type for i in infos}
        choice, several = choose_pose_type(names)
        if several and not self._warned_many:
            self._warned_many = True
            self.node.get_logger().warning(f"several pose types publish on {self.topic}: using {choice} "
                                           "(set pose_type to choose)")
        if choice is None:
            if names:
                self.node.log("warning", f"{self.topic} carries {', '.join(sorted(names))}: not a pose "
                                         "(Odometry, PoseStamped, PoseWithCovarianceStamped)", 10.0)
            return
        best_effort = any(i.topic_type == POSE_TYPES[choice][1] and
                          i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos)
        self._subscribe(choice, best_effort)
        self.node.get_logger().info(f"pose from {self.topic} ({POSE_TYPES[choice][1]}, the type its publishers use)")

    def _subscribe(self, pose_type: str, best_effort: bool = False) -> None:
        self.pose_type = pose_type
        cls = POSE_TYPES[pose_type][0]
        handler = self._on_stamped if pose_type == "pose_stamped" else self._on_with_pose
        # reliable (lock-step needs every message) unless a publisher only offers best effort
        profile = qos.STATE_BEST_EFFORT if best_effort else qos.STATE
        self.sub = self.node.create_subscription(cls, self.topic, self.wrap(handler), profile)

    def _on_with_pose(self, msg) -> None:
        self._deliver(msg.header, msg.pose.pose, self.pose_type == "odometry")

    def _on_stamped(self, msg) -> None:
        self._deliver(msg.header, msg.pose, False)

    def _deliver(self, header, pose, odometry: bool) -> None:
        xyyaw = pose_of(pose)
        if not all(math.isfinite(v) for v in xyyaw):
            self.node.log("warning", f"ignoring a pose on {self.topic} that is not finite: {xyyaw}", 5.0)
            return
        mapped = self.resolver.to_map(header.frame_id, xyyaw, f"the pose on {self.topic}", odometry)
        if mapped is not None:
            self.on_pose(*mapped, header.stamp)


__all__ = ["FrameResolver", "POSE_TYPES", "PoseSource", "choose_pose_type", "compose"]
