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

"""A stand-in TurtleBot3 burger in TB3's stage 1 or 2 room, with TB3's environment node, for the nav swap test.

Written from TurtleBot3's published numbers, sharing no code with gridnav_ros (only rclpy and the
message packages): the room's inner faces at +-1.85 m (turtlebot3_square: 4 m walls 0.15 m thick at
+-1.925 m), stage 2's four cylinders of radius 0.15 m at (+-0.6, +-0.6).

* The base: a unicycle integrated here by the midpoint rule at ``--rate`` Hz, the command clipped to the
  burger's 0.22 m/s and 2.84 rad/s, stopped after ``--cmd-timeout`` s without one; a body of 0.08 m that
  walls stop (each tick integrates the wall-clock time since the last).  /cmd_vel of one type only (Twist,
  or TwistStamped with ``--stamped``).
* Odometry on /odom at ``--odom-rate`` Hz in frame ``--odom-frame`` (child ``base_footprint``), its origin the
  start pose (0, 0, 0), as Gazebo's.
* The laser: 24 samples from -pi counter-clockwise (angle_min -pi, as many real lasers), 0.12 .. 3.5 m, cast
  here from ``--laser-x`` m ahead of the centre (TB3's base_scan: -0.032), Gaussian noise ``--laser-noise``
  (TB3's 0.01), no return: +inf; at 5 Hz.
* The environment (TB3's ``environment_stage_1.py`` and ``respawnGoal.py``): a goal on /goal_pose (frame
  ``--odom-frame``, transient local) drawn as respawnGoal draws it; reached (within 0.2 m): a new one, one
  scan later; a collision (a range under 0.13 m): the robot held for ``--hold`` s, then back at the start
  and the same goal published again; ``--give-up`` s without the goal: the same.

On SIGINT/SIGTERM it prints one JSON line: goals reached, collisions, give-ups, goals published.

    python test/ros_nav_standin.py --stage 1 --seed 3
"""

from __future__ import annotations

import argparse
import json
import math
import random
import signal
import sys
import time

import rclpy
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import LaserScan

ROOM = 1.85                     # the walls' inner faces
PILLARS = ((0.6, 0.6), (0.6, -0.6), (-0.6, 0.6), (-0.6, -0.6))
PILLAR_R = 0.15
BODY_R = 0.08                   # the body walls stop (the laser's 0.13 m rule comes first)
V_MAX, W_MAX = 0.22, 2.84
SAMPLES, RANGE_MIN, RANGE_MAX = 24, 0.12, 3.5
SCAN_HZ = 5.0
GOAL_R, CRASH_R = 0.2, 0.13


def parse_args(argv):
    p = argparse.ArgumentParser()
    p.add_argument("--stage", type=int, choices=(1, 2), default=1)
    p.add_argument("--rate", type=float, default=50.0, help="kinematics, Hz")
    p.add_argument("--odom-rate", type=float, default=30.0)
    p.add_argument("--odom-frame", default="wheel_odom")
    p.add_argument("--cmd-timeout", type=float, default=0.5)
    p.add_argument("--stamped", action="store_true")
    p.add_argument("--laser-x", type=float, default=-0.032)
    p.add_argument("--laser-noise", type=float, default=0.01)
    p.add_argument("--hold", type=float, default=0.6)
    p.add_argument("--give-up", type=float, default=100.0)
    p.add_argument("--seed", type=int, default=0)
    return p.parse_args(argv)


def ray(x, y, a, pillars):
    """Distance from (x, y) along heading ``a`` to the first wall or pillar."""
    c, s = math.cos(a), math.sin(a)
    hits = [t for t in ((ROOM - x) / c if c > 1e-12 else math.inf, (-ROOM - x) / c if c < -1e-12 else math.inf,
                        (ROOM - y) / s if s > 1e-12 else math.inf, (-ROOM - y) / s if s < -1e-12 else math.inf)]
    for px, py in pillars:
        bx, by = x - px, y - py
        b = bx * c + by * s
        disc = b * b - (bx * bx + by * by - PILLAR_R ** 2)
        if disc >= 0.0 and -b - math.sqrt(disc) > 0.0:
            hits.append(-b - math.sqrt(disc))
    return min(hits)


