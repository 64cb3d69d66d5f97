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
from ..base.errors import ConfigError
from .factory import build_agent, build_world, policy_file_name
from ..agents.tabular import TabularAgent
from ..records.metrics import EpisodeRecord, PolicyScorer, RunSummary
from ..records.runlog import RunLogger, default_run_dir
from ..records.tensorboard import has_loss, training_loss
from .loop import train


def resumable(agent) -> bool:
    """Whether ``agent`` writes a run checkpoint (tabular and policy-gradient agents; not DQN)."""
    return isinstance(agent, TabularAgent) or hasattr(agent, "save_run_checkpoint")


def run_training(cfg: TrainConfig, world=None,
                 on_episode: Callable[[dict[str, Any]], None] | None = None,
                 write: bool = True, overwrite: bool = False, resume: bool = False,
                 checkpoint_every: int = 10, keep_records: bool = True, checkpoint_min_s: float = 0.0,
                 ) -> tuple[dict[str, Any], Any, list[EpisodeRecord]]:
    """Train as ``cfg`` says in ``world`` (default: :func:`build_world(cfg)
    <gridnav_ros.core.training.factory.build_world>`); returns ``(summary, agent, records)``.

    With ``write`` the run folder (``cfg.run_dir``, or a new folder under
    ``cfg.out`` or ``runs/``) receives episodes.jsonl/.csv, summary.json,
    curves.png and the policy (``q_table.npz``, or the DQN checkpoint
    ``policy.pt``), and with ``cfg.tensorboard`` the TensorBoard scalars
    (:mod:`~gridnav_ros.core.records.tensorboard`).  ``on_episode`` gets each record as a dict (with the
    moving-window stats, and a DQN's or policy agent's ``loss``).  An existing run in the folder
    is refused unless ``overwrite``.

    Tabular agents write ``checkpoint.npz`` every ``checkpoint_every`` episodes (0:
    never; with ``checkpoint_min_s``, only when that many seconds have also passed since the
    last one, and at the run's last episode; :mod:`~gridnav_ros.core.agents.checkpoint`), the policy-gradient
    ones their own (``checkpoint.pt``: weights, optimizer, the rollout in progress, generators).  ``resume``
    continues the run in
    ``cfg.run_dir`` from its checkpoint: the records after it are dropped (and run again),
    the rest are read back into the
    summary, and the run goes on exactly as the uninterrupted one would; the summary
    says ``resumed_from`` (the episodes done at the checkpoint).  ``keep_records=False``
    returns no records (memory stays flat over any number of episodes).
    """
    if world is None:
        if cfg.env:
            raise ConfigError(f"env={cfg.env!r}: pass the Gymnasium world in "
                              "(gridnav_ros.cli.train_world builds it)")
        world = build_world(cfg)
    agent = build_agent(cfg, world.n_states, world.n_actions, world)
    scorer = PolicyScorer(world, getattr(agent, "gamma", cfg.gamma)) \
        if hasattr(world, "mdp") else None
    name = cfg.env or cfg.world
    run_dir = None
    logger = None
    stats = RunSummary(cfg.window)
    done = 0
    if resume:
        if not (write and cfg.run_dir):
            raise ConfigError("resume needs the run folder to continue (run_dir)")
        from ..agents.checkpoint import checkpoint_name, load_checkpoint
        from ..records.runlog import read_records

        run_dir = Path(cfg.run_dir)
        if not resumable(agent):
            raise ConfigError(f"--resume needs a tabular or policy-gradient run: {cfg.algo} runs write no "
                              "checkpoint (their replay buffer is not saved)")
        done = load_checkpoint(run_dir / checkpoint_name(agent), agent, world)
        jsonl = run_dir / "episodes.jsonl"
        kept = [r for r in (read_records(jsonl) if jsonl.is_file() else []) if r.get("episode", 0) <= done]
        if [r.get("episode") for r in kept] != list(range(1, done + 1)):
            raise ConfigError(f"{str(jsonl)!r} does not hold the {done} episodes of the checkpoint")
        stats = RunSummary.of_records(kept, cfg.window)
        logger = RunLogger(run_dir, config=cfg.to_dict(), keep=kept)
    elif write:
        run_dir = Path(cfg.run_dir) if cfg.run_dir else default_run_dir(cfg.out or "runs", name, cfg.algo,
                                                                        cfg.seed)
        logger = RunLogger(run_dir, config=cfg.to_dict(), overwrite=overwrite)
    optimal = scorer.optimal_steps if scorer else None
    checkpoints = bool(logger and checkpoint_every and resumable(agent))
    last_checkpoint = [time.perf_counter()]
    losses = has_loss(agent)

    def callback(rec: EpisodeRecord) -> None:
        d = rec.to_dict()
        d.update(stats.add(rec))
        d.setdefault("optimal_steps", optimal)     # per episode: from where it began
        if losses:
            d["loss"] = training_loss(agent)        # the last update's (None before the first)
        if logger:
            logger.write(d)
            if checkpoints and rec.episode % checkpoint_every == 0 and (
                    rec.episode == cfg.episodes or time.perf_counter() - last_checkpoint[0] >= checkpoint_min_s):
                from ..agents.checkpoint import checkpoint_name, save_checkpoint

                save_checkpoint(run_dir / checkpoint_name(agent), agent, world, rec.episode)
                last_checkpoint[0] = time.perf_counter()
        if on_episode:
            on_episode(d)

    if done >= cfg.episodes:
        raise ConfigError(f"the run in {str(run_dir)!r} has done {done} of {cfg.episodes} episodes already: "
                          "nothing to resume (give more --episodes)")
    t0 = time.perf_counter()
    try:
        records = train(world, agent, cfg.episodes - done, scorer=scorer, callback=callback, start_episode=done,
                        keep=keep_records)
    except BaseException:
        if logger:
            logger.close()          # an error or Ctrl-C: what was logged reaches the disk (TensorBoard's queue)
        raise
    elapsed = time.perf_counter() - t0
    final_greedy = scorer.greedy_steps(agent.q_values()) if scorer else None
    summary = stats.result(optimal_steps=optimal, final_greedy_steps=final_greedy,
                           world=name, algo=cfg.algo, seed=cfg.seed)
    summary["elapsed_s"] = elapsed
    if resume:
        summary["resumed_from"] = done
    if logger:
        logger.finish_with_policy(summary, agent, policy_file_name(cfg.algo, cfg.pg), plot=cfg.plot)
    return summary, agent, records
