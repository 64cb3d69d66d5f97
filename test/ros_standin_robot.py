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

"""A stand-in for a real differential-drive robot, for the real-robot swap test.

Deliberately independent of ``sim_node`` and of gridnav's conversions: it
integrates unicycle kinematics itself (exact arcs at ``--rate`` Hz), stops when
the last command is older than ``--cmd-timeout``, refuses to enter occupied
cells, and publishes what a robot with a map server would:

* ``/map`` (OccupancyGrid, transient local): built here from an ASCII map
  (``#`` occupied), bottom row first, origin ``--origin``;
* ``/goal_pose`` (PoseStamped, transient local): centre of the ``G`` cell (not with
  ``--no-goal``: then the test sends the goal, as a user would);
* ``/odom`` (Odometry, odom → base_link) at ``--rate`` Hz.

It subscribes ``/cmd_vel`` (Twist, or TwistStamped with ``--stamped``), has
no ``/reset_world``, and on SIGINT prints its final pose and the last command
as one JSON line on stdout.

    python test/ros_standin_robot.py --map maps/x.txt --resolution 0.2 --heading 0
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import time

import rclpy
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions


def parse_args(argv):
    p = argparse.ArgumentParser()
    p.add_argument("--map", required=True, help="ASCII map: '#' occupied, 'S' start, 'G' goal")
    p.add_argument("--resolution", type=float, default=0.2)
    p.add_argument("--origin", type=float, nargs=2, default=(-1.0, 0.5))
    p.add_argument("--heading", type=float, default=0.0, help="initial yaw, rad")
    p.add_argument("--rate", type=float, default=50.0)
    p.add_argument("--cmd-timeout", type=float, default=0.5)
    p.add_argument("--stamped", action="store_true")
    p.add_argument("--no-goal", action="store_true", help="publish no /goal_pose (someone else does)")
    return p.parse_args(argv)


class StandInRobot(Node):
    def __init__(self, args, context) -> None:
        super().__init__("standin_robot", context=context)
        rows = [r.strip() for r in open(args.map).read().splitlines() if r.strip()]
        self.rows, self.cols = len(rows), len(rows[0])
        self.res, (self.ox, self.oy) = args.resolution, args.origin
        self.occupied = {(r, c) for r, line in enumerate(rows) for c, ch in enumerate(line) if ch == "#"}

        def find(ch):
            return next((r, c) for r, line in enumerate(rows) for c, x in enumerate(line) if x == ch)

        self.x, self.y = self.centre(*find("S"))
        self.yaw = args.heading
        self.v = self.w = 0.0
        self.cmd_at = -math.inf
        self.last_cmd = None
        self.args = args
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        grid = OccupancyGrid()
        grid.header.frame_id = "map"
        grid.info.resolution, grid.info.width, grid.info.height = self.res, self.cols, self.rows
        grid.info.origin.position.x, grid.info.origin.position.y = self.ox, self.oy
        grid.info.origin.orientation.w = 1.0
        grid.data = [100 if (self.rows - 1 - i, j) in self.occupied else 0
                     for i in range(self.rows) for j in range(self.cols)]
        self.create_publisher(OccupancyGrid, "map", latched).publish(grid)
        if not args.no_goal:
            goal = PoseStamped()
            goal.header.frame_id = "map"
            goal.pose.position.x, goal.pose.position.y = self.centre(*find("G"))
            goal.pose.orientation.w = 1.0
            self.create_publisher(PoseStamped, "goal_pose", latched).publish(goal)
        self.odom_pub = self.create_publisher(Odometry, "odom", 10)
        self.create_subscription(TwistStamped if args.stamped else Twist, "cmd_vel", self.on_cmd, 10)
        self.t_last = time.monotonic()
        self.create_timer(1.0 / args.rate, self.on_tick)

    def centre(self, row, col):
        return self.ox + (col + 0.5) * self.res, self.oy + (self.rows - 1 - row + 0.5) * self.res

    def cell(self, x, y):
        return self.rows - 1 - math.floor((y - self.oy) / self.res), math.floor((x - self.ox) / self.res)

    def on_cmd(self, msg) -> None:
        t = msg.twist if self.args.stamped else msg
        self.v, self.w = t.linear.x, t.angular.z
        self.cmd_at = time.monotonic()
        self.last_cmd = [t.linear.x, t.linear.y, t.angular.z]

    def on_tick(self) -> None:
        now = time.monotonic()
        dt, self.t_last = now - self.t_last, now
        v, w = (self.v, self.w) if now - self.cmd_at <= self.args.cmd_timeout else (0.0, 0.0)
        if abs(w) < 1e-9:
            dx, dy = v * dt * math.cos(self.yaw), v * dt * math.sin(self.yaw)
        else:
            dx = v / w * (math.sin(self.yaw + w * dt) - math.sin(self.yaw))
            dy = -v / w * (math.cos(self.yaw + w * dt) - math.cos(self.yaw))
        r, c = self.cell(self.x + dx, self.y + dy)
        if 0 <= r < self.rows and 0 <= c < self.cols and (r, c) not in self.occupied:
            self.x, self.y = self.x + dx, self.y + dy
        self.yaw = math.atan2(math.sin(self.yaw + w * dt), math.cos(self.yaw + w * dt))
        odom = Odometry()
        odom.header.frame_id, odom.child_frame_id = "odom", "base_link"
        odom.header.stamp = self.get_clock().now().to_msg()
        odom.pose.pose.position.x, odom.pose.pose.position.y = self.x, self.y
        odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = math.sin(self.yaw / 2), math.cos(self.yaw / 2)
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = v, w
        self.odom_pub.publish(odom)

    def report(self) -> dict:
        return {"x": self.x, "y": self.y, "yaw": self.yaw, "cell": list(self.cell(self.x, self.y)),
                "last_cmd": self.last_cmd}


def main(argv=None) -> int:
    args = parse_args(argv if argv is not None else sys.argv[1:])
    stop = {"flag": False}
    signal.signal(signal.SIGINT, lambda *_: stop.update(flag=True))
    signal.signal(signal.SIGTERM, lambda *_: stop.update(flag=True))
    ctx = Context()
    rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    node = StandInRobot(args, ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    try:
        while ctx.ok() and not stop["flag"]:
            executor.spin_once(timeout_sec=0.05)
    except ExternalShutdownException:
        pass
    print(json.dumps(node.report()), flush=True)
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    return 0


if __name__ == "__main__":
    sys.exit(main())
