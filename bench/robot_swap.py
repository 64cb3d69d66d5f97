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

"""The real-robot swap campaign: maze25 policies on a stand-in unicycle that is not sim_node.

For each policy (holonomic grid, driven turn-then-drive; skid-steer), odometry
noise (0.05, 0.2: relative std of the executed v and w) and rate (10, 50 Hz),
one agent_node started with ``--params-file config/robot.yaml`` drives the
stand-in (test/ros_standin_robot.py: odometry from 0, 0 with the map pose on
/amcl_pose, Twist at 10 Hz and TwistStamped at 50 Hz) for N episodes, driving
itself back to the start between them.  Prints successes, steps against the
optimum, and the wall time per condition.

    .venv/bin/python bench/robot_swap.py [--episodes 20] [--clock-speed 8] [--out /tmp/swap]
"""

from __future__ import annotations

import argparse
import itertools
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "test"))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from ros_robot_campaign import run_condition, train_policy  # noqa: E402

from gridnav_ros.nodes.domain import lease_domain  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--clock-speed", type=float, default=8.0, help="the stand-in's sim time / wall time")
    p.add_argument("--out", default="/tmp/gridnav-robot-swap")
    p.add_argument("--kinds", nargs="+", default=["holonomic", "ssmr"])
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    policies = {kind: train_policy(kind, out) for kind in args.kinds}
    print(f"{'policy':10} {'noise':>5} {'rate':>5} {'cmd_vel':12} {'success':>8} {'steps (opt)':>14} "
          f"{'stuck':>5} {'wall s':>7}", flush=True)
    total = ok = 0
    for kind, noise, rate in itertools.product(args.kinds, (0.05, 0.2), (10.0, 50.0)):
        stamped = rate == 50.0
        t0 = time.monotonic()
        with lease_domain() as lease:
            o = run_condition(lease, policies[kind], kind, noise=noise, rate=rate, stamped=stamped,
                              episodes=args.episodes, seed=int(noise * 100 + rate), clock_speed=args.clock_speed,
                              timeout=60.0 * args.episodes)
        wall = time.monotonic() - t0
        (out / f"agent-{kind}-{noise}-{rate:g}.log").write_text(o.agent_log)
        if o.error:
            print(f"  ({kind}, noise {noise}, {rate:g} Hz: {o.error})", flush=True)
        steps = [r["steps"] for r in o.results if r["success"]]
        opt = o.results[0].get("optimal_steps") if o.results else None
        stuck = sum(r["end"] == "stuck" for r in o.results)
        total += len(o.results)
        ok += o.successes
        mean = f"{statistics.mean(steps):.1f}" if steps else "-"
        print(f"{kind:10} {noise:5.2f} {rate:5.0f} {'TwistStamped' if stamped else 'Twist':12} "
              f"{o.successes:>3}/{len(o.results):<4} {mean:>8} ({opt}) {stuck:>5} {wall:7.1f}", flush=True)
    print(f"all: {ok}/{total} episodes reached the goal")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
