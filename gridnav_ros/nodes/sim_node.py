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
(or ``python -m gridnav_ros.nodes.sim_node``).

=====================  ===================================  ====================================
interface              type                                 meaning
=====================  ===================================  ====================================
``/cmd_vel`` (in)      Twist, or TwistStamped when           one command = one action (see
                       ``enable_stamped_cmd_vel``            :mod:`gridnav_ros.nodes.robots`)
``/initialpose`` (in)  PoseWithCovarianceStamped             places the robot (cell/heading of the pose)
``/map``               OccupancyGrid, latched                0 free, 100 occupied, frame ``map``
``/goal_pose``         PoseStamped, latched                  centre of the goal cell
``/odom``              Odometry                              frame ``odom``, child ``base_link``
``/clock``             rosgraph_msgs/Clock                   sim time (for ``use_sim_time``)
``/tf``, ``/tf_static`` tf2_msgs/TFMessage                   odom → base_link, map → odom (identity);
                                                             only where tf2_msgs is installed
``/reset_world``       std_srvs/Trigger                      robot to the start (or a random free
                                                             cell); the response says where
=====================  ===================================  ====================================

The dynamics are the core world's (:func:`gridnav_ros.core.training.factory.build_world`,
seeded with ``seed``): walls, slip, wind, holes and cliffs behave exactly as in
``gridnav train``, and the world's generator is used only by ``/reset_world``
(``world.reset()``) and by moves (``world.step()``), in that order -- never at
start-up.

Stepping
--------
``lockstep``: every /cmd_vel that is a move advances the world one step and
sim time one ``control_period``, then publishes /clock, /odom (and /tf) at once.
A stop (zero Twist) or a NaN/inf command is not a step: nothing is published.
/odom is published only after a move or a reset, and /initialpose only
changes the state (the next /odom shows it), so a lock-step agent gets
exactly one odometry message per command.

``realtime``: a wall-clock timer fires ten times per ``control_period``; each
tick advances sim time by a tenth of the period and publishes /clock, /odom and
/tf, and every tenth tick applies the latest command if it is younger than
``cmd_vel_timeout`` -- one world step per control period (a held command keeps
moving the robot one cell per period; a stale one stops it).

/reset_world answers success=false and changes nothing while nothing
subscribes to /odom (the new odometry would be lost).

