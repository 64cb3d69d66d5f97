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

"""What the ROS 2 command line sees, tested through the same services and signals it uses:
parameter descriptors (``ros2 param describe``), run-time changes (``ros2 param set``), a dump
that round-trips (``ros2 param dump`` + ``--params-file``), ``-p`` beating a params file, warnings
for unknown parameters and for the other /cmd_vel type, the agent's status messages, a stop by
SIGINT as ``ros2 launch`` sends it (twice), and a ROS run's summary equal to the headless one.
"""

from __future__ import annotations

import importlib.util
import json
import signal
import sys
import time

import pytest
import yaml

pytest.importorskip("rclpy")

from geometry_msgs.msg import Twist  # noqa: E402
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters  # noqa: E402
from rclpy.parameter import parameter_value_to_python  # noqa: E402

from gridnav_ros.core.training.config import make_config  # noqa: E402
from gridnav_ros.core.records.metrics import RESULT_FIELDS  # noqa: E402
from gridnav_ros.core.training.session import run_training  # noqa: E402
from gridnav_ros.nodes import qos  # noqa: E402
from gridnav_ros.nodes.domain import lease_domain  # noqa: E402
from ros_harness import TIMEOUT, NodeProcess, Probe, node_env, write_params  # noqa: E402


LAUNCH_SIGTERM_TIMEOUT_S = 5.0     # ros2 launch: SIGINT, then SIGTERM after this (launch's sigterm_timeout)


def _call(probe, srv_type, name, request):
    """One service call, as ros2 param's.  A request sent the moment the service is seen can be lost (the
    server's reply writer has not yet matched this client's reader, a DDS race), so an unanswered request
    is sent again, every 5 s, until the probe's timeout.
    """
    client = probe.node.create_client(srv_type, name)
    probe.wait_for(client.service_is_ready, f"service {name}")
    futures = [client.call_async(request)]
    sent = [time.monotonic()]

    def answered():
        if any(f.done() for f in futures):
            return True
        if time.monotonic() - sent[0] > 5.0:
            futures.append(client.call_async(request))
            sent[0] = time.monotonic()
        return False

    probe.wait_for(answered, f"response of {name}")
    return next(f for f in futures if f.done()).result()


def _dump(probe, node):
    """What ``ros2 param dump /node`` writes: list, get, parameter_value_to_python, yaml.dump."""
    names = sorted(_call(probe, ListParameters, f"/{node}/list_parameters",
                         ListParameters.Request()).result.names)
    values = _call(probe, GetParameters, f"/{node}/get_parameters",
                   GetParameters.Request(names=names)).values
    return yaml.dump({f"/{node}": {"ros__parameters": {n: parameter_value_to_python(v)
                                                       for n, v in zip(names, values)}}},
                     default_flow_style=False)


def _set(probe, node, name, ptype, **value):
    req = SetParameters.Request(parameters=[Parameter(name=name, value=ParameterValue(type=ptype, **value))])
    return _call(probe, SetParameters, f"/{node}/set_parameters", req).results[0]


def _get(probe, node, *names):
    values = _call(probe, GetParameters, f"/{node}/get_parameters", GetParameters.Request(names=list(names))).values
    return [parameter_value_to_python(v) for v in values]


