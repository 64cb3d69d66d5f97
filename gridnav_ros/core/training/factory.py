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

"""Build the world and the agent a :class:`~gridnav_ros.core.training.config.TrainConfig` describes.

The one place where an algorithm name becomes an agent, shared by
``gridnav train``, the studies and the ROS ``agent_node``.  Every agent
follows the protocol of :mod:`gridnav_ros.core.agents.tabular` and offers
``q_values()`` (the ``(n_states, n_actions)`` table its greedy policy
follows), so it can be scored against the exact optimum.
"""

from __future__ import annotations

import numpy as np

from ..agents.tabular import TabularAgent
from .config import TrainConfig
from ..base.errors import ConfigError
from ..base.algorithms import ALGORITHMS, PG_ALGORITHMS
from ..worlds.registry import make_world


def build_world(cfg: TrainConfig, seed: int | None = None):
    """The world of ``cfg``, seeded: a built-in name or a map file, driven by ``cfg.robot``.

    ``robot: holonomic`` gets the world as defined (the thesis's grid moves);
    ``robot: ssmr`` gets the skid-steer kinematic world: ``ssmr_maze25`` as
    is, any other map wrapped in a :class:`KinematicGridWorld` with that map's
    reward, step limit and cliffs (slip and wind do not apply to it);
    ``robot: None`` gets the world's own robot (ssmr for ``ssmr_maze25``).
    ``gridnav train``, ``sim_node``, ``agent_node`` and ``trainer_node`` all
    build their world here, which is why a lock-step ROS run reproduces a
    headless one.
    """
    from ..worlds.registry import BUILTIN_WORLDS

    seed = cfg.seed if seed is None else seed
    spec = BUILTIN_WORLDS.get(cfg.world)
    kinematic_spec = bool(spec and spec.kinematic)
    kwargs = {"random_start": True} if cfg.random_start else {}
    if kinematic_spec and cfg.heading_bins != 8:
        kwargs["heading_bins"] = cfg.heading_bins
    if cfg.robot == "holonomic" and kinematic_spec:
        raise ConfigError(f"world {cfg.world!r} is a skid-steer world: set robot to ssmr")
    world = make_world(cfg.world, reward=cfg.reward, max_steps=cfg.max_steps, seed=seed,
                       start=tuple(cfg.start) if cfg.start else None,
                       goal=tuple(cfg.goal) if cfg.goal else None, cell_size=cfg.cell_size,
                       robot_radius=cfg.robot_radius, unknown_blocked=cfg.unknown_blocked, **kwargs)
    if cfg.robot == "ssmr" and not kinematic_spec:
        world = kinematic_from(world, cfg.heading_bins, seed=seed)
    return world


def kinematic_from(world, heading_bins: int, seed: int | None = None):
    """A skid-steer version of a grid world: same map, reward, step limit and cliffs."""
    from ..worlds.kinematic import KinematicGridWorld

    grid = world.grid
    return KinematicGridWorld(grid, world.reward_fn, heading_bins=heading_bins,
                              arena_m=grid.resolution * max(grid.shape),
                              max_steps=world.max_steps, random_start=world.random_start,
                              cliff_penalty=world.cliff_penalty, seed=seed, name=world.name)


def agent_rng(seed: int) -> np.random.Generator:
    """The agent's generator: independent of the world's, derived from the same seed."""
    return np.random.default_rng([int(seed), 1])


def build_agent(cfg: TrainConfig, n_states: int, n_actions: int, world=None):
    """The agent of ``cfg`` for a world with these sizes."""
    if cfg.algo not in ALGORITHMS:
        raise ConfigError(f"unknown algorithm {cfg.algo!r} (choose from {', '.join(ALGORITHMS)})")
    if cfg.algo == "dqn":
        return make_dqn_agent(cfg, n_states, n_actions, world)      # imports torch only when asked for
    if cfg.algo in PG_ALGORITHMS:
        return make_pg_agent(cfg, n_states, n_actions, world)       # imports torch only when asked for
    agent = TabularAgent(n_states, n_actions, algorithm=cfg.algo, alpha=cfg.alpha,
                         gamma=cfg.discount, n_planning=cfg.planning_steps,
                         epsilon=cfg.epsilon_schedule_obj(), q_init=cfg.q_init,
                         planning=cfg.planning, rng=agent_rng(cfg.seed))
    if cfg.policy:
        agent.load(cfg.policy)
    return agent


