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

from gridnav_ros.core.agents.tabular import EpsilonSchedule, TabularAgent  # noqa: E402
from gridnav_ros.core.worlds.grid import load_map  # noqa: E402
from gridnav_ros.core.worlds.kinematic import KinematicGridWorld  # noqa: E402
from gridnav_ros.core.records.metrics import PolicyScorer  # noqa: E402
from gridnav_ros.core.training.loop import train  # noqa: E402
from gridnav_ros.nodes import qos  # noqa: E402
from gridnav_ros.nodes.domain import lease_domain  # noqa: E402
from ros_harness import REPO, NodeProcess, Probe, node_env, write_params  # noqa: E402

MAP = ["S..#.", ".#...", "...#.", ".#...", "...#G"]
RES, ORIGIN = 0.2, (-1.0, 0.5)


def train_policy(map_file, out) -> int:
    """Dyna-Q on the skid-steer world of ``map_file`` until greedy-optimal; the optimal step count."""
    world = KinematicGridWorld(load_map(map_file), "step", area_m=RES * len(MAP), max_steps=200, seed=0)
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
    # a move that times out without leaving its cell (step_timeout: 5 control periods; a busy machine can
    # delay the stand-in) counts as a blocked step and is sent again: every other step is the optimal path's
    assert result["steps"] == optimal + result["collisions"] and result["collisions"] <= 1, \
        (optimal, result, agent.stderr[-3000:])
    assert result["greedy_steps"] == optimal, (optimal, result)
    assert (result["mode"], result["robot"], result["model"]) == ("eval", "ssmr", "/map")
    assert result["start"]["cell"] == [0, 0] and result["start"]["heading"] == 0
    final = json.loads(robot.stdout.strip().splitlines()[-1])
    assert final["cell"] == [4, 4]                          # the goal, by the stand-in's own reckoning
    gx, gy = ORIGIN[0] + 4.5 * RES, ORIGIN[1] + 0.5 * RES
    assert math.hypot(final["x"] - gx, final["y"] - gy) < 0.1 * RES
    assert final["last_cmd"] == [0.0, 0.0, 0.0]             # stopped on shutdown


def _is_zero(t) -> bool:
    return t.linear.x == 0.0 and t.linear.y == 0.0 and t.angular.z == 0.0


# ---------------------------------------------------------------- the maze25 swap, as documented
# (bench/robot_swap.py runs the whole campaign: 20 episodes per policy, noise and rate)

@pytest.mark.slow
@pytest.mark.parametrize("kind,rate,stamped", [("holonomic", 10.0, False), ("ssmr", 50.0, True)])
def test_the_documented_command_drives_maze25_policies_on_a_noisy_unicycle(tmp_path, kind, rate, stamped):
    """Odometry from 0, 0 (the map pose on /amcl_pose), noise 0.2, its own rate, the base's /cmd_vel type."""
    from ros_robot_campaign import run_condition, train_policy

    policy = train_policy(kind, tmp_path)
    # the stand-in's clock at most 200 ticks (odometry, pose and /clock each) per wall second: at 8x its 50 Hz
    # (400 a second) the stand-in and the agent each need about half a core, more than a busy 2-core machine
    # gives them, and poses queued behind a late agent let the robot overshoot into cells off the path
    with lease_domain() as lease:
        out = run_condition(lease, policy, kind, noise=0.2, rate=rate, stamped=stamped, episodes=3, seed=7,
                            clock_speed=min(8.0, 200.0 / rate))
    assert not out.error and out.codes == (0, 0), (out.error, out.agent_log[-3000:])
    assert [r["success"] for r in out.results] == [True] * 3, \
        [(r["end"], r["steps"], r["collisions"]) for r in out.results]
    assert all(r["start"]["cell"] == [10, 20] for r in out.results)      # driven back to the start
    assert all(r["greedy_steps"] == r["optimal_steps"] for r in out.results)
    assert {r["model"] for r in out.results} == {"world maps/maze25.yaml"}
    assert out.robot["cell"] == [1, 5] and out.robot["last_cmd"] == [0.0, 0.0, 0.0]
    if kind == "holonomic":
        assert "Twist, the type its subscribers use" in out.agent_log
    else:
        assert "TwistStamped, the type its subscribers use" in out.agent_log


