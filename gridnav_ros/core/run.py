"""One headless training run from a config to a run folder and a summary.

This is what ``gridnav train`` does; the studies call it too.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Callable

from .config import TrainConfig
from .factory import build_agent, build_world
from .metrics import ConvergenceTracker, EpisodeRecord, PolicyScorer, summarize
from .runlog import RunLogger, default_run_dir
from .train import train


def make_train_world(cfg: TrainConfig):
    """The world to train in: a built-in/map world, or a Gymnasium env when ``cfg.env`` is set."""
    if cfg.env:
        from ..gym.adapter import make_gym_world

        return make_gym_world(cfg.env, seed=cfg.seed, max_steps=cfg.max_steps)
    return build_world(cfg)


def run_training(cfg: TrainConfig, out: str | Path | None = None,
                 on_episode: Callable[[dict[str, Any]], None] | None = None,
                 write: bool = True) -> tuple[dict[str, Any], Any, list[EpisodeRecord]]:
    """Train as ``cfg`` says; returns ``(summary, agent, records)``.

    With ``write`` the run folder (``out``, or a new folder under ``cfg.out``
    or ``runs/``) receives episodes.jsonl/.csv, summary.json, curves.png and
    the policy (``q_table.npz``, or the DQN checkpoint ``policy.pt``).
    ``on_episode`` gets each record as a dict (with the moving-window stats).
    """
    world = make_train_world(cfg)
    agent = build_agent(cfg, world.n_states, world.n_actions, world)
    scorer = PolicyScorer(world, cfg.gamma if cfg.algo != "dqn" else agent.gamma) \
        if hasattr(world, "mdp") else None
    name = cfg.env or cfg.world
    run_dir = None
    logger = None
    if write:
        run_dir = Path(out) if out else default_run_dir(cfg.out or "runs", name, cfg.algo, cfg.seed)
        logger = RunLogger(run_dir, config=cfg.to_dict())
    tracker = ConvergenceTracker()
    optimal = scorer.optimal_steps if scorer else None

    def callback(rec: EpisodeRecord) -> None:
        d = rec.to_dict()
        d.update(tracker.update(rec))
        d["optimal_steps"] = optimal
        if logger:
            logger.write(d)
        if on_episode:
            on_episode(d)

    t0 = time.perf_counter()
    records = train(world, agent, cfg.episodes, scorer=scorer, callback=callback)
    elapsed = time.perf_counter() - t0
    final_greedy = scorer.greedy_steps(agent.q_values()) if scorer else None
    summary = summarize(records, optimal_steps=optimal, final_greedy_steps=final_greedy,
                        world=name, algo=cfg.algo, seed=cfg.seed)
    summary["elapsed_s"] = elapsed
    if logger:
        policy = run_dir / ("policy.pt" if cfg.algo == "dqn" else "q_table.npz")
        agent.save(policy)
        summary["policy"] = str(policy)
        summary["run_dir"] = str(run_dir)
        logger.finish(summary)
    return summary, agent, records