def make_dqn_agent(cfg: TrainConfig, n_states: int, n_actions: int, world=None):
    """The DQN agent ``cfg`` describes (called by ``factory.build_agent`` for ``algo == "dqn"``).

    Options: ``cfg.dqn_config`` (where each comes from: :mod:`.config`).  Seeded with ``cfg.seed``.  If the
    resolved options name ``max_steps`` (the ``thesis`` preset: 2000) and
    ``cfg.max_steps`` is None, ``world.max_steps`` is set to it -- the run's
    own ``max_steps`` always wins.  ``cfg.policy`` names a checkpoint to
    resume from (its options replace the resolved ones).  The agent's
    ``gamma`` attribute is the discount it uses (for scoring).
    """
    from ..agents.dqn import DQNAgent

    config = cfg.dqn_config
    if world is not None and cfg.max_steps is None and config.max_steps is not None:
        world.max_steps = int(config.max_steps)
    agent = DQNAgent(n_states, n_actions, config, world=world, seed=cfg.seed)
    if cfg.policy:
        agent.load(cfg.policy)
    return agent


def make_pg_agent(cfg: TrainConfig, n_states: int, n_actions: int, world=None):
    """The policy-based agent ``cfg`` describes for a world of these sizes (one environment).

    A world with a state table (grids, FrozenLake) feeds the encoding ``pg["encoding"]``
    of its integer states; a Box-observation world (``obs_dim``) its vectors.
    ``network: tabular`` gives :class:`TabularActorCritic`.  ``cfg.policy`` names a
    file to start from.
    """
    from ..agents.pg import TabularActorCritic

    c = cfg.pg_config
    if c.network == "tabular":
        if world is not None and hasattr(world, "obs_dim"):
            raise ConfigError(f"network=tabular needs integer states; {getattr(world, 'name', 'this world')} "
                              "has vector observations")
        agent = TabularActorCritic(n_states, n_actions, lr=c.lr, critic_lr=c.critic_lr, gamma=c.gamma,
                                   rng=agent_rng(cfg.seed))
    else:
        if world is not None and hasattr(world, "obs_dim"):
            n_in, table = int(world.obs_dim), None
        else:
            from ..agents.dqn.encodings import encoding_table

            table = encoding_table(world, c.encoding, n_states=n_states)
            n_in = table.shape[1]
        from ..agents.pg.agent import ActionSpec, PolicyAgent

        agent = PolicyAgent(n_in, ActionSpec(n=int(n_actions)), c, table=table, seed=cfg.seed)
    if cfg.policy:
        agent.load(cfg.policy)
    return agent


def preload(cfg: TrainConfig) -> None:
    """Import what :func:`build_agent` will need for ``cfg`` (torch for DQN and the neural policy
    agents) now, so that a node does not stall for seconds when it first builds its agent.
    """
    if cfg.algo == "dqn":
        from ..agents.dqn import agent, observations  # noqa: F401 - the package itself loads without torch
    elif uses_torch(cfg.algo, cfg.pg):
        from ..agents.pg import agent  # noqa: F401


def uses_torch(algo: str, pg: dict | None = None) -> bool:
    """Whether an agent of ``algo`` (with policy-gradient options ``pg``) is a torch network: DQN and
    the neural policy-gradient agents, not the tabular ones (``pg: {network: tabular}`` included).
    """
    return algo == "dqn" or algo in PG_ALGORITHMS and (pg or {}).get("network", "mlp") != "tabular"


def policy_file_name(algo: str, pg: dict | None = None) -> str:
    """The policy file a run of ``algo`` writes: ``policy.pt`` (torch agents: DQN and the neural
    policy-gradient ones), ``actor_critic.npz`` (the tabular actor-critic, ``pg: {network: tabular}``),
    else ``q_table.npz``.
    """
    if uses_torch(algo, pg):
        return "policy.pt"
    return "actor_critic.npz" if algo in PG_ALGORITHMS else "q_table.npz"


def checkpoint_file_name(algo: str, pg: dict | None = None) -> str:
    """The run checkpoint an agent of ``algo`` writes: ``checkpoint.pt`` (the neural policy-gradient
    agents), else ``checkpoint.npz`` (tabular agents and the tabular actor-critic; DQN writes none).
    """
    return "checkpoint.pt" if uses_torch(algo, pg) and algo != "dqn" else "checkpoint.npz"


def check_policy_file(path: str) -> None:
    """Read a policy file as :func:`build_agent` will (a ``.pt`` DQN or policy-gradient checkpoint,
    else a ``.npz`` Q-table or actor-critic table), without a world: a missing, corrupt or foreign
    file is a ConfigError naming it.
    """
    if str(path).endswith(".pt"):
        from ..agents.dqn import agent as dqn
        from ..agents.pg import agent as pg

        dqn.read_torch_checkpoint(path, {dqn.CHECKPOINT_FORMAT: dqn.CHECKPOINT_VERSION,
                                         pg.CHECKPOINT_FORMAT: pg.CHECKPOINT_VERSION}, "DQN or policy")
        return
    from ..agents.tabular import load_q_table

    try:
        load_q_table(path)
    except ConfigError:
        if not _is_actor_critic_table(path):
            raise


def _is_actor_critic_table(path: str) -> bool:
    try:
        with np.load(path, allow_pickle=False) as data:
            return "H" in data and "V" in data
    except Exception:  # noqa: BLE001 - any failure means "not one"
        return False
