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

"""One headless training run from a config to a run folder and a summary.

This is what ``gridnav train`` does; the studies call it too.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Callable

from .config import TrainConfig
from .errors import ConfigError
from .factory import build_agent, build_world
from .metrics import EpisodeRecord, PolicyScorer, RunSummary
from .runlog import RunLogger, default_run_dir
from .train import train


def run_training(cfg: TrainConfig, world=None,
                 on_episode: Callable[[dict[str, Any]], None] | None = None,
                 write: bool = True, overwrite: bool = False) -> tuple[dict[str, Any], Any, list[EpisodeRecord]]:
    """Train as ``cfg`` says in ``world`` (default: :func:`build_world(cfg)
    <gridnav_ros.core.factory.build_world>`); returns ``(summary, agent, records)``.

    With ``write`` the run folder (``cfg.run_dir``, or a new folder under
    ``cfg.out`` or ``runs/``) receives episodes.jsonl/.csv, summary.json,
    curves.png and the policy (``q_table.npz``, or the DQN checkpoint
    ``policy.pt``).  ``on_episode`` gets each record as a dict (with the
    moving-window stats).  An existing run in the folder is refused unless ``overwrite``.
    """
    if world is None:
        if cfg.env:
            raise ConfigError(f"env={cfg.env!r}: pass the Gymnasium world in "
                              "(gridnav_ros.cli.train_world builds it)")
        world = build_world(cfg)
    agent = build_agent(cfg, world.n_states, world.n_actions, world)
    scorer = PolicyScorer(world, cfg.gamma if cfg.algo != "dqn" else agent.gamma) \
        if hasattr(world, "mdp") else None
    name = cfg.env or cfg.world
    run_dir = None
    logger = None
    if write:
        run_dir = Path(cfg.run_dir) if cfg.run_dir else default_run_dir(cfg.out or "runs", name, cfg.algo,
                                                                        cfg.seed)
        logger = RunLogger(run_dir, config=cfg.to_dict(), overwrite=overwrite)
    stats = RunSummary(cfg.window)
    optimal = scorer.optimal_steps if scorer else None

    def callback(rec: EpisodeRecord) -> None:
        d = rec.to_dict()
        d.update(stats.add(rec))
        d.setdefault("optimal_steps", optimal)     # per episode: from where it began
        if logger:
            logger.write(d)
        if on_episode:
            on_episode(d)

    t0 = time.perf_counter()
    records = train(world, agent, cfg.episodes, scorer=scorer, callback=callback)
    elapsed = time.perf_counter() - t0
    final_greedy = scorer.greedy_steps(agent.q_values()) if scorer else None
    summary = stats.result(optimal_steps=optimal, final_greedy_steps=final_greedy,
                           world=name, algo=cfg.algo, seed=cfg.seed)
    summary["elapsed_s"] = elapsed
    if logger:
        policy = run_dir / ("policy.pt" if cfg.algo == "dqn" else "q_table.npz")
        agent.save(policy)
        summary["policy"] = str(policy)
        summary["run_dir"] = str(run_dir)
        logger.finish(summary, plot=cfg.plot)
    return summary, agent, records
