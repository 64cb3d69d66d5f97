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

"""``sim_node`` with ``world: arena`` / ``arena_random``: the thin ROS adapter of
:class:`~gridnav_ros.nodes.arena_sim.ArenaSim` (interfaces: that module's docstring).

``sim_node``'s ``main`` picks this node for the arena worlds.
"""

from __future__ import annotations

import math
import time
from array import array
from typing import Sequence

from geometry_msgs.msg import TransformStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Image, LaserScan, Range
from std_srvs.srv import Trigger

from . import compat, qos
from .arena_sim import ArenaSim, ArenaState, command_action
from .common import CmdVelMatcher, GridnavNode
from .convert import NS_PER_S
from .params import sim_specs, train_config

try:                                    # not in every install (the PyPI wheels: ros-visualization-msgs)
    from visualization_msgs.msg import Marker, MarkerArray
except ImportError:                     # pragma: no cover - depends on the install
    Marker = MarkerArray = None

NODE_NAME = "sim_node"
LASER_FRAME = "laser"


class ArenaSimNode(GridnavNode):
    """The arena simulator (see :mod:`gridnav_ros.nodes.arena_sim`)."""

    NAME = NODE_NAME
    SPECS = staticmethod(sim_specs)

    @classmethod
    def configure(cls, params):
        """The arena's config (a bad arena parameter: one line before ROS starts)."""
        return train_config(params).arena_config

    def __init__(self, context, argv: Sequence[str] = (), preflight=None) -> None:
        super().__init__(context, argv, preflight)
        p = self.params
        self.config = self.setup
        self.lockstep = p["stepping"] == "lockstep"
        self.sim = ArenaSim(self.config, p["seed"], p["arena_scale"], realtime=not self.lockstep,
                            images=p["publish_image"])
        self.stamped = p["enable_stamped_cmd_vel"]
        self._latest: int | None = None
        self._latest_at = -math.inf
        self._state_stamp = None
        self._ignored = 0
        self._make_messages()
        self._make_interfaces()
        c = self.config
        self.get_logger().info(
            f"world {p['world']} (arena {c.size:g} px = {c.size * p['arena_scale']:g} m, obs {c.obs}, "
            f"{c.beams} beams), {p['stepping']}, seed {p['seed']}, /cmd_vel "
            f"{'TwistStamped' if self.stamped else 'Twist'} (distro {compat.ros_distro()}); "
            "waiting for /reset_world")

    # ------------------------------------------------------------- set-up
    def _make_messages(self) -> None:
        p, c, s = self.params, self.config, self.params["arena_scale"]
        self._odom = Odometry()
        self._odom.header.frame_id = p["odom_frame"]
        self._odom.child_frame_id = p["base_frame"]
        self._odom.pose.pose.orientation.w = 1.0
        self._scan = LaserScan()
        self._scan.header.frame_id = LASER_FRAME
        self._scan.angle_min = 0.0
        self._scan.angle_increment = 2.0 * math.pi / c.beams
        self._scan.angle_max = self._scan.angle_increment * (c.beams - 1)
        self._scan.range_min = 0.0
        self._scan.range_max = float(self.sim.range_max)
        self._scan.scan_time = c.frame_skip * c.dt
        self._bumper = Range()
        self._bumper.header.frame_id = p["base_frame"]
        self._bumper.radiation_type = Range.INFRARED
        self._bumper.field_of_view = 2.0 * math.pi
        self._bumper.min_range = self._bumper.max_range = float(c.radius * s)
        self._image = Image()
        self._image.header.frame_id = "camera"
        self._image.height = self._image.width = c.image_size
        self._image.encoding = "mono8"
        self._image.step = c.image_size
        self._clock_msg = ClockMsg()

    def _make_interfaces(self) -> None:
        p = self.params
        self.odom_pub = self.create_publisher(Odometry, "odom", qos.STATE)
        self.scan_pub = self.create_publisher(LaserScan, "scan", qos.STATE)
        self.bumper_pub = self.create_publisher(Range, "bumper", qos.STATE)
        self.image_pub = self.create_publisher(Image, "camera/image_raw", qos.STATE) if self.sim.images else None
        self.markers_pub = None
        if MarkerArray is not None:
            self.markers_pub = self.create_publisher(MarkerArray, "obstacles", qos.STATE)
        else:
            self.get_logger().info("visualization_msgs is not installed: no /obstacles")
        self.clock_pub = self.create_publisher(ClockMsg, "/clock", qos.CLOCK) if p["publish_clock"] else None
        tf_type = compat.tf_message_type() if p["publish_tf"] else None
        self.tf_pub = None
        if tf_type is not None:
            self.tf_pub = self.create_publisher(tf_type, "/tf", qos.STATE)
            static = self.create_publisher(tf_type, "/tf_static", qos.LATCHED)
            static.publish(tf_type(transforms=[self._transform(p["map_frame"], p["odom_frame"]),
                                               self._transform(p["base_frame"], LASER_FRAME)]))
            self._tf = tf_type(transforms=[self._transform(p["odom_frame"], p["base_frame"])])
        elif p["publish_tf"]:
            self.get_logger().info("tf2_msgs is not installed: no /tf or /tf_static "
                                   "(/odom carries the odom -> base_link transform)")
        self.cmd_sub = self._subscribe_cmd_vel(self.stamped)
        self.create_service(Trigger, "reset_world", self._on_reset)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if not self.lockstep:
            self.create_timer(self.config.dt, self.guard(self._on_tick), clock=steady)
        self.cmd_types = CmdVelMatcher(self, self.cmd_sub.topic_name, self.stamped, publishers=True,
                                       switch=self._switch_cmd_vel)
        self.cmd_types.stamped = self.stamped
        self._pending_cmd_type: bool | None = None
        self.create_timer(1.0, self.guard(self._on_cmd_types), clock=steady)
        self._publish_clock()

    def _transform(self, parent: str, child: str) -> TransformStamped:
        t = TransformStamped()
        t.header.frame_id = parent
        t.child_frame_id = child
        t.transform.rotation.w = 1.0
        return t

    def _subscribe_cmd_vel(self, stamped: bool):
        return self.create_subscription(TwistStamped if stamped else Twist, "cmd_vel",
                                        self.guard(self._on_cmd_vel), qos.COMMAND)

    def _switch_cmd_vel(self, stamped: bool) -> None:
        """The publishers on /cmd_vel use the other type: take it on the next tick (see SimNode)."""
        self.destroy_subscription(self.cmd_sub)
        self.stamped = stamped
        self._pending_cmd_type = stamped

    def _on_cmd_types(self) -> None:
        if self._pending_cmd_type is not None:
            try:
                self.cmd_sub = self._subscribe_cmd_vel(self._pending_cmd_type)
            except Exception as exc:  # noqa: BLE001 - the old topic is not gone yet: next tick
                self.get_logger().debug(f"/cmd_vel not yet re-created: {exc}")
                return
            self._pending_cmd_type = None
        self.cmd_types.check()

    # ------------------------------------------------------------- commands
    def _on_cmd_vel(self, msg) -> None:
        t = msg.twist if isinstance(msg, TwistStamped) else msg
        action = command_action(t.linear.x, t.linear.y, self.config, self.params["arena_scale"])
        if action is None:
            self.log("warning", "ignoring a /cmd_vel with NaN, infinite or huge values", 5.0)
            return
        if not self.sim.started or self.sim.ended:
            self.log("info", "the episode has ended: /cmd_vel ignored until /reset_world"
                     if self.sim.started else "no episode yet: /cmd_vel ignored until /reset_world", 5.0)
            return
        if not self.lockstep:
            self._latest, self._latest_at = action, time.monotonic()
            return
        if isinstance(msg, TwistStamped):
            st = msg.header.stamp
            if (st.sec, st.nanosec) != self._state_stamp:
                self._ignored += 1
                self.log("warning", f"lockstep: ignored {self._ignored} /cmd_vel so far (a stamp that is not "
                                    "the latest state's)", 5.0)
                return
        self._publish(self.sim.step(action))

    def _on_tick(self) -> None:
        if not self.sim.started:
            return
        fresh = time.monotonic() - self._latest_at <= self.params["cmd_vel_timeout"]
        self._publish(self.sim.tick(self._latest if fresh else None))

    def _on_reset(self, _request, response):
        if self.odom_pub.get_subscription_count() == 0:
            response.success = False
            response.message = "nothing subscribes to /odom yet: not reset (call again)"
            return response
        self._latest = None
        state = self.sim.reset()
        self._publish(state)
        response.success = True
        response.message = self.sim.where()
        return response

    # ---------------------------------------------------------- publishing
    def _publish_clock(self) -> None:
        if self.clock_pub is not None:
            c = self._clock_msg.clock
            c.sec, c.nanosec = divmod(self.sim.stamp_ns, NS_PER_S)
            self.clock_pub.publish(self._clock_msg)

    def _publish(self, state: ArenaState) -> None:
        """/clock, /odom (/tf), then (a full state) /scan, /obstacles, /bumper; the frames."""
        sec, nsec = divmod(state.stamp_ns, NS_PER_S)
        self._state_stamp = (sec, nsec)
        self._publish_clock()
        msg = self._odom
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
        msg.pose.pose.position.x, msg.pose.pose.position.y = state.x, state.y
        msg.twist.twist.linear.x, msg.twist.twist.linear.y = state.velocity
        self.odom_pub.publish(msg)
        if self.tf_pub is not None:
            t = self._tf.transforms[0]
            t.header.stamp.sec, t.header.stamp.nanosec = sec, nsec
            t.transform.translation.x, t.transform.translation.y = state.x, state.y
            self.tf_pub.publish(self._tf)
        if state.full:
            scan = self._scan
            scan.header.stamp.sec, scan.header.stamp.nanosec = sec, nsec
            scan.ranges = array("f", self.sim.scan_ranges().tobytes())
            self.scan_pub.publish(scan)
            if self.markers_pub is not None:
                self.markers_pub.publish(self._markers(sec, nsec))
            b = self._bumper
            if state.contact_ns is None:
                b.header.stamp.sec, b.header.stamp.nanosec = sec, nsec
                b.range = math.inf
            else:
                b.header.stamp.sec, b.header.stamp.nanosec = divmod(state.contact_ns, NS_PER_S)
                b.range = -math.inf
            self.bumper_pub.publish(b)
        if self.image_pub is not None:
            img = self._image
            img.header.stamp.sec, img.header.stamp.nanosec = sec, nsec
            for frame in state.frames:
                img.data = frame.tobytes()
                self.image_pub.publish(img)

    def _markers(self, sec: int, nsec: int):
        p = self.params
        clear = Marker()
        clear.header.frame_id = p["odom_frame"]
        clear.header.stamp.sec, clear.header.stamp.nanosec = sec, nsec
        clear.action = Marker.DELETEALL
        out = MarkerArray(markers=[clear])
        d = 2.0 * self.config.radius * p["arena_scale"]
        for i, (x, y) in enumerate(self.sim.obstacles()):
            m = Marker()
            m.header = clear.header
            m.ns = "obstacles"
            m.id = i
            m.type = Marker.CYLINDER
            m.action = Marker.ADD
            m.pose.position.x, m.pose.position.y = float(x), float(y)
            m.pose.orientation.w = 1.0
            m.scale.x = m.scale.y = d
            m.scale.z = d
            m.color.r = m.color.a = 1.0
            out.markers.append(m)
        return out


__all__ = ["ArenaSimNode"]
