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


"""The ``ray`` engine on a two-node Ray cluster on this machine: the same results as the local engine.

Skipped where Ray Tune is not installed (``pip install -r requirements-ray.txt``;
``scripts/test.sh`` installs it and runs this file).  The cluster is a head and
one worker node (``ray.cluster_utils.Cluster``) on loopback, one CPU each, their
workers at the suite's own priority (Ray starts them at nice 15: beside two busy
processes a trial then gets 3 % of a core and the sweep seems to hang); a per-test
timeout prints every thread's stack and ends the test process if the cluster hangs.
"""

import json
import os

import pytest

ray = pytest.importorskip("ray")
pytest.importorskip("ray.tune")

from gridnav_ros.cli import main  # noqa: E402
from sweep_trials import sweep_trials  # noqa: E402

LIMIT_S = 240
LOOPBACK = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"     # "0": nodes use the loopback address, as on macOS
NICENESS = "RAY_worker_niceness"                    # Ray's own setting, read by each node's raylet

pytestmark = pytest.mark.timeout(LIMIT_S, method="thread")

SWEEP = """\
base: {world: grid4, algo: q_learning, episodes: 30, epsilon: 0.3, epsilon_schedule: constant}
space:
  alpha: {grid: [0.2, 0.9]}
  seed: {grid: [1, 2]}
"""


@pytest.fixture(scope="module")
def cluster():
    from ray.cluster_utils import Cluster

    from ray._private import ray_constants

    before = {k: os.environ.get(k) for k in (LOOPBACK, NICENESS)}
    os.environ[NICENESS] = "0"
    os.environ[LOOPBACK] = "0"          # Ray's own switch: the nodes it starts bind 127.0.0.1 ...
    ray_constants.ENABLE_RAY_CLUSTER = False      # ... and so does this driver (read when ray was imported)
    c = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False,
                                                      "node_ip_address": "127.0.0.1"})
    c.add_node(num_cpus=1, node_ip_address="127.0.0.1")
    c.wait_for_nodes()
    yield c
    ray.shutdown()
    c.shutdown()
    ray_constants.ENABLE_RAY_CLUSTER = True
    for key, value in before.items():
        if value is None:
            os.environ.pop(key)
        else:
            os.environ[key] = value


def test_a_sweep_on_a_two_node_cluster_gives_the_local_results(cluster, tmp_path):
    space = tmp_path / "space.yaml"
    space.write_text(SWEEP)
    ray.init(address=cluster.address)
    assert [n["NodeManagerAddress"] for n in ray.nodes() if n["Alive"]] == ["127.0.0.1", "127.0.0.1"]
    ray.shutdown()         # the sweep connects by --address itself
    assert main(["sweep", str(space), "--engine", "ray", "--address", cluster.address, "--workers", "2",
                 "--out", str(tmp_path / "ray"), "--no-progress"]) == 0
    assert main(["sweep", str(space), "--workers", "1", "--out", str(tmp_path / "local"), "--no-progress"]) == 0
    on_ray, local = sweep_trials(tmp_path / "ray"), sweep_trials(tmp_path / "local")
    assert list(on_ray) == [f"trial_{i:03d}" for i in range(4)]
    assert on_ray == local
    ranked = (tmp_path / "ray" / "results.csv").read_text().splitlines()
    assert ranked[1:] and [r.split(",")[1] for r in ranked[1:]] == \
        [r.split(",")[1] for r in (tmp_path / "local" / "results.csv").read_text().splitlines()[1:]]
    best = json.loads((tmp_path / "ray" / "best.json").read_text())
    assert best == json.loads((tmp_path / "local" / "best.json").read_text()) | {
        "run_dir": str(tmp_path / "ray" / "trials" / best["trial"]), "summary": best["summary"]}


def test_each_tune_trial_carries_its_swept_values_as_its_config(cluster, tmp_path):
    from ray.tune import ExperimentAnalysis, ResultGrid

    space = tmp_path / "space.yaml"
    space.write_text(SWEEP.replace("alpha: {grid: [0.2, 0.9]}", "alpha: {grid: [0.2, 0.9]}\n  dqn.lr: {grid: [0.01]}")
                     + "metric: mean_return\n")
    assert main(["sweep", str(space), "--engine", "ray", "--address", cluster.address, "--workers", "2",
                 "--out", str(tmp_path / "ray"), "--no-progress"]) == 0
    best = json.loads((tmp_path / "ray" / "best.json").read_text())
    grid = ResultGrid(ExperimentAnalysis(str(tmp_path / "ray" / "ray" / "tune")))
    configs = sorted((r.config for r in grid), key=lambda c: c["trial"])
    assert configs == [{"trial": f"trial_{i:03d}", "alpha": a, "seed": s, "dqn.lr": 0.01}
                       for i, (a, s) in enumerate([(0.2, 1), (0.2, 2), (0.9, 1), (0.9, 2)])]
    top = grid.get_best_result(metric="final_mean_return", mode="max")       # Tune's own pick: the sweep's best
    assert top.metrics["final_mean_return"] == best["value"]
    assert top.config in configs and (top.config == {"trial": best["trial"], **best["params"]}
                                      or sum(r.metrics["final_mean_return"] == best["value"] for r in grid) > 1)
