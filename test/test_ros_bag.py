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

"""Recording over ROS: ``gridnav_launch --record`` writes a rosbag2 bag (MCAP) that rosbags reads back
whole, ``gridnav bag summary`` on it, and recorder_node on its own (QoS from the graph, SIGINT).
"""

from __future__ import annotations

import io
import os
import subprocess
import sys

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("rosbags")

import yaml  # noqa: E402
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rosbags.interfaces import QosDurability, QosHistory, QosReliability  # noqa: E402
from rosbags.rosbag2 import Reader  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from gridnav_ros.bag import typestore_for  # noqa: E402
from gridnav_ros.nodes import qos  # noqa: E402
from gridnav_ros.nodes.distro import TWIST, TWIST_STAMPED, default_stamped_cmd_vel, ros_distro  # noqa: E402
from gridnav_ros.nodes.domain import lease_domain  # noqa: E402
from gridnav_ros.core.records.runlog import read_records  # noqa: E402
from gridnav_ros.launcher import recorder_command, recording_params, run_stack  # noqa: E402
from gridnav_ros.nodes.recorder_node import adapted_qos, matches, rosbags_qos  # noqa: E402
from ros_harness import REPO, TIMEOUT, NodeProcess, Probe, json_lines, node_env, write_params  # noqa: E402

EPISODES = 4


def read_back(bag):
    """{topic: [(type, deserialized message, offered qos), ...]} of every message, with rosbags' reader."""
    ts = typestore_for(ros_distro())
    out: dict[str, list] = {}
    with Reader(bag) as reader:
        for conn, _stamp, raw in reader.messages():
            msg = ts.deserialize_cdr(raw, conn.msgtype)
            out.setdefault(conn.topic, []).append((conn.msgtype, msg, conn.ext.offered_qos_profiles))
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert {t: len(v) for t, v in out.items()} == counts
    return out


def metadata_topics(bag) -> dict[str, dict]:
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    return {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}


FAKE_RVIZ = """#!/bin/sh
echo "$@" > "$FAKE_RVIZ_OUT"
trap 'echo stopped >> "$FAKE_RVIZ_OUT"; exit 0' INT TERM
while :; do sleep 0.1; done
"""