def test_descriptors_changes_and_a_dump_that_round_trips(tmp_path):
    with lease_domain() as lease:
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        sim = NodeProcess.node("sim_node", env, None, ["-p", "world:=grid4"], cwd=tmp_path)
        probe.watch.append(sim)
        try:
            desc = _call(probe, DescribeParameters, "/sim_node/describe_parameters",
                         DescribeParameters.Request(names=["control_period", "seed", "robot", "max_linear_speed"]))
            cp, seed, robot, speed = desc.descriptors
            assert cp.type == ParameterType.PARAMETER_DOUBLE and cp.read_only
            assert cp.floating_point_range[0].from_value == 0.0 and "> 0" in cp.additional_constraints
            assert seed.type == ParameterType.PARAMETER_INTEGER and seed.integer_range[0].from_value == 0
            assert robot.type == ParameterType.PARAMETER_STRING and "holonomic | ssmr" in robot.additional_constraints
            assert not speed.read_only
            # ros2 param set
            assert _set(probe, "sim_node", "use_sim_time", ParameterType.PARAMETER_BOOL, bool_value=True).successful
            refused = _set(probe, "sim_node", "seed", ParameterType.PARAMETER_INTEGER, integer_value=4)
            assert not refused.successful and "read-only" in refused.reason
            refused = _set(probe, "sim_node", "max_linear_speed", ParameterType.PARAMETER_DOUBLE, double_value=-1.0)
            assert not refused.successful
            assert _set(probe, "sim_node", "max_linear_speed", ParameterType.PARAMETER_DOUBLE,
                        double_value=0.5).successful
            assert _get(probe, "sim_node", "max_linear_speed", "seed") == [0.5, 1]
            dump = _dump(probe, "sim_node")
        finally:
            rc = sim.stop()
            probe.close()
    assert rc == 0, sim.stderr[-2000:]
    assert "start: null" in dump                 # what made the old round trip fail
    dump_file = tmp_path / "dump.yaml"
    dump_file.write_text(dump)
    with lease_domain() as lease:                # a new probe: its graph has no trace of the first sim
        probe = Probe(lease.domain_id)
        again = NodeProcess.node("sim_node", node_env(lease), dump_file, cwd=tmp_path)
        probe.watch = [again]
        try:
            assert _dump(probe, "sim_node") == dump
            probe.wait_for(lambda: probe.node.count_publishers("/odom") > 0, "the sim's /odom")
        finally:
            rc = again.stop()
            probe.close()
    assert rc == 0, again.stderr[-2000:]
    assert "Traceback" not in again.stderr and "unknown parameter" not in again.stderr


def test_command_line_beats_the_file_and_unknown_parameters_are_named(tmp_path):
    pfile = write_params(tmp_path / "robot.yaml", {"agent_node": {"mode": "eval", "policy": "", "world": "grid4"}})
    with lease_domain() as lease:
        probe = Probe(lease.domain_id)
        agent = NodeProcess.node("agent_node", node_env(lease), pfile,
                                 ["-p", "mode:=train", "-p", "nosuch_param:=1"], cwd=tmp_path)
        probe.watch.append(agent)
        try:
            assert _get(probe, "agent_node", "mode") == ["train"]   # eval without a policy would exit 2
        finally:
            rc = agent.stop()
            probe.close()
    assert rc == 0, agent.stderr[-2000:]
    assert "ignoring unknown parameter 'nosuch_param' from -p" in agent.stderr


def test_sim_takes_the_cmd_vel_type_its_publishers_use_and_an_agent_says_what_it_waits_for(tmp_path):
    from nav_msgs.msg import Odometry
    from std_srvs.srv import Trigger

    with lease_domain() as lease:
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        sim = NodeProcess.node("sim_node", env, None, ["-p", "enable_stamped_cmd_vel:=true"], cwd=tmp_path)
        probe.watch += [sim]
        try:
            odom = probe.subscribe(Odometry, "/odom", qos.STATE)
            pub = probe.node.create_publisher(Twist, "/cmd_vel", qos.COMMAND)   # a Twist-only base driver
            probe.wait_for(lambda: pub.get_subscription_count() > 0, "the sim taking Twist on /cmd_vel")
            probe.wait_for(lambda: probe.node.count_publishers("/odom") > 0, "the sim's /odom")
            for vx, vy in ((0.0, 0.16), (-0.16, 0.0)):     # docs/ros.md's, each from the start: up, left
                n = len(odom)
                while not probe.call(Trigger, "/reset_world").success:
                    probe.executor.spin_once(timeout_sec=0.1)
                probe.wait_for(lambda: len(odom) > n, "odometry after the reset")
                n = len(odom)
                twist = Twist()
                twist.linear.x, twist.linear.y = vx, vy
                pub.publish(twist)                  # in the type the sim now takes
                before = odom[n - 1].pose.pose.position
                probe.wait_for(lambda: len(odom) > n and (odom[-1].pose.pose.position.x, odom[-1].pose.pose.position.y)
                               != (before.x, before.y), "the robot moving after a Twist")
                after = odom[-1].pose.pose.position
                assert (after.x - before.x) * vx >= 0 and (after.y - before.y) * vy >= 0, (vx, vy, before, after)
        finally:
            sim_rc = sim.stop()
            probe.close()
    assert sim_rc == 0, sim.stderr[-2000:]
    assert "/cmd_vel: Twist, the type its publishers use (not enable_stamped_cmd_vel:=true)" in sim.stderr
    with lease_domain() as lease:           # an agent alone says what it waits for
        agent = NodeProcess.node("agent_node", node_env(lease), None, ["-p", "status_period:=0.5"], cwd=tmp_path)
        try:
            agent.wait_for_stderr("still waiting for /map, /goal_pose, a pose on odom, a /cmd_vel subscriber")
        finally:
            assert agent.stop() == 0, agent.stderr[-2000:]


