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

"""The real-robot swap on maze25, as a robot owner runs it: policies trained headless, driven on a stand-in.

Shared by test/test_ros_robot_swap.py (a few episodes) and bench/robot_swap.py
(the whole campaign: 20 episodes per policy, noise and rate).  The agent is
started with the documented command -- ``--params-file config/robot.yaml`` and
the policy -- plus what this rig needs: ``pose_topic:=amcl_pose`` (the stand-in's
odometry starts at 0, 0 with the map elsewhere, and there is no TF here),
``use_sim_time`` (the stand-in runs its clock faster than the wall's),
``reset_mode:=drive_to_start`` (it drives itself back to the start after each
episode, so one process runs many episodes unattended).
"""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

from ros_harness import REPO, NodeProcess, Probe, node_env

MAZE = REPO / "maps" / "maze25.txt"
RES = 0.16                      # as maps/maze25.yaml
ORIGIN = (0.0, 0.0)


def train_policy(kind: str, out_dir: Path, episodes: int = 150) -> Path:
    """``gridnav train`` on the grid config/robot.yaml names (kind ssmr: the skid-steer model)."""
    out = out_dir / f"train-{kind}"
    argv = [sys.executable, "-m", "gridnav_ros", "train", "--config", str(REPO / "config" / "robot.yaml"),
            "--episodes", str(episodes), "--out", str(out), "--overwrite", "--no-progress", "--json"]
    if kind == "ssmr":
        argv += ["--robot", "ssmr"]
    proc = subprocess.run(argv, cwd=REPO, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        raise RuntimeError(f"gridnav train failed: {proc.stderr[-2000:]}")
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    if summary["greedy_gap"] != 0:
        raise RuntimeError(f"the {kind} policy is not greedy-optimal after {episodes} episodes: {summary}")
    return out / "q_table.npz"


@dataclass
class Outcome:
    results: list[dict] = field(default_factory=list)
    robot: dict = field(default_factory=dict)
    agent_log: str = ""
    codes: tuple = ()
    error: str = ""

    @property
    def successes(self) -> int:
        return sum(bool(r["success"]) for r in self.results)


def run_condition(lease, policy: Path, kind: str, *, noise: float, rate: float, stamped: bool, episodes: int,
                  seed: int, clock_speed: float = 8.0, timeout: float = 600.0, hidden=(),
                  extra: tuple[str, ...] = ()) -> Outcome:
    """One agent_node driving the stand-in for ``episodes`` episodes; what came of them."""
    from std_msgs.msg import String

    from gridnav_ros.nodes import qos

    env = node_env(lease)
    probe = Probe(lease.domain_id)
    results = probe.subscribe(String, "/agent/episode_result", qos.RESULTS)
    argv = [sys.executable, str(REPO / "test" / "ros_standin_robot.py"), "--map", str(MAZE),
            "--resolution", str(RES), "--origin", *map(str, ORIGIN), "--rate", str(rate),
            "--noise", str(noise), "--seed", str(seed), "--odom-at-start", "--map-pose-topic", "amcl_pose",
            "--clock-speed", str(clock_speed), "--cmd-timeout", "0.5"]
    for cell in hidden:
        argv += ["--hidden", *map(str, cell)]
    if stamped:
        argv.append("--stamped")
    robot = NodeProcess(argv, env)
    params = ["-p", f"policy:={policy}", "-p", "pose_topic:=amcl_pose", "-p", "use_sim_time:=true",
              "-p", "reset_mode:=drive_to_start", "-p", f"episodes:={episodes}", "-p", f"seed:={seed}"]
    if kind == "ssmr":
        params += ["-p", "robot:=ssmr"]
    agent = NodeProcess.node("agent_node", env, REPO / "config" / "robot.yaml", params + list(extra), cwd=REPO)
    return campaign(probe, results, robot, agent, episodes, timeout)


def campaign(probe, results, robot, agent, episodes: int, timeout: float) -> Outcome:
    """Wait for ``episodes`` results of ``agent`` driving ``robot`` (both stopped after); what came of them."""
    probe.watch += [robot, agent]
    out = Outcome()
    try:
        probe.wait_for(lambda: len(results) >= episodes, f"{episodes} episode results", timeout=timeout)
    except AssertionError as exc:           # a timeout or a node that died: what came so far, and why
        out.error = str(exc).splitlines()[0]
    finally:
        out.codes = (agent.stop(), robot.stop())
        probe.close()
        out.results = [json.loads(m.data) for m in results]
        out.agent_log = agent.stderr
        lines = robot.stdout.strip().splitlines()
        out.robot = json.loads(lines[-1]) if lines else {}
    return out
