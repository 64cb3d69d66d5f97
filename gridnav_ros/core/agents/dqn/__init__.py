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

"""Deep Q-learning in torch: DQN with target network, Double, Dueling, prioritized replay,
n-step returns, soft updates, state encodings, parallel actors and checkpoints.

Pieces (each usable alone):

* :mod:`.encodings` -- ``onehot``/``coords``/``distance``/``patch`` state tables;
* :mod:`.network` -- :class:`QNetwork` (MLP, optional dueling head);
* :mod:`.sumtree`, :mod:`.replay` -- :class:`SumTree`, :class:`ReplayBuffer`, :class:`Batch`;
* :mod:`.agent` -- :class:`DQNAgent` (the algorithm and checkpoints);
* :mod:`.presets` -- :class:`DQNConfig` (every option documented there), the presets
  ``default`` (tuned), ``thesis`` and ``thesis_literal``;
* :mod:`.parallel` -- :func:`train_parallel` (K actors, one batched forward pass per step).

From a :class:`~gridnav_ros.core.training.config.TrainConfig` (``algo: dqn``) use
:func:`make_dqn_agent`; where each option comes from is explained there.
"""

from __future__ import annotations

from typing import Any

from ...training.config import TrainConfig
from .agent import DQNAgent, configure_torch, read_checkpoint
from .encodings import ENCODINGS, encoding_table
from .network import QNetwork
from .parallel import collect_throughput, train_parallel
from .presets import DQNConfig, OPTION_NAMES, PRESETS, make_config
from .replay import Batch, ReplayBuffer
from .sumtree import SumTree

#: TrainConfig fields that also mean something to DQN, and the DQN option each sets.
SHARED_FIELDS = {"gamma": "gamma", "epsilon": "epsilon", "epsilon_min": "epsilon_min",
                 "epsilon_decay": "epsilon_decay", "epsilon_schedule": "epsilon_schedule",
                 "epsilon_decay_episodes": "epsilon_decay_episodes"}


def dqn_options(cfg: TrainConfig) -> dict[str, Any]:
    """The DQN options of ``cfg``, lowest to highest precedence:

    1. the preset ``cfg.dqn["preset"]`` (``default`` if absent) -- it defines every option;
    2. the TrainConfig fields ``gamma``, ``epsilon``, ``epsilon_min``, ``epsilon_decay``,
       ``epsilon_schedule``, ``epsilon_decay_episodes`` -- but only those whose value differs
       from TrainConfig's own (tabular) default, i.e. that a user set (``--gamma 0.99``);
       setting one to exactly the tabular default is indistinguishable from not setting it,
       so use ``cfg.dqn`` for that;
    3. the other keys of ``cfg.dqn`` (any option of :class:`DQNConfig`).

    ``cfg.alpha`` (the tabular step size) is never used: the learning rate is ``dqn["lr"]``.
    """
    base = TrainConfig()
    options: dict[str, Any] = {}
    for field_name, option in SHARED_FIELDS.items():
        value = getattr(cfg, field_name)
        if value != getattr(base, field_name):
            options[option] = value
    options.update(cfg.dqn or {})
    return options


def make_dqn_agent(cfg: TrainConfig, n_states: int, n_actions: int, world=None) -> DQNAgent:
    """The DQN agent ``cfg`` describes (called by ``factory.build_agent`` for ``algo == "dqn"``).

    Options: see :func:`dqn_options`.  Seeded with ``cfg.seed``.  If the
    resolved options name ``max_steps`` (the ``thesis`` preset: 2000) and
    ``cfg.max_steps`` is None, ``world.max_steps`` is set to it -- the run's
    own ``max_steps`` always wins.  ``cfg.policy`` names a checkpoint to
    resume from (its options replace the resolved ones).  The agent's
    ``gamma`` attribute is the discount it uses (for scoring).
    """
    config = make_config(dqn_options(cfg))
    if world is not None and cfg.max_steps is None and config.max_steps is not None:
        world.max_steps = int(config.max_steps)
    agent = DQNAgent(n_states, n_actions, config, world=world, seed=cfg.seed)
    if cfg.policy:
        agent.load(cfg.policy)
    return agent


__all__ = ["Batch", "DQNAgent", "DQNConfig", "ENCODINGS", "OPTION_NAMES", "PRESETS", "QNetwork",
           "ReplayBuffer", "SHARED_FIELDS", "SumTree", "collect_throughput", "configure_torch",
           "dqn_options", "encoding_table", "make_config", "make_dqn_agent", "read_checkpoint",
           "train_parallel"]