class StandInBurger(Node):
    def __init__(self, args, context) -> None:
        super().__init__("standin_burger", context=context)
        self.args = args
        self.pillars = PILLARS if args.stage == 2 else ()
        self.rng = random.Random(args.seed)
        self.x = self.y = self.yaw = 0.0
        self.v = self.w = 0.0
        self.cmd_at = -math.inf
        self.t = time.monotonic()
        self.held_until = None                          # a collision: frozen until then
        self.goal = None
        self.last_goal = (0.6, 0.0)                     # respawnGoal's first
        self.goal_due = None
        self.since_goal = 0.0
        self.stats = {"reached": 0, "collisions": 0, "give_ups": 0, "goals": 0}
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", latched)
        self.odom_pub = self.create_publisher(Odometry, "odom", 10)
        self.scan_pub = self.create_publisher(LaserScan, "scan", 10)
        self.create_subscription(TwistStamped if args.stamped else Twist, "cmd_vel", self.on_cmd, 10)
        self.ticks = 0
        self.new_goal()
        self.create_timer(1.0 / args.rate, self.on_tick)

    def new_goal(self) -> None:
        """respawnGoal.py's draw: a 0.1 m grid in [-1.2, 1.2], off the pillars' and the start's 0.4 m boxes
        and not within a 1 m box of the last goal.
        """
        while True:
            gx, gy = self.rng.randrange(-12, 13) / 10.0, self.rng.randrange(-12, 13) / 10.0
            if any(abs(gx - px) <= 0.4 and abs(gy - py) <= 0.4 for px, py in PILLARS + ((0.0, 0.0),)):
                continue
            if abs(gx - self.last_goal[0]) < 1.0 and abs(gy - self.last_goal[1]) < 1.0:
                continue
            break
        self.goal = self.last_goal = (gx, gy)
        self.publish_goal()

    def publish_goal(self) -> None:
        msg = PoseStamped()
        msg.header.frame_id, msg.header.stamp = self.args.odom_frame, self.get_clock().now().to_msg()
        msg.pose.position.x, msg.pose.position.y = self.goal
        msg.pose.orientation.w = 1.0
        self.goal_pub.publish(msg)
        self.stats["goals"] += 1
        self.since_goal = 0.0

    def on_cmd(self, msg) -> None:
        t = msg.twist if self.args.stamped else msg
        self.v, self.w = max(-V_MAX, min(V_MAX, t.linear.x)), max(-W_MAX, min(W_MAX, t.angular.z))
        self.cmd_at = self.t

    def blocked(self, x, y) -> bool:
        return abs(x) > ROOM - BODY_R or abs(y) > ROOM - BODY_R or \
            any(math.hypot(x - px, y - py) < PILLAR_R + BODY_R for px, py in self.pillars)

    def respawn(self) -> None:
        self.x = self.y = self.yaw = 0.0
        self.v = self.w = 0.0
        self.held_until = None
        self.publish_goal()

    def on_tick(self) -> None:
        now = time.monotonic()
        dt, self.t = min(now - self.t, 0.1), now
        self.ticks += 1
        self.since_goal += dt
        if self.held_until is not None:
            if self.t >= self.held_until:
                self.respawn()
        elif self.since_goal > self.args.give_up:
            self.stats["give_ups"] += 1
            self.respawn()
        else:
            v, w = (self.v, self.w) if self.t - self.cmd_at <= self.args.cmd_timeout else (0.0, 0.0)
            mid = self.yaw + 0.5 * w * dt
            nx, ny = self.x + v * dt * math.cos(mid), self.y + v * dt * math.sin(mid)
            if not self.blocked(nx, ny):
                self.x, self.y = nx, ny
            self.yaw = math.atan2(math.sin(self.yaw + w * dt), math.cos(self.yaw + w * dt))
        if self.goal_due is not None and self.t >= self.goal_due:
            self.goal_due = None
            self.new_goal()
        elif self.held_until is None and self.goal_due is None and \
                math.hypot(self.x - self.goal[0], self.y - self.goal[1]) < GOAL_R:
            self.stats["reached"] += 1
            self.goal_due = self.t + 1.0 / SCAN_HZ
        if self.ticks % max(1, round(self.args.rate / self.args.odom_rate)) == 0:
            self.publish_odom()
        if self.ticks % max(1, round(self.args.rate / SCAN_HZ)) == 0:
            self.publish_scan()

    def publish_odom(self) -> None:
        msg = Odometry()
        msg.header.frame_id, msg.child_frame_id = self.args.odom_frame, "base_footprint"
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.pose.pose.position.x, msg.pose.pose.position.y = self.x, self.y
        msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(self.yaw / 2), math.cos(self.yaw / 2)
        self.odom_pub.publish(msg)

    def publish_scan(self) -> None:
        inc = 2.0 * math.pi / SAMPLES
        lx, ly = self.x + self.args.laser_x * math.cos(self.yaw), self.y + self.args.laser_x * math.sin(self.yaw)
        ranges = []
        for i in range(SAMPLES):
            r = ray(lx, ly, self.yaw - math.pi + i * inc, self.pillars) + self.rng.gauss(0.0, self.args.laser_noise)
            ranges.append(math.inf if r > RANGE_MAX else max(r, RANGE_MIN))
        msg = LaserScan(angle_min=-math.pi, angle_increment=inc, angle_max=-math.pi + (SAMPLES - 1) * inc,
                        range_min=RANGE_MIN, range_max=RANGE_MAX, scan_time=1.0 / SCAN_HZ, ranges=ranges)
        msg.header.frame_id, msg.header.stamp = "base_scan", self.get_clock().now().to_msg()
        self.scan_pub.publish(msg)
        if self.held_until is None and min(ranges) < CRASH_R:          # TB3's getState
            self.stats["collisions"] += 1
            self.v = self.w = 0.0
            self.goal_due = None
            self.held_until = self.t + self.args.hold


def main(argv=None) -> int:
    args = parse_args(argv if argv is not None else sys.argv[1:])
    stop = {"flag": False}
    signal.signal(signal.SIGINT, lambda *_: stop.update(flag=True))
    signal.signal(signal.SIGTERM, lambda *_: stop.update(flag=True))
    ctx = Context()
    rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    node = StandInBurger(args, ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    try:
        while ctx.ok() and not stop["flag"]:
            executor.spin_once(timeout_sec=0.05)
    except ExternalShutdownException:
        pass
    print(json.dumps(node.stats), flush=True)
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    return 0


if __name__ == "__main__":
    sys.exit(main())
