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

"""Seed 004's arena over ROS 2: sim_node's interfaces against VecArena, and the lock-step run = headless."""

from __future__ import annotations

import importlib.util
import json
import math
import sys
import time

import numpy as np
import pytest

pytest.importorskip("rclpy")

from geometry_msgs.msg import Twist  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from sensor_msgs.msg import Image, LaserScan, Range  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from gridnav_ros.core.arena.config import ArenaConfig  # noqa: E402
from gridnav_ros.core.arena.vec import VecArena  # noqa: E402
from gridnav_ros.nodes import qos  # noqa: E402
from gridnav_ros.nodes.domain import lease_domain  # noqa: E402
from ros_harness import NodeProcess, Probe, node_env, write_params  # noqa: E402

HAS_MARKERS = importlib.util.find_spec("visualization_msgs") is not None
HAS_TORCH = importlib.util.find_spec("torch") is not None
SEED = 5
SCALE = 0.01
SPEED = 120.0 * SCALE
D = math.sqrt(0.5)
# the test's own stand-in for the command of each action: (linear.x, linear.y) in REP-103 m/s (y up)
COMMANDS = {0: (0.0, 0.0), 1: (0.0, SPEED), 2: (D * SPEED, D * SPEED), 3: (SPEED, 0.0), 4: (D * SPEED, -D * SPEED),
            5: (0.0, -SPEED), 6: (-D * SPEED, -D * SPEED), 7: (-SPEED, 0.0), 8: (-D * SPEED, D * SPEED)}


@pytest.fixture(scope="module")
def arena_sim(tmp_path_factory):
    """One arena sim_node (lockstep, Twist, images of 40 px) and a probe on its topics."""
    with lease_domain() as lease:
        env = node_env(lease)
        sim = NodeProcess.node("sim_node", env, extra=[
            "-p", "world:=arena", "-p", f"seed:={SEED}", "-p", "enable_stamped_cmd_vel:=false",
            "-p", "publish_image:=true", "-p", "arena_image_size:=40"], cwd=tmp_path_factory.mktemp("sim"))
        probe = Probe(lease.domain_id)
        probe.watch.append(sim)
        topics = {"odom": probe.subscribe(Odometry, "/odom", qos.STATE),
                  "scan": probe.subscribe(LaserScan, "/scan", qos.STATE),
                  "bumper": probe.subscribe(Range, "/bumper", qos.STATE),
                  "image": probe.subscribe(Image, "/camera/image_raw", qos.STATE)}
        if HAS_MARKERS:
            from visualization_msgs.msg import MarkerArray
            topics["obstacles"] = probe.subscribe(MarkerArray, "/obstacles", qos.STATE)
        pub = probe.node.create_publisher(Twist, "/cmd_vel", qos.COMMAND)
        probe.wait_for(lambda: pub.get_subscription_count() > 0, "sim_node's /cmd_vel")
        names = {"odom": "/odom", "scan": "/scan", "bumper": "/bumper", "image": "/camera/image_raw",
                 "obstacles": "/obstacles"}
        probe.wait_for(lambda: all(probe.node.count_publishers(names[k]) > 0 for k in topics), "sim_node's topics")
        try:
            yield probe, pub, topics
        finally:
            probe.close()
            assert sim.stop() == 0, sim.stderr[-3000:]


def _reset(probe, timeout: float = 30.0):
    """Call /reset_world until it resets: it refuses ("call again") while the simulator has not yet
    matched a reader of /odom (discovery on a busy machine lags the probe's own view of the graph).
    """
    end = time.monotonic() + timeout
    while True:
        res = probe.call(Trigger, "/reset_world")
        if res.success or "call again" not in res.message or time.monotonic() > end:
            return res
        probe.executor.spin_once(timeout_sec=0.1)


def _stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _counts(topics):
    return {k: len(v) for k, v in topics.items()}


