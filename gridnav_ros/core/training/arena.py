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

"""Training and evaluation in seed 004's arena: K arenas, one batched forward pass per step.

:func:`train_arena` is the loop, in named stages::

    ε      = agent.step_epsilon()                  (linear in transitions)
    a      = agent.act_batch(rows, ε)              (one forward pass for the K arenas)
    obs'   = arenas.step(a)                        (one numpy call per frame for all K)
    store  : rows' = agent.store.add(obs')         (a collided arena's s' is not stored)
    learn  : agent.observe(row, a, r, row', ...)   (per arena: its own n-step window)
    reset  : ended arenas restart; their new observation is stored

An episode's record is written when it ends (in the order the arenas end, which
the seed fixes); ``steps`` is the survival time in steps (the headline figure,
1200 at the frame cap), ``success`` that it reached the cap, ``end``
``collision`` or ``truncated``.

:func:`evaluate` runs a policy -- the agent's greedy one, ``random`` or the
hand-written ``heuristic`` -- for a number of episodes and gives their survival
steps.  Policies see a :class:`~gridnav_ros.core.arena.vec.VecArena` and its
observations: the learned and random ones use only the observation, the
heuristic reads the obstacles' true positions and velocities (it is a
baseline, not a sensor-based policy).
"""

from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np

from ..arena.vec import ACTION_DIRECTIONS, ARENA_WORLDS, N_ACTIONS, ArenaConfig, VecArena, arena_seeds
from ..base.errors import ConfigError
from ..records.metrics import EpisodeEnd, EpisodeRecord
from ..base.algorithms import PG_ALGORITHMS

POLICIES = ("greedy", "random", "heuristic")


class ArenaLearner:
    """The agent's side of the training loop, for K arenas: what :func:`train_arena` and the
    ROS ``agent_node`` (world ``arena``) both call, so a lock-step ROS run repeats a headless one.

    ::

        learner.start(obs)                       # the K first observations
        a = learner.act()                        # ε from the agent's schedule, one forward pass
        learner.feedback(obs', r, term, trunc)   # store and learn
        learner.restart(mask, obs)               # ended arenas' new first observations
    """

    def __init__(self, agent, num_envs: int) -> None:
        self.agent = agent
        self.num_envs = int(num_envs)
        self.rows = np.zeros(self.num_envs, dtype=np.int64)
        self.actions = np.zeros(self.num_envs, dtype=np.int64)
        self.epsilon = float(agent.epsilon)

    def start(self, obs: np.ndarray) -> None:
        self.rows = self.agent.store.add(obs)

    def act(self) -> np.ndarray:
        self.epsilon = self.agent.epsilon = self.agent.step_epsilon()
        self.actions = self.agent.act_batch(self.rows, self.epsilon)
        return self.actions

    def feedback(self, obs: np.ndarray, rewards, terminated, truncated) -> None:
        """The step's outcome for every arena; a collided arena's observation is not stored."""
        terminated, truncated = np.asarray(terminated, dtype=bool), np.asarray(truncated, dtype=bool)
        next_rows = self.rows.copy()
        live = ~terminated
        if live.any():
            next_rows[live] = self.agent.store.add(np.asarray(obs)[live])
        for k in range(self.num_envs):
            self.agent.observe(int(self.rows[k]), int(self.actions[k]), float(rewards[k]), int(next_rows[k]),
                               bool(terminated[k]), bool(truncated[k]), actor=k)
        self.rows = next_rows

    def restart(self, mask, obs: np.ndarray) -> None:
        """New episodes began where ``mask`` is true; ``obs`` holds every arena's observation."""
        mask = np.asarray(mask, dtype=bool)
        if mask.any():
            self.rows[mask] = self.agent.store.add(np.asarray(obs)[mask])

    def finish(self) -> None:
        """Store the steps still pending in the n-step windows as truncated."""
        for k in range(self.num_envs):
            self.agent.buffer.flush(k)


