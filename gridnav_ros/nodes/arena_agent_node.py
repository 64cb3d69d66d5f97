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

"""``agent_node`` with ``world: arena`` / ``arena_random``: the thin ROS adapter of
:class:`~gridnav_ros.nodes.arena_agent.ArenaAgentController`.

In: ``/odom``, ``/scan`` (obs scan) or ``/camera/image_raw`` (obs pixels), ``/bumper``,
``trainer/run_dir``; out: ``/cmd_vel`` (the type its subscribers take),
``agent/episode_result``, ``agent/policy``; ``reset_world`` client, ``agent/finish`` service
-- as the grid agent (:mod:`gridnav_ros.nodes.agent_node`).
"""

from __future__ import annotations

import json
import time
from typing import Sequence

import numpy as np
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from sensor_msgs.msg import Image, LaserScan, Range
from std_msgs.msg import String
from std_srvs.srv import Trigger

from . import qos
from .arena_agent import ArenaAgentController, arena_agent_config
from .common import CmdVelMatcher, GridnavNode
from .convert import NS_PER_S, twist_message
from .params import agent_specs

NODE_NAME = "agent_node"


def _ns(stamp) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


class ArenaAgentNode(GridnavNode):
    """The arena learner's ROS adapter."""

    NAME = NODE_NAME
    SPECS = staticmethod(agent_specs)

    @classmethod
    def configure(cls, params):
        """The training config (one arena, a DQN, lockstep), checked before ROS starts."""
        return arena_agent_config(params)

    def __init__(self, context, argv: Sequence[str] = (), preflight=None) -> None:
        super().__init__(context, argv, preflight)
        p = self.params
        self.stamped = p["enable_stamped_cmd_vel"]
        self.controller = ArenaAgentController(p, self.setup, self)
        c = self.controller.config
        self.cmd_pub = None
        self.cmd_types = CmdVelMatcher(self, self.resolve_topic_name("cmd_vel"), self.stamped,
                                       publishers=False, switch=self._publish_cmd_vel_as)
        self.result_pub = self.create_publisher(String, "agent/episode_result", qos.RESULTS)
        self.policy_pub = self.create_publisher(String, "agent/policy", qos.LATCHED)
        self.odom_sub = self.create_subscription(Odometry, "odom", self.guard(self._on_odom), qos.STATE)
        if c.obs == "pixels":
            self.create_subscription(Image, "camera/image_raw", self.guard(self._on_image), qos.STATE)
        else:
            self.create_subscription(LaserScan, "scan", self.guard(self._on_scan), qos.STATE)
        self.create_subscription(Range, "bumper", self.guard(self._on_bumper), qos.STATE)
        self.create_subscription(String, "trainer/run_dir", self.guard(self._on_run_dir), qos.LATCHED)
        self.create_service(Trigger, "agent/finish", self._on_finish)
        self.reset_client = self.create_client(Trigger, p["reset_service"] or "reset_world")
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.05, self.guard(self._on_tick), clock=steady)
        self.create_timer(0.5, self.guard(self.cmd_types.check), clock=steady)
        self.cmd_types.check()
        self.get_logger().info(f"dqn (train) in {p['world']}, obs {c.obs}, lockstep, {p['episodes']} episodes; "
                               "/cmd_vel: the type its subscribers take")

    # ------------------------------------------------------------ callbacks
    def _on_odom(self, msg: Odometry) -> None:
        pos = msg.pose.pose.position
        self.controller.on_odom(_ns(msg.header.stamp), pos.x, pos.y, msg.header.stamp, time.monotonic())

    def _on_scan(self, msg: LaserScan) -> None:
        self.controller.on_scan(_ns(msg.header.stamp), np.asarray(msg.ranges, dtype=np.float32), time.monotonic())

    def _on_image(self, msg: Image) -> None:
        if msg.encoding != "mono8":
            self.log("warning", f"ignoring a /camera/image_raw in {msg.encoding!r} (mono8 expected)", 5.0)
            return
        frame = np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(msg.height, msg.step)[:, :msg.width]
        self.controller.on_image(_ns(msg.header.stamp), frame, time.monotonic())

    def _on_bumper(self, msg: Range) -> None:
        self.controller.on_bumper(_ns(msg.header.stamp), msg.range == float("-inf"), time.monotonic())

    def _on_run_dir(self, msg: String) -> None:
        self.controller.on_run_dir(msg.data)

    def _on_tick(self) -> None:
        self.controller.on_tick(time.monotonic())

    def _on_finish(self, _request, response):
        response.success, response.message = self.controller.finish()
        return response

    def _publish_cmd_vel_as(self, stamped: bool) -> None:
        if self.cmd_pub is not None:
            self.destroy_publisher(self.cmd_pub)
        self.stamped = stamped
        self.cmd_pub = self.create_publisher(TwistStamped if stamped else Twist, "cmd_vel", qos.COMMAND)

    # ------------------------------------------------------------ the port
    def stamped_commands(self) -> bool:
        return self.stamped

    def send(self, velocity, stamp) -> None:
        if self.cmd_pub is None:
            return
        msg = twist_message(*velocity, self.stamped, self.params["base_frame"])
        if self.stamped:
            msg.header.stamp = stamp if stamp is not None else self.get_clock().now().to_msg()
        self.cmd_pub.publish(msg)

    def request_reset(self) -> bool:
        if not self.reset_client.service_is_ready():
            return False
        self.reset_client.call_async(Trigger.Request()).add_done_callback(self.guard(self._on_reset_done))
        return True

    def _on_reset_done(self, future) -> None:
        try:
            res = future.result()
        except Exception as exc:  # noqa: BLE001 - a failed call is retried
            self.controller.on_reset_answer(False, f"call failed: {exc}", time.monotonic())
            return
        ok = res is not None and bool(res.success)
        self.controller.on_reset_answer(ok, res.message if res is not None else "no answer", time.monotonic())

    def reset_ready(self) -> bool:
        return self.reset_client.service_is_ready()

    def peers_ready(self) -> bool:
        return self.cmd_pub is not None and self.cmd_pub.get_subscription_count() > 0 \
            and self.count_publishers(self.odom_sub.topic_name) > 0

    def publish_result(self, text: str) -> None:
        self.result_pub.publish(String(data=text))

    def policy_saved(self, path: str, episode: int) -> None:
        self.policy_pub.publish(String(data=json.dumps({"path": path, "episode": episode})))

    # ------------------------------------------------------------ stopping
    def on_stop(self, signal_name: str | None) -> None:
        self.controller.stop(signal_name)
        try:
            self.policy_pub.wait_for_all_acked(Duration(seconds=0.5))
        except Exception:  # noqa: BLE001 - best effort on the way out
            pass


__all__ = ["ArenaAgentNode"]
