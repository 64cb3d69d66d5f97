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

"""``sim_node`` and ``agent_node`` in the arena worlds (``world: arena`` / ``arena_random``): the
shared adapters (:mod:`.adapters`) with the arena's model and controller; their ``main`` picks these.

:class:`ArenaSimNode` runs :class:`~gridnav_ros.nodes.arena_sim.ArenaSim` (interfaces: that module's
docstring).  :class:`ArenaAgentNode` runs :class:`~gridnav_ros.nodes.arena_agent.ArenaAgentController`
on ``/odom``, ``/scan`` (obs scan) or ``/camera/image_raw`` (obs pixels) and ``/bumper``; the rest --
/cmd_vel, ``agent/episode_result``, ``agent/policy``, ``agent/finish``, the ``reset_world`` client,
``trainer/run_dir`` -- is the grid agent's.
"""

from __future__ import annotations

import math
from array import array

import numpy as np
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image, LaserScan, Range

from ..core.base.optional import OptionalPart
from . import compat, qos
from .adapters import AgentAdapter, SimAdapter
from .arena_agent import ArenaAgentController, arena_agent_config
from .arena_sim import ArenaSim, ArenaState, command_action
from .convert import NS_PER_S
from .params import train_config

LASER_FRAME = "laser"


class LaserTopics:
    """A laser world's sim_node topics (the arena's, the nav world's): /scan (``self._scan``: a LaserScan to
    fill), /bumper (``self._bumper``: a Range, -inf at a contact stamped at the contact, else +inf) and
    /obstacles (cylinder markers in the odom frame, where visualization_msgs exists).
    """

    def make_laser_topics(self) -> None:
        self.scan_pub = self.create_publisher(LaserScan, "scan", qos.STATE)
        self.bumper_pub = self.create_publisher(Range, "bumper", qos.STATE)
        self.markers_pub = None
        self.marker_type = compat.optional_message("visualization_msgs", "Marker")
        if self.marker_type is not None:
            self.markers_pub = self.create_publisher(compat.optional_message("visualization_msgs", "MarkerArray"),
                                                     "obstacles", qos.STATE)
        else:
            self.get_logger().info("visualization_msgs is not installed: no /obstacles")
        self.obstacles_view = OptionalPart("/obstacles", lambda text: self.log("warning", text))

    def publish_laser(self, sec: int, nsec: int, ranges: np.ndarray, contact_ns: int | None, cylinders) -> None:
        """/scan of ``ranges`` (m), /obstacles of ``cylinders`` (x, y, diameter), /bumper, stamped (sec, nsec)."""
        scan = self._scan
        scan.header.stamp.sec, scan.header.stamp.nanosec = sec, nsec
        scan.ranges = array("f", np.asarray(ranges, dtype=np.float32).tobytes())
        self.scan_pub.publish(scan)
        if self.markers_pub is not None:
            self.obstacles_view.call(self._publish_markers, sec, nsec, cylinders)
        b = self._bumper
        if contact_ns is None:
            b.header.stamp.sec, b.header.stamp.nanosec = sec, nsec
            b.range = math.inf
        else:
            b.header.stamp.sec, b.header.stamp.nanosec = divmod(contact_ns, NS_PER_S)
            b.range = -math.inf
        self.bumper_pub.publish(b)

    def _publish_markers(self, sec: int, nsec: int, cylinders) -> None:
        Marker = self.marker_type
        clear = Marker(action=Marker.DELETEALL)
        clear.header.frame_id = self.params["odom_frame"]
        clear.header.stamp.sec, clear.header.stamp.nanosec = sec, nsec
        out = self.markers_pub.msg_type(markers=[clear])
        for i, (x, y, d) in enumerate(cylinders):
            m = Marker(header=clear.header, ns="obstacles", id=i, type=Marker.CYLINDER, action=Marker.ADD)
            m.pose.position.x, m.pose.position.y, m.pose.orientation.w = float(x), float(y), 1.0
            m.scale.x = m.scale.y = m.scale.z = float(d)
            m.color.r = m.color.a = 1.0
            out.markers.append(m)
        self.markers_pub.publish(out)


