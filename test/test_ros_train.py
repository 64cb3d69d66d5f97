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

"""Training over ROS: the launcher, /episode_stats, the trainer's files, and curve identity with headless."""

from __future__ import annotations

import importlib.util
import json
import re
import sys

import pytest

pytest.importorskip("rclpy")

from std_msgs.msg import String  # noqa: E402

from gridnav_ros.core.training.config import load_config  # noqa: E402
from gridnav_ros.core.training.session import run_training  # noqa: E402
from gridnav_ros.nodes import qos  # noqa: E402
from gridnav_ros.nodes.domain import lease_domain  # noqa: E402
from gridnav_ros.nodes.trainer_node import STATS_FIELDS  # noqa: E402
from ros_harness import REPO, NodeProcess, Probe, json_lines, node_env, write_params  # noqa: E402

HAS_PIL = importlib.util.find_spec("PIL") is not None


def headless(**settings):
    """steps, return, success and greedy_steps per episode of ``gridnav train`` with these settings."""
    _, _, recs = run_training(load_config(None, settings), write=False)
    return [(r.steps, r.return_, r.success, r.greedy_steps) for r in recs]


def curve(records):
    return [(r["steps"], r["return"], r["success"], r["greedy_steps"]) for r in records]


def test_launcher_reproduces_headless_frozenlake(tmp_path):
    """Slippery FrozenLake with holes and random starts: the world rng is used by reset and step."""
    run = tmp_path / "run"
    with lease_domain() as lease:
        proc = NodeProcess([sys.executable, "-m", "gridnav_ros.launcher", "--world", "frozenlake4",
                            "--episodes", "12", "--seed", "5", "--algo", "dyna_q", "--out", str(run),
                            "--set", "sim_node.random_start=true", "--domain-id", str(lease.domain_id),
                            "--quiet", "--timeout", "120"], node_env(lease), cwd=tmp_path)
        rc = proc.wait(180)
    assert rc == 0, proc.stderr[-3000:]
    lines = json_lines(proc.stdout)
    assert [d["episode"] for d in lines] == list(range(1, 13))
    for d in lines:
        assert set(STATS_FIELDS) <= set(d)
        assert (d["algorithm"], d["world"], d["seed"]) == ("dyna_q", "frozenlake4", 5)
    assert curve(lines) == headless(world="frozenlake4", episodes=12, seed=5, algo="dyna_q",
                                    random_start=True)
    # the run folder
    jsonl = [json.loads(x) for x in (run / "episodes.jsonl").read_text().splitlines()]
    assert jsonl == lines
    csv_rows = (run / "episodes.csv").read_text().splitlines()
    assert len(csv_rows) == 13 and csv_rows[0].startswith("episode,steps,return")
    summary = json.loads((run / "summary.json").read_text())
    assert summary["episodes"] == 12 and summary["transport"] == "ros"
    # the last episode's figures, both from its (random) start: a gap that compares like with like
    last = lines[-1]
    assert (summary["optimal_steps"], summary["greedy_steps"]) == (last["optimal_steps"], last["greedy_steps"])
    assert summary["policy"] == str((run / "q_table.npz").resolve()) and (run / "q_table.npz").is_file()
    assert (run / "config.json").is_file()
    assert (run / "curves.png").is_file() == HAS_PIL
    assert not (tmp_path / "runs").exists()          # the launcher gives the agent the run folder


def test_gridnav_launch_runs_in_the_exported_domain(tmp_path):
    """Without --domain-id the run is in the exported ROS_DOMAIN_ID (as ros2 launch's would be; leased here by
    this test, its parent), so a listener there hears /episode_stats; the id and how to listen in are printed.
    """
    with lease_domain() as lease:
        probe = Probe(lease.domain_id)
        stats = probe.subscribe(String, "/episode_stats", qos.STATS)
        proc = NodeProcess([sys.executable, "-m", "gridnav_ros.launcher", "--world", "grid4", "--episodes", "100000",
                            "--out", str(tmp_path / "run"), "--set", "trainer_node.plot=false", "--quiet"],
                           node_env(lease), cwd=tmp_path)
        probe.watch.append(proc)
        try:
            probe.wait_for(lambda: len(stats) >= 3, "/episode_stats in the exported domain")
        finally:
            proc.stop()                     # Ctrl-C: the run is cut short, its folder and summary kept
            probe.close()
    domain = f"ROS_DOMAIN_ID={lease.domain_id}"
    assert f"({domain}; listen in from another shell: {domain} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ros2 topic " \
           "echo /episode_stats)" in proc.stderr
    assert re.search(rf"finished with status \d+; run folder {re.escape(str(tmp_path / 'run'))}; {domain}\n",
                     proc.stderr), proc.stderr[-3000:]


