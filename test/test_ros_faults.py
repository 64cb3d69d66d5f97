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

"""Faults an unlucky operator meets: a simulator killed and restarted in the middle of training."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("rclpy")

from std_msgs.msg import String  # noqa: E402

from gridnav_ros.nodes import qos  # noqa: E402
from gridnav_ros.nodes.domain import lease_domain  # noqa: E402
from ros_harness import NodeProcess, Probe, node_env, write_params  # noqa: E402


def test_training_goes_on_after_the_simulator_is_killed_and_restarted(tmp_path):
    run = tmp_path / "run"
    episodes = 40
    pfile = write_params(tmp_path / "p.yaml", {
        "/**": {"world": "grid4", "seed": 2, "episodes": episodes,
                "algorithm": "q_learning"},
        "agent_node": {"odom_timeout": 0.5},
        "trainer_node": {"run_dir": str(run), "plot": False}})
    with lease_domain() as lease:
        env = node_env(lease)
        probe = Probe(lease.domain_id)
        results = probe.subscribe(String, "/agent/episode_result", qos.RESULTS)
        trainer, sim = (NodeProcess.node(n, env, pfile, cwd=tmp_path) for n in ("trainer_node", "sim_node"))
        agent = NodeProcess.node("agent_node", env, pfile, ["-p", "planning_steps:=0"], cwd=tmp_path)
        probe.watch += [trainer, agent]
        sim2 = failure = None
        try:
            probe.wait_for(lambda: len(results) >= 3, "three episodes")
            sim.proc.kill()                          # SIGKILL: no goodbye
            sim.proc.wait(10)
            sim2 = NodeProcess.node("sim_node", env, pfile, cwd=tmp_path)
            probe.watch = [agent, sim2]
            probe.wait_for(lambda: not trainer.running(), "the trainer to finish")
        except AssertionError as exc:
            failure = exc
        finally:
            codes = [p.stop() for p in (agent, sim2) if p is not None]
            trainer_rc = trainer.stop()
            probe.close()
    assert failure is None, f"{failure}\nagent:\n{agent.stderr[-3000:]}\ntrainer:\n{trainer.stderr[-1500:]}"
    assert trainer_rc == 0 and codes == [0, 0], agent.stderr[-3000:]
    records = [json.loads(x) for x in (run / "episodes.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in records] == list(range(1, episodes + 1))     # the count went on
    assert sum(r["end"] == "stopped" for r in records) <= 1                   # at most the one in flight
    assert json.loads((run / "summary.json").read_text())["episodes"] == episodes
