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

"""Faults an unlucky operator meets: a node killed and restarted mid-training, malformed messages."""

from __future__ import annotations

import importlib.util
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

from std_msgs.msg import String  # noqa: E402

from gridnav_ros.nodes import qos  # noqa: E402
from gridnav_ros.nodes.domain import lease_domain  # noqa: E402
from ros_harness import TIMEOUT, NodeProcess, Probe, node_env, write_params  # noqa: E402


@dataclass
class KillRun:
    """What came of a maze25 training run in which one node was SIGKILLed and started again."""

    run: Path
    trainer: NodeProcess
    codes: dict[str, int]           # exit codes: the restarted node, the others, the trainer
    failure: AssertionError | None
    agent_log: str                  # the stderr of the agent that ran last

    def check_finished(self) -> str:
        """Assert the run finished cleanly; the agent's log."""
        log = self.agent_log
        assert self.failure is None, f"{self.failure}\nagent:\n{log[-3000:]}\ntrainer:\n{self.trainer.stderr[-1500:]}"
        assert set(self.codes.values()) == {0}, (self.codes, log[-3000:])
        return log


def kill_and_restart(tmp_path, victim: str, seed: int, episodes: int, agent_params: dict, ready, what: str,
                     world: dict | None = None) -> KillRun:
    """Train on maze25 (Q-learning: its first episodes are long, so the kill lands mid-run; ``world``: other
    shared parameters), SIGKILL ``victim`` once ``ready(run, results)``, start it again, and wait for the
    trainer to finish.
    """
    run = tmp_path / "run"
    pfile = write_params(tmp_path / "p.yaml", {
        "/**": {"world": "maze25", "seed": seed, "episodes": episodes, "algorithm": "q_learning", **(world or {})},
        "agent_node": agent_params,
        "trainer_node": {"run_dir": str(run), "plot": False}})
    with lease_domain() as lease:
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        results = probe.subscribe(String, "/agent/episode_result", qos.RESULTS)
        procs = {n: NodeProcess.node(n, env, pfile, cwd=tmp_path) for n in ("trainer_node", "sim_node", "agent_node")}
        probe.watch += list(procs.values())
        restarted = failure = None
        try:
            probe.wait_for(lambda: ready(run, results), what)
            procs[victim].proc.kill()                # SIGKILL: no save, no goodbye
            procs[victim].proc.wait(10)
            restarted = NodeProcess.node(victim, env, pfile, cwd=tmp_path)
            probe.watch = [p for n, p in procs.items() if n != victim] + [restarted]
            probe.wait_for(lambda: not procs["trainer_node"].running(), "the trainer to finish")
        except AssertionError as exc:
            failure = exc
        finally:
            codes = {n: p.stop() for n, p in procs.items() if n not in (victim, "trainer_node")}
            if restarted is not None:
                codes[victim] = restarted.stop()
            codes["trainer_node"] = procs["trainer_node"].stop()
            procs[victim].stop()                     # killed already, unless something failed before
            probe.close()
    agent = restarted if victim == "agent_node" and restarted is not None else procs["agent_node"]
    return KillRun(run, procs["trainer_node"], codes, failure, agent.stderr)


