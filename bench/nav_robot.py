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

"""The nav swap's success rate (issue 27): a DQN trained headless on gridnav/NavStage1-v0, on the stand-in burger.

Trains (or takes ``--run``), then prints the headless success of ``gridnav play --episodes N --seed 10001``
beside the success over N goals that agent_node (docs/ros.md's robot command, realtime) reaches on
test/ros_nav_standin.py (TB3's goal draw, its laser 3.2 cm behind the centre with 0.01 m noise, from -pi),
and how the others ended.  The goals differ (the stand-in's own draw, each from where the last ended).

    .venv/bin/python bench/nav_robot.py --goals 20 [--episodes 400] [--run runs/nav1]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "test"))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from ros_nav_campaign import drive, headless_successes, train_policy  # noqa: E402

from gridnav_ros.nodes.domain import lease_domain  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--goals", type=int, default=20)
    p.add_argument("--episodes", type=int, default=400, help="training episodes (without --run)")
    p.add_argument("--run", default="", help="a trained run folder (else one is trained under --out)")
    p.add_argument("--seed", type=int, default=3, help="the stand-in's goal and noise seed")
    p.add_argument("--out", default="/tmp/gridnav-nav-robot")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    run = Path(args.run).resolve() if args.run else train_policy(out / "run", args.episodes)
    print(f"policy: {run} ({time.monotonic() - t0:.0f} s)", flush=True)
    headless = headless_successes(run, args.goals, 10001)
    t0 = time.monotonic()
    with lease_domain() as lease:
        o = drive(lease, run, args.goals, seed=args.seed, timeout=120.0 * args.goals)
    (out / "agent.log").write_text(o.agent_log)
    if o.error:
        print(f"  (stand-in run: {o.error})", flush=True)
    ends = Counter(r["end"] for r in o.results)
    h, r = sum(headless), o.successes
    print(f"headless (gridnav play, seed 10001): {h}/{len(headless)} = {100 * h / len(headless):.0f} %")
    print(f"stand-in burger (realtime over ROS): {r}/{len(o.results)} = {100 * r / max(1, len(o.results)):.0f} % "
          f"(ends {dict(ends)}; the robot's count: {o.robot}; {time.monotonic() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
