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

Importing the package imports no torch: :mod:`.agent` (and so torch) loads when a
neural agent is built or one of its names is first used.

From a :class:`~gridnav_ros.core.training.config.TrainConfig`,
:func:`gridnav_ros.core.training.factory.make_pg_agent` builds the agent.
"""

from __future__ import annotations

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


__all__ = ["ActionSpec", "OPTION_NAMES", "PG_ALGORITHMS", "PGConfig", "PRESETS", "PolicyAgent",
           "TabularActorCritic", "gae", "make_pg_config",
           "read_pg_checkpoint", "returns_to_go"]
