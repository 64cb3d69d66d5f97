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

"""One run session, from a config to a run folder and a summary, for every world and agent.

:func:`run_training` is what ``gridnav train``, ``gridnav sweep`` and the benchmarks call.  It
builds the pool and the agent (:func:`~gridnav_ros.core.training.factory.build_run`: grids, the
skid-steer grid, Gymnasium environments, arenas), then owns the run folder:

* the resume check: the checkpoint loaded, the records after it dropped (and run again), the rest
  read back into the summary;
* the records: ``episodes.jsonl``/``.csv`` (with the moving-window figures and the agent's
  loss), TensorBoard scalars (``cfg.tensorboard``), the ``on_episode`` callback;
* the checkpoint cadence: every ``checkpoint_every`` episodes, but with ``checkpoint_min_s``
  at most once per that many seconds and ten times the last write's time (and at the run's last episode);
* the training itself (:func:`~gridnav_ros.core.training.loop.run`), the evaluation after it
  (the greedy policy in fresh environments, where no exact model scores it), the summary, the
  policy file and ``curves.png``.

Checkpoints.  A run in one world whose generator can be saved (the grid worlds, a Gymnasium environment's
``np_random``) resumes *exactly*: the checkpoint holds the learner's whole state (a DQN's replay buffer
too, unless ``save_replay`` is off) and the generator state the next episode's reset draws from, so the
resumed run repeats the uninterrupted one episode for episode.  With K > 1 environments (arenas, the
policy agents' Gymnasium environments) the others are mid-episode at a checkpoint and their inner state
is not saved: a resumed run is a *continuation*, the agent as it was (replay included) in environments
seeded anew from the seed and the episodes done (arena ``k``: ``[seed, done, k]``; Gymnasium environment
``k``: ``seed + 1000 · done + k``); steps the cut episodes left in n-step windows are stored as truncated.
"""

from __future__ import annotations

import functools
import time
from pathlib import Path
from typing import Any, Callable

from ..agents import checkpoint as ckpt
from ..base.errors import ConfigError
from ..records.metrics import EpisodeRecord, PolicyScorer, RunSummary
from ..records.runlog import RunLogger, default_run_dir, kept_records
from ..records.tensorboard import has_loss, training_loss
from .config import TrainConfig
from .factory import build_run, policy_file_name
from .learners import make_learner
from .loop import run

#: ``gridnav train``'s checkpoint cadence when none is asked for: every 10 episodes, but at most once per
#: 5 s (at 100 episodes/s of a compiled Dyna-Q run, checkpoints would cost more than learning).
CHECKPOINT_EVERY = 10
CHECKPOINT_MIN_S = 5.0
#: The greedy evaluation after training is seeded the run's seed + this (``gridnav play``'s episodes too).
EVAL_SEED = 10_000


class _Checkpoints:
    """Writes and reads a run's checkpoint: exact (a world's generator saved with it) or a continuation."""

    def __init__(self, run_dir: Path | None, agent, pool, replay: bool = True) -> None:
        self.agent, self.pool = agent, pool
        self.path = None if run_dir is None or agent is None else run_dir / ckpt.checkpoint_name(agent)
        # exact: a world's generator saved beside the learner (grid worlds, Gymnasium environments); else a
        # continuation
        self.exact = bool(pool.num_envs == 1 and getattr(pool, "generators_saved", False) and ckpt.resumable(agent))
        if hasattr(agent, "save_replay"):
            agent.save_replay = replay          # a DQN's checkpoints hold its replay buffer (save_replay)

    def save(self, done: int) -> None:
        """Write the checkpoint after ``done`` episodes (atomic: a failed write keeps the last one)."""
        try:
            ckpt.save_checkpoint(self.path, self.agent, self.pool.began[0] if self.exact else None, done)
        except OSError as exc:          # a full disk, a quota, an I/O error
            raise ConfigError(f"cannot write the checkpoint {str(self.path)!r}: {exc.strerror or exc} (one written "
                              "before is kept whole)") from None

    def load(self, seed: int) -> int:
        """Restore the agent (and the pool: exactly, or seeded anew); the episodes done."""
        if not self.path.is_file():
            raise ConfigError(f"--resume {str(self.path.parent)!r}: no {self.path.name} there (checkpoints are "
                              "written every --checkpoint-every episodes)")
        done, world_rng = ckpt.load_checkpoint(self.path, self.agent)
        if not self.exact:
            self.pool.reseed(self.pool.resume_seed(seed, done))
            return done
        if world_rng is None:
            raise ConfigError(f"checkpoint {str(self.path)!r} holds no world generator to resume exactly")
        world = self.pool.worlds[0]
        ckpt.set_generator_state(world.np_random, world_rng)
        if hasattr(world, "reseed"):
            world.reseed(None)                  # a Gymnasium environment: its next reset draws from that state
        return done


