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

"""``gridnav train --env ID --algo reinforce|actor_critic|a2c|ppo``: K Gymnasium environments, one run folder.

The policy agents learn from ``pg["envs"]`` environments stepped together
(:class:`~gridnav_ros.gym.pool.EnvPool`, :func:`~gridnav_ros.core.agents.pg.vector.train_vector`)
and the run folder is the grids' one: ``episodes.jsonl``/``.csv`` (one record per
finished episode), ``summary.json``, ``curves.png``, ``policy.pt`` and every
``checkpoint_every`` episodes ``checkpoint.pt``.  The run stops after
``cfg.episodes`` episodes or ``pg["total_steps"]`` environment steps, whichever comes
first.  ``eval_episodes`` greedy episodes (the policy's mode), one in each of as many
environments seeded apart from training, follow; the summary's ``eval`` gives their returns.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..core.training.config import TrainConfig
from ..core.base.errors import ConfigError
from ..core.records.metrics import RunSummary
from ..core.agents.pg import ActionSpec, PolicyAgent
from ..core.agents.pg.vector import train_vector
from .pool import EnvPool

CHECKPOINT = PolicyAgent.CHECKPOINT


def pool_agent(cfg: TrainConfig, pool: EnvPool) -> PolicyAgent:
    """The policy agent of ``cfg`` for ``pool``'s spaces (K = its size)."""
    c = cfg.pg_config
    if c.network == "tabular":
        raise ConfigError(f"network=tabular learns over a world's states one environment at a time: "
                          f"not on {pool.name!r} with K environments (use a built-in world)")
    space = pool.action_space
    if pool.continuous:
        low, high = np.asarray(space.low, dtype=np.float64).reshape(-1), np.asarray(space.high).reshape(-1)
        if c.squash and not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise ConfigError(f"pg option squash=true needs finite action bounds; {pool.name!r} has {space}")
        actions = ActionSpec(low=tuple(float(v) for v in low), high=tuple(float(v) for v in high))
    else:
        actions = ActionSpec(n=int(space.n))
    if pool.obs_dim is None:
        table = np.eye(pool.n_states, dtype=np.float32)
        return PolicyAgent(pool.n_states, actions, c, table=table, seed=cfg.seed, num_envs=pool.num_envs)
    return PolicyAgent(pool.obs_dim, actions, c, seed=cfg.seed, num_envs=pool.num_envs)


def evaluate_greedy(cfg: TrainConfig, agent: PolicyAgent, episodes: int, seed: int) -> dict[str, Any]:
    """The greedy policy's mean / min / max return and mean length over ``episodes`` episodes.

    Each of ``episodes`` environments (seeded ``seed + k``) plays exactly its first episode, so
    short episodes are not over-counted (taking the first N to finish in a few environments would).
    """
    pool = EnvPool(cfg.env, int(episodes), seed=seed, max_steps=cfg.max_steps)
    obs = pool.reset()
    running = np.ones(pool.num_envs, dtype=bool)
    returns = np.zeros(pool.num_envs)
    lengths = np.zeros(pool.num_envs, dtype=np.int64)
    while running.any():
        obs, rewards, term, trunc, _, _ = pool.step(agent.act_batch(obs, greedy=True))
        returns += np.where(running, rewards, 0.0)
        lengths += running
        running &= ~(term | trunc)
    pool.close()
    return {"episodes": int(episodes), "mean_return": float(returns.mean()), "min_return": float(returns.min()),
            "max_return": float(returns.max()), "mean_steps": float(lengths.mean())}


