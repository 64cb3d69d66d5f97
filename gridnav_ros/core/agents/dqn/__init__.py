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
* :mod:`.observations` -- :class:`ObservationDQNAgent` (observation vectors or frames, the arena's);

K parallel actors with one batched forward pass per step are the training loop's
(:class:`~gridnav_ros.core.training.learners.StepLearner` over a pool of K worlds).

From a :class:`~gridnav_ros.core.training.config.TrainConfig` (``algo: dqn``),
:func:`gridnav_ros.core.training.factory.make_dqn_agent` builds the agent from the options the
config resolved (:attr:`~gridnav_ros.core.training.config.TrainConfig.dqn_config`; where each
option comes from is explained there).

The options and presets load without torch (the command line lists them, a config file is
checked with them); the torch parts load when first named here.
"""

from __future__ import annotations

import importlib

from .encodings import ENCODINGS, encoding_table
from .presets import DQNConfig, OPTION_NAMES, PRESETS, make_config

#: The torch parts, by the module that defines them: imported when first used.
_TORCH = {"DQNAgent": "agent", "configure_torch": "agent", "read_checkpoint": "agent", "QNetwork": "network",
          "Batch": "replay", "ReplayBuffer": "replay", "SumTree": "sumtree"}


def __getattr__(name: str):
    if name in _TORCH:
        return getattr(importlib.import_module(f".{_TORCH[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["Batch", "DQNAgent", "DQNConfig", "ENCODINGS", "OPTION_NAMES", "PRESETS", "QNetwork",
           "ReplayBuffer", "SumTree", "configure_torch", "encoding_table", "make_config", "read_checkpoint"]
