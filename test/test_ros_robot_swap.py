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

"""The real-robot swap: agent_node (eval) drives a stand-in differential-drive robot that is not sim_node.

The policy is trained headless with the core on the skid-steer world of the
same map; the stand-in (test/ros_standin_robot.py) integrates its own
kinematics, publishes /odom, /map and /goal_pose and has no /reset_world, so
the agent runs one episode for the latched goal from where the robot stands.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

pytest.importorskip("rclpy")

from geometry_msgs.msg import PoseStamped, Twist  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from gridnav_ros.core.agents import EpsilonSchedule, TabularAgent  # noqa: E402
from gridnav_ros.core.grid import load_map  # noqa: E402
from gridnav_ros.core.kinematic_world import KinematicGridWorld  # noqa: E402
from gridnav_ros.core.metrics import PolicyScorer  # noqa: E402
from gridnav_ros.core.train import train  # noqa: E402
from gridnav_ros.nodes import qos  # noqa: E402
from gridnav_ros.nodes.domain import lease_domain  # noqa: E402
from ros_harness import REPO, NodeProcess, Probe, node_env, write_params  # noqa: E402

MAP = ["S..#.", ".#...", "...#.", ".#...", "...#G"]
RES, ORIGIN = 0.2, (-1.0, 0.5)


def train_policy(map_file, out) -> int:
    """Dyna-Q on the skid-steer world of ``map_file`` until greedy-optimal; the optimal step count."""
    world = KinematicGridWorld(load_map(map_file), "step", arena_m=RES * len(MAP), max_steps=200, seed=0)
    agent = TabularAgent(world.n_states, world.n_actions, algorithm="dyna_q", n_planning=50, gamma=0.95,
                         epsilon=EpsilonSchedule("constant", 0.3), rng=np.random.default_rng(0))
    scorer = PolicyScorer(world, 0.95)
    recs = train(world, agent, 150, scorer=scorer)
    assert recs[-1].greedy_optimal, "the headless policy did not converge"
    agent.save(out)
    return scorer.optimal_steps


def test_agent_drives_a_standin_robot_to_the_goal(tmp_path):
    map_file = tmp_path / "m5.txt"
    map_file.write_text("\n".join(MAP) + "\n")
    policy = tmp_path / "q.npz"
    optimal = train_policy(map_file, policy)
    pfile = write_params(tmp_path / "agent.yaml", {"agent_node": {
        "world": "", "robot": "ssmr", "stepping": "realtime", "mode": "eval", "policy": str(policy),
        "reset_service": "", "control_period": 0.25, "episodes": 1, "max_steps": 40,
        "enable_stamped_cmd_vel": False}})
    with lease_domain() as lease:
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        results = probe.subscribe(String, "/agent/episode_result", qos.RESULTS)
        odom = probe.subscribe(Odometry, "/odom", qos.STATE)
        cmds = probe.subscribe(Twist, "/cmd_vel", qos.COMMAND)
        goal_pub = probe.node.create_publisher(PoseStamped, "/goal_pose", qos.LATCHED)
        robot = NodeProcess([sys.executable, str(REPO / "test" / "ros_standin_robot.py"), "--map",
                             str(map_file), "--resolution", str(RES), "--origin", *map(str, ORIGIN),
                             "--no-goal"], env)
        agent = NodeProcess.node("agent_node", env, pfile)
        probe.watch += [robot, agent]
        try:
            # like a user: send the goal once the agent is up and we hear its /cmd_vel
            probe.wait_for(lambda: probe.node.count_publishers("/cmd_vel") > 0
                           and goal_pub.get_subscription_count() > 0, "agent_node's endpoints")
            goal = PoseStamped()
            goal.header.frame_id = "map"
            goal.pose.position.x, goal.pose.position.y = ORIGIN[0] + 4.5 * RES, ORIGIN[1] + 0.5 * RES
            goal.pose.orientation.w = 1.0
            goal_pub.publish(goal)
            probe.wait_for(lambda: results, "the agent's episode result", timeout=90)
            result = json.loads(results[0].data)
            probe.wait_for(lambda: cmds and _is_zero(cmds[-1]), "a zero Twist after the episode")
            n = len(odom)
            probe.wait_for(lambda: len(odom) > n + 3, "odometry after the stop")
        finally:
            codes = (agent.stop(), robot.stop())
            probe.close()
    assert codes == (0, 0), (agent.stderr[-3000:], robot.stderr[-3000:])
    assert result["success"], result
    assert result["steps"] == optimal and result["greedy_steps"] == optimal
    assert (result["mode"], result["robot"], result["model"]) == ("eval", "ssmr", "/map")
    assert result["start"]["cell"] == [0, 0] and result["start"]["heading"] == 0
    final = json.loads(robot.stdout.strip().splitlines()[-1])
    assert final["cell"] == [4, 4]                          # the goal, by the stand-in's own reckoning
    gx, gy = ORIGIN[0] + 4.5 * RES, ORIGIN[1] + 0.5 * RES
    assert math.hypot(final["x"] - gx, final["y"] - gy) < 0.1 * RES
    assert final["last_cmd"] == [0.0, 0.0, 0.0]             # stopped on shutdown


def _is_zero(t) -> bool:
    return t.linear.x == 0.0 and t.linear.y == 0.0 and t.angular.z == 0.0
