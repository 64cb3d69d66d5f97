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

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..agents.tabular import TabularAgent
from ..arena.config import is_arena_world
from .config import TrainConfig
from ..base.errors import ConfigError
from ..base.algorithms import ALGORITHMS, OFF_POLICY_ALGORITHMS, PG_ALGORITHMS
from ..worlds.mdp import return_bound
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
                              area_m=grid.resolution * max(grid.shape),
                              max_steps=world.max_steps, random_start=world.random_start,
                              cliff_penalty=world.cliff_penalty, seed=seed, name=world.name)


def agent_rng(seed: int) -> np.random.Generator:
    """The agent's generator: independent of the world's, derived from the same seed."""
    return np.random.default_rng([int(seed), 1])


def build_agent(cfg: TrainConfig, n_states: int, n_actions: int, world=None):
    """The agent of ``cfg`` for a world with these sizes."""
    if cfg.algo not in ALGORITHMS:
        raise ConfigError(f"unknown algorithm {cfg.algo!r} (choose from {', '.join(ALGORITHMS)})")
    require_torch(cfg)
    if cfg.algo == "dqn":
        return make_dqn_agent(cfg, n_states, n_actions, world)      # imports torch only when asked for
    if cfg.algo in PG_ALGORITHMS:
        return make_pg_agent(cfg, n_states, n_actions, world)       # imports torch only when asked for
    agent = TabularAgent(n_states, n_actions, algorithm=cfg.algo, alpha=cfg.step_size,
                         gamma=cfg.discount, n_planning=cfg.planning_steps,
                         epsilon=cfg.epsilon_schedule_obj(), q_init=tabular_q_init(cfg, world),
                         planning=cfg.planning, rng=agent_rng(cfg.seed))
    if cfg.policy:
        agent.load(cfg.policy)
    return agent


def tabular_q_init(cfg: TrainConfig, world=None) -> float:
    """``cfg.q_init``, or where unset the algorithm's own: Dyna-Q (with planning) and SARSA start optimistic, at
    the largest return ``world`` allows (:func:`~gridnav_ros.core.worlds.mdp.return_bound`: every pair not yet
    tried looks at least as good as any route known, so none that could be shorter stays untried; 0 in a
    world without a model); Q-learning at 0 (docs/tabular.md).
    """
    if cfg.q_init is not None:
        return cfg.q_init
    optimistic = cfg.algo == "sarsa" or (cfg.algo == "dyna_q" and cfg.planning_steps > 0)
    if not optimistic or not hasattr(world, "mdp"):
        return 0.0
    bound = return_bound(world.mdp(), cfg.discount)
    if not math.isfinite(bound):
        raise ConfigError(f"gamma={cfg.discount:g}: no finite optimistic q_init in a world whose steps can pay "
                          "(set q_init or a gamma below 1)")
    return bound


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


def make_pg_agent(cfg: TrainConfig, n_states: int | None, n_actions: int | None, world=None, num_envs: int = 1):
    """The policy-based agent ``cfg`` describes for ``num_envs`` worlds like ``world``.

    A world of integer states (grids, FrozenLake) feeds the encoding ``pg["encoding"]`` of its
    states; a Box-observation world (``obs_dim``) its vectors.  Continuous actions
    (``world.continuous``: a Box action space) get a Gaussian policy within the world's bounds.
    ``network: tabular`` gives :class:`~gridnav_ros.core.agents.pg.tabular.TabularActorCritic` (integer
    states, one world).  ``cfg.policy`` names a file to start from.
    """
    from ..agents.pg import TabularActorCritic

    c = cfg.pg_config
    name = getattr(world, "name", "this world")
    vector = world is not None and hasattr(world, "obs_dim")
    if c.network == "tabular":
        if vector:
            raise ConfigError(f"network=tabular needs integer states; {name!r} has vector observations")
        if num_envs != 1:
            raise ConfigError(f"network=tabular learns over a world's states one environment at a time: not on "
                              f"{name!r} with {num_envs} environments (pg envs=1)")
        agent = TabularActorCritic(n_states, n_actions, lr=c.lr, critic_lr=c.critic_lr, gamma=c.gamma,
                                   rng=agent_rng(cfg.seed))
    else:
        from ..agents.pg.agent import ActionSpec

        if vector:
            n_in, table = int(world.obs_dim), None
        else:
            from ..agents.dqn.encodings import encoding_table

            table = encoding_table(world, c.encoding, n_states=n_states)
            n_in = table.shape[1]
        if getattr(world, "continuous", False):
            low, high = np.asarray(world.action_low), np.asarray(world.action_high)
            if c.squash and not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
                raise ConfigError(f"pg option squash=true needs finite action bounds; {name!r} has {low} .. {high}")
            actions = ActionSpec(low=tuple(world.action_low), high=tuple(world.action_high))
        else:
            actions = ActionSpec(n=int(n_actions))
        agent = policy_agent(n_in, actions, c, table=table, seed=cfg.seed, num_envs=num_envs)
    if cfg.policy:
        agent.load(cfg.policy)
    return agent