def _greedy_cells(q_file, map_file):
    """The cells of the greedy path of a holonomic Q-table on a map (excluding the start)."""
    from gridnav_ros.core.worlds.gridworld import GridWorld

    world = GridWorld(load_map(map_file), "step")
    q = np.load(q_file, allow_pickle=False)["Q"]
    s, cells = world.start_state, []
    for _ in range(50):
        mdp = world.mdp()
        a = int(np.argmax(q[s]))
        k = int(np.argmax(mdp.prob[s, a]))
        s = int(mdp.next_state[s, a, k])
        cells.append(world.cell_of(s))
        if world.is_goal(s):
            return cells
    raise AssertionError("the greedy path does not reach the goal")


def _train_holonomic(map_file, out):
    from gridnav_ros.core.worlds.gridworld import GridWorld

    world = GridWorld(load_map(map_file), "step", max_steps=200, seed=0)
    agent = TabularAgent(world.n_states, world.n_actions, algorithm="dyna_q", n_planning=50, gamma=0.95,
                         epsilon=EpsilonSchedule("constant", 0.3), rng=np.random.default_rng(0))
    recs = train(world, agent, 100, scorer=PolicyScorer(world, 0.95))
    assert recs[-1].greedy_optimal
    agent.save(out)


def _standin(map_file, env, *extra):
    return NodeProcess([sys.executable, str(REPO / "test" / "ros_standin_robot.py"), "--map", str(map_file),
                        "--resolution", str(RES), "--origin", *map(str, ORIGIN), "--clock-speed", "5",
                        "--rate", "20", *extra], env)


def test_a_move_into_a_wall_the_map_does_not_show_ends_the_episode_as_stuck(tmp_path):
    map_file = tmp_path / "m5.txt"
    map_file.write_text("\n".join(MAP) + "\n")
    policy = tmp_path / "q.npz"
    _train_holonomic(map_file, policy)
    cells = _greedy_cells(policy, map_file)
    hidden = cells[1]                                   # the second cell of the greedy path
    pfile = write_params(tmp_path / "agent.yaml", {"agent_node": {
        "world": "", "mode": "eval", "policy": str(policy), "episodes": 1, "control_period": 0.25,
        "step_timeout": 2.0, "use_sim_time": True}})
    with lease_domain() as lease:
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        results = probe.subscribe(String, "/agent/episode_result", qos.RESULTS)
        robot = _standin(map_file, env, "--hidden", *map(str, hidden))
        agent = NodeProcess.node("agent_node", env, REPO / "config" / "robot.yaml",
                                 ["--params-file", str(pfile)], cwd=REPO)
        probe.watch += [robot, agent]
        try:
            probe.wait_for(lambda: results, "the episode result", timeout=90)
        finally:
            codes = (agent.stop(), robot.stop())
            probe.close()
    assert codes == (0, 0), agent.stderr[-3000:]
    result = json.loads(results[0].data)
    # the move into the hidden wall timed out stuck_after (3) times in a row; a busy machine can delay the
    # stand-in past step_timeout on another move too, which counts as one more blocked step (4 once)
    assert result["end"] == "stuck" and not result["success"] and result["collisions"] >= 3, result
    stuck = [line for line in agent.stderr.splitlines() if "episode ended as stuck" in line]
    assert len(stuck) == 1 and f"'cell': {[int(v) for v in cells[0]]}" in stuck[0] and "3 times in a row" in stuck[0], \
        agent.stderr[-3000:]
    assert json.loads(robot.stdout.strip().splitlines()[-1])["last_cmd"] == [0.0, 0.0, 0.0]