class ArenaSimNode(LaserTopics, SimAdapter):
    """The arena simulator (see :mod:`gridnav_ros.nodes.arena_sim`)."""

    @classmethod
    def configure(cls, params):
        """The arena's config (a bad arena parameter: one line before ROS starts)."""
        return train_config(params).arena_config

    def make_world(self) -> None:
        p = self.params
        self.config = c = self.setup
        self.sim = ArenaSim(c, p["seed"], p["arena_scale"], realtime=not self.lockstep, images=p["publish_image"])
        self.tick_s = c.dt
        inc, r = 2.0 * math.pi / c.beams, float(c.radius * p["arena_scale"])
        self._scan = LaserScan(angle_min=0.0, angle_increment=inc, angle_max=inc * (c.beams - 1), range_min=0.0,
                               range_max=float(self.sim.range_max), scan_time=c.frame_skip * c.dt)
        self._scan.header.frame_id = LASER_FRAME
        self._bumper = Range(radiation_type=Range.INFRARED, field_of_view=2.0 * math.pi, min_range=r, max_range=r)
        self._bumper.header.frame_id = p["base_frame"]
        self._image = Image(height=c.image_size, width=c.image_size, encoding="mono8", step=c.image_size)
        self._image.header.frame_id = "camera"

    def make_topics(self) -> None:
        self.make_laser_topics()
        self.image_pub = self.create_publisher(Image, "camera/image_raw", qos.STATE) if self.sim.images else None

    def static_transforms(self) -> list[tuple[str, str]]:
        return super().static_transforms() + [(self.params["base_frame"], LASER_FRAME)]

    def reset_readers(self) -> list:
        return super().reset_readers() + [self.image_pub if self.config.obs == "pixels" else self.scan_pub]

    def start_line(self) -> str:
        p, c = self.params, self.config
        return (f"world {p['world']} (arena {c.size:g} px = {c.size * p['arena_scale']:g} m, obs {c.obs}, "
                f"{c.beams} beams), {p['stepping']}, seed {p['seed']}, /cmd_vel "
                f"{'TwistStamped' if self.stamped else 'Twist'} (distro {compat.ros_distro()}); "
                "waiting for /reset_world")

    # ------------------------------------------------------------- commands
    def command(self, vx: float, vy: float, wz: float) -> int | None:
        action = command_action(vx, vy, self.config, self.params["arena_scale"])
        if action is None:
            self.log("warning", "ignoring a /cmd_vel with NaN, infinite or huge values", 5.0)
            return None
        if not self.sim.started or self.sim.ended:
            self.log("info", "the episode has ended: /cmd_vel ignored until /reset_world"
                     if self.sim.started else "no episode yet: /cmd_vel ignored until /reset_world", 5.0)
            return None
        return action

    def step(self, action: int) -> None:
        self._publish(self.sim.step(action))

    def tick(self, action: int | None) -> None:
        if self.sim.started:
            self._publish(self.sim.tick(action))

    def reset_world(self) -> str:
        self._publish(self.sim.reset())
        return self.sim.where()

    # ---------------------------------------------------------- publishing
    def _publish(self, state: ArenaState) -> None:
        """/clock, /odom (/tf), then (a full state) /scan, /obstacles, /bumper; the frames."""
        sec, nsec = self.publish_state(state.stamp_ns, state.x, state.y, 0.0, 1.0, (*state.velocity, 0.0))
        if state.full:
            d = 2.0 * self.config.radius * self.params["arena_scale"]
            self.publish_laser(sec, nsec, self.sim.scan_ranges(), state.contact_ns,
                               [(x, y, d) for x, y in self.sim.obstacles()])
        if self.image_pub is not None:
            img = self._image
            img.header.stamp.sec, img.header.stamp.nanosec = sec, nsec
            for frame in state.frames:
                img.data = frame.tobytes()
                self.image_pub.publish(img)


def _ns(stamp) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


class ArenaAgentNode(AgentAdapter):
    """The arena learner's ROS adapter."""

    TICK_S = 0.05
    RESET_FALLBACK = "reset_world"

    @classmethod
    def configure(cls, params):
        """The training config (one arena, a DQN, lockstep), checked before ROS starts."""
        return arena_agent_config(params)

    def make_controller(self) -> ArenaAgentController:
        return ArenaAgentController(self.params, self.setup, self)

    def make_inputs(self) -> None:
        self.odom_sub = self.create_subscription(Odometry, "odom", self.guard(self._on_odom), qos.STATE)
        if self.controller.config.obs == "pixels":
            self.create_subscription(Image, "camera/image_raw", self.guard(self._on_image), qos.STATE)
        else:
            self.create_subscription(LaserScan, "scan", self.guard(self._on_scan), qos.STATE)
        self.create_subscription(Range, "bumper", self.guard(self._on_bumper), qos.STATE)

    def state_publishers(self) -> int:
        return self.count_publishers(self.odom_sub.topic_name)

    def start_line(self) -> str:
        p = self.params
        return f"dqn (train) in {p['world']}, obs {self.controller.config.obs}, lockstep, {p['episodes']} episodes"

    # ------------------------------------------------------------ callbacks
    def _on_odom(self, msg: Odometry) -> None:
        pos = msg.pose.pose.position
        self.tell(self.controller.on_odom, _ns(msg.header.stamp), (pos.x, pos.y), msg.header.stamp)

    def _on_scan(self, msg: LaserScan) -> None:
        self.tell(self.controller.on_scan, _ns(msg.header.stamp), np.asarray(msg.ranges, dtype=np.float32))

    def _on_image(self, msg: Image) -> None:
        if msg.encoding != "mono8":
            self.log("warning", f"ignoring a /camera/image_raw in {msg.encoding!r} (mono8 expected)", 5.0)
            return
        frame = np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(msg.height, msg.step)[:, :msg.width]
        self.tell(self.controller.on_image, _ns(msg.header.stamp), frame)

    def _on_bumper(self, msg: Range) -> None:
        self.tell(self.controller.on_bumper, _ns(msg.header.stamp), msg.range == float("-inf"))
