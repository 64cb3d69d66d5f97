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

"""``sim_node`` and ``agent_node`` in the nav worlds (``world: nav_stage1`` .. ``nav_stage4``): the shared
adapters (:mod:`.adapters`) with :mod:`.nav`'s controllers; their ``main`` picks these.

:class:`NavSimNode` publishes /odom (+ /tf), /scan (frame ``base_scan``), /bumper, /obstacles, /goal_pose and
/map (latched, frame ``map_frame``) and /clock, and steps on /cmd_vel (``realtime``: every ``dt`` on the newest,
a new goal as each episode ends); :class:`NavAgentNode` drives a trained
policy from /odom, /scan (any angles that hold the policy's beams), /bumper and /goal_pose, lock-step or
(``realtime``, a robot) on a ``dt`` timer.  Topics and commands: docs/ros.md, "The nav worlds".
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import LaserScan, Range

from . import compat, qos
from .adapters import AgentAdapter, SimAdapter
from .arena_nodes import LaserTopics, _ns
from .convert import occupancy_grid, pose_of, pose_stamped, yaw_to_quaternion
from .nav import NavAgentController, NavSim, beam_indices, nav_agent_config

LASER_FRAME = "base_scan"       # TB3's (REP-103: x ahead, angles counter-clockwise)


class NavSimNode(LaserTopics, SimAdapter):
    """The nav world's simulator (see the module docstring)."""

    @classmethod
    def configure(cls, params):
        """The world (a bad parameter: one line before ROS starts)."""
        return NavSim(params["world"], params["seed"], params["episode_seeds"], params["stepping"] == "realtime")

    def make_world(self) -> None:
        self.sim = self.setup
        self.config = c = self.sim.config
        self.tick_s = c.dt
        self.cmd_topic = self.resolve_topic_name("cmd_vel")
        inc = 2.0 * math.pi / c.beams
        self._scan = LaserScan(angle_min=0.0, angle_increment=inc, angle_max=inc * (c.beams - 1), range_min=0.0,
                               range_max=float(c.max_range), scan_time=float(c.dt))
        self._scan.header.frame_id = LASER_FRAME
        r = float(c.robot_radius)
        self._bumper = Range(radiation_type=Range.INFRARED, field_of_view=2.0 * math.pi, min_range=r, max_range=r)
        self._bumper.header.frame_id = self.params["base_frame"]

    def make_topics(self) -> None:
        self.make_laser_topics()
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", qos.LATCHED)
        self.create_publisher(OccupancyGrid, "map", qos.LATCHED).publish(
            occupancy_grid(self.sim.walls(), self.params["map_frame"]))

    def static_transforms(self) -> list[tuple[str, str]]:
        return super().static_transforms() + [(self.params["base_frame"], LASER_FRAME)]

    def reset_readers(self) -> list:
        return super().reset_readers() + [self.scan_pub]

    def start_line(self) -> str:
        p, c = self.params, self.config
        seeds = "one sequence, as gridnav train" if self.sim.sequence else "episode i: seed + i"
        wait = "waiting for /reset_world" if self.lockstep else \
            f"episodes of at most {c.max_steps} steps, the first once /cmd_vel has a publisher"
        return (f"world {p['world']} ({c.beams} beams to {c.max_range:g} m, dt {c.dt:g} s), {p['stepping']}, seed "
                f"{p['seed']} ({seeds}), /cmd_vel {'TwistStamped' if self.stamped else 'Twist'} "
                f"(distro {compat.ros_distro()}); {wait}")

    # ------------------------------------------------------------- commands
    def command(self, vx: float, vy: float, wz: float):
        c = self.config
        cmd, limited = self.sim.command(vx, vy, wz)
        if cmd is None:
            self.log("warning", "ignoring a /cmd_vel with NaN, infinite or huge values", 5.0)
            return None
        if limited:
            self.log("warning", f"/cmd_vel limited to the robot's {c.min_speed:g}..{c.max_speed:g} m/s, "
                                f"±{c.max_yaw_rate:g} rad/s (linear.y dropped)", 5.0)
        if self.lockstep and (not self.sim.started or self.sim.ended):
            self.log("info", "the episode has ended: /cmd_vel ignored until /reset_world"
                     if self.sim.started else "no episode yet: /cmd_vel ignored until /reset_world", 5.0)
            return None
        return cmd

    def step(self, cmd) -> None:
        self.sim.step(*cmd)
        self._publish()

    def tick(self, cmd) -> None:
        """Realtime: a step of the newest command; where the episode has ended the next one (its /goal_pose), the
        first once /cmd_vel has a publisher.
        """
        if not self.sim.started and not self.count_publishers(self.cmd_topic):
            return
        if self.sim.tick(cmd):
            self._latest = None             # (a command for the episode that has ended)
            self._publish_goal()
        elif self.sim.ended:
            self.get_logger().info(f"{self.sim.end_line()}: a new goal at the next step")
        self._publish()

    def reset_world(self) -> str:
        self.sim.reset()
        self._publish_goal()
        self._publish()
        return self.sim.where()

    def _publish_goal(self) -> None:
        gx, gy = self.sim.nav.goal[0]
        self.goal_pub.publish(pose_stamped(self.params["map_frame"], (gx, gy, 0.0), self.sim.stamp_ns))

    def _publish(self) -> None:
        """/clock, /odom (/tf), /scan, /obstacles, /bumper of the world now."""
        nav, stamp = self.sim.nav, self.sim.stamp_ns
        x, y, yaw = nav.pose[0]
        _, _, qz, qw = yaw_to_quaternion(float(yaw))
        v, w = nav.command[0]
        sec, nsec = self.publish_state(stamp, float(x), float(y), qz, qw, (float(v), 0.0, float(w)))
        self.publish_laser(sec, nsec, nav.ranges[0], stamp if nav.collided[0] else None,
                           [(cx, cy, 2.0 * r) for cx, cy, r in nav.circles[0]])


