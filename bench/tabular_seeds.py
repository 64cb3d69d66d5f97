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

"""Benchmark: does a tabular default reach the optimal path on every seed, and hold it?

    python bench/tabular_seeds.py [--algo dyna_q] [--seeds 10] [--set KEY=VALUE ...] [--peer KEY=VALUE ...]

``gridnav train``'s defaults (plus the ``--set`` settings) on maze25, seed 003's three other
25x25 mazes (``maze25-s1..s3``, the map-invariance study's), ``ssmr_maze25`` and the
robot-swap recipe (``maze25.yaml-ssmr``: ``maps/maze25.yaml``, the skid-steer robot, 200 steps, 150 episodes),
seeds 1..N.  Per world: the seeds whose greedy path was optimal after some episode, the
min/median/max episode of that first optimal path, the seeds on which it held to the end (the
convergence episode), and the longest final greedy path.  With ``--peer`` the same runs with
those settings instead (e.g. the thesis's values) are printed beside them.
Counts, not timings; asserts nothing.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gridnav_ros.core.training.config import make_config  # noqa: E402
from gridnav_ros.core.training.session import run_training  # noqa: E402
from gridnav_ros.core.worlds.grid import generate_maze  # noqa: E402
from gridnav_ros.core.worlds.registry import MAZE25_DENSITY  # noqa: E402


def worlds(folder: Path) -> dict[str, dict]:
    """The worlds measured: a label and its settings (the episodes included)."""
    out = {"maze25": {"world": "maze25"}}
    for maze_seed in (1, 2, 3):        # seed 003's map-invariance mazes (experiments/seed003/maps.py)
        grid = generate_maze(25, MAZE25_DENSITY, maze_seed, name=f"maze25-s{maze_seed}")
        path = folder / f"{grid.name}.txt"
        path.write_text(str(grid) + "\n")
        out[grid.name] = {"world": str(path)}
    out["ssmr_maze25"] = {"world": "ssmr_maze25"}
    out["maze25.yaml-ssmr"] = {"world": str(ROOT / "maps" / "maze25.yaml"), "robot": "ssmr", "max_steps": 200,
                               "episodes": 150}
    return out


def measure(settings: dict, seeds: list[int]) -> dict:
    """First optimal episode, convergence episode and final greedy path of each seed."""
    first, held, final = [], [], []
    for seed in seeds:
        summary, _, records = run_training(make_config(settings, {"seed": seed}), write=False)
        first.append(next((r.episode for r in records if r.greedy_optimal), None))
        held.append(summary["convergence_episode"])
        final.append(summary["greedy_steps"])
    return {"first": first, "held": held, "final": final, "optimal": summary["optimal_steps"]}


def column(m: dict) -> str:
    reached = [e for e in m["first"] if e is not None]
    spread = (f"{min(reached)}/{statistics.median(reached):g}/{max(reached)}" if reached else "-")
    held = sum(e is not None for e in m["held"])
    worst = "none" if None in m["final"] else max(m["final"])     # none: a greedy path that never arrives
    return f"{len(reached):>6}/{len(m['first']):<3}{spread:>13}{held:>5}/{len(m['held']):<3}{worst:>6}"


def parse_settings(pairs: list[str]) -> dict:
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep:
            sys.exit(f"--set/--peer takes KEY=VALUE, not {pair!r}")
        out[key] = value
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algo", default="dyna_q")
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a training setting")
    p.add_argument("--peer", action="append", default=None, metavar="KEY=VALUE",
                   help="the peer run's settings (printed beside; repeat for several)")
    p.add_argument("--worlds", nargs="+", help="only these labels (or built-in worlds, `gridnav worlds`)")
    args = p.parse_args(argv)
    seeds = list(range(1, args.seeds + 1))
    own = {"algo": args.algo, **parse_settings(args.set)}
    peer = None if args.peer is None else {"algo": args.algo, **parse_settings(args.peer)}
    runs = [("default" + "".join(f" {s}" for s in args.set), own)]
    if peer is not None:
        runs.append(("peer:" + "".join(f" {s}" for s in args.peer), peer))
    print(f"{args.algo}, seeds {seeds[0]}..{seeds[-1]}; per run: seeds optimal, first optimal episode "
          "min/median/max, seeds holding it to the end, longest final greedy path")
    for label, _ in runs:
        print(f"  {label}")
    head = f"{'world':<24}{'opt':>4}" + f"{'optimal':>10}{'first':>13}{'held':>9}{'final':>6}  " * len(runs)
    print(head)
    print("-" * len(head))
    with tempfile.TemporaryDirectory() as tmp:
        table = worlds(Path(tmp))
        table.update({name: {"world": name} for name in args.worlds or () if name not in table})
        for name, world in table.items():
            if args.worlds and name not in args.worlds:
                continue
            cols = [measure({**world, **settings}, seeds) for _, settings in runs]
            print(f"{name:<24}{cols[0]['optimal']:>4}" + "".join(f"{column(c)}  " for c in cols), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