@pytest.mark.parametrize("algorithm, policy", [
    ("q_learning", "q_table.npz"),
    pytest.param("dqn", "policy.pt", marks=pytest.mark.skipif(importlib.util.find_spec("torch") is None,
                                                              reason="torch is not installed"))])
def test_sigint_twice_as_ros2_launch_sends_it_exits_0_with_the_policy(tmp_path, algorithm, policy):
    """Each node exits 0 with everything saved, and within ros2 launch's ``sigterm_timeout`` of the first
    SIGINT (after which it sends SIGTERM): the DQN agent once took 5-7 s, freeing torch's objects.
    """
    run = tmp_path / "run"
    pfile = write_params(tmp_path / "p.yaml", {
        "/**": {"world": "maze25", "episodes": 100000, "algorithm": algorithm, "max_steps": 60},
        "trainer_node": {"run_dir": str(run), "print_stats": False}})     # short episodes: DQN on a loaded
    with lease_domain() as lease:                                           # machine took 60 s for three of 500
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        nodes = [NodeProcess.node(n, env, pfile, cwd=tmp_path) for n in ("trainer_node", "sim_node", "agent_node")]
        probe.watch += nodes
        try:
            probe.wait_for(lambda: (run / "episodes.jsonl").is_file()
                           and len((run / "episodes.jsonl").read_text().splitlines()) >= 3, "three episodes")
            deadline = time.monotonic() + LAUNCH_SIGTERM_TIMEOUT_S
            for p in nodes:                         # the terminal's Ctrl-C ...
                p.proc.send_signal(signal.SIGINT)
            time.sleep(0.05)
            for p in nodes:                         # ... and the one ros2 launch forwards
                p.proc.send_signal(signal.SIGINT)
            codes = [p.wait(max(0.0, deadline - time.monotonic())) for p in nodes]
        finally:
            for p in nodes:
                p.stop()
            probe.close()
    assert codes == [0, 0, 0], [p.stderr[-1500:] for p in nodes]
    assert not any("Traceback" in p.stderr for p in nodes)
    summary = json.loads((run / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["policy"] == str((run / policy).resolve())
    assert (run / policy).is_file() and (run / "curves.png").is_file()
    assert nodes[2].stderr.count("stopped by SIGINT") == 1


def test_a_ros_run_summary_equals_the_headless_one(tmp_path):
    """The summaries, not just the curves: one optimum, one convergence definition, one accumulator."""
    run = tmp_path / "run"
    settings = {"world": "windy5", "episodes": 15, "seed": 3, "algorithm": "q_learning"}
    with lease_domain() as lease:
        proc = NodeProcess([sys.executable, "-m", "gridnav_ros.launcher", "--world", "windy5", "--episodes", "15",
                            "--seed", "3", "--algo", "q_learning", "--out", str(run), "--quiet",
                            "--set", "trainer_node.plot=false", "--domain-id", str(lease.domain_id),
                            "--timeout", "120"], node_env(lease), cwd=tmp_path)
        assert proc.wait(180) == 0, proc.stderr[-3000:]
    ros = json.loads((run / "summary.json").read_text())
    headless, _, _ = run_training(make_config({**settings, "run_dir": str(tmp_path / "h")}))
    assert {k: ros[k] for k in RESULT_FIELDS} == {k: headless[k] for k in RESULT_FIELDS}
    assert ros["optimal_steps"] == 5                 # the model's optimum (wind helps), not BFS's 8
    assert (ros["world"], ros["algo"], ros["seed"]) == (headless["world"], headless["algo"], headless["seed"])


def _children(pid: int) -> list[int]:
    try:
        return [int(c) for c in open(f"/proc/{pid}/task/{pid}/children").read().split()]
    except OSError:
        return []


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(") ")[-1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="parent-death signal is Linux's")
def test_nodes_die_with_a_killed_launcher_and_save(tmp_path):
    run = tmp_path / "run"
    with lease_domain() as lease:
        proc = NodeProcess([sys.executable, "-m", "gridnav_ros.launcher", "--episodes", "100000", "--algo",
                            "q_learning", "--out", str(run), "--quiet", "--set", "trainer_node.plot=false",
                            "--domain-id", str(lease.domain_id)], node_env(lease), cwd=tmp_path)
        end = time.monotonic() + TIMEOUT
        while not ((run / "episodes.jsonl").is_file() and (run / "episodes.jsonl").read_text().count("\n") >= 3):
            assert proc.running() and time.monotonic() < end, proc.stderr
            time.sleep(0.1)
        nodes = _children(proc.proc.pid)
        assert len(nodes) == 3
        proc.proc.kill()                                   # SIGKILL: no chance to stop its children
        proc.wait(TIMEOUT)
        end = time.monotonic() + 20.0
        while any(_alive(p) for p in nodes) and time.monotonic() < end:
            time.sleep(0.1)
    assert not any(_alive(p) for p in nodes), "a node outlived its killed launcher"
    summary = json.loads((run / "summary.json").read_text())
    assert summary["interrupted"] is True and (run / "q_table.npz").is_file()


def test_a_cmd_vel_flood_does_not_change_a_lockstep_run(tmp_path):
    """Another publisher floods /cmd_vel with moves: the run is still the headless one.

    Stamped lock-step ignores every move that does not answer the latest odometry.
    """
    from geometry_msgs.msg import TwistStamped

    run = tmp_path / "run"
    settings = {"world": "grid4", "seed": 4, "episodes": 8, "algorithm": "q_learning",
                "enable_stamped_cmd_vel": True}
    pfile = write_params(tmp_path / "p.yaml", {"/**": settings,
                                               "trainer_node": {"run_dir": str(run), "plot": False}})
    with lease_domain() as lease:
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        flood = probe.node.create_publisher(TwistStamped, "/cmd_vel", qos.COMMAND)
        trainer, sim = (NodeProcess.node(n, env, pfile, cwd=tmp_path) for n in ("trainer_node", "sim_node"))
        probe.watch += [sim]
        msg = TwistStamped()
        msg.header.stamp.nanosec = 1                # a stamp no odometry of this run has
        msg.twist.linear.x = 0.16                   # move right, as fast as we can send it
        agent = None
        try:
            probe.wait_for(lambda: flood.get_subscription_count() > 0, "the flood reaching the sim")
            for _ in range(50):                     # the flood is on before the agent starts
                flood.publish(msg)
                probe.executor.spin_once(timeout_sec=0.002)
            agent = NodeProcess.node("agent_node", env, pfile, cwd=tmp_path)
            probe.watch.append(agent)
            end = time.monotonic() + TIMEOUT
            while trainer.running() and time.monotonic() < end:       # about 1 kHz of foreign moves
                flood.publish(msg)
                probe.executor.spin_once(timeout_sec=0.001)
            assert trainer.wait() == 0, trainer.stderr[-2000:]
        finally:
            codes = [p.stop() for p in (sim, agent) if p is not None]
            trainer.stop()
            probe.close()
    assert codes == [0, 0], agent.stderr[-3000:]
    records = [json.loads(x) for x in (run / "episodes.jsonl").read_text().splitlines()]
    learner = {k: v for k, v in settings.items() if k != "enable_stamped_cmd_vel"}
    _, _, recs = run_training(make_config({**learner, "run_dir": str(tmp_path / "h")}))
    assert [(r["steps"], r["return"]) for r in records] == [(r.steps, r.return_) for r in recs]
    assert "lockstep: ignored" in sim.stderr
