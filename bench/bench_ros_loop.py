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

"""Lock-step training over ROS 2 against the raw rclpy round trip, and Dyna-Q(100) on maze25 vs headless.

    PYTHONPATH=. python bench/bench_ros_loop.py            # about a minute on 2 cores
    PYTHONPATH=. python bench/bench_ros_loop.py --quick    # fewer episodes and round trips

In one run, on one leased ROS_DOMAIN_ID (localhost discovery):

1. raw: ``bench/ros_roundtrip.py``'s Twist -> Odometry round trips per second
   between two rclpy processes, on the EventsExecutor the nodes spin by default
   and on the SingleThreadedExecutor, each measured before and after the ROS
   runs and averaged;
2. lock-step training rate of sim_node + agent_node (+ trainer_node) on
   maze25 with Q-learning (the cheapest learner, so the number is the
   transport's), over episodes 2..N (the first includes warm-up): env steps
   per second *within* episodes (the agent's own per-episode wall times) and
   *end to end* (from the end of episode 1 to the end of episode N: resets,
   scoring and logging included), with the nodes' default
   EventsExecutor, with ``executor: single_threaded``, and with agent and
   trainer on sim time (``use_sim_time`` true: each also takes /clock) and on
   wall time; and the ratio to the raw rate on the same executor (like for like);
3. Dyna-Q(100) on maze25 over ROS next to headless ``gridnav train``:
   episodes to converge, wall time, and whether the curves are identical.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / "bench")]

from gridnav_ros.core.training.config import load_config  # noqa: E402
from gridnav_ros.core.training.session import run_training  # noqa: E402
from gridnav_ros.nodes.domain import lease_domain  # noqa: E402


EXECUTORS = ("events", "single_threaded")


def raw_rate(n: int, domain_id: int, executor: str) -> float:
    """Round trips/s of bench/ros_roundtrip.py on ``executor`` (NaN if that file is missing)."""
    try:
        from ros_roundtrip import measure_raw_roundtrip
    except ImportError:
        return float("nan")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return measure_raw_roundtrip(n, domain_id, executor_kind=executor)


def ros_run(domain_id: int, out: Path, world: str, algo: str, episodes: int, *sets: str) -> dict:
    """One launcher run; its summary, records and rates."""
    cmd = [sys.executable, "-m", "gridnav_ros.launcher", "--world", world, "--algo", algo,
           "--episodes", str(episodes), "--seed", "1", "--out", str(out), "--domain-id", str(domain_id),
           "--quiet", "--set", "trainer_node.plot=false", "--set", "trainer_node.print_stats=false"]
    for s in sets:
        cmd += ["--set", s]
    env = dict(os.environ, PYTHONPATH=str(REPO), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"bench: the ROS run failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    summary = json.loads((out / "summary.json").read_text())
    records = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    summary["records"] = records
    later = records[1:] or records                   # episode 1 includes warm-up
    summary["in_episode_rate"] = sum(r["steps"] for r in later) / sum(r["wall_time_s"] for r in later)
    span = records[-1]["time"] - records[0]["time"]      # end of episode 1 to end of episode N
    summary["end_to_end_rate"] = sum(r["steps"] for r in later) / span if span > 0 else float("nan")
    summary["process_wall_s"] = time.perf_counter() - t0
    return summary


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--episodes", type=int, default=40, help="Q-learning episodes per ROS rate run")
    p.add_argument("--dyna-episodes", type=int, default=60, help="Dyna-Q(100) episodes on maze25")
    p.add_argument("--raw-n", type=int, default=3000, help="raw round trips per measurement")
    p.add_argument("--quick", action="store_true", help="20 / 30 episodes, 1500 round trips")
    args = p.parse_args(argv)
    if args.quick:
        args.episodes, args.dyna_episodes, args.raw_n = 20, 30, 1500

    import rclpy  # noqa: F401 - fail early without ROS
    from gridnav_ros.nodes.compat import ros_distro, rclpy_version

    print(f"ROS 2 {ros_distro()} (rclpy {'.'.join(map(str, rclpy_version()))}), "
          f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}")
    with lease_domain() as lease, tempfile.TemporaryDirectory(prefix="bench_ros_") as tmp:
        d = lease.domain_id
        raws = {e: [raw_rate(args.raw_n, d, e)] for e in EXECUTORS}
        q_events = ros_run(d, Path(tmp) / "q_events", "maze25", "q_learning", args.episodes)
        q_single = ros_run(d, Path(tmp) / "q_single", "maze25", "q_learning", args.episodes,
                           "executor=single_threaded")
        q_simtime = ros_run(d, Path(tmp) / "q_simtime", "maze25", "q_learning", args.episodes,
                            "agent_node.use_sim_time=true", "trainer_node.use_sim_time=true")
        q_wall = ros_run(d, Path(tmp) / "q_wall", "maze25", "q_learning", args.episodes,
                         "agent_node.use_sim_time=false", "trainer_node.use_sim_time=false")
        for e in EXECUTORS:
            raws[e].append(raw_rate(args.raw_n, d, e))
        dyna = ros_run(d, Path(tmp) / "dyna", "maze25", "dyna_q", args.dyna_episodes, "planning_steps=100")
    raw = {e: sum(r) / len(r) for e, r in raws.items()}
    print()
    for e in EXECUTORS:
        print(f"raw rclpy Twist->Odometry round trip, {e:<16}: {raw[e]:8.0f} /s   "
              f"(runs: {', '.join(f'{r:.0f}' for r in raws[e])})")
    print(f"{'lock-step training, maze25':<38}{'in-episode':>12}{'end-to-end':>12}{'ratio to raw (same executor)':>30}")
    for label, s, e in (("  q_learning, EventsExecutor", q_events, "events"),
                        ("  q_learning, SingleThreadedExecutor", q_single, "single_threaded"),
                        ("  q_learning, use_sim_time true", q_simtime, "events"),
                        ("  q_learning, use_sim_time false", q_wall, "events"),
                        ("  dyna_q(100), EventsExecutor", dyna, "events")):
        print(f"{label:<38}{s['in_episode_rate']:>10.0f}/s{s['end_to_end_rate']:>10.0f}/s"
              f"{s['in_episode_rate'] / raw[e]:>18.0%} /{s['end_to_end_rate'] / raw[e]:>4.0%}")

    cfg = load_config(None, {"world": "maze25", "algo": "dyna_q", "planning_steps": 100,
                             "episodes": args.dyna_episodes, "seed": 1})
    t0 = time.perf_counter()
    h_summary, _, h_recs = run_training(cfg, write=False)
    h_wall = time.perf_counter() - t0
    same = [(r.steps, r.return_) for r in h_recs] == [(r["steps"], r["return"]) for r in dyna["records"]]
    print(f"\nDyna-Q(100) on maze25, seed 1, {args.dyna_episodes} episodes"
          f"{'':<8}{'converged at':>14}{'train wall':>12}{'steps':>8}")
    print(f"  headless (gridnav train){'':<26}{str(h_summary['convergence_episode']):>14}"
          f"{h_summary['wall_time_s']:>10.2f} s{h_summary['total_steps']:>8}")
    print(f"  ROS lock-step (sim_node + agent_node){'':<13}{str(dyna['convergence_episode']):>14}"
          f"{dyna['wall_time_s']:>10.2f} s{dyna['total_steps']:>8}")
    print(f"  identical curves (steps, return per episode): {same};  ROS run incl. start-up "
          f"{dyna['process_wall_s']:.1f} s, headless {h_wall:.1f} s")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
