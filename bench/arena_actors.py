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

"""Actors in seed 004's arena: K arenas in one process vs the seed's worker processes.

Runs :func:`~gridnav_ros.core.training.arena.train_arena` for ``--episodes``
episodes of ``--envs`` arenas with the arenas in this process (``workers 0``)
and in 2, 4 ... worker processes, interleaved over ``--repeats`` rounds, and
prints transitions per second (best round; from the first episode's end on, so
the workers' start-up is left out) and the ratio to in-process.  Two
settings: collecting only (the replay never reaches its warm-up, so no
learning) and training (the ``arena`` preset).  The curves are identical in every
setting (tested), so only the speed differs.

    .venv/bin/python bench/arena_actors.py [--obs state] [--envs 16] [--workers 2 4 16]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from gridnav_ros.core.arena.config import ArenaConfig  # noqa: E402
from gridnav_ros.core.training.arena import train_arena  # noqa: E402
from gridnav_ros.core.agents.dqn import make_config  # noqa: E402
from gridnav_ros.core.agents.dqn.observations import ObservationDQNAgent  # noqa: E402


def rate(config: ArenaConfig, options: dict, envs: int, workers: int, episodes: int) -> float:
    """Transitions per second from the first episode's end on (the workers' start-up left out)."""
    agent = ObservationDQNAgent(config.obs_shape, config.obs_dtype, 9, make_config(options), seed=1,
                                actors=envs, max_steps=config.max_steps)
    first: list[tuple[float, int]] = []

    def on_episode(_rec) -> None:
        if not first:
            first.append((time.perf_counter(), agent.env_steps))

    train_arena(config, agent, episodes, num_envs=envs, seed=1, keep=False, workers=workers, callback=on_episode)
    t_end, steps_end = time.perf_counter(), agent.env_steps
    return (steps_end - first[0][1]) / (t_end - first[0][0])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--obs", default="state", choices=("state", "scan", "pixels"))
    p.add_argument("--envs", type=int, default=16)
    p.add_argument("--workers", type=int, nargs="+", default=[2, 4, 16])
    p.add_argument("--episodes", type=int, default=400)
    p.add_argument("--repeats", type=int, default=2)
    args = p.parse_args(argv)
    config = ArenaConfig(obs=args.obs)
    preset = "seed004" if args.obs == "pixels" else "arena"
    settings = {"collecting": {"preset": preset, "warmup": 10 ** 9, "buffer_size": 50_000},
                "training": {"preset": preset, "warmup": 2000}}
    counts = [0] + list(args.workers)
    print(f"obs {args.obs}, {args.envs} arenas, {args.episodes} episodes a run, best of {args.repeats} rounds "
          f"(interleaved); transitions per second")
    print(f"{'setting':<12}" + "".join(f"{'workers ' + str(w):>18}" for w in counts))
    for name, options in settings.items():
        best = {w: 0.0 for w in counts}
        for _ in range(args.repeats):
            for w in counts:
                best[w] = max(best[w], rate(config, options, args.envs, w, args.episodes))
        cells = [f"{best[w]:.0f} ({best[w] / best[0]:.2f}x)" for w in counts]
        print(f"{name:<12}" + "".join(f"{c:>18}" for c in cells))
    return 0


if __name__ == "__main__":
    sys.exit(main())