def _check_state(topics, ref: VecArena, before, frames: int, contact: bool = False):
    """Exactly one new message per topic (``frames`` images), one stamp, equal to the reference arena."""
    after = _counts(topics)
    expected = {k: before[k] + (frames if k == "image" else 1) for k in before}
    assert after == expected
    odom, scan, bumper = topics["odom"][-1], topics["scan"][-1], topics["bumper"][-1]
    stamp = _stamp(odom)
    assert _stamp(scan) == stamp and all(_stamp(m) == stamp for m in topics["image"][-frames:])
    assert (_stamp(bumper) <= stamp if contact else _stamp(bumper) == stamp)     # contact: its frame's time
    assert (bumper.range == -math.inf) == contact
    x, y = ref.agent[0]
    assert odom.pose.pose.position.x == pytest.approx(x * SCALE, abs=1e-12)
    assert odom.pose.pose.position.y == pytest.approx((400.0 - y) * SCALE, abs=1e-12)
    assert (odom.header.frame_id, odom.child_frame_id, scan.header.frame_id) == ("odom", "base_link", "laser")
    assert scan.angle_min == 0.0 and scan.angle_increment == pytest.approx(2 * math.pi / 32)
    assert scan.range_max == 2.0
    np.testing.assert_array_equal(np.asarray(scan.ranges, dtype=np.float32), ref.scan([0])[0] * np.float32(2.0))
    assert bumper.min_range == bumper.max_range == pytest.approx(ArenaConfig().radius * SCALE)
    if HAS_MARKERS:
        markers = topics["obstacles"][-1].markers
        assert markers[0].action == 3 and _stamp(markers[0]) == stamp          # DELETEALL first
        assert len(markers) == 1 + int(ref.alive[0].sum())
        assert all(m.scale.x == pytest.approx(2 * ArenaConfig().radius * SCALE) for m in markers[1:])
    img = topics["image"][-1]
    assert (img.encoding, img.height, img.width) == ("mono8", 40, 40)
    pixels = np.frombuffer(bytes(img.data), dtype=np.uint8).reshape(40, 40)
    assert pixels[int(y * 0.1), int(x * 0.1)] == 255                       # the agent's pixel
    return stamp


def _send(probe, pub, topics, vx, vy, wz=0.0):
    before = _counts(topics)
    t = Twist()
    t.linear.x, t.linear.y, t.angular.z = vx, vy, wz
    pub.publish(t)
    probe.wait_for(lambda: all(len(topics[k]) > before[k] for k in ("odom", "scan", "bumper")) and
                   (not HAS_MARKERS or len(topics["obstacles"]) > before["obstacles"]) and
                   len(topics["image"]) >= before["image"] + 3, "the step's messages")
    return before


def test_sim_lockstep_against_vecarena(arena_sim):
    probe, pub, topics = arena_sim
    ref = VecArena(ArenaConfig(image_size=40), 1, seed=SEED)
    # the reset: the start state, the start frame three times
    before = _counts(topics)
    res = _reset(probe)
    assert res.success and "x=2.000 y=1.000" in res.message
    ref.reset()
    probe.wait_for(lambda: len(topics["image"]) >= before["image"] + 3 and len(topics["bumper"]) > before["bumper"],
                   "the start state")
    last = _check_state(topics, ref, before, 3)
    # all 9 actions, then a diff-drive command (linear.x alone: right), a turn in place (stay)
    cases = [(a, (*COMMANDS[a], 0.0)) for a in range(9)] + [(3, (1.0, 0.0, 0.5)), (0, (0.0, 0.0, 1.0))]
    for action, (vx, vy, wz) in cases:
        before = _send(probe, pub, topics, vx, vy, wz)
        ref.step(np.array([action]))
        stamp = _check_state(topics, ref, before, 3)
        assert stamp - last == round(3 / 60 * 1e9) or abs(stamp - last - 5e7) <= 1
        last = stamp
        tw = topics["odom"][-1].twist.twist.linear
        ex, ey = COMMANDS[action]
        assert (tw.x, tw.y) == (pytest.approx(ex), pytest.approx(ey))
    # NaN and huge commands are no step: the next valid one is the only one answered
    for bad in ((math.nan, 0.0), (1e30, 0.0), (math.inf, 1.0)):
        t = Twist()
        t.linear.x, t.linear.y = bad
        pub.publish(t)
    before = _send(probe, pub, topics, *COMMANDS[0])
    ref.step(np.array([0]))
    _check_state(topics, ref, before, 3)
    # stay until hit: /bumper -inf stamped at the contact frame; then commands are ignored until a reset
    for _ in range(400):
        before = _send(probe, pub, topics, *COMMANDS[0])
        ref.step(np.array([0]))
        if ref.collided[0]:
            break
    assert ref.collided[0]
    _check_state(topics, ref, before, 3, contact=True)
    contact_frames = (_stamp(topics["bumper"][-1]) - _stamp(topics["odom"][0])) / (1e9 / 60)
    assert round(contact_frames) == ref.t[0]
    before = _counts(topics)
    pub.publish(Twist())
    end = probe.node.get_clock().now().nanoseconds + 300_000_000
    probe.wait_for(lambda: probe.node.get_clock().now().nanoseconds > end, "a pause")
    assert _counts(topics) == before
    res = _reset(probe)
    assert res.success
    ref.reset_arenas(np.ones(1, dtype=bool))
    probe.wait_for(lambda: len(topics["image"]) >= before["image"] + 3 and len(topics["bumper"]) > before["bumper"],
                   "the new start state")
    _check_state(topics, ref, before, 3)


