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

"""Seed 004's arena as training sees it: its worlds, its evaluations and its survival figures.

The arena worlds (:data:`~gridnav_ros.core.arena.config.ARENA_WORLDS`: ``arena`` and the randomised
``arena_random``) train in the one loop over an :class:`~gridnav_ros.core.arena.pool.ArenaPool` like every
other world.  An episode's ``steps`` is the survival time in steps (the headline figure, 1200 at the frame cap),
``success`` that it reached the cap, ``end`` ``collision`` or ``truncated``.

:func:`evaluate_arena` runs a policy -- the agent's greedy one, ``random`` or the hand-written
``heuristic`` (:mod:`~gridnav_ros.core.arena.heuristic`) -- for a number of episodes
(:func:`~gridnav_ros.core.training.loop.evaluate`) and gives their survival steps: the learned and
random policies use only the observation, the heuristic reads the obstacles' true positions and
velocities (it is a baseline, not a sensor-based policy).
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from ..arena.heuristic import heuristic_actions
from ..arena.pool import ArenaPool
from ..arena.config import N_ACTIONS, ArenaConfig
from ..base.algorithms import PG_ALGORITHMS
from ..base.errors import ConfigError
from ..records.metrics import EpisodeRecord
from .learners import make_learner
from .loop import evaluate, run

POLICIES = ("greedy", "random", "heuristic")
ARENA_ALGOS = ("dqn", "random") + PG_ALGORITHMS


def train_arena(config: ArenaConfig, agent, episodes: int | None = None, *, num_envs: int = 16, seed=0,
                workers: int = 0, keep: bool = True, **kwargs) -> list[EpisodeRecord]:
    """Train ``agent`` (the arena's DQN or a policy agent) in ``num_envs`` arenas of ``config`` seeded
    ``seed`` (in ``workers`` processes): :func:`~gridnav_ros.core.training.loop.run` over an
    :class:`~gridnav_ros.core.arena.pool.ArenaPool` (``kwargs``: its steps, stop, callback,
    start_episode); returns the records (none unless ``keep``).
    """
    records: list[EpisodeRecord] = []
    callback = kwargs.pop("callback", None)

    def collect(rec: EpisodeRecord) -> None:
        if keep:
            records.append(rec)
        if callback is not None:
            callback(rec)

    pool = ArenaPool(config, num_envs, seed, continuous=bool(getattr(agent, "continuous", False)), workers=workers)
    try:
        run(pool, make_learner(agent, pool.num_envs), episodes=episodes, callback=collect, **kwargs)
    finally:
        pool.close()
    return records


def evaluate_arena(config: ArenaConfig, policy: str = "greedy", episodes: int = 100, *, agent=None,
                   seed: int = 10_000, num_envs: int = 16, epsilon: float = 0.0,
                   on_step: Callable[[ArenaPool], None] | None = None) -> np.ndarray:
    """Survival steps of ``episodes`` episodes of ``policy`` (see :data:`POLICIES`).

    ``greedy`` needs the ``agent`` (ε-greedy with ``epsilon``, from a generator seeded by ``seed``);
    ``random`` draws uniform actions from a generator seeded by ``seed``.  ``min(num_envs, episodes)``
    arenas seeded ``[seed, k]`` play them, an arena that ended beginning another only while more are
    owed (the others stay as they ended); ``on_step`` sees the pool after the reset and after every
    step (trajectory snapshots).
    """
    if policy not in POLICIES:
        raise ConfigError(f"unknown arena policy {policy!r} (choose from {', '.join(POLICIES)})")
    if policy == "greedy" and agent is None:
        raise ConfigError("the greedy policy needs a trained agent")
    K = max(1, min(int(num_envs), int(episodes)))
    continuous = policy == "greedy" and bool(getattr(agent, "continuous", False))
    pool = ArenaPool(config, K, seed=seed, continuous=continuous, autoreset=False)
    rng = np.random.default_rng([int(seed), 99])
    if policy == "random":
        def act(obs):
            return rng.integers(N_ACTIONS, size=K)
    elif policy == "heuristic":
        def act(obs):
            return heuristic_actions(pool.arenas)
    else:
        def act(obs):
            actions = agent.greedy_obs(obs)
            if epsilon > 0:
                explore = rng.random(K) < epsilon
                actions = np.where(explore, rng.integers(N_ACTIONS, size=K), actions)
            return actions
    return evaluate(pool, act, int(episodes), on_step=on_step)["steps"]


class SurvivalTally:
    """The arena's headline figures over a run's episodes (memory flat in the run's length):
    ``mean_steps`` (all episodes), ``final_mean_steps`` (the last ``window``), ``max_steps``.

    ``gridnav train --world arena`` and the ROS trainer_node both report them from here.
    """

    def __init__(self, window: int = 100) -> None:
        from collections import deque

        self.tail: deque[int] = deque(maxlen=int(window))
        self.episodes = self.total = self.max = 0

    def add(self, steps: int) -> float:
        """Count one episode's survival steps; returns the moving mean over the window."""
        self.tail.append(int(steps))
        self.episodes += 1
        self.total += int(steps)
        self.max = max(self.max, int(steps))
        return self.window_mean()

    def window_mean(self) -> float | None:
        return float(np.mean(self.tail)) if self.tail else None

    def figures(self, step_cap: int | None) -> dict[str, Any]:
        return {"mean_steps": self.total / self.episodes if self.episodes else None,
                "final_mean_steps": self.window_mean(), "max_steps": self.max if self.episodes else None,
                "step_cap": step_cap}


def survival_table(rows: dict[str, np.ndarray]) -> list[dict[str, Any]]:
    """Seed 004's Table 4-2 columns (max, min, mean steps) for each named result."""
    return [{"model": name, "max_steps": int(v.max()), "min_steps": int(v.min()), "mean_steps": float(v.mean()),
             "episodes": int(len(v))} for name, v in rows.items()]


# ------------------------------------------------------------------ gridnav train --world arena

#: The arena worlds ``gridnav train --world`` knows: the seed's deterministic arena and our
#: randomised variant (random start, spawn phase and ±20 % obstacle speeds).


def format_arena_summary(s: dict[str, Any]) -> str:
    """The arena run's table: survival figures first."""
    ev = s.get("eval") or {}
    what = f"{s.get('world')} / {s.get('obs')} / {s.get('algo')} / {s.get('seed')}"
    rows = [("world / obs / algorithm / seed", what),
            ("episodes", str(s["episodes"])),
            ("survival steps: mean / last window / max", f"{s['mean_steps']:.1f} / "
             f"{s['final_mean_steps'] if s['final_mean_steps'] is None else round(s['final_mean_steps'], 1)} / "
             f"{s['max_steps']} (cap {s['step_cap']})"),
            ("reached the cap", f"{s['success_rate']:.1%}")]
    if s.get("stopped_by"):
        rows.insert(2, ("ended by", f"{s['stopped_by']} ({s['total_steps']} steps)"))
    if ev:
        rows.append((f"greedy evaluation ({ev['episodes']} episodes)",
                     f"mean {ev['mean_steps']:.1f}, min {ev['min_steps']}, max {ev['max_steps']}"))
    elapsed = s.get("elapsed_s", s.get("wall_time_s"))      # headless: the run's time; ROS: the episodes'
    rows.append(("training time [s]", "-" if elapsed is None else f"{elapsed:.1f}"))
    if s.get("run_dir"):
        rows.append(("run folder", s["run_dir"]))
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


__all__ = ["ARENA_ALGOS", "POLICIES", "SurvivalTally", "evaluate_arena",
           "format_arena_summary", "survival_table", "train_arena"]