``world: arena`` or ``arena_random`` runs seed 004's moving-obstacle arena instead
(:mod:`gridnav_ros.nodes.arena_sim`: /scan, /bumper, /obstacles, /camera/image_raw).
"""

from __future__ import annotations

import math
import time
from typing import Sequence

from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, TransformStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.clock import Clock, ClockType
from rosgraph_msgs.msg import Clock as ClockMsg
from std_srvs.srv import Trigger

from ..core.training.factory import build_world
from ..core.worlds.grid import WALL
from ..core.worlds.pool import describe_state
from . import compat, qos
from .common import CmdVelMatcher, GridnavNode, node_class, run_node
from .convert import NS_PER_S, occupancy_grid, pose_of, pose_stamped, yaw_to_quaternion
from .params import sim_specs, train_config
from .robots import ZERO, CommandKind, RobotKind, Velocity, make_model
from .worlds import map_frame

NODE_NAME = "sim_node"
TICKS_PER_PERIOD = 10       # realtime: odometry messages per control period


class SimNode(GridnavNode):
    """The simulator (see the module docstring)."""

    NAME = NODE_NAME
    SPECS = staticmethod(sim_specs)

    @classmethod
    def configure(cls, params):
        """The world the sim runs (a bad world, map or endpoint: one line before ROS starts)."""
        return build_world(train_config(params))

    def __init__(self, context, argv: Sequence[str] = (), preflight=None) -> None:
        super().__init__(context, argv, preflight)
        p = self.params
        self.robot = RobotKind(p["robot"])
        self.world = self.setup
        self.frame = map_frame(self.world.grid)
        self.model = make_model(self.world, self.frame, p["control_period"])
        self.lockstep = p["stepping"] == "lockstep"
        self.period_ns = int(round(p["control_period"] * NS_PER_S))
        self.time_ns = 0
        self.stamped = p["enable_stamped_cmd_vel"]
        self._poses = [self._pose_entry(s) for s in range(self.world.n_states)]
        self._odom = self._odom_template()
        self._clock_msg = ClockMsg()
        self._latest = None
        self._latest_at = -math.inf
        self._odom_stamp = (0, 0)
        self._ignored = 0
        self._tick = 0
        self._velocity = ZERO
        self._make_interfaces()
        self._publish_static()
        self._log_start()

    @property
    def v_max(self) -> float:
        """The speed cap (m/s): max_linear_speed, or twice one cell per period (settable at run time)."""
        return self.params["max_linear_speed"] or 2.0 * self.model.v_nominal

    @property
    def w_max(self) -> float:
        return self.params["max_angular_speed"] or 2.0 * getattr(self.model, "w_nominal", 0.0)

    # ------------------------------------------------------------- set-up
    def _pose_entry(self, s: int) -> tuple[float, float, float, float]:
        x, y, yaw = self.model.pose(s)
        _, _, qz, qw = yaw_to_quaternion(yaw)
        return x, y, qz, qw

    def _odom_template(self) -> Odometry:
        msg = Odometry()
        msg.header.frame_id = self.params["odom_frame"]
        msg.child_frame_id = self.params["base_frame"]
        return msg

    def _make_interfaces(self) -> None:
        p = self.params
        self.map_pub = self.create_publisher(OccupancyGrid, "map", qos.LATCHED)
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", qos.LATCHED)
        self.odom_pub = self.create_publisher(Odometry, "odom", qos.STATE)
        self.clock_pub = self.create_publisher(ClockMsg, "/clock", qos.CLOCK) if p["publish_clock"] else None
        tf_type = compat.tf_message_type() if p["publish_tf"] else None
        self.tf_pub = self.tf_static_pub = None
        if tf_type is not None:
            self.tf_pub = self.create_publisher(tf_type, "/tf", qos.STATE)
            self.tf_static_pub = self.create_publisher(tf_type, "/tf_static", qos.LATCHED)
            self._tf = tf_type(transforms=[self._transform(p["odom_frame"], p["base_frame"])])
        elif p["publish_tf"]:
            self.get_logger().info("tf2_msgs is not installed: no /tf or /tf_static "
                                   "(/odom carries the odom -> base_link transform)")
        self.cmd_sub = self._subscribe_cmd_vel(self.stamped)
        self.create_subscription(PoseWithCovarianceStamped, "initialpose",
                                 self.guard(self._on_initial_pose), qos.POSE_INPUT)
        self.create_service(Trigger, "reset_world", self._on_reset)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if not self.lockstep:
            self.create_timer(self.period_ns / NS_PER_S / TICKS_PER_PERIOD, self.guard(self._on_tick),
                              clock=steady)
        self.cmd_types = CmdVelMatcher(self, self.cmd_sub.topic_name, self.stamped, publishers=True,
                                       switch=self._switch_cmd_vel)
        self.cmd_types.stamped = self.stamped
        self._pending_cmd_type: bool | None = None
        self.create_timer(1.0, self.guard(self._on_cmd_types), clock=steady)

    def _subscribe_cmd_vel(self, stamped: bool):
        return self.create_subscription(TwistStamped if stamped else Twist, "cmd_vel",
                                        self.guard(self._on_cmd_vel), qos.COMMAND)

    def _switch_cmd_vel(self, stamped: bool) -> None:
        """The publishers on /cmd_vel use the other type: take that one (see CmdVelMatcher).

        The old subscription is destroyed when the executor lets go of it; DDS refuses a
        second type on the topic until then, so the new one is made on the next tick.
        """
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

    def _transform(self, parent: str, child: str) -> TransformStamped:
        t = TransformStamped()
        t.header.frame_id = parent
        t.child_frame_id = child
        t.transform.rotation.w = 1.0
        return t

    def _publish_static(self) -> None:
        p = self.params
        grid = self.world.grid
        self.map_pub.publish(occupancy_grid(grid, p["map_frame"], self.time_ns))
        goal_state = self.world.state_of(grid.goal)
        self.goal_pub.publish(pose_stamped(p["map_frame"], self.model.pose(goal_state), self.time_ns))
        if self.tf_static_pub is not None:
            tf_type = type(self._tf)
            self.tf_static_pub.publish(tf_type(transforms=[self._transform(p["map_frame"], p["odom_frame"])]))
        self._publish_clock()

    def _log_start(self) -> None:
        p, g = self.params, self.world.grid
        self.get_logger().info(
            f"world {self.world.name} ({g.rows}x{g.cols}, {g.resolution} m cells), robot "
            f"{self.robot.value}, {p['stepping']}, control period {p['control_period']} s, "
            f"start {g.start}, goal {g.goal}, /cmd_vel {'TwistStamped' if self.stamped else 'Twist'} "
            f"(distro {compat.ros_distro()})")

    # ---------------------------------------------------------- publishing
    def _publish_clock(self) -> None:
        if self.clock_pub is not None:
            c = self._clock_msg.clock
            c.sec, c.nanosec = divmod(self.time_ns, NS_PER_S)
            self.clock_pub.publish(self._clock_msg)

    def _publish_state(self, twist: Velocity) -> None:
        """/clock, then /odom (and /tf) for the world's current state."""
        self._publish_clock()
        x, y, qz, qw = self._poses[self.world.state]
        msg = self._odom
        sec, nsec = divmod(self.time_ns, NS_PER_S)
        st = msg.header.stamp
        st.sec, st.nanosec = sec, nsec
        self._odom_stamp = (sec, nsec)
        pose = msg.pose.pose
        pose.position.x, pose.position.y = x, y
        pose.orientation.z, pose.orientation.w = qz, qw
        tw = msg.twist.twist
        tw.linear.x, tw.linear.y, tw.angular.z = twist
        self.odom_pub.publish(msg)
        if self.tf_pub is not None:
            t = self._tf.transforms[0]
            t.header.stamp.sec, t.header.stamp.nanosec = sec, nsec
            t.transform.translation.x, t.transform.translation.y = x, y
            t.transform.rotation.z, t.transform.rotation.w = qz, qw
            self.tf_pub.publish(self._tf)

    # ------------------------------------------------------------- commands
    def _on_cmd_vel(self, msg) -> None:
        t = msg.twist if isinstance(msg, TwistStamped) else msg
        vx, vy, wz = t.linear.x, t.linear.y, t.angular.z
        if not (math.isfinite(vx) and math.isfinite(vy) and math.isfinite(wz)):
            self.get_logger().warning("ignoring a /cmd_vel with NaN or infinite values",
                                      throttle_duration_sec=5.0)
            return
        capped = self.model.cap(vx, vy, wz, self.v_max, self.w_max)
        if capped[0] != vx or capped[2] != wz or (self.robot is RobotKind.HOLONOMIC and capped[1] != vy):
            self.get_logger().warning(f"/cmd_vel above the caps ({self.v_max:.3g} m/s, "
                                      f"{self.w_max:.3g} rad/s) was limited", throttle_duration_sec=5.0)
        cmd = self.model.decode(*capped)
        if cmd.kind is CommandKind.UNAVAILABLE:
            self.get_logger().warning(f"world {self.world.name} has no move in the direction of "
                                      f"this /cmd_vel: ignored", throttle_duration_sec=5.0)
        if self.lockstep:
            if cmd.kind is CommandKind.MOVE:
                why = self._not_the_answer(msg)
                if why:
                    self._ignored += 1
                    self.get_logger().warning(f"lockstep: ignored {self._ignored} /cmd_vel moves so far "
                                              f"(this one: {why})", throttle_duration_sec=5.0)
                    return
                self._lockstep_move(cmd.action)
            return
        self._latest, self._latest_at = cmd, time.monotonic()

    def _not_the_answer(self, msg) -> str | None:
        """Why a lock-step move does not answer the latest odometry (None: it does).

        A TwistStamped answers when its stamp is that odometry's (the agent copies
        it): anything else -- a flood, a stale or foreign command -- would change the
        run behind the agent's back, so it is dropped and counted.  A plain Twist
        carries nothing to tell (rclpy's EventsExecutor gives no publisher id): it is
        taken, which is why lock-step training is flood-proof only with TwistStamped.
        """
        if isinstance(msg, TwistStamped):
            st = msg.header.stamp
            return None if (st.sec, st.nanosec) == self._odom_stamp else \
                "its stamp is not the latest odometry's"
        return None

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

    def _on_tick(self) -> None:
        self._tick += 1
        self.time_ns += self.period_ns // TICKS_PER_PERIOD
        if self._tick % TICKS_PER_PERIOD == 0:
            cmd = self._latest
            fresh = cmd is not None and time.monotonic() - self._latest_at <= self.params["cmd_vel_timeout"]
            self._velocity = self._move(cmd.action) if fresh and cmd.kind is CommandKind.MOVE else ZERO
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

    def _on_reset(self, _request, response):
        if self.odom_pub.get_subscription_count() == 0:
            response.success = False
            response.message = "nothing subscribes to /odom yet: not reset (call again)"
            return response
        s, _ = self.world.reset()
        self._latest, self._velocity = None, ZERO
        self._publish_state(ZERO)
        response.success = True
        response.message = f"robot at {self._where(s)}"
        return response

    def _where(self, s: int) -> str:
        d = describe_state(self.world, s)
        x, y, yaw = self.model.pose(s)
        heading = f" heading {d['heading']}" if "heading" in d else ""
        return (f"cell {tuple(d['cell'])}{heading}: x={x:.3f} y={y:.3f} yaw={yaw:.3f} "
                f"(frame {self.params['map_frame']})")


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``sim_node`` (world ``arena`` / ``arena_random``: :mod:`.arena_sim_node`)."""
    return run_node(node_class(argv, sim_specs, SimNode, ".arena_sim_node", "ArenaSimNode", NODE_NAME), argv)


if __name__ == "__main__":
    raise SystemExit(main())
