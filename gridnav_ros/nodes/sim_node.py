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

"""``sim_node``: the grid world and its robot, behind the topics a real robot has.

Run: ``ros2 run gridnav_ros sim_node --ros-args --params-file config/train.yaml``
(or ``python -m gridnav_ros.nodes.sim_node``).  In: ``/cmd_vel``, ``/initialpose``; out: ``/map`` and
``/goal_pose`` (latched), ``/odom``, ``/clock``, ``/tf``; the ``/reset_world`` service.  The dynamics
are the core world's (:func:`gridnav_ros.core.training.factory.build_world`, seeded with ``seed``, its
generator used only by resets and moves, in ``gridnav train``'s order), stepped ``lockstep`` (one
command, one step, answered at once) or ``realtime``.  The node is the simulator adapter every world
shares (:class:`~gridnav_ros.nodes.adapters.SimAdapter`) with the grid world's model and topics (the
arena's: :class:`~gridnav_ros.nodes.arena_nodes.ArenaSimNode`).  Interfaces and stepping:
``docs/ros.md``.
"""

from __future__ import annotations

import math
from typing import Sequence

from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid

from ..core.training.factory import build_world
from ..core.worlds.grid import WALL
from ..core.worlds.pool import describe_state
from . import compat, qos
from .common import argv_world_family, run_node
from .convert import NS_PER_S, occupancy_grid, pose_of, pose_stamped, yaw_to_quaternion
from .params import train_config
from .robots import ZERO, Command, CommandKind, RobotKind, Velocity, make_model
from .adapters import SimAdapter
from .worlds import map_frame

TICKS_PER_PERIOD = 10       # realtime: odometry messages per control period