@pytest.mark.slow
def test_drive_to_start_trains_unattended_on_coarse_cells_over_a_fine_map(tmp_path):
    """10 training episodes, no reset service and no one sending goals; /map at 0.04 m, agent cells 0.2 m."""
    map_file = tmp_path / "m5.txt"
    map_file.write_text("\n".join(MAP) + "\n")
    pfile = write_params(tmp_path / "agent.yaml", {"agent_node": {
        "world": "", "mode": "train", "algorithm": "dyna_q", "planning_steps": 30, "episodes": 10,
        "reset_mode": "drive_to_start", "cell_size": RES, "control_period": 0.25, "use_sim_time": True,
        "policy_out": str(tmp_path / "learned.npz"), "max_steps": 100}})
    with lease_domain() as lease:
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        results = probe.subscribe(String, "/agent/episode_result", qos.RESULTS)
        robot = _standin(map_file, env, "--upsample", "5")
        agent = NodeProcess.node("agent_node", env, REPO / "config" / "robot.yaml",
                                 ["--params-file", str(pfile)], cwd=REPO)
        probe.watch += [robot, agent]
        try:
            probe.wait_for(lambda: len(results) >= 10, "10 episode results", timeout=300)
        finally:
            codes = (agent.stop(), robot.stop())
            probe.close()
    assert codes == (0, 0), agent.stderr[-3000:]
    recs = [json.loads(m.data) for m in results]
    assert [r["episode"] for r in recs] == list(range(1, 11))
    assert all(r["start"]["cell"] == [0, 0] for r in recs)              # back at S each time
    assert "/map 25x25 at 0.04 m: agent grid 5x5 of 0.2 m cells" in agent.stderr
    assert recs[-1]["optimal_steps"] == 8 and sum(r["success"] for r in recs) >= 8
    assert np.load(tmp_path / "learned.npz", allow_pickle=False)["Q"].shape == (25, 4)


def _goal(cell, rows):
    goal = PoseStamped()
    goal.header.frame_id = "map"
    goal.pose.position.x = ORIGIN[0] + (cell[1] + 0.5) * RES
    goal.pose.position.y = ORIGIN[1] + (rows - 1 - cell[0] + 0.5) * RES
    goal.pose.orientation.w = 1.0
    return goal


@pytest.mark.slow
def test_the_trainer_scores_alternating_goals_on_the_agents_coarse_cells(tmp_path):
    """A 0.04 m map, agent cells of 0.2 m; cell_size, start and goal under /** (config/robot.yaml's layout);
    a user sends goals A, B, A, B: every record and the summary carry the goal driven and its optimum in
    agent cells, the trainer's own figure equal to the agent's.
    """
    from gridnav_ros.core.worlds.grid import GridMap, parse_map, save_map_server
    from gridnav_ros.core.worlds.registry import make_world

    rows = ["######", "#S...#", "#.##.#", "#...##", "##..G#", "######"]
    map_file = tmp_path / "m6.txt"
    map_file.write_text("\n".join(rows) + "\n")
    fine = parse_map(rows).cells.repeat(5, axis=0).repeat(5, axis=1)     # what the stand-in serves on /map
    save_map_server(GridMap(fine, (7, 7), (22, 22), resolution=RES / 5, origin=ORIGIN), tmp_path / "fine.yaml")
    world, run, goals = str(tmp_path / "fine.yaml"), tmp_path / "run", [(4, 4), (1, 4), (4, 4), (1, 4)]
    pfile = write_params(tmp_path / "p.yaml", {
        "/**": {"world": world, "cell_size": RES, "start": [1, 1], "goal": [4, 4], "episodes": len(goals),
                "control_period": 0.25, "use_sim_time": True},
        "agent_node": {"mode": "train", "algorithm": "dyna_q", "planning_steps": 30, "max_steps": 60,
                       "policy_out": str(tmp_path / "learned.npz")},
        "trainer_node": {"run_dir": str(run), "plot": False}})
    with lease_domain() as lease:
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        results = probe.subscribe(String, "/agent/episode_result", qos.RESULTS)
        stats = probe.subscribe(String, "/episode_stats", qos.STATS)
        goal_pub = probe.node.create_publisher(PoseStamped, "/goal_pose", qos.LATCHED)
        robot = _standin(map_file, env, "--upsample", "5", "--no-goal")
        nodes = [NodeProcess.node(n, env, REPO / "config" / "robot.yaml", ["--params-file", str(pfile)], cwd=REPO)
                 for n in ("agent_node", "trainer_node")]
        probe.watch += [robot, *nodes]
        try:
            probe.wait_for(lambda: probe.node.count_publishers("/cmd_vel") > 0
                           and goal_pub.get_subscription_count() > 0, "agent_node's endpoints")
            for i, cell in enumerate(goals):          # the next goal once the last one's episode is over
                goal_pub.publish(_goal(cell, len(rows)))
                probe.wait_for(lambda: len(stats) > i, f"episode {i + 1}", timeout=120)
            probe.watch.remove(nodes[1])
            probe.wait_for(lambda: not nodes[1].running(), "the trainer to finish")
        finally:
            codes = (nodes[0].stop(), robot.stop(), nodes[1].stop())
            probe.close()
    assert codes == (0, 0, 0), (nodes[1].stderr[-2000:], nodes[0].stderr[-3000:])
    recs = [json.loads(m.data) for m in stats]
    assert [tuple(r["goal"]) for r in recs] == goals
    optima = []
    for r in recs:
        coarse = make_world(world, cell_size=RES, start=(1, 1), goal=tuple(r["goal"]))
        optima.append(coarse.optimal_steps(coarse.state_of(tuple(r["start"]["cell"]))))
    assert [r["optimal_steps"] for r in recs] == optima == [json.loads(m.data)["optimal_steps"] for m in results]
    summary = json.loads((run / "summary.json").read_text())
    assert (summary["goal"], summary["optimal_steps"]) == (list(goals[-1]), optima[-1])
    greedy = recs[-1]["greedy_steps"]
    assert summary["greedy_gap"] == (None if greedy is None else greedy - optima[-1])
    assert summary["goals"] == [{"goal": [4, 4], "episodes": 2}, {"goal": [1, 4], "episodes": 2}]