def run_training(cfg: TrainConfig, on_episode: Callable[[dict[str, Any]], None] | None = None,
                 write: bool = True, overwrite: bool = False, resume: bool = False,
                 checkpoint_every: int = CHECKPOINT_EVERY, keep_records: bool = True,
                 checkpoint_min_s: float = 0.0) -> tuple[dict[str, Any], Any, list[EpisodeRecord]]:
    """Train as ``cfg`` says; returns ``(summary, agent, records)`` (see the module docstring).

    With ``write`` the run folder (``cfg.run_dir``, or a new folder under ``cfg.out`` or ``runs/``)
    receives episodes.jsonl/.csv, summary.json, curves.png (``cfg.plot``), the policy (``q_table.npz``,
    ``actor_critic.npz`` or ``policy.pt``) and the checkpoints; an existing run there is refused
    unless ``overwrite``.  ``on_episode`` gets each record as a dict (with the moving-window
    figures).  ``resume`` continues the run in ``cfg.run_dir`` from its checkpoint (``--episodes``
    may have grown); the summary says ``resumed_from``.  With ``cfg.total_timesteps`` its ``stopped_by``
    says which bound ended the run.  ``keep_records=False`` returns no records (memory stays flat over any
    number of episodes).
    """
    parts = build_run(cfg)
    pool, agent = parts.pool, parts.agent
    learner = make_learner(agent, pool.num_envs, rng=parts.rng, n_actions=pool.n_actions)
    scorer = None
    if parts.scored:
        scorer = PolicyScorer(pool.worlds[0], getattr(agent, "gamma", cfg.discount))
    run_dir: Path | None = None
    logger = None
    stats = RunSummary(cfg.window)
    survival = None
    if pool.survival:
        from .arena import SurvivalTally        # (the arena's modules only where a run needs them)

        survival = SurvivalTally(cfg.window)
    done = 0
    if resume:
        if not (write and cfg.run_dir):
            raise ConfigError("resume needs the run folder to continue (run_dir)")
        if agent is None:
            raise ConfigError(f"{cfg.algo} in {parts.name!r} draws uniform actions and keeps no state: nothing to "
                              "resume (run it again with the episodes you want)")
        run_dir = Path(cfg.run_dir)
        checkpoints = _Checkpoints(run_dir, agent, pool, cfg.save_replay)
        done = checkpoints.load(cfg.seed)
        kept = functools.partial(kept_records, run_dir / "episodes.jsonl", done)    # streamed, for each use
        stats = RunSummary.of_records(kept(), cfg.window)
        if stats.episodes != done:
            raise ConfigError(f"{str(run_dir / 'episodes.jsonl')!r} holds {stats.episodes} of the {done} episodes "
                              "of the checkpoint")
        if done >= cfg.episodes:
            raise ConfigError(f"the run in {str(run_dir)!r} has done {done} of {cfg.episodes} episodes already: "
                              "nothing to resume (give more --episodes)")
        if cfg.total_timesteps is not None and stats.total_steps >= cfg.total_timesteps:
            raise ConfigError(f"the run in {str(run_dir)!r} has taken {stats.total_steps} of {cfg.total_timesteps} "
                              "steps already: nothing to resume (give more --total-timesteps)")
        if survival is not None:
            for r in kept():
                survival.add(int(r["steps"]))
        logger = RunLogger(run_dir, config=cfg.to_dict(), keep=kept(), curves=cfg.plot)
    elif write:
        run_dir = Path(cfg.run_dir) if cfg.run_dir else default_run_dir(cfg.out or "runs", parts.name, cfg.algo,
                                                                        cfg.seed)
        logger = RunLogger(run_dir, config=cfg.to_dict(), overwrite=overwrite, curves=cfg.plot)
        checkpoints = _Checkpoints(run_dir, agent, pool, cfg.save_replay)
    else:
        checkpoints = _Checkpoints(None, agent, pool)
    optimal = scorer.optimal_steps if scorer else None
    every = checkpoint_every if logger is not None and checkpoints.path is not None else 0
    last_checkpoint, gap = [time.perf_counter()], [checkpoint_min_s]
    losses = agent is not None and has_loss(agent)
    records: list[EpisodeRecord] = []

    def callback(rec: EpisodeRecord) -> None:
        if keep_records:
            records.append(rec)
        d = rec.to_dict()
        d.update(stats.add(rec))
        d.setdefault("optimal_steps", optimal)     # per episode: from where it began
        if survival is not None:
            d["mean_steps_window"] = survival.add(rec.steps)
        if losses:
            d["loss"] = training_loss(agent)        # the last update's (None before the first)
        if logger is not None:
            logger.write(d)
            if every and rec.episode % every == 0 and (
                    rec.episode == cfg.episodes or time.perf_counter() - last_checkpoint[0] >= gap[0]):
                began = time.perf_counter()
                checkpoints.save(rec.episode)
                last_checkpoint[0] = time.perf_counter()
                if checkpoint_min_s > 0:    # a paced cadence: writing (a big replay) takes at most a tenth
                    gap[0] = max(checkpoint_min_s, 10.0 * (last_checkpoint[0] - began))
        if on_episode is not None:
            on_episode(d if cfg.total_timesteps is None else {**d, "timesteps": stats.total_steps})

    steps = limit = None
    total = getattr(getattr(agent, "config", None), "total_steps", None)
    if total is not None and hasattr(agent, "observe_batch"):
        steps, limit = max(0, int(total) - int(agent.steps)), "pg total_steps"
    if cfg.total_timesteps is not None:         # the steps of the episodes kept count (a resumed run's)
        budget = cfg.total_timesteps - stats.total_steps
        if steps is None or budget <= steps:
            steps, limit = budget, "total_timesteps"
    t0 = time.perf_counter()
    try:
        if steps != 0:
            run(pool, learner, episodes=cfg.episodes - done, steps=steps, callback=callback, start_episode=done,
                scorer=scorer)
    except BaseException:
        if logger is not None:
            logger.close()          # an error or Ctrl-C: what was logged reaches the disk (TensorBoard's queue)
        raise
    finally:
        pool.close()
    elapsed = time.perf_counter() - t0
    final_greedy = scorer.greedy_steps(agent.q_values()) if scorer else None
    context: dict[str, Any] = {"world": parts.name, "algo": cfg.algo, "seed": cfg.seed}
    if parts.arena is not None:
        context["obs"] = parts.arena.obs
    summary = stats.result(optimal_steps=optimal, final_greedy_steps=final_greedy, **context)
    summary["elapsed_s"] = elapsed
    if survival is not None:
        summary.update(survival.figures(pool.max_steps))
        summary["arena"] = parts.arena.to_dict()
    if resume:
        summary["resumed_from"] = done
    if cfg.total_timesteps is not None:
        summary["stopped_by"] = "episodes" if stats.episodes >= cfg.episodes else limit
    if agent is not None and hasattr(agent, "stats"):
        summary.update(agent.stats())
    if agent is not None and hasattr(agent, "observe_batch"):
        summary["pg"] = dict(agent.config.to_dict(), envs=pool.num_envs)      # the environments it stepped
    if cfg.eval_episodes and agent is not None and hasattr(agent, "greedy_obs") and parts.kind != "grid":
        if parts.arena is not None:
            from .arena import evaluate_arena, survival_table

            ev = evaluate_arena(parts.arena, "greedy", cfg.eval_episodes, agent=agent, seed=EVAL_SEED + cfg.seed,
                                num_envs=cfg.num_envs)
            summary["eval"] = survival_table({"greedy": ev})[0]
        else:
            summary["eval"] = parts.evaluate_greedy(agent, int(cfg.eval_episodes), EVAL_SEED + cfg.seed)
    if logger is not None and agent is not None:
        logger.finish_with_policy(summary, agent, policy_file_name(cfg.algo, cfg.pg), plot=cfg.plot)
    elif logger is not None:
        summary["run_dir"] = str(run_dir)
        logger.finish(summary, plot=cfg.plot)
    return summary, agent, records


__all__ = ["CHECKPOINT_EVERY", "CHECKPOINT_MIN_S", "EVAL_SEED", "run_training"]