class SimNode(SimAdapter):
    """The grid world's simulator (see the module docstring)."""

    @classmethod
    def configure(cls, params):
        """The world the sim runs (a bad world, map or endpoint: one line before ROS starts)."""
        return build_world(train_config(params))

    def make_world(self) -> None:
        p = self.params
        self.robot = RobotKind(p["robot"])
        self.world = self.setup
        self.frame = map_frame(self.world.grid)
        self.model = make_model(self.world, self.frame, p["control_period"])
        self.period_ns = int(round(p["control_period"] * NS_PER_S))
        self.tick_s = self.period_ns / NS_PER_S / TICKS_PER_PERIOD
        self.time_ns = 0
        self._poses = [self._pose_entry(s) for s in range(self.world.n_states)]
        self._tick = 0
        self._velocity = ZERO

    @property
    def v_max(self) -> float:
        """The speed cap (m/s): max_linear_speed, or twice one cell per period (settable at run time)."""
        return self.params["max_linear_speed"] or 2.0 * self.model.v_nominal

    @property
    def w_max(self) -> float:
        return self.params["max_angular_speed"] or 2.0 * getattr(self.model, "w_nominal", 0.0)

    def _pose_entry(self, s: int) -> tuple[float, float, float, float]:
        x, y, yaw = self.model.pose(s)
        _, _, qz, qw = yaw_to_quaternion(yaw)
        return x, y, qz, qw

    def make_topics(self) -> None:
        """/map and /goal_pose (latched, published once), /initialpose."""
        p, grid = self.params, self.world.grid
        self.map_pub = self.create_publisher(OccupancyGrid, "map", qos.LATCHED)
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", qos.LATCHED)
        self.create_subscription(PoseWithCovarianceStamped, "initialpose",
                                 self.guard(self._on_initial_pose), qos.POSE_INPUT)
        self.map_pub.publish(occupancy_grid(grid, p["map_frame"], self.time_ns))
        goal_state = self.world.state_of(grid.goal)
        self.goal_pub.publish(pose_stamped(p["map_frame"], self.model.pose(goal_state), self.time_ns))

    def start_line(self) -> str:
        p, g = self.params, self.world.grid
        return (f"world {self.world.name} ({g.rows}x{g.cols}, {g.resolution} m cells), robot "
                f"{self.robot.value}, {p['stepping']}, control period {p['control_period']} s, "
                f"start {g.start}, goal {g.goal}, /cmd_vel {'TwistStamped' if self.stamped else 'Twist'} "
                f"(distro {compat.ros_distro()})")

    def _publish_state(self, twist: Velocity) -> None:
        """/clock, then /odom (and /tf) for the world's current state."""
        self.publish_state(self.time_ns, *self._poses[self.world.state], twist)

    # ------------------------------------------------------------- commands
    def command(self, vx: float, vy: float, wz: float) -> Command | None:
        if not (math.isfinite(vx) and math.isfinite(vy) and math.isfinite(wz)):
            self.get_logger().warning("ignoring a /cmd_vel with NaN or infinite values",
                                      throttle_duration_sec=5.0)
            return None
        capped = self.model.cap(vx, vy, wz, self.v_max, self.w_max)
        if capped[0] != vx or capped[2] != wz or (self.robot is RobotKind.HOLONOMIC and capped[1] != vy):
            self.get_logger().warning(f"/cmd_vel above the caps ({self.v_max:.3g} m/s, "
                                      f"{self.w_max:.3g} rad/s) was limited", throttle_duration_sec=5.0)
        cmd = self.model.decode(*capped)
        if cmd.kind is CommandKind.UNAVAILABLE:
            self.get_logger().warning(f"world {self.world.name} has no move in the direction of "
                                      f"this /cmd_vel: ignored", throttle_duration_sec=5.0)
        return None if self.lockstep and cmd.kind is not CommandKind.MOVE else cmd   # (a stop is no step)

    def step(self, command: Command) -> None:
        self._lockstep_move(command.action)

    def _move(self, action: int) -> Velocity:
        """One world step of ``action``; the velocity of the motion."""
        s = self.world.state
        s2 = self.world.step(action)[0]
        return self.model.motion(s, action, s2)

    def _lockstep_move(self, action: int) -> None:
        """One world step and one control period of sim time, then publish."""
        twist = self._move(action)
        self.time_ns += self.period_ns
        self._publish_state(twist)

    def tick(self, command: Command | None) -> None:
        """A tenth of a control period; every tenth tick one world step of the fresh command."""
        self._tick += 1
        self.time_ns += self.period_ns // TICKS_PER_PERIOD
        if self._tick % TICKS_PER_PERIOD == 0:
            moving = command is not None and command.kind is CommandKind.MOVE
            self._velocity = self._move(command.action) if moving else ZERO
        self._publish_state(self._velocity)

    # ---------------------------------------------------- placing the robot
    def _on_initial_pose(self, msg: PoseWithCovarianceStamped) -> None:
        frame = msg.header.frame_id.lstrip("/")
        if frame and frame != self.params["map_frame"]:
            self.get_logger().warning(f"/initialpose in frame {frame!r}, not "
                                      f"{self.params['map_frame']!r}: ignored")
            return
        x, y, yaw = pose_of(msg.pose.pose)
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            self.get_logger().warning(f"/initialpose ({x}, {y}, yaw {yaw}) is not finite: ignored",
                                      throttle_duration_sec=5.0)
            return
        s = self.model.state_at(x, y, yaw)
        if s is None:
            self.get_logger().warning(f"/initialpose ({x:.3f}, {y:.3f}) is off the map: ignored")
            return
        cell = self.world.cell_of(s)
        if self.world.grid.cells[cell] == WALL:
            self.get_logger().warning(f"/initialpose cell {cell} is an obstacle: ignored")
            return
        self.world.state = s
        self.get_logger().info(f"robot placed at {self._where(s)}")

    def reset_world(self) -> str:
        s, _ = self.world.reset()
        self._velocity = ZERO
        self._publish_state(ZERO)
        return f"robot at {self._where(s)}"

    def _where(self, s: int) -> str:
        d = describe_state(self.world, s)
        x, y, yaw = self.model.pose(s)
        heading = f" heading {d['heading']}" if "heading" in d else ""
        return (f"cell {tuple(d['cell'])}{heading}: x={x:.3f} y={y:.3f} yaw={yaw:.3f} "
                f"(frame {self.params['map_frame']})")


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``sim_node`` (world ``arena`` / ``arena_random``: :class:`~.arena_nodes.ArenaSimNode`;
    ``nav_stage1`` .. ``nav_stage4``: :class:`~.nav_nodes.NavSimNode`).
    """
    family = argv_world_family(argv, SimNode)
    if family == "arena":
        from .arena_nodes import ArenaSimNode

        return run_node(ArenaSimNode, argv)
    if family == "nav":
        from .nav_nodes import NavSimNode

        return run_node(NavSimNode, argv)
    return run_node(SimNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
