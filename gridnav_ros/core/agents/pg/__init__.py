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

"""Policy-based agents in torch: REINFORCE with a baseline, actor-critic (neural and tabular), A2C, PPO.

Pieces (each usable alone), laid out as :mod:`gridnav_ros.core.agents.dqn` is:

* :mod:`.advantages` -- :func:`gae` and :func:`returns_to_go` (numpy; truncation bootstraps);
* :mod:`.distributions` -- softmax and Gaussian log-probabilities and entropies in closed form;
* :mod:`.network` -- :class:`ActorCriticNet` (MLP body shared or separate, policy and value heads);
* :mod:`.presets` -- :class:`PGConfig` (every option), the presets ``default``, ``grid``, ``arena``,
  ``cartpole``, ``pendulum``;
* :mod:`.agent` -- :class:`PolicyAgent` (the four algorithms, batched and one-environment faces, checkpoints);
* :mod:`.tabular` -- :class:`TabularActorCritic` (Sutton & Barto §13.5);
* :mod:`.vector` -- :func:`train_vector`: K synchronous Gymnasium environments.

Importing the package imports no torch: :mod:`.agent` (and so torch) loads when a
neural agent is built or one of its names is first used.

From a :class:`~gridnav_ros.core.training.config.TrainConfig` use :func:`make_pg_agent`.
"""

from __future__ import annotations

from typing import Any

from ...training.config import TrainConfig
from ...base.errors import ConfigError
from .advantages import gae, returns_to_go
from .presets import OPTION_NAMES, PG_ALGORITHMS, PGConfig, PRESETS, make_pg_config
from .tabular import TabularActorCritic

#: Names served from :mod:`.agent` on first use: importing this package does not import torch
#: (the tabular actor-critic needs only numpy).
_TORCH_NAMES = ("ActionSpec", "PolicyAgent", "read_pg_checkpoint")


def __getattr__(name: str):
    if name in _TORCH_NAMES:
        from . import agent

        return getattr(agent, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: TrainConfig fields that also set a pg option when a user set them (differ from TrainConfig's default).
SHARED_FIELDS = {"gamma": "gamma"}


def pg_options(cfg: TrainConfig) -> dict[str, Any]:
    """The pg options of ``cfg``, lowest to highest precedence: the preset ``cfg.pg["preset"]``
    over the algorithm's defaults; ``cfg.gamma`` where it differs from TrainConfig's own
    default (``--gamma 0.95``); the other keys of ``cfg.pg``.  ``cfg.alpha`` and the ε
    settings are not used (the step size is ``pg["lr"]``; the policy explores by sampling).
    """
    base = TrainConfig()
    options: dict[str, Any] = {}
    for field_name, option in SHARED_FIELDS.items():
        if getattr(cfg, field_name) != getattr(base, field_name):
            options[option] = getattr(cfg, field_name)
    options.update(cfg.pg or {})
    return options


def make_pg_agent(cfg: TrainConfig, n_states: int, n_actions: int, world=None):
    """The policy-based agent ``cfg`` describes for a world of these sizes (one environment).

    A world with a state table (grids, FrozenLake) feeds the encoding ``pg["encoding"]``
    of its integer states; a Box-observation world (``obs_dim``) its vectors.
    ``network: tabular`` gives :class:`TabularActorCritic`.  ``cfg.policy`` names a
    file to start from.
    """
    from ...training.factory import agent_rng

    c = make_pg_config(cfg.algo, pg_options(cfg))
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
            from ..dqn.encodings import encoding_table

            table = encoding_table(world, c.encoding, n_states=n_states)
            n_in = table.shape[1]
        from .agent import ActionSpec, PolicyAgent

        agent = PolicyAgent(n_in, ActionSpec(n=int(n_actions)), c, table=table, seed=cfg.seed)
    if cfg.policy:
        agent.load(cfg.policy)
    return agent


__all__ = ["ActionSpec", "OPTION_NAMES", "PG_ALGORITHMS", "PGConfig", "PRESETS", "PolicyAgent",
           "TabularActorCritic", "gae", "make_pg_agent", "make_pg_config", "pg_options",
           "read_pg_checkpoint", "returns_to_go"]
