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

"""RViz's topics over ROS 2: a viewer that joins after training still gets the policy, values and paths."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("visualization_msgs")

from nav_msgs.msg import OccupancyGrid, Path  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from gridnav_ros.core.worlds.registry import make_world  # noqa: E402
from gridnav_ros.nodes import qos  # noqa: E402
from gridnav_ros.nodes.domain import lease_domain  # noqa: E402
from ros_harness import NodeProcess, Probe, node_env, write_params  # noqa: E402


def test_a_late_viewer_gets_the_policy_markers_value_map_and_paths(tmp_path):
    episodes = 30
    run = tmp_path / "run"
    pfile = write_params(tmp_path / "p.yaml", {
        "/**": {"world": "grid4", "seed": 2, "episodes": episodes, "algorithm": "q_learning"},
        "trainer_node": {"run_dir": str(run), "plot": False}})
    with lease_domain() as lease:
        env = node_env(lease)
        procs = {n: NodeProcess.node(n, env, pfile, cwd=tmp_path) for n in ("trainer_node", "sim_node", "agent_node")}
        probe = Probe(lease.domain_id)
        probe.watch += [procs["sim_node"], procs["agent_node"]]
        try:
            probe.wait_for(lambda: not procs["trainer_node"].running(), "the trainer to finish")
            got = {topic: probe.subscribe(kind, topic, qos.LATCHED) for topic, kind in (
                ("/policy_markers", MarkerArray), ("/value_map", OccupancyGrid), ("/greedy_path", Path),
                ("/trajectory", Path))}
            probe.wait_for(lambda: all(got.values()), "the latched RViz topics")
        finally:
            codes = [p.stop() for p in procs.values()]
            probe.close()
    assert codes == [0, 0, 0], procs["agent_node"].stderr[-3000:]
    world = make_world("grid4")
    markers = got["/policy_markers"][-1].markers
    assert markers[0].action == Marker.DELETEALL
    assert len(markers) - 1 == len(world.grid.free_cells())         # (the goal is not among them)
    assert {m.header.frame_id for m in markers} == {"map"}
    grid = got["/value_map"][-1]
    assert (grid.info.width, grid.info.height) == (4, 4) and 0 <= min(grid.data) and max(grid.data) == 100
    last = json.loads((run / "episodes.jsonl").read_text().splitlines()[-1])
    greedy = got["/greedy_path"][-1]
    assert greedy.header.frame_id == "map" and len(greedy.poses) - 1 == last["greedy_steps"]
    trajectory = got["/trajectory"][-1]
    assert 2 <= len(trajectory.poses) <= last["steps"] + 1
    assert "/value_map: 0 = value" in procs["agent_node"].stderr
