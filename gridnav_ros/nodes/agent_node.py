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

"""``agent_node``: the learner and controller, using only what a real robot offers.

Run: ``ros2 run gridnav_ros agent_node --ros-args --params-file config/train.yaml``
(or ``python -m gridnav_ros.nodes.agent_node``).  In: ``/map``, ``/goal_pose`` (latched), the pose on
``pose_topic``, ``trainer/run_dir``; out: ``/cmd_vel``, ``agent/episode_result``, ``agent/policy``
(latched) and the RViz views; the ``reset_world`` client and the ``agent/finish`` service.  The
episode logic is :class:`~gridnav_ros.nodes.agent_control.AgentController` (no rclpy); this node is
the adapter every world's agent shares (:class:`~gridnav_ros.nodes.adapters.AgentAdapter`) with the
grid world's inputs and views (the arena's: :class:`~gridnav_ros.nodes.arena_nodes.ArenaAgentNode`).
Every interface, the stepping, the episodes and the safety stops: ``docs/ros.md``.
"""

from __future__ import annotations

import time
from typing import Sequence

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid

from ..core.base.errors import ConfigError
from . import compat, qos
from .adapters import AgentAdapter
from .agent_control import AgentController, agent_config
from .common import argv_world_family, run_node
from .convert import occupancy_from_message, stamp_seconds
from .episode import ObservedPose
from .pose_source import FrameResolver, PoseSource

CLOCK_WAIT_S = 5.0      # use_sim_time: warn when no /clock came within this


class AgentNode(AgentAdapter):
    """The grid worlds' agent: /map, /goal_pose and a pose in; the RViz view out (see the module docstring)."""

    @classmethod
    def configure(cls, params):
        """The training config (eval: a policy file that loads), checked before ROS starts."""
        return agent_config(params)

    def make_controller(self) -> AgentController:
        self._control_timer = None      # (the controller may start the realtime loop at once)
        return AgentController(self.params, self.setup, self, time.monotonic())

    def make_inputs(self) -> None:
        p = self.params
        self._started = time.monotonic()
        self._clock_warned = False
        self.viz_pubs = None        # /policy_markers, /value_map, /greedy_path, /trajectory: at first use
        self._markers: dict = {}    # viz.policy_markers' kept markers, for the cells of _marker_frame
        self._marker_frame = None
        self._trajectory = None     # viz.TrajectoryPath, at first use
        self.create_subscription(OccupancyGrid, "map", self.guard(self._on_map), qos.LATCHED)
        self.create_subscription(PoseStamped, "goal_pose", self.guard(self._on_goal), qos.LATCHED)
        self.frames = FrameResolver(self, p["map_frame"])
        self.pose_source = PoseSource(self, self.resolve_topic_name(p["pose_topic"]), p["pose_type"],
                                      self.frames, self._on_pose, self.guard)
        if not self.controller.lockstep:
            self.start_control_loop()

    def state_publishers(self) -> int:
        return self.pose_source.publisher_count()

    def start_line(self) -> str:
        p = self.params
        return f"{p['algorithm']} ({p['mode']}), robot {p['robot']}, {p['stepping']}, {p['episodes']} episodes"

    # ------------------------------------------------------------ callbacks
    def _on_graph_check(self) -> None:
        super()._on_graph_check()
        self.pose_source.check()

    def _on_map(self, msg: OccupancyGrid) -> None:
        try:
            values, frame = occupancy_from_message(msg)
        except ConfigError as exc:
            self.log("error", f"ignoring /map: {exc}", 5.0)
            return
        if msg.header.frame_id and msg.header.frame_id != self.params["map_frame"]:
            self.log("warning", f"/map is in frame '{msg.header.frame_id}', not map_frame "
                                f"'{self.params['map_frame']}': poses and goals are taken in /map's frame", 30.0)
        self.tell(self.controller.on_map, values, frame)

    def _on_goal(self, msg: PoseStamped) -> None:
        p = msg.pose.position
        goal = self.frames.to_map(msg.header.frame_id, (p.x, p.y, 0.0), "a /goal_pose")
        if goal is not None:
            self.tell(self.controller.on_goal, goal[0], goal[1])

    def _on_pose(self, x: float, y: float, yaw: float, st) -> None:
        self.tell(self.controller.on_pose, ObservedPose(x, y, yaw, st, stamp_seconds(st)))

    def _on_tick(self) -> None:
        super()._on_tick()
        if not self._clock_warned and not self.controller.lockstep \
                and time.monotonic() - self._started > CLOCK_WAIT_S and self.ros_time() == 0.0:
            self._clock_warned = True      # realtime, use_sim_time true, and no /clock came
            self.get_logger().warning(f"use_sim_time is true but no /clock arrived in {CLOCK_WAIT_S:g} s: "
                                      "ROS time stands still (the realtime control loop cannot run); "
                                      "start the sim's /clock or set use_sim_time:=false")

    def _on_control(self) -> None:
        self.tell(self.controller.on_control)

    # ---------------------------------------- AgentPort: the view and the realtime loop
    def _viz(self):
        if self.viz_pubs is None:
            from nav_msgs.msg import Path as PathMsg

            markers = compat.optional_message("visualization_msgs", "MarkerArray")
            if markers is None:
                self.get_logger().info("visualization_msgs is not installed: no /policy_markers")
            self.viz_pubs = {name: self.create_publisher(kind, name, qos.LATCHED) for name, kind in (
                ("policy_markers", markers), ("value_map", OccupancyGrid), ("greedy_path", PathMsg),
                ("trajectory", PathMsg)) if kind is not None}
        return self.viz_pubs

    def publish_view(self, view, frame) -> None:
        from . import viz

        pubs, now, fid = self._viz(), self.get_clock().now().to_msg(), self.params["map_frame"]
        if self._marker_frame != frame:
            self._marker_frame, self._markers = frame, {}        # a new map: new cells
        if "policy_markers" in pubs:
            pubs["policy_markers"].publish(viz.policy_markers(view, frame, fid, now, self._markers))
        pubs["value_map"].publish(viz.value_map(view, frame, fid, now))
        pubs["greedy_path"].publish(viz.path_message(view.path, fid, now))

    def publish_trajectory(self, poses) -> None:
        from . import viz

        if self._trajectory is None:
            self._trajectory = viz.TrajectoryPath()
        msg = self._trajectory.update(poses, self.params["map_frame"], self.get_clock().now().to_msg())
        self._viz()["trajectory"].publish(msg)

    def viz_watched(self) -> tuple[bool, bool]:
        pubs = self._viz()
        return (any(pubs[t].get_subscription_count() > 0 for t in ("policy_markers", "value_map", "greedy_path")
                    if t in pubs),
                pubs["trajectory"].get_subscription_count() > 0)

    def start_control_loop(self) -> None:
        if self._control_timer is None:
            self._control_timer = self.create_timer(self.params["control_period"] / 10.0,
                                                    self.guard(self._on_control))

    def ros_time(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``agent_node`` (world ``arena`` / ``arena_random``: :class:`~.arena_nodes.ArenaAgentNode`;
    ``nav_stage1`` .. ``nav_stage4``: :class:`~.nav_nodes.NavAgentNode`).
    """
    family = argv_world_family(argv, AgentNode)
    if family == "arena":
        from .arena_nodes import ArenaAgentNode

        return run_node(ArenaAgentNode, argv)
    if family == "nav":
        from .nav_nodes import NavAgentNode

        return run_node(NavAgentNode, argv)
    return run_node(AgentNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())


__all__ = ["AgentNode", "main"]
