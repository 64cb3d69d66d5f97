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
integrates unicycle kinematics itself (exact arcs at ``--rate`` Hz) with
actuation noise (``--noise``: each tick the executed v and w are the commanded
ones times ``1 + N(0, noise)``, seeded by ``--seed``), honours only linear.x and
angular.z, stops when the last command is older than ``--cmd-timeout``,
refuses to enter occupied cells (and ``--hidden`` ones the map does not show),
and publishes what a robot with a map server and a localiser would:

* ``/map`` (OccupancyGrid, transient local): built here from an ASCII map
  (``#`` occupied), bottom row first, origin ``--origin``; with ``--upsample K``
  each map cell becomes K x K cells of ``resolution / K`` (a finer SLAM-like map);
* ``/goal_pose`` (PoseStamped, transient local): centre of the ``G`` cell (not with
  ``--no-goal``: then the test sends the goal, as a user would);
* ``/odom`` (Odometry, odom → base_link) at ``--rate`` Hz; with ``--odom-at-start``
  the odom frame starts at the robot's start pose (0, 0, 0), as on a real base,
  and only ``--map-pose-topic`` (PoseWithCovarianceStamped in ``map``, what amcl
  publishes) gives the map pose;
* ``/clock`` with ``--clock-speed S``: sim time runs S times faster than the wall
  clock, every stamp and timeout in it (nodes use_sim_time).

It subscribes ``/cmd_vel`` (Twist, or TwistStamped with ``--stamped``), has
no ``/reset_world``, and on SIGINT prints its final pose, the last command
and how many ticks a wall stopped it as one JSON line on stdout.

    python test/ros_standin_robot.py --map maps/x.txt --resolution 0.2 --heading 0
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import time

import random

import rclpy
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rosgraph_msgs.msg import Clock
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
    p.add_argument("--noise", type=float, default=0.0, help="relative std of the executed v and w")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--odom-at-start", action="store_true", help="odom frame origin at the start pose")
    p.add_argument("--map-pose-topic", default="", help="publish the map pose here (PoseWithCovarianceStamped)")
    p.add_argument("--clock-speed", type=float, default=0.0, help="publish /clock, sim time this many times "
                   "faster than the wall clock (0: no /clock, wall time)")
    p.add_argument("--upsample", type=int, default=1, help="publish /map at resolution / K")
    p.add_argument("--hidden", type=int, nargs=2, action="append", default=[], metavar=("ROW", "COL"),
                   help="a blocked cell that /map shows free")
    return p.parse_args(argv)


class StandInRobot(Node):
    def __init__(self, args, context) -> None:
        super().__init__("standin_robot", context=context)
        rows = [r.strip() for r in open(args.map).read().splitlines() if r.strip()]
        self.rows, self.cols = len(rows), len(rows[0])
        self.res, (self.ox, self.oy) = args.resolution, args.origin
        self.occupied = {(r, c) for r, line in enumerate(rows) for c, ch in enumerate(line) if ch == "#"}
        self.blocked = self.occupied | {tuple(c) for c in args.hidden}
        self.rng = random.Random(args.seed)
        self.wall_ticks = 0

        def find(ch):
            return next((r, c) for r, line in enumerate(rows) for c, x in enumerate(line) if x == ch)

        self.x, self.y = self.centre(*find("S"))
        self.yaw = args.heading
        self.odom0 = (self.x, self.y, self.yaw) if args.odom_at_start else (0.0, 0.0, 0.0)
        self.sim_ns = 0                                  # --clock-speed: sim time (ns)
        self.v = self.w = 0.0
        self.cmd_at = -math.inf
        self.last_cmd = None
        self.args = args
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        k = max(1, args.upsample)
        grid = OccupancyGrid()
        grid.header.frame_id = "map"
        grid.info.resolution, grid.info.width, grid.info.height = self.res / k, self.cols * k, self.rows * k
        grid.info.origin.position.x, grid.info.origin.position.y = self.ox, self.oy
        grid.info.origin.orientation.w = 1.0
        grid.data = [100 if (self.rows - 1 - i // k, j // k) in self.occupied else 0
                     for i in range(self.rows * k) for j in range(self.cols * k)]
        self.create_publisher(OccupancyGrid, "map", latched).publish(grid)
        if not args.no_goal:
            goal = PoseStamped()
            goal.header.frame_id = "map"
            goal.pose.position.x, goal.pose.position.y = self.centre(*find("G"))
            goal.pose.orientation.w = 1.0
            self.create_publisher(PoseStamped, "goal_pose", latched).publish(goal)
        self.odom_pub = self.create_publisher(Odometry, "odom", 10)
        self.pose_pub = (self.create_publisher(PoseWithCovarianceStamped, args.map_pose_topic, 10)
                         if args.map_pose_topic else None)
        self.clock_pub = self.create_publisher(Clock, "clock", 10) if args.clock_speed > 0 else None
        self.create_subscription(TwistStamped if args.stamped else Twist, "cmd_vel", self.on_cmd, 10)
        self.t_last = self.now()
        speed = args.clock_speed if args.clock_speed > 0 else 1.0
        self.create_timer(1.0 / (args.rate * speed), self.on_tick)

    def now(self) -> float:
        """Seconds of this robot's clock: sim time with --clock-speed, else the wall clock."""
        return self.sim_ns * 1e-9 if self.args.clock_speed > 0 else time.monotonic()

    def stamp(self) -> Time:
        if self.args.clock_speed > 0:
            return Time(sec=self.sim_ns // 1_000_000_000, nanosec=self.sim_ns % 1_000_000_000)
        return self.get_clock().now().to_msg()

    def centre(self, row, col):
        return self.ox + (col + 0.5) * self.res, self.oy + (self.rows - 1 - row + 0.5) * self.res

    def cell(self, x, y):
        return self.rows - 1 - math.floor((y - self.oy) / self.res), math.floor((x - self.ox) / self.res)

    def on_cmd(self, msg) -> None:
        t = msg.twist if self.args.stamped else msg
        self.v, self.w = t.linear.x, t.angular.z
        self.cmd_at = self.now()
        self.last_cmd = [t.linear.x, t.linear.y, t.angular.z]

    def on_tick(self) -> None:
        if self.clock_pub is not None:      # fixed steps of sim time, announced on /clock
            self.sim_ns += int(round(1e9 / self.args.rate))
            self.clock_pub.publish(Clock(clock=self.stamp()))
        now = self.now()
        dt, self.t_last = now - self.t_last, now
        v, w = (self.v, self.w) if now - self.cmd_at <= self.args.cmd_timeout else (0.0, 0.0)
        if self.args.noise > 0.0:
            v *= 1.0 + self.rng.gauss(0.0, self.args.noise)
            w *= 1.0 + self.rng.gauss(0.0, self.args.noise)
        if abs(w) < 1e-9:
            dx, dy = v * dt * math.cos(self.yaw), v * dt * math.sin(self.yaw)
        else:
            dx = v / w * (math.sin(self.yaw + w * dt) - math.sin(self.yaw))
            dy = -v / w * (math.cos(self.yaw + w * dt) - math.cos(self.yaw))
        r, c = self.cell(self.x + dx, self.y + dy)
        if 0 <= r < self.rows and 0 <= c < self.cols and (r, c) not in self.blocked:
            self.x, self.y = self.x + dx, self.y + dy
        elif abs(v) > 0.0:
            self.wall_ticks += 1
        self.yaw = math.atan2(math.sin(self.yaw + w * dt), math.cos(self.yaw + w * dt))
        stamp = self.stamp()
        # odom pose: the map pose relative to the start pose (--odom-at-start), else the map pose
        x0, y0, yaw0 = self.odom0
        c0, s0 = math.cos(yaw0), math.sin(yaw0)
        ox, oy = c0 * (self.x - x0) + s0 * (self.y - y0), -s0 * (self.x - x0) + c0 * (self.y - y0)
        oyaw = self.yaw - yaw0
        odom = Odometry()
        odom.header.frame_id, odom.child_frame_id = "odom", "base_link"
        odom.header.stamp = stamp
        odom.pose.pose.position.x, odom.pose.pose.position.y = ox, oy
        odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = math.sin(oyaw / 2), math.cos(oyaw / 2)
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = v, w
        self.odom_pub.publish(odom)
        if self.pose_pub is not None:
            pose = PoseWithCovarianceStamped()
            pose.header.frame_id, pose.header.stamp = "map", stamp
            pose.pose.pose.position.x, pose.pose.pose.position.y = self.x, self.y
            pose.pose.pose.orientation.z = math.sin(self.yaw / 2)
            pose.pose.pose.orientation.w = math.cos(self.yaw / 2)
            self.pose_pub.publish(pose)

    def report(self) -> dict:
        return {"x": self.x, "y": self.y, "yaw": self.yaw, "cell": list(self.cell(self.x, self.y)),
                "last_cmd": self.last_cmd, "wall_ticks": self.wall_ticks}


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
