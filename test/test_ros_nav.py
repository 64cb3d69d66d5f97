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

"""The nav worlds over ROS 2 (issue 27): a policy trained headless, driven lock-step over sim_node's /scan, /odom,
/bumper and /goal_pose, repeats ``gridnav play``'s greedy episodes; a DQN trained over ROS in lock-step repeats
``gridnav train``'s episodes and plays as its policy does; bad input is one line.
"""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from geometry_msgs.msg import PoseStamped, Twist, TwistStamped  # noqa: E402
from nav_msgs.msg import OccupancyGrid, Odometry  # noqa: E402
from sensor_msgs.msg import LaserScan  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from gridnav_ros.nodes import qos  # noqa: E402
from gridnav_ros.nodes.distro import default_stamped_cmd_vel  # noqa: E402
from gridnav_ros.nodes.domain import lease_domain  # noqa: E402
from resume_harness import differences  # noqa: E402
from ros_harness import NodeProcess, Probe, node_env  # noqa: E402

HAS_TORCH = importlib.util.find_spec("torch") is not None
EPISODES, SEED = 3, 10002
REPO = Path(__file__).resolve().parents[1]


def _gridnav(*args: str, cwd) -> str:
    out = subprocess.run([sys.executable, "-m", "gridnav_ros", *args], cwd=cwd, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout


@pytest.mark.skipif(not HAS_TORCH, reason="torch is not installed")
@pytest.mark.parametrize("env, train", [
    ("gridnav/NavStage1-v0", ["--algo", "dqn", "--episodes", "40"]),
    ("gridnav/NavStage1Continuous-v0", ["--algo", "sac", "--pg", "hidden=[32]", "--pg", "learning_starts=200",
                                        "--episodes", "10"]),     # any policy: the episodes are compared
])
def test_lockstep_nav_eval_is_the_headless_evaluation(tmp_path, env, train):
    _gridnav("train", "--env", env, *train, "--max-steps", "80",
             "--seed", "2", "--out", "run", "--no-plot", cwd=tmp_path)
    headless = json.loads(_gridnav("play", "run", "--episodes", str(EPISODES), "--seed", str(SEED), "--json",
                                   cwd=tmp_path).splitlines()[-1])["episodes"]
    with lease_domain() as lease:
        env = node_env(lease)
        sim = NodeProcess.node("sim_node", env, extra=["-p", "world:=nav_stage1", "-p", f"seed:={SEED}"], cwd=tmp_path)
        probe = Probe(lease.domain_id)
        probe.watch.append(sim)
        agent = None
        try:
            results = probe.subscribe(String, "/agent/episode_result", qos.RESULTS)
            seen = {name: probe.subscribe(kind, f"/{name}", qos.LATCHED if name in ("map", "goal_pose") else qos.STATE)
                    for name, kind in (("map", OccupancyGrid), ("goal_pose", PoseStamped), ("scan", LaserScan),
                                       ("odom", Odometry))}
            # the agent starts once the probe hears the sim: a short policy's episodes, over before the probe had
            # matched sim_node's volatile /scan, left it no scan to check (a fresh-clone CI failure)
            probe.wait_for(lambda: seen["map"] and probe.node.count_publishers("/scan") > 0
                           and probe.node.count_publishers("/odom") > 0, "sim_node's /map, /scan and /odom")
            agent = NodeProcess.node("agent_node", env, extra=[
                "-p", "world:=nav_stage1", "-p", "mode:=eval", "-p", f"policy:={tmp_path / 'run'}",
                "-p", f"episodes:={EPISODES}"], cwd=tmp_path)
            probe.watch.append(agent)
            stamped = default_stamped_cmd_vel()
            cmd = probe.node.create_publisher(TwistStamped if stamped else Twist, "/cmd_vel", qos.COMMAND)
            scan = probe.node.create_publisher(LaserScan, "/scan", qos.STATE)
            probe.wait_for(lambda: cmd.get_subscription_count() > 0 and scan.get_subscription_count() > 0,
                           "sim_node's /cmd_vel and agent_node's /scan")
            bad = TwistStamped() if stamped else Twist()
            (bad.twist if stamped else bad).linear.x = math.nan
            # NaN commands and short scans, sent until their nodes match the probe: ignored, one line each
            probe.wait_for(lambda: cmd.publish(bad) or "ignoring a /cmd_vel with NaN" in sim.stderr, "sim's line")
            probe.wait_for(lambda: scan.publish(LaserScan(ranges=[1.0] * 5)) or "ignoring a /scan of 5" in agent.stderr,
                           "agent's line")
            probe.wait_for(lambda: len(results) >= EPISODES, f"{EPISODES} episode results", timeout=240)
        finally:
            probe.close()
            codes = [p.stop() for p in (agent, sim) if p is not None]
    assert codes == [0, 0], agent.stderr[-3000:] + sim.stderr[-3000:]
    ros = [json.loads(m.data) for m in results]
    assert [(r["steps"], r["success"]) for r in ros] == [(e["steps"], e["success"]) for e in headless]
    assert [r["return"] for r in ros] == pytest.approx([e["return"] for e in headless], rel=1e-6)
    assert sim.stderr.count("ignoring a /cmd_vel with NaN") == 1, sim.stderr[-3000:]
    assert agent.stderr.count("ignoring a /scan of 5 ranges") == 1, agent.stderr[-3000:]
    sims = [m for m in seen["scan"] if len(m.ranges) != 5]      # (the probe hears its own 5-range scans too)
    s, grid, goal = sims[-1], seen["map"][-1], seen["goal_pose"][-1]
    assert (s.header.frame_id, len(s.ranges), s.range_max, s.angle_min) == ("base_scan", 24, 3.5, 0.0)
    assert s.angle_increment == pytest.approx(2 * math.pi / 24)
    assert (seen["odom"][-1].header.frame_id, seen["odom"][-1].child_frame_id) == ("odom", "base_link")
    assert goal.header.frame_id == grid.header.frame_id == "map" and grid.info.resolution == pytest.approx(0.05)
    cells = np.asarray(grid.data).reshape(grid.info.height, grid.info.width)
    assert cells[0].min() == 100 and cells[grid.info.height // 2, grid.info.width // 2] == 0   # walls round a room


def test_sim_lockstep_against_vecnav(tmp_path):
    """sim_node's /odom, /scan and /bumper after a reset and each command are VecNav's (seeded seed + episode)."""
    from std_srvs.srv import Trigger

    from gridnav_ros.core.nav.config import make_nav_config
    from gridnav_ros.core.nav.vec import VecNav
    from gridnav_ros.nodes.convert import pose_of
    from gridnav_ros.nodes.domain import lease_domain

    ref = VecNav(make_nav_config({"stage": "nav_stage2", "actions": "continuous"}), 1)
    with lease_domain() as lease:
        sim = NodeProcess.node("sim_node", node_env(lease), extra=["-p", "world:=nav_stage2", "-p", "seed:=7",
                                                                   "-p", "enable_stamped_cmd_vel:=false"], cwd=tmp_path)
        probe = Probe(lease.domain_id)
        probe.watch.append(sim)
        try:
            odom, scans = probe.subscribe(Odometry, "/odom", qos.STATE), probe.subscribe(LaserScan, "/scan", qos.STATE)
            pub = probe.node.create_publisher(Twist, "/cmd_vel", qos.COMMAND)
            probe.wait_for(lambda: pub.get_subscription_count() > 0 and probe.node.count_publishers("/scan") > 0,
                           "sim_node's topics")
            probe.wait_for(lambda: probe.call(Trigger, "/reset_world").success, "a reset")
            ref.reset([7])
            for v, w in [(None, None), (0.2, 1.0), (0.5, -9.0), (0.1, 0.0)]:     # (0.5, -9): limited
                if v is not None:
                    n = len(odom)
                    t = Twist()
                    t.linear.x, t.angular.z = v, w
                    pub.publish(t)
                    ref.step(np.array([[v, w]]))
                    probe.wait_for(lambda: len(odom) > n and len(scans) > n, "the step's state")
                probe.wait_for(lambda: odom and scans and odom[-1].header.stamp == scans[-1].header.stamp, "a state")
                x, y, yaw = pose_of(odom[-1].pose.pose)
                assert (x, y) == tuple(ref.pose[0, :2]) and yaw == pytest.approx(ref.pose[0, 2], abs=1e-12)
                np.testing.assert_array_equal(np.asarray(scans[-1].ranges, dtype=np.float32),
                                              ref.ranges[0].astype(np.float32))
        finally:
            probe.close()
            assert sim.stop() == 0, sim.stderr[-3000:]
    assert sim.stderr.count("/cmd_vel limited to the robot's") == 1, sim.stderr[-3000:]


@pytest.mark.skipif(not HAS_TORCH, reason="torch is not installed")
def test_lockstep_nav_training_is_the_headless_training(tmp_path):
    """gridnav_launch with config/nav.yaml (nav.launch.py's nodes and merge; sim_node's episode_seeds follows the
    agent's mode) trains a DQN in lock-step as ``gridnav train --env`` does: the same episodes and the same
    weights bit for bit (the headless laser is float32, as /scan is), and the run folder plays (``gridnav play
    RUN``) the headless policy's greedy episodes.
    """
    episodes, seed, steps = 6, 3, 120
    dqn = ("hidden=[32]", "warmup=64", "epsilon=0.0", "epsilon_min=0.0")      # greedy: the network decides
    _gridnav("train", "--env", "gridnav/NavStage2-v0", "--algo", "dqn", "--episodes", str(episodes), "--seed",
             str(seed), "--max-steps", str(steps), *[w for o in dqn for w in ("--dqn", o)],
             "--eval-episodes", "0", "--out", "headless", "--no-plot", cwd=tmp_path)
    options = "'{%s}'" % ", ".join(o.replace("=", ": ") for o in dqn)       # the same, as a YAML mapping
    out = subprocess.run([sys.executable, "-m", "gridnav_ros.launcher", "--config", str(REPO / "config" / "nav.yaml"),
                          "--world", "nav_stage2", "--episodes", str(episodes), "--seed", str(seed), "--out", "ros",
                          "--set", f"agent_node.max_steps={steps}", "--set", f"agent_node.dqn_options={options}",
                          "--set", "trainer_node.plot=false", "--timeout", "240"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "seed 3 (one sequence, as gridnav train)" in out.stderr
    ros, headless = ([json.loads(line) for line in (tmp_path / run / "episodes.jsonl").read_text().splitlines()]
                     for run in ("ros", "headless"))
    same = ("steps", "end", "epsilon")
    assert [[r[k] for k in same] for r in ros] == [[r[k] for k in same] for r in headless]
    assert [r["return"] for r in ros] == pytest.approx([r["return"] for r in headless], rel=1e-9)
    assert {r["end"] for r in ros} - {"truncated"}, "a smoke run whose episodes all ran to the step limit"
    assert differences(tmp_path / "ros" / "policy.pt", tmp_path / "headless" / "policy.pt") == []
    assert json.loads((tmp_path / "ros" / "config.json").read_text())["env"] == "gridnav/NavStage2-v0"
    plays = [json.loads(_gridnav("play", run, "--episodes", "2", "--max-steps", str(steps), "--json",
                                 cwd=tmp_path).splitlines()[-1])["episodes"] for run in ("ros", "headless")]
    assert [(e["steps"], e["success"]) for e in plays[0]] == [(e["steps"], e["success"]) for e in plays[1]]


@pytest.mark.skipif(not HAS_TORCH, reason="torch is not installed")
def test_a_realtime_sim_node_is_a_robot_the_realtime_agent_drives(tmp_path):
    """sim_node with ``stepping: realtime`` steps every dt on the newest /cmd_vel and draws a new goal as each
    episode ends (TB3's environment); agent_node drives it with the robot command (docs/ros.md), one episode per
    /goal_pose: the sim's account of each episode is the agent's, its goals are seeded seed + i, and a NaN
    /cmd_vel is one line.
    """
    from gridnav_ros.core.nav.config import make_nav_config
    from gridnav_ros.core.nav.vec import VecNav
    from ros_nav_campaign import train_policy

    goals, seed = 3, 3
    run = train_policy(tmp_path / "run", episodes=150)
    with lease_domain() as lease:
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        sim = NodeProcess.node("sim_node", env, extra=["-p", "world:=nav_stage1", "-p", f"seed:={seed}",
                                                       "-p", "stepping:=realtime"], cwd=tmp_path)
        agent = NodeProcess.node("agent_node", env, extra=[
            "-p", "world:=nav_stage1", "-p", "mode:=eval", "-p", f"policy:={run}", "-p", "stepping:=realtime",
            "-p", "reset_service:=''", "-p", f"episodes:={goals}"], cwd=tmp_path)
        probe.watch += [sim, agent]
        try:
            results = probe.subscribe(String, "/agent/episode_result", qos.RESULTS)
            drawn = probe.subscribe(PoseStamped, "/goal_pose", qos.LATCHED)
            probe.wait_for(lambda: len(results) >= goals, f"{goals} episode results", timeout=300)
            stamped = default_stamped_cmd_vel()
            cmd = probe.node.create_publisher(TwistStamped if stamped else Twist, "/cmd_vel", qos.COMMAND)
            bad = TwistStamped() if stamped else Twist()
            (bad.twist if stamped else bad).linear.x = math.nan
            probe.wait_for(lambda: cmd.publish(bad) or "ignoring a /cmd_vel with NaN" in sim.stderr, "sim's line")
        finally:
            probe.close()
            codes = [p.stop() for p in (agent, sim)]
    assert codes == [0, 0], agent.stderr[-3000:] + sim.stderr[-3000:]
    recs = [json.loads(m.data) for m in results]
    assert [r["episode"] for r in recs] == list(range(1, goals + 1))
    assert all(r["stepping"] == "realtime" and r["steps"] > 0 for r in recs), recs
    assert any(r["success"] for r in recs), recs        # the policy drove the robot to a goal (measured: all three)
    ended = [line.split("ended (")[1].split(")")[0] for line in sim.stderr.splitlines() if ") after " in line]
    assert ended[:goals] == [r["end"] for r in recs], (ended, recs)          # the sim's account is the agent's
    ref = VecNav(make_nav_config({"stage": "nav_stage1", "actions": "continuous"}), 1)
    want = []
    for i in range(goals):
        ref.reset([seed + i])
        want.append(list(ref.goal[0]))
    assert [r["start"]["goal"] for r in recs] == want
    assert [[g.pose.position.x, g.pose.position.y] for g in drawn][:goals] == want
    assert sim.stderr.count("ignoring a /cmd_vel with NaN") == 1, sim.stderr[-3000:]


def test_realtime_navsim_runs_its_episodes_on_its_own():
    """A realtime NavSim (sim_node's model): each tick a step (None: stopped), an episode truncated at the stage's
    max_steps, and the next begun at the next tick with the goal of seed + i; lock-step never truncates.
    """
    from gridnav_ros.core.nav.config import make_nav_config
    from gridnav_ros.core.nav.vec import VecNav
    from gridnav_ros.nodes.nav import NavSim

    sim = NavSim("nav_stage1", 5, realtime=True)
    assert sim.tick((0.2, 0.0)) and sim.episodes == 1 and sim.clock == 1
    steps = sim.config.max_steps
    assert not any(sim.tick(None) for _ in range(steps)) and sim.ended and sim.clock == 1 + steps
    assert sim.end_line() == f"episode 1 ended (truncated) after {steps} steps"
    ref = VecNav(make_nav_config({"stage": "nav_stage1", "actions": "continuous"}), 1)
    ref.reset([6])
    assert sim.tick((0.2, 0.0)) and sim.episodes == 2 and tuple(sim.nav.goal[0]) == tuple(ref.goal[0])
    assert NavSim("nav_stage1", 5).config.max_steps > 10 ** 8


@pytest.mark.parametrize("node, bad, text", [
    ("agent_node", ["mode:=train", "algorithm:=sarsa"], "parameter algorithm='sarsa': the nav worlds train a DQN"),
    ("agent_node", ["mode:=train", "algorithm:=dqn", "stepping:=realtime", "reset_service:=''"],
     "parameter stepping=realtime: the nav worlds train in lockstep"),
    ("agent_node", ["mode:=eval", "policy:=nowhere"], "parameter policy='nowhere'"),
    pytest.param("agent_node", ["mode:=train", "algorithm:=dqn", "policy:=nowhere.pt"],
                 "parameter policy='nowhere.pt': checkpoint 'nowhere.pt' does not exist",
                 marks=pytest.mark.skipif(not HAS_TORCH, reason="torch is not installed")),
    ("agent_node", ["mode:=eval", "stepping:=realtime"],
     "parameter reset_service='reset_world' with stepping=realtime"),
    ("sim_node", ["episode_seeds:=both"], "parameter episode_seeds")])
def test_bad_nav_parameter(tmp_path, node, bad, text):
    with lease_domain() as lease:
        extra = ["-p", "world:=nav_stage2"] + [w for b in bad for w in ("-p", b)]
        proc = NodeProcess.node(node, node_env(lease), extra=extra, cwd=tmp_path)
        rc = proc.wait(30)
    lines = proc.stderr.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith(f"{node}: error: {text}"), proc.stderr
