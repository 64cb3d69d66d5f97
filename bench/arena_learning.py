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

"""Learning in seed 004's arena within a wall-clock budget: survival over evaluation episodes.

Trains the DQN (preset ``arena`` on ``--obs state`` or ``scan``; ``seed004`` on
``pixels``), or with ``--algo ppo`` (``a2c``, ...) the policy agent (pg preset ``arena``),
on one arena (``arena``: the seed's deterministic one, or
``arena_random``) for ``--minutes``, evaluating every ``--eval-every`` minutes:
mean / min / max survival steps of ``--eval-episodes`` episodes of the greedy
policy (ε = 0.05, arenas seeded apart from training), beside a uniformly random
policy's on the same arenas, and the mean of the greedy policy at ε = 0 (``greedy_mean``:
on the deterministic arena all its episodes are the same).  Prints one line per evaluation, then the figures
as JSON.  With ``pixels`` it also prints updates per second and the replay's
memory.  One torch thread.

    .venv/bin/python bench/arena_learning.py --world arena --obs state --minutes 30
    .venv/bin/python bench/arena_learning.py --world arena_random --obs scan --minutes 30
    .venv/bin/python bench/arena_learning.py --world arena --obs pixels --minutes 30 --dqn buffer_size=200000
    .venv/bin/python bench/arena_learning.py --world arena_random --obs scan --algo ppo --envs 32 \
        --arena time_feature=true --arena beams=64 --arena stack=3 --arena max_range=100
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from gridnav_ros.cli import _key_values as key_values  # noqa: E402
from gridnav_ros.core.arena.config import make_arena_config  # noqa: E402
from gridnav_ros.core.training.arena import evaluate_arena, train_arena  # noqa: E402
from gridnav_ros.core.training.factory import arena_agent  # noqa: E402
from gridnav_ros.core.training.config import make_config  # noqa: E402


def rss_mib() -> float:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--world", default="arena", choices=("arena", "arena_random"))
    p.add_argument("--obs", default="state", choices=("state", "scan", "pixels"))
    p.add_argument("--minutes", type=float, default=30.0)
    p.add_argument("--eval-every", type=float, default=5.0, help="minutes between evaluations")
    p.add_argument("--eval-episodes", type=int, default=100)
    p.add_argument("--envs", type=int, default=16)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--algo", default="dqn", help="dqn, or a policy-based algorithm (ppo, a2c, ...)")
    p.add_argument("--pg", action="append", default=[], metavar="KEY=VALUE",
                   help="a policy-based agent's option (repeatable), as gridnav train --pg")
    p.add_argument("--dqn", action="append", default=[], metavar="KEY=VALUE", help="a DQN option (repeatable)")
    p.add_argument("--arena", action="append", default=[], metavar="KEY=VALUE",
                   help="an arena parameter (repeatable), as gridnav train --arena")
    p.add_argument("--train-arena", action="append", default=[], metavar="KEY=VALUE",
                   help="an arena parameter of the training arenas only (e.g. action_noise=0.05); "
                        "the evaluations run on the arena without it")
    args = p.parse_args(argv)
    dqn = key_values(args.dqn, "--dqn")
    arena = key_values(args.arena, "--arena")
    pg = key_values(args.pg, "--pg")
    cfg = make_config({"world": args.world, "obs": args.obs, "algo": args.algo, "seed": args.seed,
                       "num_envs": args.envs, "dqn": dqn, "pg": pg, "arena": arena})
    config = cfg.arena_config                   # the evaluations' arena
    agent = arena_agent(cfg, config)
    train_options = key_values(args.train_arena, "--train-arena")
    train_config = make_arena_config({**config.to_dict(), **train_options}) if train_options else config
    eval_seed = 10_000 + args.seed
    random = evaluate_arena(config, "random", args.eval_episodes, seed=eval_seed)
    preset = getattr(agent.config, "preset", pg.get("preset", "arena"))
    store = (f"; replay store {agent.store.nbytes / 2 ** 30:.2f} GiB for {agent.store.rows} rows"
             if hasattr(agent, "store") else "")
    print(f"{args.world} / {args.obs} / {args.algo} preset {preset}: random policy mean {random.mean():.1f} "
          f"(min {random.min()}, max {random.max()}) over {len(random)} episodes{store}", flush=True)
    budget = args.minutes * 60.0
    clock = {"start": time.perf_counter(), "paused": 0.0, "next": args.eval_every * 60.0}
    results, recent = [], []

    def training_time() -> float:
        return time.perf_counter() - clock["start"] - clock["paused"]

    def on_episode(rec) -> None:
        recent.append(rec.steps)
        clock["episode"] = rec.episode
        elapsed = training_time()
        if elapsed < clock["next"] and elapsed < budget:
            return
        evaluation(rec.episode, elapsed)

    def evaluation(episode: int, elapsed: float) -> None:
        e0 = time.perf_counter()
        learned = evaluate_arena(config, "greedy", args.eval_episodes, agent=agent, seed=eval_seed, epsilon=0.05)
        greedy = evaluate_arena(config, "greedy", args.eval_episodes, agent=agent, seed=eval_seed)
        row = {"minutes": round(elapsed / 60, 2), "episodes": episode,
               "transitions": getattr(agent, "env_steps", getattr(agent, "steps", 0)),
               "updates": agent.updates, "updates_per_s": round(agent.updates / elapsed, 1),
               "epsilon": round(agent.epsilon, 3), "train_mean_last_200": float(np.mean(recent[-200:])),
               "eval_mean": float(learned.mean()), "eval_min": int(learned.min()),
               "eval_max": int(learned.max()), "x_random": float(learned.mean() / random.mean()),
               "greedy_mean": float(greedy.mean()), "greedy_x_random": float(greedy.mean() / random.mean()),
               "rss_mib": round(rss_mib(), 1)}
        results.append(row)
        print(json.dumps(row), flush=True)
        clock["paused"] += time.perf_counter() - e0          # evaluation time is not training time
        clock["next"] += args.eval_every * 60.0

    train_arena(train_config, agent, num_envs=args.envs, seed=args.seed, callback=on_episode, keep=False,
                stop=lambda: training_time() >= budget)
    end = training_time()
    if not results or results[-1]["minutes"] < round(end / 60, 2) - 0.01:     # the budget's own evaluation
        evaluation(clock.get("episode", 0), end)
    print(json.dumps({"world": args.world, "obs": args.obs, "algo": args.algo, "preset": preset,
                      "arena": arena, "train_arena": train_options, "dqn": dqn, "pg": pg,
                      "random_mean": float(random.mean()), "evaluations": results}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
