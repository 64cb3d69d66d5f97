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

"""The nav swap, as a robot owner runs it: a DQN trained headless on gridnav/NavStage1-v0, driven realtime on a
stand-in burger (test/ros_nav_standin.py) with docs/ros.md's command.

Shared by test/test_ros_nav_robot.py (a few goals) and bench/nav_robot.py (20 goals beside ``gridnav play``).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from ros_harness import REPO, NodeProcess, Probe, node_env
from ros_robot_campaign import Outcome, campaign

ODOM_FRAME = "wheel_odom"       # the stand-in's odometry frame: its goals are in it


def gridnav(*args: str, cwd: Path, timeout: float = 900.0) -> str:
    proc = subprocess.run([sys.executable, "-m", "gridnav_ros", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"gridnav {args[0]} failed: {proc.stderr[-2000:]}")
    return proc.stdout


def train_policy(out: Path, episodes: int, seed: int = 1) -> Path:
    """``gridnav train --env gridnav/NavStage1-v0 --algo dqn``: the run folder."""
    gridnav("train", "--env", "gridnav/NavStage1-v0", "--algo", "dqn", "--episodes", str(episodes), "--seed",
            str(seed), "--out", str(out), "--overwrite", "--no-plot", "--no-progress", cwd=out.parent)
    return out


def headless_successes(run: Path, episodes: int, seed: int) -> list[bool]:
    """``gridnav play RUN --episodes N --seed S --json``: each episode's success."""
    last = gridnav("play", str(run), "--episodes", str(episodes), "--seed", str(seed), "--json",
                   cwd=run.parent).strip().splitlines()[-1]
    return [bool(e["success"]) for e in json.loads(last)["episodes"]]


def agent_command(run: Path, goals: int) -> list[str]:
    """docs/ros.md's ``ros2 run gridnav_ros agent_node --ros-args ...`` arguments for a robot."""
    return ["-p", "world:=nav_stage1", "-p", "mode:=eval", "-p", f"policy:={run}", "-p", "stepping:=realtime",
            "-p", "reset_service:=''", "-p", f"map_frame:={ODOM_FRAME}", "-p", f"episodes:={goals}"]


def drive(lease, run: Path, goals: int, *, seed: int, stamped: bool = False, timeout: float = 600.0,
          robot_args: tuple[str, ...] = ()) -> Outcome:
    """agent_node driving the stand-in to ``goals`` goals (episodes); what came of them."""
    from std_msgs.msg import String

    from gridnav_ros.nodes import qos

    env = node_env(lease)
    probe = Probe(lease.domain_id)
    results = probe.subscribe(String, "/agent/episode_result", qos.RESULTS)
    argv = [sys.executable, str(REPO / "test" / "ros_nav_standin.py"), "--seed", str(seed), "--odom-frame",
            ODOM_FRAME, *robot_args] + (["--stamped"] if stamped else [])
    robot = NodeProcess(argv, env)
    agent = NodeProcess.node("agent_node", env, extra=agent_command(run, goals), cwd=REPO)
    return campaign(probe, results, robot, agent, goals, timeout)
