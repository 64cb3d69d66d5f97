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

"""Every node exits with status 2 and one line naming the parameter on a bad value (no traceback)."""

from __future__ import annotations

import pytest

pytest.importorskip("rclpy")

from gridnav_ros.nodes.domain import lease_domain  # noqa: E402
from ros_harness import REPO, NodeProcess, node_env  # noqa: E402

CASES = [
    ("sim_node", ["-p", "control_period:=-1.0"], "parameter control_period=-1.0 must be > 0"),
    ("sim_node", ["-p", "world:=no_such_world"], "unknown world 'no_such_world'"),
    ("sim_node", ["-p", "robot:=tank"], "parameter robot='tank' is not one of: holonomic, ssmr"),
    ("sim_node", ["-p", "world:=ssmr_maze25"], "world 'ssmr_maze25' is a skid-steer world"),
    ("agent_node", ["-p", "alpha:=2.0"], "parameter alpha=2.0 must be <= 1"),
    ("agent_node", ["-p", "algorithm:=trpo"], "parameter algorithm='trpo' is not one of"),
    ("agent_node", ["-p", "algo:=trpo"], "parameter algorithm='trpo' is not one of"),     # the CLI's spelling
    ("agent_node", ["-p", "gamma:=1.5"], "parameter gamma=1.5 must be <= 1"),            # unset by default
    ("agent_node", ["-p", "algorithm:=dqn", "-p", "dqn_options:='{lrr: 1}'"], "unknown DQN option 'lrr'"),
    ("agent_node", ["-p", "mode:=eval"], "parameter policy must name a policy file in mode eval"),
    ("agent_node", ["-p", "start:=[1]"], "parameter start=[1] must be a cell [row, col]"),
    ("trainer_node", ["-p", "episodes:=0"], "parameter episodes=0 must be >= 1"),
    ("trainer_node", ["-p", "seed:=abc"], "parameter seed='abc' must be an integer"),
    ("trainer_node", ["-p", "plot:=3"], "parameter plot=3 must be true or false"),
    # files of the run's folder (FILES): a map_server map with a bad value, a params file that is no mapping
    ("sim_node", ["-p", "world:=bad_start.yaml"], "map YAML 'bad_start.yaml' start=[0, 0, 0] must be a cell"),
    ("sim_node", ["-p", "world:=bad_thresh.yaml"], "map YAML 'bad_thresh.yaml' occupied_thresh must be a number"),
    ("agent_node", ["--params-file", "list.yaml"], "config file 'list.yaml' must hold a mapping"),
    ("agent_node", ["--params-file", "empty.yaml"], "config file 'empty.yaml' is empty"),
]
_MAP = f"image: {REPO / 'maps' / 'maze25.pgm'}\nresolution: 0.16\norigin: [0.0, 0.0, 0.0]\ngoal: [1, 5]\n"
FILES = {"bad_start.yaml": _MAP + "start: [0, 0, 0]\n",
         "bad_thresh.yaml": _MAP + "start: [10, 20]\noccupied_thresh: x\n",
         "list.yaml": "- agent_node\n- ros__parameters\n", "empty.yaml": ""}


@pytest.mark.slow
def test_bad_parameters_exit_2_with_one_line(tmp_path):
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    with lease_domain() as lease:
        env = node_env(lease)
        procs = [(NodeProcess.node(node, env, None, args, cwd=tmp_path), node, text)
                 for node, args, text in CASES]          # all at once: each costs a process start
        for proc, node, text in procs:
            rc = proc.wait()
            lines = proc.stderr.strip().splitlines()
            assert rc == 2, (node, text, proc.stderr)
            assert "Traceback" not in proc.stderr
            assert len(lines) == 1 and lines[0].startswith(f"{node}: error: ") and text in lines[0], lines


def test_unreadable_params_file_exits_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("sim_node: {ros__parameters: [unclosed\n")
    with lease_domain() as lease:
        proc = NodeProcess.node("sim_node", node_env(lease), bad, cwd=tmp_path)
        rc = proc.wait()
    assert rc == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines() == [f"sim_node: error: config file {str(bad)!r} is not valid YAML: "
                                                "while parsing a flow sequence"]
