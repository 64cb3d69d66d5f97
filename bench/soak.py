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

"""Memory soak: does a long run grow?  Resident memory over a long lock-step ROS run, or headless.

Starts sim_node, agent_node and trainer_node (lock-step, grid4 by default) for
``--episodes`` episodes -- or, with ``--headless``, one ``gridnav train`` -- and
samples each process's resident set size (``/proc/<pid>/status`` VmRSS) every
``--every`` seconds; prints the samples, and per process the growth from the
first sample after warm-up to the last, in MiB and in KiB per 1000 episodes.  A
leak shows as growth that keeps rising with the episode count; a flat line is the
healthy result.

    .venv/bin/python bench/soak.py [--episodes 20000] [--world grid4] [--every 10]
    .venv/bin/python bench/soak.py --headless --episodes 1000000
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

REPO = Path(__file__).resolve().parent.parent
NODES = ("trainer_node", "sim_node", "agent_node")


def rss_kib(pid: int) -> int | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=20000)
    p.add_argument("--world", default="grid4")
    p.add_argument("--algo", default="q_learning")
    p.add_argument("--every", type=float, default=10.0, help="seconds between samples")
    p.add_argument("--headless", action="store_true", help="soak gridnav train instead of the ROS nodes")
    args = p.parse_args(argv)
    sys.path.insert(0, str(REPO))
    from gridnav_ros.nodes.domain import lease_domain

    folder = Path(tempfile.mkdtemp(prefix="gridnav-soak-"))
    params = folder / "p.yaml"
    params.write_text(json.dumps({
        "/**": {"ros__parameters": {"world": args.world, "episodes": args.episodes, "algorithm": args.algo,
                                    "seed": 1}},
        "trainer_node": {"ros__parameters": {"run_dir": str(folder / "run"), "plot": False,
                                             "print_stats": False}}}))
    names = ("gridnav train",) if args.headless else NODES
    with lease_domain() as lease:
        env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        if args.headless:
            procs = {names[0]: subprocess.Popen(
                [sys.executable, "-m", "gridnav_ros", "train", "--world", args.world, "--algo", args.algo,
                 "--episodes", str(args.episodes), "--out", str(folder / "run"), "--no-progress",
                 "--checkpoint-every", "0"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)}
        else:
            procs = {n: subprocess.Popen([sys.executable, "-m", f"gridnav_ros.nodes.{n}", "--ros-args",
                                          "--params-file", str(params)], env=env, stdout=subprocess.DEVNULL,
                                         stderr=subprocess.DEVNULL) for n in NODES}
        first = procs[names[0]]
        samples: list[tuple[float, int, dict[str, int | None]]] = []
        t0 = time.monotonic()
        jsonl = folder / "run" / "episodes.jsonl"
        print(f"{'t s':>7} {'episodes':>9} " + " ".join(f"{n + ' MiB':>18}" for n in names), flush=True)
        try:
            while first.poll() is None:
                time.sleep(args.every)
                done = sum(1 for _ in open(jsonl)) if jsonl.is_file() else 0
                rss = {n: rss_kib(pr.pid) for n, pr in procs.items()}
                samples.append((time.monotonic() - t0, done, rss))
                print(f"{samples[-1][0]:7.0f} {done:9d} " + " ".join(
                    f"{(v or 0) / 1024:18.1f}" for v in rss.values()), flush=True)
        finally:
            for pr in procs.values():
                if pr.poll() is None:
                    pr.send_signal(2)
            for pr in procs.values():
                try:
                    pr.wait(20)
                except subprocess.TimeoutExpired:
                    pr.kill()
    warm = [s for s in samples if s[1] >= min(1000, args.episodes // 10)]
    if len(warm) >= 2:
        (ta, ea, ra), (tb, eb, rb) = warm[0], warm[-1]
        print(f"growth from episode {ea} to {eb} ({tb - ta:.0f} s):")
        for n in names:
            if ra[n] and rb[n]:
                per_k = (rb[n] - ra[n]) / max(1, (eb - ea) / 1000)
                print(f"  {n:15} {(rb[n] - ra[n]) / 1024:+7.2f} MiB  ({per_k:+.1f} KiB per 1000 episodes)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
