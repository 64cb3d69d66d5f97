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

"""The policy-based agents over ROS 2: lock-step training reproduces ``gridnav train``; eval acts greedily."""

from __future__ import annotations

import importlib.util
import json
import sys

import pytest

pytest.importorskip("rclpy")

from gridnav_ros.core.training.config import load_config  # noqa: E402
from gridnav_ros.core.training.session import run_training  # noqa: E402
from gridnav_ros.nodes.domain import lease_domain  # noqa: E402
from ros_harness import NodeProcess, json_lines, node_env  # noqa: E402

HAS_TORCH = importlib.util.find_spec("torch") is not None


def launch(tmp_path, run, *args, timeout=150):
    with lease_domain() as lease:
        proc = NodeProcess([sys.executable, "-m", "gridnav_ros.launcher", "--world", "grid4", "--out", str(run),
                            "--domain-id", str(lease.domain_id), "--quiet", "--timeout", str(timeout), *args],
                           node_env(lease), cwd=tmp_path)
        rc = proc.wait(timeout + 60)
    assert rc == 0, proc.stderr[-3000:]
    return json_lines(proc.stdout)


def headless(**settings):
    _, _, recs = run_training(load_config(None, settings), write=False)
    return [(r.steps, r.return_, r.success, r.greedy_steps) for r in recs]


def curve(lines):
    return [(d["steps"], d["return"], d["success"], d["greedy_steps"]) for d in lines]


def test_tabular_actor_critic_over_ros_is_the_headless_run(tmp_path):
    run = tmp_path / "run"
    lines = launch(tmp_path, run, "--episodes", "10", "--seed", "3", "--algo", "actor_critic",
                   "--set", 'agent_node.pg_options="{network: tabular, lr: 0.5}"')
    assert [d["algorithm"] for d in lines] == ["actor_critic"] * 10
    assert curve(lines) == headless(world="grid4", episodes=10, seed=3, algo="actor_critic",
                                    pg={"network": "tabular", "lr": 0.5})
    assert (run / "actor_critic.npz").is_file()
    assert json.loads((run / "summary.json").read_text())["policy"] == str((run / "actor_critic.npz").resolve())


@pytest.mark.skipif(not HAS_TORCH, reason="torch is not installed (the Jazzy test venv)")
def test_ppo_over_ros_trains_as_headless_then_evaluates_greedily(tmp_path):
    run = tmp_path / "run"
    lines = launch(tmp_path, run, "--episodes", "30", "--seed", "1", "--algo", "ppo",
                   "--set", 'agent_node.pg_options="{preset: grid}"')
    want = headless(world="grid4", episodes=30, seed=1, algo="ppo", pg={"preset": "grid"})
    assert curve(lines) == want
    policy = run / "policy.pt"
    assert policy.is_file()
    greedy = want[-1][3]
    assert greedy == 6                  # solved: the greedy path is the optimum
    ev = launch(tmp_path, tmp_path / "eval", "--episodes", "2", "--seed", "9", "--algo", "ppo",
                "--set", 'agent_node.pg_options="{preset: grid}"', "--set", "agent_node.mode=eval",
                "--set", f"agent_node.policy={policy}")
    assert [(d["steps"], d["success"]) for d in ev] == [(greedy, True)] * 2
