"""Build the world and the agent a :class:`~gridnav_ros.core.config.TrainConfig` describes.

The one place where an algorithm name becomes an agent, shared by
``gridnav train``, the studies and the ROS ``agent_node``.  Every agent
follows the protocol of :mod:`gridnav_ros.core.agents` and offers
``q_values()`` (the ``(n_states, n_actions)`` table its greedy policy
follows), so it can be scored against the exact optimum.
"""

from __future__ import annotations

import numpy as np

from .agents import ALGORITHMS as TABULAR_ALGORITHMS
from .agents import TabularAgent
from .config import TrainConfig
from .errors import ConfigError
from .worlds import make_world

ALGORITHMS = TABULAR_ALGORITHMS + ("dqn",)


def build_world(cfg: TrainConfig, seed: int | None = None):
    """The world of ``cfg`` (a built-in name or a map file), seeded."""
    kwargs = {}
    if cfg.random_start:
        kwargs["random_start"] = True
    return make_world(cfg.world, reward=cfg.reward, max_steps=cfg.max_steps,
                      seed=cfg.seed if seed is None else seed,
                      start=tuple(cfg.start) if cfg.start else None,
                      goal=tuple(cfg.goal) if cfg.goal else None, **kwargs)


def agent_rng(seed: int) -> np.random.Generator:
    """The agent's generator: independent of the world's, derived from the same seed."""
    return np.random.default_rng([int(seed), 1])


def build_agent(cfg: TrainConfig, n_states: int, n_actions: int, world=None):
    """The agent of ``cfg`` for a world with these sizes."""
    if cfg.algo not in ALGORITHMS:
        raise ConfigError(f"unknown algorithm {cfg.algo!r} (choose from {', '.join(ALGORITHMS)})")
    if cfg.algo == "dqn":
        from .dqn import make_dqn_agent   # imports torch only when asked for

        return make_dqn_agent(cfg, n_states, n_actions, world)
    agent = TabularAgent(n_states, n_actions, algorithm=cfg.algo, alpha=cfg.alpha,
                         gamma=cfg.gamma, n_planning=cfg.planning_steps,
                         epsilon=cfg.epsilon_schedule_obj(), q_init=cfg.q_init,
                         planning=cfg.planning, rng=agent_rng(cfg.seed))
    if cfg.policy:
        agent.load(cfg.policy)
    return agent