@pytest.mark.parametrize("bad, text", [("arena_radius:=0.0", "arena_radius"), ("obs:=lidar", "obs")])
def test_bad_arena_parameter(tmp_path, bad, text):
    with lease_domain() as lease:
        proc = NodeProcess.node("sim_node", node_env(lease), extra=["-p", "world:=arena", "-p", bad], cwd=tmp_path)
        rc = proc.wait(30)
    lines = proc.stderr.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("sim_node: error: parameter " + text), proc.stderr


@pytest.mark.skipif(not HAS_TORCH, reason="torch is not installed")
@pytest.mark.parametrize("time_feature", [False, True])
def test_lockstep_arena_run_is_the_headless_run(tmp_path, time_feature):
    """sim_node + agent_node + trainer_node in lock-step = the headless run with one arena, episode for episode
    (with the time feature, the agent counts the frames from the stamps as VecArena does).
    """
    from gridnav_ros.core.training.config import make_config
    from gridnav_ros.core.training.session import run_training

    episodes, seed = 4, 3
    run = tmp_path / "run"
    pfile = write_params(tmp_path / "p.yaml", {
        "/**": {"world": "arena", "seed": seed, "episodes": episodes, "algorithm": "dqn", "obs": "scan",
                "arena_max_frames": 300, "arena_time_feature": time_feature},
        "agent_node": {"dqn_options": "{hidden: [32], warmup: 64, epsilon: 0.0, epsilon_min: 0.0}"},
        "trainer_node": {"run_dir": str(run), "plot": False, "print_stats": False}})
    with lease_domain() as lease:
        env = node_env(lease)
        procs = [NodeProcess.node(n, env, pfile, cwd=tmp_path) for n in ("trainer_node", "sim_node", "agent_node")]
        try:
            assert procs[0].wait(120) == 0, procs[0].stderr[-3000:]
        finally:
            codes = [p.stop() for p in procs[1:]]
        assert codes == [0, 0], procs[2].stderr[-3000:]
    records = [json.loads(line) for line in (run / "episodes.jsonl").read_text().splitlines()]
    cfg = make_config({"world": "arena", "seed": seed, "episodes": episodes, "algo": "dqn", "obs": "scan",
                       "num_envs": 1, "eval_episodes": 0, "arena": {"max_frames": 300, "time_feature": time_feature},
                       "dqn": {"hidden": [32], "warmup": 64, "epsilon": 0.0, "epsilon_min": 0.0}})
    headless: list[dict] = []
    summary, _, _ = run_training(cfg, on_episode=headless.append, write=False)
    assert [(r["steps"], r["return"], r["end"]) for r in records] == \
        [(r["steps"], r["return"], r["end"]) for r in headless]
    ros = json.loads((run / "summary.json").read_text())
    for key in ("mean_steps", "final_mean_steps", "max_steps", "step_cap", "obs", "episodes", "success_rate"):
        assert ros[key] == summary[key], key
    assert ros["policy"] == str((run / "policy.pt").resolve()) and (run / "policy.pt").is_file()
    assert sys.executable
