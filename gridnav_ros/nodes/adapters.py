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

"""The ROS adapters every world's nodes share: :class:`SimAdapter` (``sim_node``) and :class:`AgentAdapter`
(``agent_node``).  A world's node adds its model, controller and topics to one of them: the grid's
:class:`~gridnav_ros.nodes.sim_node.SimNode` and :class:`~gridnav_ros.nodes.agent_node.AgentNode`
(their docstrings describe the interfaces and the stepping), the arena's
:class:`~gridnav_ros.nodes.arena_nodes.ArenaSimNode` and :class:`~gridnav_ros.nodes.arena_nodes.ArenaAgentNode`.
"""

from __future__ import annotations

import json
import math
import time
from typing import Any, Sequence

from geometry_msgs.msg import TransformStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import String
from std_srvs.srv import Trigger

from . import compat, qos
from .common import RECORDER_NODE, CmdVelMatcher, GridnavNode
from .convert import NS_PER_S, twist_message
from .params import agent_specs, sim_specs
from .robots import Velocity


class RecorderWait:
    """A node's ``recorder_wait``: before the first message of its run on a topic it publishes, wait at
    most that many seconds until the message would reach recorder_node's bag -- this node's graph has a
    subscription of recorder_node on the topic and the publisher is matched to every subscription the
    graph has.  (A recorder subscribes once it has seen the publisher, so its side matches first: its
    recorder/ready says nothing of this side, where the first message is sent.)
    """

    def __init__(self, node: GridnavNode, seconds: float) -> None:
        self.node, self.seconds = node, seconds
        self.due = time.monotonic() + seconds if seconds else None

    def reached(self, publisher) -> bool:
        """Whether ``publisher``'s next message reaches the recorder, or the wait is over (said so)."""
        if self.due is None:
            return True
        infos = self.node.get_subscriptions_info_by_topic(publisher.topic_name)
        if any(i.node_name == RECORDER_NODE for i in infos) and publisher.get_subscription_count() >= len(infos):
            self.due = None
        elif time.monotonic() > self.due:
            self.due = None
            self.node.get_logger().warning(f"recorder_wait={self.seconds:g} s: {RECORDER_NODE} does not subscribe "
                                           f"to {publisher.topic_name}: going on (its bag may miss the start)")
        return self.due is None


