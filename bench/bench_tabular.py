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

"""Benchmark: Q-learning and Dyna-Q(100) on maze25 with the thesis's settings.

    python bench/bench_tabular.py [--seeds 5] [--episodes 1000]

Runs each algorithm over several seeds (thesis settings: α 0.8, γ 0.9,
ε 0.7 → 0.01 ×0.9 per episode, Q from 0, 500 steps per episode, 1000 episodes) and
prints the median convergence episode, success rate, greedy path length vs
the BFS optimum and wall time, beside the thesis's figures (seed 003, tables
4.1-4.3).  It also times Dyna-Q's sequential (textbook) planning loop
against the default vectorised one, side by side, on the same seeds.
Training goes through the compiled kernel where a C compiler built it (the same
results; ``GRIDNAV_KERNEL=python`` times the Python path, and
``bench/bench_kernel.py`` compares the two).  Prints figures; asserts nothing.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gridnav_ros.core.training.config import TrainConfig  # noqa: E402
from gridnav_ros.core.training.session import run_training  # noqa: E402

THESIS = {  # seed 003, tables 4.1-4.3 (their maze; optimal path 21 steps there)
    "q_learning": {"convergence": 170, "success": 0.658, "time": "20 min"},
    "dyna_q": {"convergence": 24, "success": 0.862, "time": "45 min"},
}


def bench(algo: str, seeds: list[int], episodes: int, planning: str = "vectorized") -> dict:
    rows = []
    for seed in seeds:
        cfg = TrainConfig(world="maze25", algo=algo, episodes=episodes, seed=seed,
                          planning_steps=100 if algo == "dyna_q" else 0, planning=planning, q_init=0.0)
        t0 = time.perf_counter()
        summary, _, _ = run_training(cfg, write=False)
        summary["bench_wall_s"] = time.perf_counter() - t0
        rows.append(summary)

    def med(key):
        vals = [r[key] for r in rows if r[key] is not None]
        return statistics.median(vals) if vals else None

    return {
        "algo": algo, "planning": planning, "runs": len(rows),
        "convergence": med("convergence_episode"),
        "thesis_convergence": med("thesis_convergence_episode"),
        "not_converged": sum(r["convergence_episode"] is None for r in rows),
        "success": med("success_rate"), "greedy": med("greedy_steps"),
        "optimal": rows[0]["optimal_steps"], "train_s": med("wall_time_s"),
        "wall_s": med("bench_wall_s"),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--episodes", type=int, default=1000)
    p.add_argument("--no-sequential", action="store_true", help="skip the sequential-planning baseline")
    args = p.parse_args(argv)
    seeds = list(range(1, args.seeds + 1))
    results = [bench("q_learning", seeds, args.episodes), bench("dyna_q", seeds, args.episodes)]
    if not args.no_sequential:
        results.append(bench("dyna_q", seeds, args.episodes, planning="sequential"))
    print(f"maze25, {args.episodes} episodes, seeds {seeds[0]}..{seeds[-1]} (medians)\n")
    head = (f"{'algorithm':<24}{'conv. ep':>9}{'(thesis def.)':>14}{'not conv.':>10}{'success':>9}"
            f"{'greedy/opt':>11}{'train s':>9}{'wall s':>8}   thesis: conv / success / time")
    print(head)
    print("-" * len(head))
    for r in results:
        t = THESIS[r["algo"]]
        name = r["algo"] + ("(100)" if r["algo"] == "dyna_q" else "") + (
            f" {r['planning']}" if r["algo"] == "dyna_q" else "")
        print(f"{name:<24}{str(r['convergence']):>9}{str(r['thesis_convergence']):>14}"
              f"{r['not_converged']:>10}{r['success']:>9.1%}{str(r['greedy']) + '/' + str(r['optimal']):>11}"
              f"{r['train_s']:>9.2f}{r['wall_s']:>8.2f}   {t['convergence']} / {t['success']:.1%} / {t['time']}")
    if len(results) == 3:
        from gridnav_ros.core.agents import tabular_kernel

        path = "compiled kernel" if tabular_kernel.available() else "Python path"
        print(f"\nsequential / vectorised planning, median training time: "
              f"{results[2]['train_s'] / results[1]['train_s']:.2f} ({path})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
