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

"""Benchmark of the DQN agent on maze25: episodes and seconds to the BFS-optimal greedy path.

Not a test: it prints tables.  For each preset (``default``, ``thesis``,
``thesis_literal``) and variant (the preset as is, then with Double /
Dueling / PER / n-step / soft target updates / optimism switched the other
way) it plays episodes with :func:`gridnav_ros.core.training.loop.train` (what
``train`` does) and scores the greedy policy after every episode with
:class:`~gridnav_ros.core.records.metrics.PolicyScorer`.  "as is" runs every seed of
``--seeds``, the variants the first ``--variant-seeds`` of them.

Columns (one value per seed where comma-separated; '-' = not reached)
  first     first episode after which the greedy policy follows a BFS-optimal path
  stable    metrics.summarize's convergence_episode: start of the optimal streak the run
            ended in (a run stops once that streak is --patience episodes long)
  t_first   training seconds up to ``first`` (EpisodeRecord.wall_time_s: acting and
            learning, not the scoring); ``wall`` is the mean whole run, scoring included
  succ      mean success rate over the episodes played; ``played`` episodes per seed
  steps/s, upd/s   environment steps and gradient updates per training second

Then gradient updates/s by torch thread count, and the K-actors table
(a :class:`~gridnav_ros.core.training.learners.StepLearner` over K worlds, default preset): env steps/s with
learning (same replay ratio for every K) and acting alone (``learn=False``).

    python bench/bench_dqn.py            # everything (~25 min on 2 cores)
    python bench/bench_dqn.py --quick    # presets as they are, one seed; threads; K scaling
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import torch  # noqa: E402

from gridnav_ros.core.agents.dqn import DQNAgent, make_config  # noqa: E402
from gridnav_ros.core.training.learners import StepLearner  # noqa: E402
from gridnav_ros.core.records.metrics import PolicyScorer, Streak, summarize  # noqa: E402
from gridnav_ros.core.training.loop import run, train  # noqa: E402
from gridnav_ros.core.worlds.pool import WorldPool  # noqa: E402
from gridnav_ros.core.worlds.registry import make_world  # noqa: E402

#: variants: name -> option overrides, relative to each preset ("as is" first)
VARIANTS = {
    "default": {
        "as is": {},
        "-double": {"double": False},
        "+dueling": {"dueling": True},
        "+PER": {"prioritized": True},
        "n_step=3": {"n_step": 3},
        "soft tau": {"tau": 0.01},
        "-optimism": {"optimism": None},
    },
    "thesis": {
        "as is": {},
        "+double": {"double": True},
        "+dueling": {"dueling": True},
        "+PER": {"prioritized": True},
        "n_step=3": {"n_step": 3},
    },
    "thesis_literal": {"as is": {}},
}


def run_one(world_name: str, preset: str, overrides: dict, seed: int, episodes: int,
            patience: int, max_seconds: float) -> dict:
    """Train until the greedy policy has been optimal ``patience`` episodes in a row
    (or ``episodes`` episodes, or ``max_seconds`` of wall time, have gone by).
    """
    cfg = make_config({"preset": preset, **overrides})
    kwargs = {"max_steps": cfg.max_steps} if cfg.max_steps else {}
    world = make_world(world_name, seed=seed, **kwargs)
    agent = DQNAgent(world.n_states, world.n_actions, cfg, world=world, seed=seed)
    scorer = PolicyScorer(world, agent.gamma)
    records, streak, t0 = [], Streak(), time.perf_counter()

    def after(rec) -> None:
        rec.greedy_steps, rec.greedy_optimal = scorer.score(agent.q_values())
        records.append(rec)
        streak.update(rec.greedy_optimal, rec.episode)

    train(world, agent, episodes, callback=after, keep=False,
          stop=lambda: bool(patience and streak.length >= patience) or time.perf_counter() - t0 > max_seconds)
    wall = time.perf_counter() - t0
    summary = summarize(records, optimal_steps=scorer.optimal_steps,
                        final_greedy_steps=records[-1].greedy_steps)
    first = next((r.episode for r in records if r.greedy_optimal), None)
    train_s = sum(r.wall_time_s for r in records)
    return {"first": first, "stable": summary["convergence_episode"],
            "t_first": sum(r.wall_time_s for r in records[:first]) if first else None,
            "succ": summary["success_rate"], "episodes": len(records), "wall": wall,
            "steps_s": summary["total_steps"] / train_s, "upd_s": agent.updates / train_s}


def _fmt(v, spec: str = "") -> str:
    return "-" if v is None else format(v, spec)


def bench_variants(args) -> None:
    print(f"\n## {args.world}: episodes to the BFS-optimal greedy path; a run stops after "
          f"{args.patience} optimal episodes in a row, {args.max_seconds:.0f} s or the episode cap "
          f"(default {args.episodes_default}, thesis {args.episodes_thesis})")
    print(f"{'preset':15} {'variant':10} {'seeds':>7} {'first':>12} {'stable':>12} {'t_first s':>16} "
          f"{'succ':>5} {'played':>12} {'wall s':>6} {'steps/s':>7} {'upd/s':>6}")
    for preset in args.presets:
        variants = VARIANTS[preset]
        for name, overrides in variants.items():
            if args.quick and name != "as is":
                continue
            seeds = args.seeds if name == "as is" else args.seeds[:args.variant_seeds]
            episodes = args.episodes_default if preset == "default" else args.episodes_thesis
            rows = [run_one(args.world, preset, overrides, s, episodes, args.patience, args.max_seconds)
                    for s in seeds]
            col = lambda key, spec="": ",".join(_fmt(r[key], spec) for r in rows)  # noqa: E731
            print(f"{preset:15} {name:10} {','.join(map(str, seeds)):>7} {col('first'):>12} "
                  f"{col('stable'):>12} {col('t_first', '.1f'):>16} "
                  f"{statistics.mean(r['succ'] for r in rows):5.2f} {col('episodes'):>12} "
                  f"{statistics.mean(r['wall'] for r in rows):6.0f} "
                  f"{statistics.mean(r['steps_s'] for r in rows):7.0f} "
                  f"{statistics.mean(r['upd_s'] for r in rows):6.0f}", flush=True)


def bench_threads(args) -> None:
    print("\n## gradient updates per second by torch thread count (maze25 networks)")
    print(f"{'preset':8} {'threads':>7} {'upd/s':>7}")
    world = make_world(args.world, seed=1)
    for preset in ("default", "thesis"):
        for threads in (1, 2):
            agent = DQNAgent(world.n_states, world.n_actions, make_config({"preset": preset, "threads": threads}),
                             world=world, seed=1)
            s, _ = world.reset()
            for _ in range(2 * agent.config.batch_size):         # fill the buffer, no learning
                a = int(agent.rng.integers(world.n_actions))
                s2, r, term, trunc, _ = world.step(a)
                agent.buffer.add(s, a, r, s2, term, trunc)
                s = world.reset()[0] if (term or trunc) else s2
            n = 300 if not args.quick else 100
            agent.learn()
            t0 = time.perf_counter()
            for _ in range(n):
                agent.learn()
            print(f"{preset:8} {threads:7d} {n * agent.config.gradient_steps / (time.perf_counter() - t0):7.0f}",
                  flush=True)
    torch.set_num_threads(1)


def _acting(worlds, agent, steps: int) -> float:
    """Environment steps per second of acting alone (batched ε-greedy, no learning)."""
    t0 = time.perf_counter()
    run(WorldPool(worlds), StepLearner(agent, len(worlds), learn=False), steps=steps)
    return steps / (time.perf_counter() - t0)


def bench_actors(args) -> None:
    print(f"\n## K parallel actors on {args.world} (default preset, {args.actor_episodes} episodes "
          f"after warm-up; one batched forward pass per step)")
    print(f"{'K':>3} {'steps/s learning':>17} {'upd/s':>7} {'steps/s acting only':>20}")
    for k in args.actors:
        worlds = [make_world(args.world, seed=100 + i) for i in range(k)]
        agent = DQNAgent(worlds[0].n_states, worlds[0].n_actions, make_config({}), world=worlds[0],
                         seed=1)
        run(WorldPool(worlds), StepLearner(agent, k), episodes=max(k, 2))      # warm-up: fills the buffer
        steps0, upd0, t0 = agent.env_steps, agent.updates, time.perf_counter()
        run(WorldPool(worlds), StepLearner(agent, k), episodes=args.actor_episodes, start_episode=max(k, 2))
        dt = time.perf_counter() - t0
        acting = _acting(worlds, agent, 20_000 if not args.quick else 5_000)
        print(f"{k:3d} {(agent.env_steps - steps0) / dt:17.0f} {(agent.updates - upd0) / dt:7.0f} "
              f"{acting:20.0f}", flush=True)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--world", default="maze25")
    p.add_argument("--seeds", type=lambda s: [int(x) for x in s.split(",")], default=[1, 2, 3])
    p.add_argument("--presets", type=lambda s: s.split(","), default=list(VARIANTS))
    p.add_argument("--variant-seeds", type=int, default=2,
                   help="how many of --seeds the variants (other than 'as is') run")
    p.add_argument("--max-seconds", type=float, default=120.0, help="wall-time cap of one run")
    p.add_argument("--episodes-default", type=int, default=300)
    p.add_argument("--episodes-thesis", type=int, default=600)
    p.add_argument("--patience", type=int, default=20,
                   help="stop a run once the greedy policy was optimal this many episodes in a row")
    p.add_argument("--actors", type=lambda s: [int(x) for x in s.split(",")], default=[1, 2, 4, 8])
    p.add_argument("--actor-episodes", type=int, default=16)
    p.add_argument("--skip-variants", action="store_true")
    p.add_argument("--skip-actors", action="store_true")
    p.add_argument("--skip-threads", action="store_true")
    p.add_argument("--quick", action="store_true", help="presets as they are, the first seed only")
    args = p.parse_args(argv)
    if args.quick:
        args.seeds = args.seeds[:1]
    print(f"torch {torch.__version__}; torch threads by default {torch.get_num_threads()}, "
          "the presets use 1 (option threads)")
    if not args.skip_variants:
        bench_variants(args)
    if not args.skip_threads:
        bench_threads(args)
    if not args.skip_actors:
        bench_actors(args)


if __name__ == "__main__":
    main()
