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

"""Learning regressions: each tabular agent's default on its reference task, seeds 1-5, is no worse than
recorded in ``test/learning_reference.json``.

Per run the figures a seed fixes exactly (counts, not timings): the convergence episode (the first
from which the greedy path is optimal to the end; none is worst), the final greedy path length (none
is worst) and the final mean return.  A change may improve any of them (then record again) but not
make one worse.  The torch agents are left out: their numbers depend on the machine's floating point.

    .venv/bin/python test/test_learning.py record      # after a change that improves learning
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gridnav_ros.core.training.config import TrainConfig  # noqa: E402
from gridnav_ros.core.training.session import run_training  # noqa: E402

REFERENCE = Path(__file__).with_name("learning_reference.json")
#: (world, algorithm, episodes): each default agent on its reference task.
TASKS = (("maze25", "dyna_q", 300), ("maze25", "q_learning", 1000), ("maze25", "sarsa", 1000),
         ("cliff", "q_learning", 500), ("grid20", "dyna_q", 200), ("dyna_maze", "dyna_q", 100))
SEEDS = (1, 2, 3, 4, 5)


def key(world: str, algo: str, episodes: int) -> str:
    return f"{world}/{algo}/{episodes}"


def figures(world: str, algo: str, episodes: int, seed: int) -> dict:
    s, _, _ = run_training(TrainConfig(world=world, algo=algo, episodes=episodes, seed=seed), write=False)
    return {"convergence_episode": s["convergence_episode"], "greedy_steps": s["greedy_steps"],
            "final_mean_return": s["final_mean_return"]}


def worse(now: dict, then: dict) -> list[str]:
    """The figures of ``now`` that are worse than ``then``'s (None counts as infinitely many episodes or steps)."""
    def count(v):
        return math.inf if v is None else v

    out = [name for name in ("convergence_episode", "greedy_steps") if count(now[name]) > count(then[name])]
    if now["final_mean_return"] < then["final_mean_return"] - 1e-9:
        out.append("final_mean_return")
    return out


@pytest.mark.parametrize("world, algo, episodes", TASKS, ids=[key(*t) for t in TASKS])
def test_no_default_agent_learns_worse_than_recorded(world, algo, episodes):
    recorded = json.loads(REFERENCE.read_text())[key(world, algo, episodes)]
    for seed in SEEDS:
        now, then = figures(world, algo, episodes, seed), recorded[str(seed)]
        assert not worse(now, then), (seed, now, then)


def record() -> None:
    data = {key(*t): {str(seed): figures(*t, seed) for seed in SEEDS} for t in TASKS}
    REFERENCE.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {REFERENCE}")


if __name__ == "__main__":
    if sys.argv[1:] != ["record"]:
        sys.exit("usage: test_learning.py record")
    record()