def policy_agent(n_in: int, actions, c, *, table=None, seed: int = 0, num_envs: int = 1):
    """The neural policy agent of options ``c``: :class:`~gridnav_ros.core.agents.pg.agent.PolicyAgent`, or
    for td3 and sac :class:`~gridnav_ros.core.agents.pg.offpolicy.OffPolicyAgent` (vector inputs only).
    """
    if c.algo in OFF_POLICY_ALGORITHMS:
        from ..agents.pg.offpolicy import OffPolicyAgent

        return OffPolicyAgent(n_in, actions, c, seed=seed, num_envs=num_envs)
    from ..agents.pg.agent import PolicyAgent

    return PolicyAgent(n_in, actions, c, table=table, seed=seed, num_envs=num_envs)


def preload(cfg: TrainConfig) -> None:
    """Import what :func:`build_agent` will need for ``cfg`` (torch for DQN and the neural policy
    agents) now, so that a node does not stall for seconds when it first builds its agent.
    """
    require_torch(cfg)
    if cfg.algo == "dqn":
        from ..agents.dqn import agent, observations  # noqa: F401 - the package itself loads without torch
    elif uses_torch(cfg.algo, cfg.pg):
        from ..agents.pg import agent  # noqa: F401


def require_torch(cfg: TrainConfig) -> None:
    """Refuse (ConfigError, naming the algorithm) an agent that is a PyTorch network where torch is not
    installed (the tabular agents and ``pg: {network: tabular}`` run without it).
    """
    if uses_torch(cfg.algo, cfg.pg) and not torch_installed():
        raise ConfigError(f"algorithm {cfg.algo!r} trains a PyTorch network and torch is not installed: "
                          "pip install torch==2.13.0 (the CPU build: requirements.txt), or choose "
                          "q_learning, sarsa, dyna_q, or actor_critic with pg: {network: tabular}")


def torch_installed() -> bool:
    """Whether PyTorch can be imported here (found, not imported: that takes seconds)."""
    import importlib.util

    return importlib.util.find_spec("torch") is not None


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
    """The run checkpoint an agent of ``algo`` writes: ``checkpoint.pt`` (torch agents: DQN and the
    neural policy-gradient ones), else ``checkpoint.npz`` (tabular agents and the tabular actor-critic).
    """
    return "checkpoint.pt" if uses_torch(algo, pg) else "checkpoint.npz"


def check_policy_file(path: str) -> None:
    """Read a policy file as :func:`build_agent` will (a ``.pt`` DQN or policy-gradient checkpoint,
    else a ``.npz`` Q-table or actor-critic table), without a world: a missing, corrupt or foreign
    file is a ConfigError naming it.
    """
    if str(path).endswith(".pt"):
        if not torch_installed():
            raise ConfigError(f"policy file {str(path)!r} is a PyTorch checkpoint and torch is not installed: "
                              "pip install torch==2.13.0 (the CPU build: requirements.txt)")
        from ..agents.dqn import agent as dqn
        from ..agents.pg import agent as pg

        dqn.read_torch_checkpoint(path, {dqn.CHECKPOINT_FORMAT: (dqn.CHECKPOINT_VERSION, dqn.CHECKPOINT_FIELDS),
                                         pg.CHECKPOINT_FORMAT: (pg.CHECKPOINT_VERSION, pg.CHECKPOINT_FIELDS)},
                                  "DQN or policy")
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