class SimAdapter(GridnavNode):
    """What ``sim_node`` is in every world: ``/cmd_vel`` (in; the type its publishers use), ``/odom``,
    ``/clock``, ``/tf``, ``/tf_static``, ``/reset_world`` and the stepping.  A world's node
    defines ``make_world()`` (its model from ``self.setup``; ``tick_s``, the realtime timer's period),
    ``make_topics()`` (its own topics and latched messages), ``start_line()``, ``command(vx, vy, wz)``
    (its command of a /cmd_vel; None: ignored, said why, or no step in lock-step), and -- each publishing with
    :meth:`publish_state` -- ``step(command)`` (lock-step), ``reset_world()`` (where the robot is, in
    words) and ``tick(command)`` (realtime; None: no fresh command).
    """

    NAME = "sim_node"
    SPECS = staticmethod(sim_specs)

    def __init__(self, context, argv: Sequence[str] = (), preflight=None) -> None:
        super().__init__(context, argv, preflight)
        p = self.params
        self.lockstep = p["stepping"] == "lockstep"
        self.stamped = p["enable_stamped_cmd_vel"]
        self._latest: Any = None            # realtime: the latest command, and when it came
        self._latest_at = -math.inf
        self._state_stamp = (0, 0)          # the latest state's stamp: a lock-step command answers it
        self._ignored = 0
        self._clock_msg = ClockMsg()
        self._odom = Odometry()
        self._odom.header.frame_id = p["odom_frame"]
        self._odom.child_frame_id = p["base_frame"]
        self.tick_s = 0.0
        self._recorder = RecorderWait(self, p["recorder_wait"])
        self.make_world()
        self._make_interfaces()
        self.get_logger().info(self.start_line())

    def reset_readers(self) -> list:
        """The publishers of the state an agent steps on, each of which a reset waits to have a subscriber: /odom
        (a laser world's adds its /scan: an agent's subscriptions are matched here one by one, so /odom's says
        nothing of the next one).
        """
        return [self.odom_pub]

    def static_transforms(self) -> list[tuple[str, str]]:
        """The (parent, child) frames of /tf_static (identities)."""
        return [(self.params["map_frame"], self.params["odom_frame"])]

    # ------------------------------------------------------------- set-up
    def _make_interfaces(self) -> None:
        p = self.params
        self.make_topics()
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
        self.create_service(Trigger, "reset_world", self._on_reset)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if not self.lockstep:
            self.create_timer(self.tick_s, self.guard(self._on_tick), clock=steady)
        self.cmd_types = CmdVelMatcher(self, self.cmd_sub.topic_name, self.stamped, publishers=True,
                                       switch=self._switch_cmd_vel)
        self.cmd_types.stamped = self.stamped
        self._pending_cmd_type: bool | None = None
        self.create_timer(1.0, self.guard(self._on_cmd_types), clock=steady)
        if self.tf_static_pub is not None:
            self.tf_static_pub.publish(type(self._tf)(transforms=[self._transform(parent, child)
                                                                  for parent, child in self.static_transforms()]))
        self._publish_clock(0)

    def _transform(self, parent: str, child: str) -> TransformStamped:
        t = TransformStamped(child_frame_id=child)
        t.header.frame_id, t.transform.rotation.w = parent, 1.0
        return t

    def _subscribe_cmd_vel(self, stamped: bool):
        return self.create_subscription(TwistStamped if stamped else Twist, "cmd_vel",
                                        self.guard(self._on_cmd_vel), qos.COMMAND)

    def _switch_cmd_vel(self, stamped: bool) -> None:
        """The publishers on /cmd_vel use the other type: take it on the next tick (DDS refuses a second
        type on the topic until the executor has let go of the old subscription).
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

    # ---------------------------------------------------------- publishing
    def _publish_clock(self, stamp_ns: int) -> None:
        if self.clock_pub is not None:
            c = self._clock_msg.clock
            c.sec, c.nanosec = divmod(stamp_ns, NS_PER_S)
            self.clock_pub.publish(self._clock_msg)

    def publish_state(self, stamp_ns: int, x: float, y: float, qz: float, qw: float, twist) -> tuple[int, int]:
        """/clock, then /odom (and /tf) of a state at ``stamp_ns``; its stamp (sec, nanosec)."""
        sec, nsec = divmod(stamp_ns, NS_PER_S)
        self._state_stamp = (sec, nsec)
        self._publish_clock(stamp_ns)
        msg = self._odom
        st = msg.header.stamp
        st.sec, st.nanosec = sec, nsec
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
        return sec, nsec

    # ------------------------------------------------------------- commands
    def _on_cmd_vel(self, msg) -> None:
        t = msg.twist if isinstance(msg, TwistStamped) else msg
        command = self.command(t.linear.x, t.linear.y, t.angular.z)
        if command is None:
            return
        if not self.lockstep:
            self._latest, self._latest_at = command, time.monotonic()
        elif self._answers(msg):
            self.step(command)

    def _answers(self, msg) -> bool:
        """Whether a lock-step move answers the latest state: a TwistStamped with its stamp (the agent
        copies it; a flood, a stale or foreign command is dropped and counted), or any plain Twist --
        it carries nothing to tell, which is why lock-step training is flood-proof only with TwistStamped.
        """
        if not isinstance(msg, TwistStamped):
            return True
        st = msg.header.stamp
        if (st.sec, st.nanosec) == self._state_stamp:
            return True
        self._ignored += 1
        self.get_logger().warning(f"lockstep: ignored {self._ignored} /cmd_vel moves so far (this one: its "
                                  "stamp is not the latest odometry's)", throttle_duration_sec=5.0)
        return False

    def _on_tick(self) -> None:
        fresh = time.monotonic() - self._latest_at <= self.params["cmd_vel_timeout"]
        self.tick(self._latest if fresh else None)

    def _on_reset(self, _request, response):
        for pub in self.reset_readers():
            if pub.get_subscription_count() == 0:
                response.success = False
                response.message = f"nothing subscribes to {pub.topic_name} yet: not reset (call again)"
                return response
        if self.lockstep and not self._recorder.reached(self.odom_pub):
            response.success = False
            response.message = f"/odom does not reach {RECORDER_NODE} yet (recorder_wait): not reset (call again)"
            return response
        self._latest = None
        response.message = self.reset_world()
        response.success = True
        return response


class AgentAdapter(GridnavNode):
    """What ``agent_node`` is in every world: ``/cmd_vel`` (out; the type its subscribers take),
    ``agent/episode_result``, ``agent/policy``, ``agent/finish``, the ``reset_world`` client,
    ``trainer/run_dir``, the port of its controller (:class:`~gridnav_ros.nodes.episode.AgentPort`) and
    the stop.  A world's node defines ``make_controller()`` (its controller, this node its port),
    ``make_inputs()`` (what its agent observes), ``state_publishers()`` (how many publish the state it
    steps on) and ``start_line()``.
    """

    NAME = "agent_node"
    SPECS = staticmethod(agent_specs)
    TICK_S = 0.1            # the steady-clock housekeeping timer's period
    RESET_FALLBACK = ""     # the reset service when reset_service is '' ('': none, a robot)

    def __init__(self, context, argv: Sequence[str] = (), preflight=None) -> None:
        super().__init__(context, argv, preflight)
        p = self.params
        self.stamped = p["enable_stamped_cmd_vel"]
        self._messages: dict[Velocity, Any] = {}
        self.cmd_pub = None         # created once the subscribers' type is known (CmdVelMatcher)
        self.controller = self.make_controller()
        self.cmd_types = CmdVelMatcher(self, self.resolve_topic_name("cmd_vel"), self.stamped,
                                       publishers=False, switch=self._publish_cmd_vel_as)
        self.result_pub = self.create_publisher(String, "agent/episode_result", qos.RESULTS)
        self.policy_pub = self.create_publisher(String, "agent/policy", qos.LATCHED)
        self.make_inputs()
        self.run_dir_sub = self.create_subscription(String, "trainer/run_dir", self.guard(self._on_run_dir),
                                                    qos.LATCHED)
        self._recorder = RecorderWait(self, p["recorder_wait"])     # recorder/ready, then the first /cmd_vel reaches it
        self._recorder_started = self._recorder.due is None         # recorder/ready came, or none is waited for
        if not self._recorder_started:
            self.create_subscription(String, "recorder/ready", self.guard(self._on_recorder_ready), qos.LATCHED)
        self.create_service(Trigger, "agent/finish", self._on_finish)
        service = p["reset_service"] or self.RESET_FALLBACK
        self.reset_client = self.create_client(Trigger, service) if service else None
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.TICK_S, self.guard(self._on_tick), clock=steady)
        self.create_timer(0.5, self.guard(self._on_graph_check), clock=steady)
        self._on_graph_check()
        self.get_logger().info(f"{self.start_line()}; /cmd_vel: the type its subscribers take")

    # ------------------------------------------------------------ callbacks
    def _on_graph_check(self) -> None:
        self.cmd_types.check()

    def _on_run_dir(self, msg: String) -> None:
        self.controller.on_run_dir(msg.data)

    def _on_recorder_ready(self, _msg: String) -> None:
        if not self._recorder_started:
            self._recorder_started = True
            self.get_logger().info("recorder_node records the run: starting")

    def _on_tick(self) -> None:
        self.tell(self.controller.on_tick)

    def tell(self, call, *args) -> None:
        """``call(*args, now)`` of the controller; a call that kept the node busy (a learner built: seconds
        on a busy machine) is reported (``on_busy``), a fatal problem it found ends the node.
        """
        now = time.monotonic()
        call(*args, now)
        done = time.monotonic()
        if done - now > self.TICK_S:
            self.controller.on_busy(done)
        self._check_failed()

    def _on_finish(self, _request, response):
        response.success, response.message = self.controller.finish()
        return response

    def _check_failed(self) -> None:
        if self.controller.failed and not self.finished:
            self.fail(self.controller.failed)

    def _publish_cmd_vel_as(self, stamped: bool) -> None:
        """The /cmd_vel subscribers take ``stamped`` (TwistStamped) or Twist: publish that."""
        if self.cmd_pub is not None:
            self.destroy_publisher(self.cmd_pub)
        self.stamped = stamped
        self._messages.clear()
        self.cmd_pub = self.create_publisher(TwistStamped if stamped else Twist, "cmd_vel", qos.COMMAND)

    # ------------------------------------------------- AgentPort (for the controller)
    def cmd_ready(self) -> bool:
        return self.cmd_pub is not None

    def stamped_commands(self) -> bool:
        return self.stamped

    def send(self, velocity: Velocity, stamp: Any) -> None:
        if self.cmd_pub is None:
            return                  # nobody takes /cmd_vel yet: nothing would arrive
        msg = self._messages.get(velocity)
        if msg is None:
            msg = twist_message(*velocity, self.stamped, self.params["base_frame"])
            if len(self._messages) < 64:        # the lock-step commands: built once
                self._messages[velocity] = msg
        if self.stamped:
            msg.header.stamp = stamp if stamp is not None else self.get_clock().now().to_msg()
        self.cmd_pub.publish(msg)

    def request_reset(self) -> bool:
        if not self.reset_ready():
            return False
        self.reset_client.call_async(Trigger.Request()).add_done_callback(self.guard(self._on_reset_done))
        return True

    def _on_reset_done(self, future) -> None:
        try:
            res = future.result()
        except Exception as exc:  # noqa: BLE001 - a failed call is retried
            self.tell(self.controller.on_reset_answer, False, f"call failed: {exc}")
            return
        ok, message = (False, "no answer") if res is None else (bool(res.success), res.message)
        self.tell(self.controller.on_reset_answer, ok, message)

    def reset_ready(self) -> bool:
        return self.reset_client is not None and self.reset_client.service_is_ready()

    def recorder_ready(self) -> bool:
        if not self._recorder_started:
            if time.monotonic() <= self._recorder.due:
                return False
            self._recorder_started, self._recorder.due = True, None
            self.get_logger().warning(f"no recorder/ready in recorder_wait={self.params['recorder_wait']:g} s: "
                                      "starting without the recorder (its bag may miss the start)")
        return self.cmd_pub is None or self._recorder.reached(self.cmd_pub)

    def peers_ready(self) -> bool:
        return self.cmd_pub is not None and self.cmd_pub.get_subscription_count() > 0 \
            and self.state_publishers() > 0

    def trainer_seen(self) -> bool:
        return self.count_publishers(self.run_dir_sub.topic_name) > 0

    def publish_result(self, text: str) -> None:
        self.result_pub.publish(String(data=text))

    def policy_saved(self, path: str, episode: int) -> None:
        self.policy_pub.publish(String(data=json.dumps({"path": path, "episode": episode})))

    # ------------------------------------------------------------ stopping
    def on_stop(self, signal_name: str | None) -> None:
        self.controller.stop(signal_name)
        try:
            if self.cmd_pub is not None:
                self.cmd_pub.wait_for_all_acked(Duration(seconds=0.5))
            self.policy_pub.wait_for_all_acked(Duration(seconds=0.5))
        except Exception:  # noqa: BLE001 - best effort on the way out
            pass