@pytest.mark.slow
def test_launcher_records_the_run(tmp_path):
    """--record and --rviz (an rviz2 on PATH that notes how it was started and stopped)."""
    bag, run = tmp_path / "bag", tmp_path / "run"
    tools = tmp_path / "bin"
    tools.mkdir()
    (tools / "rviz2").write_text(FAKE_RVIZ)
    (tools / "rviz2").chmod(0o755)
    with lease_domain() as lease:
        env = node_env(lease)
        env["PATH"] = f"{tools}{os.pathsep}{env.get('PATH', '')}"
        env["FAKE_RVIZ_OUT"] = str(tmp_path / "rviz.txt")
        proc = NodeProcess([sys.executable, "-m", "gridnav_ros.launcher", "--world", "grid4", "--episodes",
                            str(EPISODES), "--seed", "3", "--algo", "q_learning", "--out", str(run),
                            "--record", str(bag), "--rviz", "--domain-id", str(lease.domain_id), "--quiet",
                            "--timeout", "150"], env, cwd=tmp_path)
        rc = proc.wait(200)
    assert rc == 0, proc.stderr[-3000:]
    stats = json_lines(proc.stdout)
    assert len(stats) == EPISODES
    assert (tmp_path / "rviz.txt").read_text().splitlines() == [
        f"-d {REPO / 'rviz' / 'gridnav.rviz'} --ros-args -p use_sim_time:=true", "stopped"]
    files = sorted(p.name for p in bag.iterdir())
    assert files == ["bag.mcap", "metadata.yaml"]
    assert (bag / "bag.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n"

    topics = read_back(bag)
    assert {"/episode_stats", "/odom", "/cmd_vel", "/map", "/goal_pose"} <= set(topics)
    assert set(topics) <= {"/episode_stats", "/odom", "/cmd_vel", "/map", "/goal_pose", "/policy_markers",
                           "/value_map", "/greedy_path", "/trajectory"}
    # the stats, as the trainer printed them
    import json

    assert [json.loads(m.data) for _, m, _ in topics["/episode_stats"]] == stats
    # the map once, latched, and what it says
    assert len(topics["/map"]) == 1
    kind, grid, offered = topics["/map"][0]
    assert kind == "nav_msgs/msg/OccupancyGrid" and (grid.info.width, grid.info.height) == (4, 4)
    assert grid.header.frame_id == "map" and len(grid.data) == 16
    assert offered and all(q.durability == QosDurability.TRANSIENT_LOCAL for q in offered)
    assert all(q.reliability == QosReliability.RELIABLE for q in offered)
    meta = metadata_topics(bag)
    for topic in ("/map", "/goal_pose", "/episode_stats"):
        assert [q["durability"] for q in meta[topic]["topic_metadata"]["offered_qos_profiles"]] == \
            ["transient_local"], topic
    assert [q["durability"] for q in meta["/odom"]["topic_metadata"]["offered_qos_profiles"]] == ["volatile"]
    assert meta["/map"]["message_count"] == 1 and meta["/episode_stats"]["message_count"] == EPISODES
    # the loop: one odometry per reset and per move, from the first episode's first reset on
    assert len(topics["/odom"]) == sum(d["steps"] for d in stats) + EPISODES
    assert {kind for kind, _, _ in topics["/cmd_vel"]} == {TWIST_STAMPED if default_stamped_cmd_vel() else TWIST}
    assert len(topics["/goal_pose"]) == 1 and topics["/goal_pose"][0][1].header.frame_id == "map"

    # gridnav bag summary on it
    res = subprocess.run([sys.executable, "-m", "gridnav_ros.cli", "bag", "summary", str(bag)], cwd=tmp_path,
                         env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    rows = {line.split()[0]: line.split() for line in res.stdout.splitlines() if line.startswith("/")}
    for topic, msgs in topics.items():
        assert rows[topic][1:3] == [msgs[0][0], str(len(msgs))], topic
    assert f"episodes on /episode_stats: {EPISODES} (algorithm q_learning, world grid4, seed 3)" in res.stdout
    assert (bag / "curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_recorder_node_qos_from_the_graph_and_sigint(tmp_path):
    """Latched messages sent before it starts, a best-effort topic, a topic nobody publishes; Ctrl-C closes."""
    bag = tmp_path / "bag"
    best_effort = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.VOLATILE)
    with lease_domain() as lease:
        probe = Probe(lease.domain_id)
        stats = probe.node.create_publisher(String, "/episode_stats", qos.STATS)
        noisy = probe.node.create_publisher(String, "/noisy", best_effort)
        for i in range(3):
            stats.publish(String(data=f'{{"episode": {i + 1}}}'))
        ready = probe.subscribe(String, "/recorder/ready", qos.LATCHED)
        rec = NodeProcess.node("recorder_node", node_env(lease), extra=[
            "-p", f"bag:={bag}", "-p", "topics:=/episode_stats,/noisy,/absent",
            "-p", "ready_topics:=/episode_stats,/noisy"], cwd=tmp_path)
        probe.watch.append(rec)
        try:
            probe.wait_for(lambda: ready, "the recorder's recorder/ready")
            for i in range(3, 5):
                stats.publish(String(data=f'{{"episode": {i + 1}}}'))
            # (its recorder/ready says its side matched: this side learns of its subscription a little later)
            probe.wait_for(lambda: noisy.get_subscription_count() > 0, "the recorder on /noisy")
            probe.wait_for(lambda: probe.node.get_subscriptions_info_by_topic("/noisy"), "the recorder's /noisy")
            seen = probe.node.get_subscriptions_info_by_topic("/noisy")
            assert [int(i.qos_profile.reliability) for i in seen] == [int(ReliabilityPolicy.BEST_EFFORT)]
            for i in range(5):
                noisy.publish(String(data=f"n{i}"))
            probe.watch.remove(rec)
            assert rec.stop() == 0, rec.stderr[-3000:]
        finally:
            rec.stop()
            probe.close()
    recorded = ["/episode_stats", "std_msgs/msg/String", "/noisy", "std_msgs/msg/String"]
    assert len(ready) == 1 and sorted(ready[0].data.split()) == sorted(recorded)
    topics = read_back(bag)
    assert "/absent" not in topics
    assert [m.data for _, m, _ in topics["/episode_stats"]] == [f'{{"episode": {i + 1}}}' for i in range(5)]
    assert 1 <= len(topics["/noisy"]) <= 5
    meta = metadata_topics(bag)
    assert meta["/noisy"]["topic_metadata"]["offered_qos_profiles"][0]["reliability"] == "best_effort"
    assert meta["/episode_stats"]["topic_metadata"]["offered_qos_profiles"][0]["durability"] == "transient_local"
    assert "closed: " in rec.stderr


def test_a_recorder_started_last_still_records_the_run_from_its_start(tmp_path):
    """The nodes as record:=DIR starts them (the agent waits for recorder/ready: recording_params), the
    recorder last of all, as a slow start under ros2 launch has it: the bag holds every odometry of the run
    (once it held none, and 218 of 328 commands).
    """
    bag, run = tmp_path / "bag", tmp_path / "run"
    pfile = write_params(tmp_path / "p.yaml", {
        "/**": {"world": "grid4", "seed": 3, "episodes": EPISODES, "algorithm": "q_learning"},
        "agent_node": {"status_period": 0.5, **recording_params(bag)["agent_node"]},
        "sim_node": recording_params(bag)["sim_node"],
        "trainer_node": {"run_dir": str(run), "plot": False, "print_stats": False}})
    with lease_domain() as lease:
        env = node_env(lease)
        procs = [NodeProcess.node(n, env, pfile, cwd=tmp_path) for n in ("trainer_node", "sim_node", "agent_node")]
        try:
            procs[2].wait_for_stderr("recorder_node (recorder/ready)")      # (its status line)
            recorder = NodeProcess(recorder_command(bag, tmp_path, quiet=False), env, cwd=tmp_path)
            assert procs[0].wait(TIMEOUT) == 0, procs[2].stderr[-3000:]
        finally:
            codes = [p.stop() for p in procs[1:]] + [recorder.stop()]
    assert codes == [0, 0, 0], recorder.stderr[-3000:]
    stats = read_records(run / "episodes.jsonl")
    topics = read_back(bag)
    assert len(topics["/odom"]) == sum(d["steps"] for d in stats) + EPISODES     # one per reset and per move
    assert len(topics["/cmd_vel"]) >= sum(d["steps"] for d in stats)              # one per move, and the stops
    assert len(topics["/episode_stats"]) == EPISODES and len(topics["/map"]) == 1


def test_a_recorder_that_exits_stops_nothing(tmp_path, capfd):
    run = tmp_path / "run"
    pfile = write_params(tmp_path / "p.yaml", {
        "/**": {"world": "grid4", "seed": 3, "episodes": EPISODES, "algorithm": "q_learning"},
        "trainer_node": {"run_dir": str(run), "plot": False}})
    with lease_domain() as lease:
        status = run_stack(pfile, node_env(lease), quiet=True, timeout=TIMEOUT, out=io.StringIO(),
                           recorder=[sys.executable, "-c", "raise SystemExit(3)"])
    err = capfd.readouterr().err
    assert "gridnav_launch: recorder_node exited with status 3; training goes on" in err
    assert len(read_records(run / "episodes.jsonl")) == EPISODES
    assert status == 3 and "recorder_node exited with status 3: the bag may be incomplete" in err


def test_recorder_node_refuses_a_used_folder(tmp_path):
    full = tmp_path / "full"
    full.mkdir()
    (full / "x").write_text("x")
    with lease_domain() as lease:
        proc = NodeProcess.node("recorder_node", node_env(lease), extra=["-p", f"bag:={full}"], cwd=tmp_path)
        rc = proc.wait()
    assert rc == 2
    assert proc.stderr.strip().splitlines() == [
        f"recorder_node: error: record folder '{full}' exists, is not a bag and is not empty (name a new folder)"]
    assert sorted(p.name for p in full.iterdir()) == ["x"]


def test_launcher_bad_record_folder_starts_nothing(tmp_path):
    (tmp_path / "file").write_text("x")
    res = subprocess.run([sys.executable, "-m", "gridnav_ros.launcher", "--world", "grid4", "--record",
                          str(tmp_path / "file")], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                         env={**os.environ, "PYTHONPATH": str(REPO)})
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.strip().splitlines() == [
        f"gridnav_launch: error: record folder '{tmp_path / 'file'}' exists and is not a folder (nor a bag)"]


def test_qos_of_the_bag():
    latched = rosbags_qos(qos.LATCHED)
    assert (latched.history, latched.depth, latched.reliability, latched.durability) == (
        QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL)
    assert (latched.deadline.sec, latched.deadline.nsec) == (0, 0)
    be = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
    assert rosbags_qos(be).reliability == QosReliability.BEST_EFFORT
    # a subscription that matches every publisher: transient local only if all of them are
    both = adapted_qos([qos.LATCHED, qos.STATE], 1000)
    assert (both.reliability, both.durability, both.depth) == (
        ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE, 1000)
    latched_sub = adapted_qos([qos.LATCHED, qos.STATS], 7)
    assert latched_sub.durability == DurabilityPolicy.TRANSIENT_LOCAL and matches(latched_sub, [qos.STATS])
    assert not matches(latched_sub, [qos.STATE]) and not matches(adapted_qos([qos.STATE], 1), [be])
    assert adapted_qos([qos.STATE, be], 1).reliability == ReliabilityPolicy.BEST_EFFORT


class _Graph:
    """A node's view for RecorderWait: the subscriptions on a topic in its graph, and its own warnings."""

    def __init__(self):
        self.subscriptions, self.warnings = [], []

    def get_subscriptions_info_by_topic(self, _topic):
        return self.subscriptions

    def get_logger(self):
        return self

    def warning(self, text):
        self.warnings.append(text)


class _Publisher:
    topic_name = "/odom"

    def __init__(self):
        self.matched = 0

    def get_subscription_count(self):
        return self.matched


def test_recorder_wait_needs_the_publishers_side_matched(monkeypatch):
    """The recorder matches a publisher first (its reader is made once it sees the publisher): a node with
    recorder_wait goes on only when its own publisher is matched to every subscription its graph has, one of
    them recorder_node's -- the first /odom of the run once missed the bag for want of this (1 of 141).
    """
    from types import SimpleNamespace

    from gridnav_ros.nodes import adapters

    clock = [100.0]
    monkeypatch.setattr(adapters.time, "monotonic", lambda: clock[0])
    node, pub = _Graph(), _Publisher()
    assert adapters.RecorderWait(node, 0.0).reached(pub)            # no wait
    wait = adapters.RecorderWait(node, 60.0)
    agent = SimpleNamespace(node_name="agent_node")
    node.subscriptions, pub.matched = [agent], 1
    assert not wait.reached(pub)                                    # no recorder in the graph yet
    node.subscriptions = [agent, SimpleNamespace(node_name="recorder_node")]
    assert not wait.reached(pub)                                    # seen, not matched on this side
    pub.matched = 2
    assert wait.reached(pub) and wait.reached(pub) and node.warnings == []
    late = adapters.RecorderWait(node, 60.0)
    node.subscriptions, pub.matched = [agent], 1
    clock[0] += 60.5
    assert late.reached(pub) and len(node.warnings) == 1 and "/odom" in node.warnings[0]