def run_pg_env(cfg: TrainConfig, on_episode: Callable[[dict[str, Any]], None] | None = None,
               write: bool = True, overwrite: bool = False, resume: bool = False,
               checkpoint_every: int = 100) -> tuple[dict[str, Any], PolicyAgent]:
    """Train a policy agent on ``cfg.env``; returns ``(summary, agent)`` (see the module docstring).

    ``resume`` continues the run in ``cfg.run_dir`` from ``checkpoint.pt`` (weights,
    optimizer, counters, the rollout in progress): the records after it are dropped and
    training goes on in environments seeded ``seed + 1000 · episodes done + k`` -- a
    continuation, since a Gymnasium environment's inner state is not saved.
    """
    from ..core.records.runlog import RunLogger, default_run_dir, read_records
    from ..core.records.tensorboard import has_loss, training_loss

    c = cfg.pg_config
    done = 0
    stats = RunSummary(cfg.window)
    logger = run_dir = None
    kept: list[dict[str, Any]] = []
    if resume:
        if not (write and cfg.run_dir):
            raise ConfigError("resume needs the run folder to continue (run_dir)")
        run_dir = Path(cfg.run_dir)
        if not (run_dir / CHECKPOINT).is_file():
            raise ConfigError(f"--resume {str(run_dir)!r}: no {CHECKPOINT} there (checkpoints are written "
                              "every --checkpoint-every episodes)")
    seed = cfg.seed
    pool = EnvPool(cfg.env, c.envs, seed=seed, max_steps=cfg.max_steps)
    agent = pool_agent(cfg, pool)
    if resume:
        agent.load(run_dir / CHECKPOINT)
        done = agent.next_episode
        jsonl = run_dir / "episodes.jsonl"
        kept = [r for r in (read_records(jsonl) if jsonl.is_file() else []) if r.get("episode", 0) <= done]
        if [r.get("episode") for r in kept] != list(range(1, done + 1)):
            raise ConfigError(f"{str(jsonl)!r} does not hold the {done} episodes of the checkpoint")
        if done >= cfg.episodes:
            raise ConfigError(f"the run in {str(run_dir)!r} has done {done} of {cfg.episodes} episodes already: "
                              "nothing to resume (give more --episodes)")
        stats = RunSummary.of_records(kept, cfg.window)
        logger = RunLogger(run_dir, config=cfg.to_dict(), keep=kept)
        pool.close()
        pool = EnvPool(cfg.env, c.envs, seed=seed + 1000 * done, max_steps=cfg.max_steps)
    elif write:
        run_dir = Path(cfg.run_dir) if cfg.run_dir else default_run_dir(cfg.out or "runs", cfg.env, cfg.algo,
                                                                        cfg.seed)
        logger = RunLogger(run_dir, config=cfg.to_dict(), overwrite=overwrite)

    losses = has_loss(agent)

    def callback(rec) -> None:
        d = rec.to_dict()
        d.update(stats.add(rec))
        if losses:
            d["loss"] = training_loss(agent)        # the last update's (None before the first)
        if logger:
            logger.write(d)
            if checkpoint_every and rec.episode % checkpoint_every == 0:
                agent.next_episode = rec.episode
                agent.save(run_dir / CHECKPOINT)
        if on_episode:
            on_episode(d)

    budget = None if c.total_steps is None else max(0, int(c.total_steps) - agent.steps)
    t0 = time.perf_counter()
    if budget != 0:
        train_vector(pool, agent, episodes=cfg.episodes - done, steps=budget, callback=callback, start_episode=done)
    elapsed = time.perf_counter() - t0
    pool.close()
    summary = stats.result(optimal_steps=None, final_greedy_steps=None, world=cfg.env, algo=cfg.algo, seed=cfg.seed)
    summary["elapsed_s"] = elapsed
    summary.update(agent.stats())
    summary["pg"] = agent.config.to_dict()
    if resume:
        summary["resumed_from"] = done
    if cfg.eval_episodes:
        summary["eval"] = evaluate_greedy(cfg, agent, int(cfg.eval_episodes), seed=10_000 + cfg.seed)
    if logger:
        logger.finish_with_policy(summary, agent, "policy.pt", plot=cfg.plot)
    return summary, agent
