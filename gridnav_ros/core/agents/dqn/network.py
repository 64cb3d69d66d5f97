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

"""The Q-network: encoded state → hidden layers → one Q-value per action.

:class:`QNetwork` takes a LongTensor of integer world states and looks their features up in the
encoding table it holds (:mod:`.encodings`); a plain or dueling head (``Q = V + A − mean A``); a
sparse first layer where the table rows have few non-zeros; Keras's or torch's initialisation
(the ``init`` option) from the ``torch.Generator`` given.  The layers and the speed-up: docs/dqn.md.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from ...base.errors import ConfigError
from .encodings import sparse_rows

ACTIVATIONS = {"tanh": torch.tanh, "relu": torch.relu, "elu": F.elu}


def _init(weight: torch.Tensor, bias: torch.Tensor | None, fan_in: int, generator: torch.Generator,
          init: str = "glorot") -> None:
    """``init`` (:data:`~gridnav_ros.core.agents.dqn.presets.INITS`): glorot (Keras's: Glorot-uniform, zero biases)
    or torch (``nn.Linear``'s: weights and biases U(±1/√fan_in)).
    """
    bound = (6.0 / sum(weight.shape)) ** 0.5 if init == "glorot" else fan_in ** -0.5
    with torch.no_grad():
        weight.uniform_(-bound, bound, generator=generator)
        if bias is not None:
            bias.zero_() if init == "glorot" else bias.uniform_(-bound, bound, generator=generator)


def _linear(n_in: int, n_out: int, generator: torch.Generator, bias: bool = True,
            init: str = "glorot") -> nn.Linear:
    layer = nn.utils.skip_init(nn.Linear, n_in, n_out, bias=bias)
    _init(layer.weight, layer.bias, n_in, generator, init)
    return layer


class StateInput(nn.Module):
    """The first affine layer, applied to the encoded states ``table[s]``.

    ``weight`` is stored ``(n_features, n_out)`` so that the sparse path can
    gather rows.  The table itself is not part of the ``state_dict`` (it is
    rebuilt from the world and the encoding name).
    """

    def __init__(self, table: np.ndarray, n_out: int, generator: torch.Generator,
                 bias: bool = True, init: str = "glorot") -> None:
        super().__init__()
        table = np.ascontiguousarray(table, dtype=np.float32)
        self.n_states, self.n_features = table.shape
        self.register_buffer("table", torch.from_numpy(table.copy()), persistent=False)
        self.weight = nn.Parameter(torch.empty(self.n_features, n_out))
        self.bias = nn.Parameter(torch.zeros(n_out)) if bias else None
        _init(self.weight, self.bias, self.n_features, generator, init)
        sparse = sparse_rows(table)
        self.sparse = sparse is not None
        self.unit = self.single = False
        if sparse is not None:
            idx, val = sparse
            self.unit = bool(np.all(val == 1.0))
            self.single = self.unit and idx.shape[1] == 1
            self.register_buffer("hot_index", torch.from_numpy(idx), persistent=False)
            self.register_buffer("hot_first", torch.from_numpy(idx[:, 0].copy()), persistent=False)
            self.register_buffer("hot_value", torch.from_numpy(val), persistent=False)

    def forward(self, states: torch.Tensor) -> torch.Tensor:
        if not self.sparse:
            return self.dense(self.table[states])
        if self.single:
            out = F.embedding(self.hot_first[states], self.weight)
        else:
            rows = F.embedding(self.hot_index[states], self.weight)            # (B, k, n_out)
            if not self.unit:
                rows = rows * self.hot_value[states].unsqueeze(-1)
            out = rows.sum(dim=1)
        return out if self.bias is None else out + self.bias

    def dense(self, features: torch.Tensor) -> torch.Tensor:
        if self.bias is None:
            return features @ self.weight
        return torch.addmm(self.bias, features, self.weight)


class DuelingHead(nn.Module):
    """``Q = V + A − mean(A)`` over the last hidden layer."""

    def __init__(self, n_in: int, n_actions: int, generator: torch.Generator, bias: bool = True,
                 init: str = "glorot") -> None:
        super().__init__()
        self.value = _linear(n_in, 1, generator, bias, init)
        self.advantage = _linear(n_in, n_actions, generator, bias, init)

    def streams(self, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(V, A)``: shapes ``(B, 1)`` and ``(B, n_actions)``."""
        return self.value(h), self.advantage(h)

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        v, a = self.streams(h)
        return v + a - a.mean(dim=1, keepdim=True)


class QNetwork(nn.Module):
    """An MLP Q-function over the states of one encoding table (see the module docstring)."""

    def __init__(self, table: np.ndarray, n_actions: int, hidden: Sequence[int] = (64,),
                 activation: str = "relu", dueling: bool = False,
                 generator: torch.Generator | None = None, bias: bool = True, init: str = "glorot") -> None:
        super().__init__()
        if activation not in ACTIVATIONS:
            raise ConfigError(f"unknown activation {activation!r} (choose from {', '.join(ACTIVATIONS)})")
        hidden = [int(h) for h in hidden]
        if not hidden or min(hidden) < 1:
            raise ConfigError(f"hidden={hidden!r} must list at least one layer size, each at least 1")
        if int(n_actions) < 1:
            raise ConfigError(f"n_actions={n_actions!r} must be at least 1")
        gen = generator if generator is not None else torch.Generator().manual_seed(0)
        self.activation = activation
        self._act = ACTIVATIONS[activation]
        self.n_actions = int(n_actions)
        self.input = StateInput(table, hidden[0], gen, bias, init)
        self.body = nn.ModuleList(_linear(a, b, gen, bias, init) for a, b in zip(hidden[:-1], hidden[1:]))
        self.head = DuelingHead(hidden[-1], self.n_actions, gen, bias, init) if dueling else _linear(
            hidden[-1], self.n_actions, gen, bias, init)
        self.dueling = bool(dueling)

    @property
    def n_states(self) -> int:
        return self.input.n_states

    def forward(self, states: torch.Tensor) -> torch.Tensor:
        """Q-values ``(B, n_actions)`` of the integer states ``states`` (LongTensor ``(B,)``)."""
        return self._head(self._body(self.input(states)))

    def forward_features(self, features: torch.Tensor) -> torch.Tensor:
        """Q-values of feature vectors ``(B, n_features)`` given directly."""
        return self._head(self._body(self.input.dense(features)))

    def hidden_features(self, states: torch.Tensor) -> torch.Tensor:
        """The last hidden layer's activations (what the head sees)."""
        return self._body(self.input(states))

    # layers are applied functionally: nn.Module.__call__ costs more than these tiny matmuls
    def _body(self, x: torch.Tensor) -> torch.Tensor:
        h = self._act(x)
        for layer in self.body:
            h = self._act(F.linear(h, layer.weight, layer.bias))
        return h

    def _head(self, h: torch.Tensor) -> torch.Tensor:
        if not self.dueling:
            return F.linear(h, self.head.weight, self.head.bias)
        v = F.linear(h, self.head.value.weight, self.head.value.bias)
        a = F.linear(h, self.head.advantage.weight, self.head.advantage.bias)
        return v + a - a.mean(dim=1, keepdim=True)