def train_arena(config: ArenaConfig, agent, episodes: int, *, num_envs: int = 16, seed: int = 0,
                callback: Callable[[EpisodeRecord], None] | None = None,
                keep: bool = True, start_episode: int = 0,
                stop: Callable[[], bool] | None = None, workers: int = 0) -> list[EpisodeRecord]:
    """Train ``agent`` (an :class:`~gridnav_ros.core.agents.dqn.observations.ObservationDQNAgent`)
    until ``episodes`` episodes have ended, or ``stop()`` says so after an episode;
    returns their records (none unless ``keep``).

    Arena ``k`` is seeded ``[seed, k]`` (``seed`` may be a tuple: :func:`arena_seeds`);
    episodes still running when the count is reached are dropped (their pending
    n-step steps are stored as truncated).
    ``workers`` > 0 steps the arenas in that many processes (seed 004's parallel
    actors, :mod:`~gridnav_ros.core.arena.workers`): the same curve, in other processes.
    """
    if int(episodes) < 1:
        raise ConfigError(f"episodes={episodes!r} must be at least 1")
    if workers:
        from ..arena.workers import WorkerArenas

        with WorkerArenas(config, num_envs, int(workers), seed=seed) as arenas:
            return _train(config, arenas, agent, episodes, callback, keep, start_episode, stop)
    arenas = VecArena(config, num_envs)
    arenas.seed(arena_seeds(seed, arenas.num_envs))
    return _train(config, arenas, agent, episodes, callback, keep, start_episode, stop)


def _train(config, arenas, agent, episodes, callback, keep, start_episode, stop) -> list[EpisodeRecord]:
    K = arenas.num_envs
    learner = ArenaLearner(agent, K)
    learner.start(arenas.reset())
    episode = EpisodeTally(K)
    records: list[EpisodeRecord] = []
    done = 0
    while done < episodes:
        actions = learner.act()
        obs, rewards, terminated, truncated = arenas.step(actions)
        learner.feedback(obs, rewards, terminated, truncated)
        ended = episode.add(rewards, terminated, truncated)
        if ended.any():
            for k in np.flatnonzero(ended):
                if done >= episodes:
                    break
                done += 1
                rec = episode.record(k, start_episode + done, learner.epsilon, bool(terminated[k]),
                                     frames=int(arenas.t[k]))
                if callback:
                    callback(rec)
                if keep:
                    records.append(rec)
                if stop is not None and stop():
                    episodes = done
            arenas.reset_arenas(ended)
            learner.restart(ended, arenas.observe())
            episode.restart(ended)
    learner.finish()
    agent.next_episode = max(agent.next_episode, start_episode + done)
    return records


class EpisodeTally:
    """Steps, return and wall time of the K arenas' current episodes, and their records."""

    def __init__(self, num_envs: int) -> None:
        self.steps = np.zeros(num_envs, dtype=np.int64)
        self.returns = np.zeros(num_envs)
        self.began = np.full(num_envs, time.perf_counter())

    def add(self, rewards, terminated, truncated) -> np.ndarray:
        """Count one step of every arena; returns which ended."""
        self.steps += 1
        self.returns += rewards
        return np.asarray(terminated, dtype=bool) | np.asarray(truncated, dtype=bool)

    def record(self, k: int, episode: int, epsilon: float, collided: bool, **extra: Any) -> EpisodeRecord:
        """Arena ``k``'s episode that just ended: ``steps`` survived, ``success`` = reached the cap."""
        return EpisodeRecord(episode, int(self.steps[k]), float(self.returns[k]), not collided, int(collided),
                             float(epsilon), float(time.perf_counter() - self.began[k]),
                             end=EpisodeEnd.COLLISION if collided else EpisodeEnd.TRUNCATED,
                             extra={"arena": int(k), **extra})

    def restart(self, mask) -> None:
        self.steps[mask] = 0
        self.returns[mask] = 0.0
        self.began[mask] = time.perf_counter()