# ------------------------------------------------------------------ a run: its pool and its agent

#: The algorithms that keep a table over integer states (and need Discrete observations and actions).
_TABLE_ALGOS = ("q_learning", "sarsa", "dyna_q")


@dataclass
class RunParts:
    """What one run trains: its pool, its agent (None: uniform random actions from ``rng``) and what
    the session needs to know of them.
    """

    kind: str                   # "grid" (a built-in world or a map), "env" (Gymnasium), "arena"
    name: str                   # the world's name in the summary and the run folder's name
    pool: Any
    agent: Any
    rng: np.random.Generator    # the random actions' generator (agent None)
    scored: bool                # the pool's one world has an exact model the greedy policy is scored against
    arena: Any = None           # the ArenaConfig of an arena run
    evaluate_greedy: Callable[[Any, int, int], dict[str, Any]] | None = None


def run_kind(cfg: TrainConfig) -> str:
    """``arena``, ``env`` (``cfg.env``: a Gymnasium id) or ``grid``."""
    return "arena" if is_arena_world(cfg.world) else "env" if cfg.env else "grid"


def _refuse(cfg: TrainConfig, pool, name: str) -> None:
    """A one-line ConfigError where ``cfg.algo`` cannot learn in ``pool`` (before anything is built on it)."""
    from ..base.algorithms import PG_ALGORITHMS

    policy_agents = ", ".join(PG_ALGORITHMS)
    if cfg.algo in _TABLE_ALGOS and pool.n_states is None:
        raise ConfigError(f"algorithm {cfg.algo!r} learns a table over integer states: {name!r} has vector "
                          f"observations (use dqn or a policy agent: {policy_agents})")
    if cfg.algo not in PG_ALGORITHMS and pool.continuous:
        raise ConfigError(f"algorithm {cfg.algo!r} chooses among discrete actions: {name!r} has continuous "
                          f"actions (use a policy agent: {policy_agents})")


def build_run(cfg: TrainConfig) -> RunParts:
    """The pool and the agent of a run of ``cfg``: the world's kind decides the pool, the algorithm
    and the pool's spaces the agent; a combination that cannot learn is a one-line ConfigError.

    * grid: one world (:func:`build_world`) and :func:`build_agent`'s agent;
    * env: ``cfg.env``'s Gymnasium environments -- the policy agents step ``pg["envs"]`` of them, the
      others one; a Box observation gives the observation DQN (:func:`vector_dqn_agent`) and
      ``random`` uniform actions;
    * arena: ``cfg.num_envs`` arenas (in ``cfg.workers`` processes) and the arena's DQN or policy agent.
    """
    from ..base.algorithms import PG_ALGORITHMS
    from ..worlds.pool import WorldPool

    kind = run_kind(cfg)
    require_torch(cfg)
    rng = agent_rng(cfg.seed)
    if kind == "arena":
        from .arena import ARENA_ALGOS

        if cfg.algo not in ARENA_ALGOS:
            raise ConfigError(f"algorithm {cfg.algo!r} does not run in the arena (choose from "
                              f"{', '.join(ARENA_ALGOS)}; the heuristic baseline is in `gridnav experiment run "
                              "s004_avoidance`)")
        config = cfg.arena_config
        if cfg.algo in PG_ALGORITHMS and cfg.workers:
            raise ConfigError(f"workers={cfg.workers}: {cfg.algo} steps its arenas in this process (the worker "
                              "processes are the DQN's actors)")
        from ..arena.pool import ArenaPool

        agent = None if cfg.algo == "random" else arena_agent(cfg, config)
        pool = ArenaPool(config, cfg.num_envs, cfg.seed, continuous=bool(getattr(agent, "continuous", False)),
                         workers=cfg.workers)
        return RunParts(kind, cfg.world, pool, agent, rng, False, arena=config)
    if kind == "grid":
        world = build_world(cfg)
        pool = WorldPool([world])
        return RunParts(kind, cfg.world, pool, build_agent(cfg, world.n_states, world.n_actions, world), rng,
                        hasattr(world, "mdp"))
    from ..worlds.gym_env import gym_pool

    envs = cfg.pg_config.envs if cfg.algo in PG_ALGORITHMS else 1
    pool = gym_pool(cfg.env, envs, seed=cfg.seed, max_steps=cfg.max_steps)
    _refuse(cfg, pool, cfg.env)
    world = pool.worlds[0]

    def evaluate_greedy(agent, episodes: int, seed: int) -> dict[str, Any]:
        """The greedy policy's returns: one episode in each of ``episodes`` environments seeded ``seed + k``."""
        from .loop import evaluate

        ev = evaluate(gym_pool(cfg.env, episodes, seed=seed, max_steps=cfg.max_steps), agent.greedy_obs, episodes)
        return {"episodes": int(episodes), "mean_return": float(ev["returns"].mean()),
                "min_return": float(ev["returns"].min()), "max_return": float(ev["returns"].max()),
                "mean_steps": float(ev["steps"].mean())}

    if cfg.algo in PG_ALGORITHMS:
        agent = make_pg_agent(cfg, pool.n_states, pool.n_actions, world, num_envs=pool.num_envs)
    elif pool.n_states is not None:
        agent = build_agent(cfg, world.n_states, world.n_actions, world)
    elif cfg.algo == "dqn":
        agent = vector_dqn_agent(cfg.dqn_config, world, seed=cfg.seed)
        if cfg.policy:
            agent.load(cfg.policy)
    else:
        agent = None            # random: uniform actions
    scored = hasattr(world, "mdp") and agent is not None and _has_table(agent)
    return RunParts(kind, cfg.env, pool, agent, rng, scored, evaluate_greedy=evaluate_greedy)