def test_stats_topic_and_trainer_files(tmp_path):
    """Nodes started by hand: /episode_stats on the wire, the policy ending up in the trainer's run folder."""
    run = tmp_path / "run"
    settings = {"world": "grid4", "seed": 4, "episodes": 6, "algorithm": "q_learning"}
    pfile = write_params(tmp_path / "p.yaml", {
        "/**": settings, "sim_node": {"random_start": True},
        "trainer_node": {"run_dir": str(run), "plot": False, "tensorboard": str(tmp_path / "tb")}})
    with lease_domain() as lease:
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        stats = probe.subscribe(String, "/episode_stats", qos.STATS)
        trainer = NodeProcess.node("trainer_node", env, pfile, cwd=tmp_path)
        probe.watch.append(trainer)
        probe.wait_for(lambda: probe.node.count_publishers("/episode_stats") > 0, "the trainer's /episode_stats")
        sim = NodeProcess.node("sim_node", env, pfile, cwd=tmp_path)
        agent = NodeProcess.node("agent_node", env, pfile, cwd=tmp_path)
        probe.watch += [sim, agent]
        try:
            probe.wait_for(lambda: len(stats) >= 6, "six /episode_stats messages")
            probe.watch.remove(trainer)
            probe.wait_for(lambda: not trainer.running(), "the trainer to exit")
            assert trainer.wait() == 0, trainer.stderr[-3000:]
            assert agent.stop() == 0, agent.stderr[-3000:]
            assert sim.stop() == 0, sim.stderr[-3000:]
        finally:
            for p in (trainer, sim, agent):
                p.stop()
            probe.close()
    records = [json.loads(m.data) for m in stats]
    assert records == json_lines(trainer.stdout)
    assert curve(records) == headless(world="grid4", episodes=6, seed=4, algo="q_learning", random_start=True)
    summary = json.loads((run / "summary.json").read_text())
    assert summary["policy"] == str((run / "q_table.npz").resolve()) and (run / "q_table.npz").is_file()
    assert not (run / "curves.png").exists()
    # the trainer's tensorboard parameter: the records as TensorBoard scalars (test_tensorboard.py has the rest)
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(tmp_path / "tb" / "run"))
    acc.Reload()
    assert {"rollout/ep_rew_mean", "train/epsilon", "time/fps", "eval/greedy_steps"} <= set(acc.Tags()["scalars"])
    steps = [sum(r["steps"] for r in records[:i + 1]) for i in range(6)]
    means = [sum(r["return"] for r in records[:i + 1]) / (i + 1) for i in range(6)]
    assert [e.step for e in acc.Scalars("rollout/ep_rew_mean")] == steps
    assert [e.value for e in acc.Scalars("rollout/ep_rew_mean")] == pytest.approx(means, rel=1e-6)


def _has_dqn() -> bool:
    if importlib.util.find_spec("torch") is None:
        return False
    try:
        from gridnav_ros.core.agents import dqn
    except ImportError:
        return False
    return hasattr(dqn, "DQNAgent")


@pytest.mark.skipif(not _has_dqn(), reason="core.agents.dqn or torch is not available")
def test_dqn_over_ros(tmp_path):
    run = tmp_path / "run"
    with lease_domain() as lease:
        proc = NodeProcess([sys.executable, "-m", "gridnav_ros.launcher", "--world", "grid4",
                            "--episodes", "3", "--seed", "1", "--algo", "dqn", "--out", str(run),
                            "--domain-id", str(lease.domain_id), "--quiet", "--timeout", "150"],
                           node_env(lease), cwd=tmp_path)
        rc = proc.wait(200)
    assert rc == 0, proc.stderr[-3000:]
    assert len(json_lines(proc.stdout)) == 3
    assert (run / "policy.pt").is_file()


@pytest.mark.parametrize("name", ["train.launch.py", "robot.launch.py"])
def test_launch_file(name):
    """The launch files compile; where the launch package exists, they build their description."""
    path = REPO / "launch" / name
    code = compile(path.read_text(), str(path), "exec")
    if importlib.util.find_spec("launch") is None or importlib.util.find_spec("launch_ros") is None:
        pytest.skip("the launch and launch_ros packages are not installed (not on PyPI)")
    namespace: dict = {"__file__": str(path)}
    exec(code, namespace)
    assert namespace["generate_launch_description"]().entities