def heuristic_actions(arenas: VecArena, horizon: tuple[int, ...] = (3, 6, 9, 12, 18, 24)) -> np.ndarray:
    """A hand-written avoider: the action whose straight-line motion keeps the agent farthest
    from every obstacle (each moving on at its velocity) over the next ``horizon`` frames,
    a near frame counting more than a far one; ties and near-ties broken towards the
    arena's corners (where the spray is sparsest).  A move is followed as the arena does:
    it stops where the next frame's move would leave the area.
    """
    c = arenas.config
    K = arenas.num_envs
    moves = ACTION_DIRECTIONS * (c.agent_speed * c.dt)           # (9, 2) per frame
    lo, hi = c.radius, c.size - c.radius
    p = arenas.agent[:, None, :]                                 # (K, 1, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(moves > 0, (hi - p) / moves, np.where(moves < 0, (lo - p) / moves, np.inf))
    frames_left = np.floor(np.nan_to_num(room.min(axis=2), posinf=1e9))        # (K, 9)
    score = np.full((K, N_ACTIONS), np.inf)
    for h in horizon:
        n = np.minimum(h, frames_left)[..., None]
        a = p + moves[None] * n                                  # (K, 9, 2)
        ox = arenas.px + arenas.vx * (c.dt * h)                  # (K, S)
        oy = arenas.py + arenas.vy * (c.dt * h)
        d2 = (ox[:, None, :] - a[..., 0:1]) ** 2 + (oy[:, None, :] - a[..., 1:2]) ** 2
        d = np.sqrt(np.where(arenas.alive[:, None, :], d2, np.inf).min(axis=2)) - 2 * c.radius
        score = np.minimum(score, d * (horizon[0] / h) ** 0.5)
    cx, cy = c.centre
    end = p + moves[None] * np.minimum(horizon[-1], frames_left)[..., None]
    outward = np.hypot(end[..., 0] - cx, end[..., 1] - cy) / c.size
    safe = np.minimum(score, 2.0 * c.radius)                    # beyond that, clearance is enough
    return np.argmax(safe + 4.0 * outward, axis=1)


def evaluate(config: ArenaConfig, policy: str = "greedy", episodes: int = 100, *, agent=None,
             seed: int = 10_000, num_envs: int = 16, epsilon: float = 0.0,
             on_step: Callable[[VecArena], None] | None = None) -> np.ndarray:
    """Survival steps of ``episodes`` episodes of ``policy`` (see :data:`POLICIES`).

    ``greedy`` needs the ``agent`` (ε-greedy with ``epsilon``, from its own generator
    seeded by ``seed``); ``random`` draws uniform actions from a generator seeded by
    ``seed``.  The arenas are seeded ``[seed, k]``; ``on_step`` sees the arenas after
    every step (trajectory snapshots).
    """
    if policy not in POLICIES:
        raise ConfigError(f"unknown arena policy {policy!r} (choose from {', '.join(POLICIES)})")
    if policy == "greedy" and agent is None:
        raise ConfigError("the greedy policy needs a trained agent")
    K = max(1, min(int(num_envs), int(episodes)))
    arenas = VecArena(config, K, seed=seed)
    obs = arenas.reset()
    rng = np.random.default_rng([int(seed), 99])
    steps = np.zeros(K, dtype=np.int64)
    out: list[int] = []
    started = K                       # episodes begun (one per arena so far)
    active = np.ones(K, dtype=bool)
    while len(out) < episodes:
        if policy == "random":
            actions = rng.integers(N_ACTIONS, size=K)
        elif policy == "heuristic":
            actions = heuristic_actions(arenas)
        else:
            actions = agent.greedy_obs(obs)
            if epsilon > 0:
                explore = rng.random(K) < epsilon
                actions = np.where(explore, rng.integers(N_ACTIONS, size=K), actions)
        if getattr(agent, "continuous", False) and policy == "greedy":
            obs, _, terminated, truncated = arenas.step_velocity(np.where(active[:, None], actions, 0.0))
        else:
            obs, _, terminated, truncated = arenas.step(np.where(active, actions, 0).astype(np.int64))
        steps += active
        if on_step:
            on_step(arenas)
        ended = (terminated | truncated) & active
        for k in np.flatnonzero(ended):
            out.append(int(steps[k]))
        if ended.any():
            more = ended.copy()
            for k in np.flatnonzero(ended):           # begin new episodes only while some are owed
                if started >= episodes:
                    more[k] = False
                    active[k] = False
                else:
                    started += 1
            arenas.reset_arenas(more)
            steps[ended] = 0
            obs = arenas.observe()
    return np.asarray(out[:episodes])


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
ARENA_ALGOS = ("dqn", "random") + PG_ALGORITHMS