def vector_dqn_agent(config, world, seed: int = 0):
    """The DQN over a world's observation vectors (a Box Gymnasium environment: CartPole), one world:
    :class:`~gridnav_ros.core.agents.dqn.observations.ObservationDQNAgent`, as in the arena.
    """
    from ..agents.dqn.observations import ObservationDQNAgent

    return ObservationDQNAgent((int(world.obs_dim),), np.float32, int(world.n_actions), config, seed=seed,
                               max_steps=world.max_steps or 1000)


def _has_table(agent) -> bool:
    """Whether ``agent`` gives a value (or logit) table over the world's states to score."""
    try:
        return agent.q_values() is not None
    except ConfigError:
        return False


def arena_agent(cfg: TrainConfig, config):
    """The arena's agent of ``cfg``: the DQN (``cfg.dqn_config``: preset ``arena`` for scan and state,
    ``seed004`` for pixels, unless ``cfg.dqn`` names one) or a policy agent over the scan or state vector
    (``cfg.pg_config``: preset ``arena``; ``pg: {action: gaussian}``: the continuous velocity command
    ``(vx, vy)`` in units of the agent's speed, a diagonal Gaussian, instead of the 9 actions).
    """
    from ..arena.config import N_ACTIONS
    from ..base.algorithms import PG_ALGORITHMS

    require_torch(cfg)
    if cfg.algo in PG_ALGORITHMS:
        if config.obs == "pixels":
            raise ConfigError(f"{cfg.algo} takes the arena's vector observations (obs scan or state); pixels "
                              "need a convolutional network: use algo dqn")
        from ..agents.pg.agent import ActionSpec

        c = cfg.pg_config
        if c.network == "tabular":
            raise ConfigError("network=tabular needs integer states; the arena's observations are vectors")
        actions = ActionSpec(low=(-1.0, -1.0), high=(1.0, 1.0)) if c.action == "gaussian" \
            else ActionSpec(n=N_ACTIONS)
        agent = policy_agent(int(np.prod(config.obs_shape)), actions, c, seed=cfg.seed, num_envs=cfg.num_envs)
    else:
        from ..agents.dqn.observations import ObservationDQNAgent

        agent = ObservationDQNAgent(config.obs_shape, config.obs_dtype, N_ACTIONS, cfg.dqn_config,
                                    seed=cfg.seed, actors=cfg.num_envs, max_steps=config.max_steps)
    if cfg.policy:
        agent.load(cfg.policy)
    return agent
