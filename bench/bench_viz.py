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

"""What the RViz topics cost lock-step training: agent_node with ``visualize`` off, on (the default
throttle, ``viz_period`` 1 s) and on at every episode (``viz_period`` 0), side by side.

    PYTHONPATH=. python bench/bench_viz.py              # about two minutes on 2 cores
    PYTHONPATH=. python bench/bench_viz.py --rounds 1   # one run of each

1. One policy view and its messages (/policy_markers, /value_map, /greedy_path)
   built for maze25 and ssmr_maze25 (5000 states): milliseconds each.
2. sim_node + agent_node + trainer_node on maze25, Q-learning, ``--episodes``
   episodes, the three settings interleaved ``--rounds`` times: env steps per
   second within episodes and end to end (resets, scoring, logging and the
   views included; ``bench_ros_loop.py`` defines both), and each setting's
   ratio to ``visualize`` off, from the medians over rounds.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / "bench")]

from bench_ros_loop import ros_run  # noqa: E402

from gridnav_ros.nodes.domain import lease_domain  # noqa: E402

SETTINGS = (("visualize off", ("agent_node.visualize=false",)),
            ("visualize on, viz_period 1 s (default)", ()),
            ("visualize on, every episode", ("agent_node.viz_period=0.0",)))


def view_cost(world_name: str, repeat: int = 20) -> float:
    """Milliseconds to build one view of a random Q-table of ``world_name`` and its three messages
    (the markers kept between views, as agent_node keeps them).
    """
    import numpy as np
    from builtin_interfaces.msg import Time

    from gridnav_ros.core.records.metrics import PolicyScorer
    from gridnav_ros.core.worlds.registry import make_world
    from gridnav_ros.nodes import viz
    from gridnav_ros.nodes.policy_view import PolicyViewer
    from gridnav_ros.nodes.robots import make_model
    from gridnav_ros.nodes.worlds import map_frame

    world = make_world(world_name)
    frame = map_frame(world.grid)
    viewer = PolicyViewer(world, make_model(world, frame, 0.5), frame)
    scorer = PolicyScorer(world, 0.95)
    rng = np.random.default_rng(0)
    Q = rng.normal(size=(world.n_states, world.n_actions))
    cache: dict = {}
    viz.policy_markers(viewer.view(Q), frame, "map", Time(), cache)     # the node keeps its markers
    t0 = time.perf_counter()
    for _ in range(repeat):
        Q += rng.normal(scale=0.1, size=Q.shape)
        path, reached = scorer.greedy_path(Q)
        view = viewer.view(Q, None, path, reached)
        viz.policy_markers(view, frame, "map", Time(), cache)
        viz.value_map(view, frame, "map", Time())
        viz.path_message(view.path, "map", Time())
    return (time.perf_counter() - t0) / repeat * 1e3


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--episodes", type=int, default=40, help="Q-learning episodes on maze25 per run")
    p.add_argument("--rounds", type=int, default=3, help="interleaved rounds of the three settings")
    args = p.parse_args(argv)
    import os

    print(f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}")
    for name in ("maze25", "ssmr_maze25"):
        print(f"one view + its messages, {name:<12}: {view_cost(name):6.2f} ms")
    rates: dict[str, list[tuple[float, float, int]]] = {label: [] for label, _ in SETTINGS}
    with lease_domain() as lease, tempfile.TemporaryDirectory(prefix="bench_viz_") as tmp:
        for r in range(args.rounds):
            for i, (label, sets) in enumerate(SETTINGS):
                s = ros_run(lease.domain_id, Path(tmp) / f"r{r}-{i}", "maze25", "q_learning", args.episodes, *sets)
                rates[label].append((s["in_episode_rate"], s["end_to_end_rate"], len(s["records"])))
    base = [statistics.median(x[k] for x in rates[SETTINGS[0][0]]) for k in (0, 1)]
    print(f"\nlock-step maze25 Q-learning, {args.episodes} episodes, median of {args.rounds} interleaved rounds")
    print(f"{'setting':<42}{'in-episode':>12}{'end-to-end':>12}{'ratio to off':>16}")
    for label, _ in SETTINGS:
        med = [statistics.median(x[k] for x in rates[label]) for k in (0, 1)]
        print(f"  {label:<40}{med[0]:>10.0f}/s{med[1]:>10.0f}/s{med[0] / base[0]:>9.2f} /{med[1] / base[1]:>5.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