class ArenaPool:
    """K arenas as the pool :func:`gridnav_ros.core.agents.pg.vector.train_vector` drives (the policy agents).

    Arena ``k`` is seeded ``[seed, k]`` (``seed`` may be a tuple); an ended arena starts its next
    episode in the same step; a success is surviving to the step limit, a termination a collision.
    ``continuous``: the actions are velocity commands (:meth:`VecArena.step_velocity`), else the 9
    discrete ones.
    """

    failure_end = EpisodeEnd.COLLISION
    success_end = EpisodeEnd.TRUNCATED     # surviving to the cap, as the DQN's records say

    def __init__(self, config: ArenaConfig, num_envs: int, seed=0, continuous: bool = False) -> None:
        self.arenas = VecArena(config, num_envs)
        self.arenas.seed(arena_seeds(seed, self.arenas.num_envs))
        self.num_envs = self.arenas.num_envs
        self._step = self.arenas.step_velocity if continuous else self.arenas.step

    def reset(self) -> np.ndarray:
        return self.arenas.reset().reshape(self.num_envs, -1)

    def step(self, actions):
        obs, rewards, terminated, truncated = self._step(actions)
        final = obs.reshape(self.num_envs, -1).copy()
        ended = terminated | truncated
        if ended.any():
            self.arenas.reset_arenas(ended)
            obs = self.arenas.observe()
        return obs.reshape(self.num_envs, -1), rewards, terminated, truncated, final, truncated & ~terminated


def is_arena(world: str | None) -> bool:
    return world in ARENA_WORLDS


def arena_agent(cfg, config: ArenaConfig):
    """The DQN of a TrainConfig for this arena (:attr:`~gridnav_ros.core.training.config.TrainConfig.dqn_config`:
    preset ``arena`` for scan and state, ``seed004`` for pixels, unless ``cfg.dqn`` names one), or its policy agent.
    """
    if cfg.algo in PG_ALGORITHMS:
        return _pg_arena_agent(cfg, config)
    from ..agents.dqn.observations import ObservationDQNAgent

    agent = ObservationDQNAgent(config.obs_shape, config.obs_dtype, N_ACTIONS, cfg.dqn_config,
                                seed=cfg.seed, actors=cfg.num_envs, max_steps=config.max_steps)
    if cfg.policy:
        agent.load(cfg.policy)
    return agent


def _pg_arena_agent(cfg, config: ArenaConfig):
    """A policy agent over the arena's ``scan`` or ``state`` vector, stepping ``cfg.num_envs`` arenas.

    Preset ``arena`` unless ``cfg.pg`` names one.  ``pg: {action: gaussian}`` gives it the
    continuous velocity command ``(vx, vy)`` in units of the agent's speed (a diagonal Gaussian;
    :meth:`~gridnav_ros.core.arena.vec.VecArena.step_velocity`) instead of the 9 actions.
    """
    from ..agents.pg.agent import ActionSpec, PolicyAgent

    if config.obs == "pixels":
        raise ConfigError(f"{cfg.algo} takes the arena's vector observations (obs scan or state); pixels need "
                          "a convolutional network: use algo dqn")
    c = cfg.pg_config
    if c.network == "tabular":
        raise ConfigError("network=tabular needs integer states; the arena's observations are vectors")
    actions = ActionSpec(low=(-1.0, -1.0), high=(1.0, 1.0)) if c.action == "gaussian" else ActionSpec(n=N_ACTIONS)
    agent = PolicyAgent(int(np.prod(config.obs_shape)), actions, c, seed=cfg.seed, num_envs=cfg.num_envs)
    if cfg.policy:
        agent.load(cfg.policy)
    return agent