def test_training_goes_on_after_the_simulator_is_killed_and_restarted(tmp_path):
    episodes = 60
    out = kill_and_restart(tmp_path, "sim_node", 2, episodes, {"odom_timeout": 0.5},
                           lambda run, results: len(results) >= 2, "two episodes")
    out.check_finished()
    assert "sim_node" in out.codes                  # the restarted simulator stopped cleanly too
    run = out.run
    records = [json.loads(x) for x in (run / "episodes.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in records] == list(range(1, episodes + 1))     # the count went on
    assert sum(r["end"] == "stopped" for r in records) <= 1                   # at most the one in flight
    assert json.loads((run / "summary.json").read_text())["episodes"] == episodes


@pytest.mark.skipif(importlib.util.find_spec("torch") is None, reason="torch is not installed")
def test_arena_training_goes_on_after_the_simulator_is_killed_and_restarted(tmp_path):
    """The arena agent finds a restarted sim_node as the grid agent does (it once waited forever)."""
    episodes = 8
    out = kill_and_restart(tmp_path, "sim_node", 3, episodes,
                           {"odom_timeout": 0.5, "dqn_options": "{hidden: [32], warmup: 64}"},
                           lambda run, results: len(results) >= 2, "two episodes",
                           {"world": "arena", "algorithm": "dqn", "arena_max_frames": 600})
    out.check_finished()
    records = [json.loads(x) for x in (out.run / "episodes.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in records] == list(range(1, episodes + 1))
    assert sum(r["end"] == "stopped" for r in records) <= 1


@pytest.mark.parametrize("world, algorithm", [
    ("grid4", "q_learning"),
    pytest.param("arena", "dqn", marks=pytest.mark.skipif(importlib.util.find_spec("torch") is None,
                                                          reason="torch is not installed"))])
def test_training_goes_to_the_end_without_visualization_msgs(tmp_path, world, algorithm):
    """The RViz markers' package does not import (a shim shadows it): the views that need it are left out,
    once, and every episode is trained (the agent once dropped every tick after its first episode).
    """
    shim = tmp_path / "shim" / "visualization_msgs"
    shim.mkdir(parents=True)
    (shim / "__init__.py").write_text("raise ModuleNotFoundError(\"No module named 'visualization_msgs'\", "
                                      "name='visualization_msgs')\n")
    episodes, run = 6, tmp_path / "run"
    pfile = write_params(tmp_path / "p.yaml", {
        "/**": {"world": world, "seed": 1, "episodes": episodes, "algorithm": algorithm,
                **({"arena_max_frames": 120} if world == "arena" else {})},
        "agent_node": {"viz_period": 0.0},
        "trainer_node": {"run_dir": str(run), "plot": False, "print_stats": False}})
    with lease_domain() as lease:
        env = node_env(lease)
        env["PYTHONPATH"] = f"{shim.parent}{os.pathsep}{env['PYTHONPATH']}"
        procs = {n: NodeProcess.node(n, env, pfile, cwd=tmp_path) for n in ("trainer_node", "sim_node", "agent_node")}
        try:
            code = procs["trainer_node"].wait(TIMEOUT)
        finally:
            codes = [p.stop() for p in procs.values()]
    logs = procs["agent_node"].stderr + procs["sim_node"].stderr
    assert code == 0 and codes == [0, 0, 0], logs[-3000:]
    assert len((run / "episodes.jsonl").read_text().splitlines()) == episodes
    assert "[ERROR]" not in logs and "Traceback" not in logs, logs[-3000:]
    missing = "visualization_msgs is not installed: no /obstacles" if world == "arena" else \
        "visualization_msgs is not installed: no /policy_markers"
    assert logs.count(missing) == 1, logs[-3000:]


def test_agent_node_survives_malformed_messages_on_every_input(tmp_path):
    """NaN, inf, huge and inconsistent messages on /map, /goal_pose and the pose topic: logged, dropped."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import OccupancyGrid, Odometry
    from rcl_interfaces.srv import ListParameters

    def grid(res=0.2, w=4, h=4, data=None, ox=0.0):
        m = OccupancyGrid()
        m.header.frame_id = "map"
        m.info.resolution, m.info.width, m.info.height = res, w, h
        m.info.origin.position.x = ox
        m.info.origin.orientation.w = 1.0
        m.data = [0] * (w * h) if data is None else data
        return m

    def goal(x, y, frame="map"):
        g = PoseStamped()
        g.header.frame_id = frame
        g.pose.position.x, g.pose.position.y = x, y
        g.pose.orientation.w = 1.0
        return g

    def odom(x, y, qz=0.0, qw=1.0):
        o = Odometry()
        o.header.frame_id = "odom"
        o.pose.pose.position.x, o.pose.pose.position.y = x, y
        o.pose.pose.orientation.z, o.pose.pose.orientation.w = qz, qw
        return o

    bad_maps = [grid(res=0.0), grid(res=-0.1), grid(res=float("nan")), grid(data=[0] * 3),
                grid(ox=float("inf")), grid(w=0, h=0, data=[])]
    bad_goals = [goal(float("nan"), 0.1), goal(float("-inf"), 0.1), goal(1e300, 1e300), goal(0.1, 0.1, "elsewhere")]
    bad_poses = [odom(float("nan"), 0.0), odom(0.1, float("inf")), odom(0.1, 0.1, float("nan"), float("nan"))]
    with lease_domain() as lease:
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        pubs = {t: probe.node.create_publisher(m, t, q) for t, m, q in (
            ("/map", OccupancyGrid, qos.LATCHED), ("/goal_pose", PoseStamped, qos.LATCHED),
            ("/odom", Odometry, qos.STATE))}
        agent = NodeProcess.node("agent_node", env, None, ["-p", "world:=''", "-p", "reset_service:=''",
                                                           "-p", "stepping:=realtime", "-p", "status_period:=0.5",
                                                           "-p", "pose_type:=odometry"], cwd=tmp_path)
        probe.watch.append(agent)
        try:
            probe.wait_for(lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), "agent_node")
            probe.call(ListParameters, "/agent_node/list_parameters")   # answered: the agent is spinning
            for msgs, topic in ((bad_maps, "/map"), (bad_goals, "/goal_pose"), (bad_poses, "/odom")):
                for m in msgs:
                    pubs[topic].publish(m)
                    end = time.monotonic() + 0.3
                    while time.monotonic() < end:
                        probe.executor.spin_once(timeout_sec=0.05)
            pubs["/map"].publish(grid())                 # then good input: the agent uses it
            pubs["/goal_pose"].publish(goal(0.7, 0.7))
            end = time.monotonic() + 1.5
            while time.monotonic() < end:
                probe.executor.spin_once(timeout_sec=0.05)
            assert agent.running()
        finally:
            rc = agent.stop()
            probe.close()
    err = agent.stderr
    assert rc == 0, err[-3000:]
    assert "Traceback" not in err and "dropped after" not in err, err[-3000:]
    for fragment in ("resolution 0.0", "resolution -0.1", "resolution nan", "has 3 cells", "origin (inf",
                     "at least one", "(nan, 0.1): not finite", "(-inf, 0.1): not finite", "frame 'elsewhere'",
                     "pose on /odom that is not finite"):
        assert fragment in err, (fragment, err[-3000:])
    status = [line for line in err.splitlines() if "still waiting for" in line]
    # every bad /map was refused: /map was missing until the good one, which was taken
    assert "/map" in status[0] and not any("/map" in line for line in status[-2:]), status


@pytest.mark.parametrize("learner", [{}, {"algorithm": "actor_critic", "pg_options": "{network: tabular, lr: 0.1}"}],
                         ids=["q_learning", "tabular_actor_critic"])
def test_a_killed_agent_resumes_and_the_trainer_keeps_one_contiguous_log(tmp_path, learner):
    episodes = 40
    out = kill_and_restart(tmp_path, "agent_node", 5, episodes, {"checkpoint_every": 2, **learner},
                           lambda run, results: (run / "checkpoint.npz").exists() and len(results) >= 3,
                           "a checkpoint")
    log = out.check_finished()
    assert "agent_node" in out.codes                # the restarted agent stopped cleanly too
    run = out.run
    assert "resuming a killed run from" in log
    records = [json.loads(x) for x in (run / "episodes.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in records] == list(range(1, episodes + 1))
    resumed = {r.get("resumed_from") for r in records} - {None}
    assert len(resumed) == 1
    resumed = resumed.pop()
    assert resumed % 2 == 0 and resumed >= 2
    summary = json.loads((run / "summary.json").read_text())
    # (how many of the killed agent's results reached the trainer before it died depends on the load)
    assert summary["episodes"] == episodes and [r["at_episode"] for r in summary["agent_restarts"]] == [resumed + 1]
    assert not (run / "checkpoint.npz").exists()                       # complete: nothing left to resume


def test_a_map_of_another_size_mid_run_is_ignored_and_the_run_goes_on_as_before(tmp_path):
    """A valid 10x10 /map published after the first episode of a 25x25 run: the agent says once that it
    ignores it, every record is whole and the run is the headless one, episode for episode.
    """
    from nav_msgs.msg import OccupancyGrid

    from gridnav_ros.core.training.config import load_config
    from gridnav_ros.core.training.session import run_training

    run, episodes = tmp_path / "run", 40        # long enough that the map lands mid-run on an idle machine
    settings = {"world": "maze25", "seed": 2, "episodes": episodes, "algorithm": "q_learning"}
    pfile = write_params(tmp_path / "p.yaml", {"/**": settings, "trainer_node": {"run_dir": str(run), "plot": False}})
    with lease_domain() as lease:
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        results = probe.subscribe(String, "/agent/episode_result", qos.RESULTS)
        procs = [NodeProcess.node(n, env, pfile, cwd=tmp_path) for n in ("trainer_node", "sim_node", "agent_node")]
        probe.watch += procs
        small = OccupancyGrid()
        small.header.frame_id = "map"
        small.info.resolution, small.info.width, small.info.height = 0.16, 10, 10
        small.info.origin.orientation.w = 1.0
        small.data = [0] * 100
        pub = probe.node.create_publisher(OccupancyGrid, "/map", qos.LATCHED)   # matched before episode 1 ends
        try:
            probe.wait_for(lambda: pub.get_subscription_count() > 0, "the nodes to subscribe to the probe's /map")
            probe.wait_for(lambda: results and pub.get_subscription_count() > 0, "the first episode")
            pub.publish(small)
            probe.watch.remove(procs[0])
            probe.wait_for(lambda: not procs[0].running(), "the trainer to finish", timeout=180)
        finally:
            codes = [p.stop() for p in procs]
            probe.close()
    assert codes == [0, 0, 0], (procs[2].stderr[-3000:], procs[0].stderr[-2000:])
    log = procs[2].stderr
    assert log.count("ignoring a /map whose agent grid is 10x10 cells of 0.16 m") == 1
    assert log.index("ignoring a /map") < log.index(f"finished {episodes} episodes")       # mid-run
    records = [json.loads(x) for x in (run / "episodes.jsonl").read_text().splitlines()]
    _, _, headless = run_training(load_config(None, settings), write=False)
    assert [(r["episode"], r["steps"], r["return"]) for r in records] == \
        [(r.episode, r.steps, r.return_) for r in headless]
    assert json.loads((run / "summary.json").read_text())["episodes"] == episodes