class NavAgentNode(AgentAdapter):
    """The nav world's agent (see the module docstring)."""

    TICK_S = 0.05
    RESET_FALLBACK = "reset_world"

    @classmethod
    def configure(cls, params):
        """The policy and the world (a bad one: one line before ROS starts)."""
        return nav_agent_config(params)

    def make_controller(self) -> NavAgentController:
        return NavAgentController(self.params, self.setup, self)

    def make_inputs(self) -> None:
        self._beams: dict[tuple, np.ndarray | None] = {}
        if self.controller.realtime:
            self.create_timer(self.controller.config.dt, self.guard(lambda: self.tell(self.controller.on_control)),
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.odom_sub = self.create_subscription(Odometry, "odom", self.guard(self._on_odom), qos.STATE)
        self.create_subscription(LaserScan, "scan", self.guard(self._on_scan), qos.STATE)
        self.create_subscription(Range, "bumper", self.guard(self._on_bumper), qos.STATE)
        self.create_subscription(PoseStamped, "goal_pose", self.guard(self._on_goal), qos.LATCHED)

    def state_publishers(self) -> int:
        return self.count_publishers(self.odom_sub.topic_name)

    def start_line(self) -> str:
        cfg, c = self.setup
        realtime = f", realtime: an episode per new /goal_pose, a step every {c.dt:g} s" if self.controller.realtime \
            else ", lockstep"
        what = f"(train, seed {cfg.seed})" if self.controller.learn else f"(eval) of {cfg.policy}"
        return (f"{cfg.algo} {what} in {self.params['world']} ({cfg.env}){realtime}, "
                f"{self.params['episodes']} episodes of at most {c.max_steps} steps")

    # ------------------------------------------------------------ callbacks
    def _on_odom(self, msg: Odometry) -> None:
        self.tell(self.controller.on_odom, _ns(msg.header.stamp), pose_of(msg.pose.pose), msg.header.stamp)

    def _on_scan(self, msg: LaserScan) -> None:
        c = self.controller.config
        key = (msg.angle_min, msg.angle_increment, len(msg.ranges))
        if key not in self._beams:
            self._beams[key] = beam_indices(*key, c.beams)
        idx = self._beams[key]
        if idx is None:
            self.log("warning", f"ignoring a /scan of {len(msg.ranges)} ranges from {msg.angle_min:g} rad "
                                f"{msg.angle_increment:g} apart (the policy sees {c.beams} beams 2π/{c.beams} apart "
                                "from straight ahead)", 5.0)
            return
        ranges = np.nan_to_num(np.asarray(msg.ranges, dtype=np.float32)[idx], nan=c.max_range, posinf=c.max_range,
                               neginf=0.0)     # REP-117: NaN no return, +inf out of range, -inf too close
        self.tell(self.controller.on_scan, _ns(msg.header.stamp), np.minimum(ranges, np.float32(c.max_range)))

    def _on_bumper(self, msg: Range) -> None:
        self.tell(self.controller.on_bumper, _ns(msg.header.stamp), msg.range == -math.inf)

    def _on_goal(self, msg: PoseStamped) -> None:
        frame = msg.header.frame_id.lstrip("/")
        if frame != self.params["map_frame"]:
            self.log("warning", f"ignoring a /goal_pose in frame {frame!r} (the nav world's goals are in "
                                f"{self.params['map_frame']!r})", 5.0)
            return
        p = msg.pose.position
        self.tell(self.controller.on_goal, _ns(msg.header.stamp), p.x, p.y)