def test_an_odometry_pose_that_no_tf_places_in_a_wall_starts_no_episode(tmp_path):
    """pose_topic odom, the robot's own odom frame (0, 0 at its start) and no TF: taken as a map pose, it is
    in an obstacle; the agent says once what it waits for and never counts an episode.
    """
    from gridnav_ros.core.worlds.grid import GridMap, parse_map, save_map_server

    map_file = tmp_path / "m5.txt"
    map_file.write_text("\n".join(MAP) + "\n")
    origin = (-0.3, -0.7)                               # the map point (0, 0) lies in cell (1, 1), a wall
    grid = parse_map(MAP)
    save_map_server(GridMap(grid.cells, grid.start, grid.goal, resolution=RES, origin=origin), tmp_path / "m5.yaml")
    pfile = write_params(tmp_path / "agent.yaml", {"agent_node": {        # the map server's map: its model
        "world": str(tmp_path / "m5.yaml"), "mode": "train", "use_sim_time": True, "status_period": 0.5,
        "policy_out": str(tmp_path / "learned.npz")}})
    with lease_domain() as lease:
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        results = probe.subscribe(String, "/agent/episode_result", qos.RESULTS)
        robot = NodeProcess([sys.executable, str(REPO / "test" / "ros_standin_robot.py"), "--map", str(map_file),
                             "--resolution", str(RES), "--origin", *map(str, origin), "--clock-speed", "5",
                             "--rate", "20", "--odom-at-start"], env)
        agent = NodeProcess.node("agent_node", env, REPO / "config" / "robot.yaml",
                                 ["--params-file", str(pfile)], cwd=REPO)
        probe.watch += [robot, agent]
        try:
            agent.wait_for_stderr("is in cell (1, 1), an obstacle of the agent's grid: waiting for a pose on a free "
                                  "cell before an episode")
            agent.wait_for_stderr("still waiting for a pose on a free cell (in cell (1, 1)")
        finally:
            codes = (agent.stop(), robot.stop())
            probe.close()
    assert codes == (0, 0), agent.stderr[-3000:]
    assert not results and agent.stderr.count("waiting for a pose on a free cell before an episode") == 1
    assert f"world model from world {tmp_path / 'm5.yaml'}" not in agent.stderr       # no learner: no episode
    final = json.loads(robot.stdout.strip().splitlines()[-1])
    assert final["cell"] == [0, 0] and final["wall_ticks"] == 0 and final["last_cmd"] in (None, [0.0, 0.0, 0.0])
