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

"""Episodes to the optimal greedy path on the 20x20 grid: the tabular actor-critic against Q-learning.

Not a test: it prints a table.  Every agent runs the same seeds on seed 000's open 20x20
grid (-1 a move, +100 at the goal, shortest path 38 moves) and is scored after every
episode (:class:`~gridnav_ros.core.records.metrics.PolicyScorer`).  Columns: ``first`` the first
episode after which the greedy path is a shortest one, ``stable`` the episode from which
it stays one to the end, ``wall`` seconds per run.

    python bench/bench_actor_critic.py                      # 5 seeds, 800 episodes
    python bench/bench_actor_critic.py --seeds 1 2 --episodes 300
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from gridnav_ros.core.agents.tabular import EpsilonSchedule, TabularAgent
from gridnav_ros.core.records.metrics import PolicyScorer
from gridnav_ros.core.agents.pg import TabularActorCritic
from gridnav_ros.core.worlds.registry import make_world
from gridnav_ros.experiments.common import agent_seed, convergence_episodes, train_run

GAMMA = 0.95


def agents(seed: int, world):
    n, m = world.n_states, world.n_actions
    yield "actor-critic, step 0.1", TabularActorCritic(n, m, lr=0.1, gamma=GAMMA, rng=agent_seed(seed))
    yield "actor-critic, step 0.01", TabularActorCritic(n, m, lr=0.01, gamma=GAMMA, rng=agent_seed(seed))
    yield "Q-learning α 0.1, ε 0.1", TabularAgent(n, m, algorithm="q_learning", alpha=0.1, gamma=GAMMA,
                                                  epsilon=EpsilonSchedule("constant", 0.1), rng=agent_seed(seed))
    yield "Q-learning α 0.5, ε 0.7→0.01", TabularAgent(n, m, algorithm="q_learning", alpha=0.5, gamma=GAMMA,
                                                       epsilon=EpsilonSchedule("exponential", 0.7, 0.01, 0.9),
                                                       rng=agent_seed(seed))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[2])
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3, 4, 5])
    ap.add_argument("--episodes", type=int, default=800)
    args = ap.parse_args(argv)
    rows: dict[str, list[tuple]] = {}
    for seed in args.seeds:
        world = make_world("grid20", seed=seed)
        scorer = PolicyScorer(world, GAMMA)
        for label, agent in agents(seed, make_world("grid20", seed=seed)):
            w = make_world("grid20", seed=seed)
            t0 = time.perf_counter()
            run = train_run(w, agent, args.episodes, scorer=scorer)
            first = next((r.episode for r in run.records if r.greedy_optimal), None)
            rows.setdefault(label, []).append((first, convergence_episodes([run])[0], time.perf_counter() - t0))
            print(f"  seed {seed} {label:<30} first {first}  stable {rows[label][-1][1]}", flush=True)
    print(f"\n20x20 grid, {args.episodes} episodes, seeds {args.seeds}: episodes to the optimal greedy path")
    print(f"{'agent':<30} {'first (per seed)':<28} {'stable (per seed)':<28} {'mean stable':>11} {'wall s':>7}")
    for label, r in rows.items():
        stable = [s for _, s, _ in r if s is not None]
        print(f"{label:<30} {', '.join(str(f) for f, _, _ in r):<28} {', '.join(str(s) for _, s, _ in r):<28} "
              f"{(statistics.fmean(stable) if stable else float('nan')):>11.1f} "
              f"{statistics.fmean(w for _, _, w in r):>7.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