def train_pg_arena(config: ArenaConfig, agent, num_envs: int, seed, **kwargs) -> int:
    """A policy agent's training in ``num_envs`` arenas seeded ``seed``:
    :func:`~gridnav_ros.core.agents.pg.vector.train_vector` over an :class:`ArenaPool` (``kwargs``: its
    episodes, steps, stop, callback, ...); returns the episodes finished.
    """
    from ..agents.pg.vector import train_vector

    return train_vector(ArenaPool(config, num_envs, seed, agent.continuous), agent, **kwargs)


def _random_records(config: ArenaConfig, episodes: int, num_envs: int, seed: int, callback) -> None:
    arenas = VecArena(config, num_envs, seed=seed)
    arenas.reset()
    rng = np.random.default_rng([int(seed), 1])
    episode = EpisodeTally(arenas.num_envs)
    done = 0
    while done < episodes:
        _, rewards, terminated, truncated = arenas.step(rng.integers(N_ACTIONS, size=arenas.num_envs))
        ended = episode.add(rewards, terminated, truncated)
        for k in np.flatnonzero(ended):
            if done < episodes:
                done += 1
                callback(episode.record(k, done, 1.0, bool(terminated[k]), frames=int(arenas.t[k])))
        arenas.reset_arenas(ended)
        episode.restart(ended)


def run_arena(cfg, on_episode=None, write: bool = True, overwrite: bool = False, resume: bool = False,
              checkpoint_every: int = 100) -> tuple[dict[str, Any], Any]:
    """``gridnav train`` in an arena world: train (``dqn``) or run (``random``), write the run
    folder as for the grids, evaluate the result; returns ``(summary, agent)``.

    A DQN run writes ``checkpoint.pt`` (weights, optimizer, counters; atomic) every
    ``checkpoint_every`` episodes (0: never).  ``resume`` continues the run in
    ``cfg.run_dir`` from it: the records after it are dropped, the rest read back
    into the summary, and training goes on with an empty replay buffer (the replay
    is not saved) on arenas seeded ``[seed, episodes done, k]`` -- so a resumed
    run is a continuation, not a replay of the uninterrupted one.

    Summary figures beyond the grids' (:class:`~gridnav_ros.core.records.metrics.RunSummary`):
    ``mean_steps`` and ``final_mean_steps`` (survival steps, all episodes and the last
    ``window``), ``max_steps``, and ``eval`` -- the greedy policy's survival over
    ``eval_episodes`` episodes on arenas seeded apart from training (ε = 0; on the
    deterministic ``arena`` every greedy episode is the same).
    """
    from pathlib import Path

    from ..records.metrics import RunSummary
    from ..records.runlog import RunLogger, default_run_dir
    from ..records.tensorboard import has_loss, training_loss

    if cfg.algo not in ARENA_ALGOS:
        raise ConfigError(f"algorithm {cfg.algo!r} does not run in the arena (choose from {', '.join(ARENA_ALGOS)}; "
                          "the heuristic baseline is in `gridnav experiment run s004_avoidance`)")
    config = cfg.arena_config
    if cfg.algo in PG_ALGORITHMS and cfg.workers:
        raise ConfigError(f"workers={cfg.workers}: {cfg.algo} steps its arenas in this process (the worker "
                          "processes are the DQN's actors)")
    agent = arena_agent(cfg, config) if cfg.algo != "random" else None
    losses = agent is not None and has_loss(agent)
    stats = RunSummary(cfg.window)
    survival = SurvivalTally(cfg.window)
    logger = run_dir = None
    done = 0
    if resume:
        if not (write and cfg.run_dir) or agent is None:
            raise ConfigError("resume needs the run folder of a learning agent to continue (run_dir)")
        run_dir = Path(cfg.run_dir)
        done, kept = _resume_arena(run_dir, agent)
        stats = RunSummary.of_records(kept, cfg.window)
        for r in kept:
            survival.add(int(r["steps"]))
        logger = RunLogger(run_dir, config=cfg.to_dict(), keep=kept)
        if done >= cfg.episodes:
            raise ConfigError(f"the run in {str(run_dir)!r} has done {done} of {cfg.episodes} episodes already: "
                              "nothing to resume (give more --episodes)")
    elif write:
        run_dir = Path(cfg.run_dir) if cfg.run_dir else default_run_dir(cfg.out or "runs", cfg.world, cfg.algo,
                                                                        cfg.seed)
        logger = RunLogger(run_dir, config=cfg.to_dict(), overwrite=overwrite)

    def callback(rec: EpisodeRecord) -> None:
        d = rec.to_dict()
        d.update(stats.add(rec))
        d["mean_steps_window"] = survival.add(rec.steps)
        if losses:
            d["loss"] = training_loss(agent)        # the last update's (None before the first)
        if logger:
            logger.write(d)
            if agent is not None and checkpoint_every and rec.episode % checkpoint_every == 0:
                agent.next_episode = rec.episode
                agent.save(run_dir / ARENA_CHECKPOINT)
        if on_episode:
            on_episode(d)

    t0 = time.perf_counter()
    if cfg.algo in PG_ALGORITHMS:
        train_pg_arena(config, agent, cfg.num_envs, (cfg.seed, done) if done else cfg.seed,
                       episodes=cfg.episodes - done, callback=callback, start_episode=done)
    elif agent is not None:
        train_arena(config, agent, cfg.episodes - done, num_envs=cfg.num_envs,
                    seed=(cfg.seed, done) if done else cfg.seed, callback=callback, keep=False,
                    workers=cfg.workers, start_episode=done)
    else:
        _random_records(config, cfg.episodes, cfg.num_envs, cfg.seed, callback)
    elapsed = time.perf_counter() - t0
    summary = stats.result(optimal_steps=None, final_greedy_steps=None, world=cfg.world, algo=cfg.algo,
                           seed=cfg.seed, obs=config.obs)
    summary["elapsed_s"] = elapsed
    summary.update(survival.figures(config.max_steps))
    summary["arena"] = config.to_dict()
    if resume:
        summary["resumed_from"] = done
    if agent is not None:
        summary.update(agent.stats())
        if cfg.eval_episodes:
            ev = evaluate(config, "greedy", cfg.eval_episodes, agent=agent, seed=10_000 + cfg.seed,
                          num_envs=cfg.num_envs)
            summary["eval"] = survival_table({"greedy": ev})[0]
    if logger and agent is not None:
        logger.finish_with_policy(summary, agent, "policy.pt", plot=cfg.plot)
    elif logger:
        summary["run_dir"] = str(run_dir)
        logger.finish(summary, plot=cfg.plot)
    return summary, agent


ARENA_CHECKPOINT = "checkpoint.pt"


def _resume_arena(run_dir, agent) -> tuple[int, list[dict[str, Any]]]:
    """Load ``run_dir``'s checkpoint into ``agent``; returns (episodes done, their records)."""
    from ..records.runlog import read_records

    path = run_dir / ARENA_CHECKPOINT
    if not path.is_file():
        raise ConfigError(f"--resume {str(run_dir)!r}: no {ARENA_CHECKPOINT} there (checkpoints are written every "
                          "--checkpoint-every episodes)")
    agent.load(path)
    done = int(agent.next_episode)
    jsonl = run_dir / "episodes.jsonl"
    kept = [r for r in (read_records(jsonl) if jsonl.is_file() else []) if r.get("episode", 0) <= done]
    if [r.get("episode") for r in kept] != list(range(1, done + 1)):
        raise ConfigError(f"{str(jsonl)!r} does not hold the {done} episodes of the checkpoint")
    return done, kept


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
    if ev:
        rows.append((f"greedy evaluation ({ev['episodes']} episodes)",
                     f"mean {ev['mean_steps']:.1f}, min {ev['min_steps']}, max {ev['max_steps']}"))
    elapsed = s.get("elapsed_s", s.get("wall_time_s"))      # headless: the run's time; ROS: the episodes'
    rows.append(("training time [s]", "-" if elapsed is None else f"{elapsed:.1f}"))
    if s.get("run_dir"):
        rows.append(("run folder", s["run_dir"]))
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


__all__ = ["ARENA_ALGOS", "POLICIES", "ArenaLearner", "EpisodeTally", "SurvivalTally", "arena_agent",
           "evaluate",
           "format_arena_summary", "heuristic_actions", "is_arena", "run_arena", "survival_table", "train_arena"]
