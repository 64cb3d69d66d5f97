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

"""DQN on observations (laser scans, state vectors, pixel frames) instead of integer states.

:class:`ObservationDQNAgent` is the core's DQN whose state numbers are rows of an
:class:`ObservationStore` (each observation written once; pixel frames packed 2 bits a pixel), with
the ``mlp`` or seed 004's ``conv`` network on option ``device``.  How the store is sized and packed,
and the networks' layers, are in ``docs/dqn.md``.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from ...base.errors import ConfigError, check_memory
from .agent import DQNAgent, _adam
from .network import ACTIVATIONS, QNetwork, _linear
from .presets import DQNConfig, make_config

PIXEL_VALUES = (0, 128, 255)


def _pack_lut() -> tuple[np.ndarray, np.ndarray]:
    code = np.zeros(256, dtype=np.uint8)
    for i, v in enumerate(PIXEL_VALUES):
        code[v] = i
    unpack = np.zeros((256, 4), dtype=np.uint8)
    values = np.array(PIXEL_VALUES + (0,), dtype=np.uint8)
    for b in range(256):
        unpack[b] = values[[(b >> (2 * j)) & 3 for j in range(4)]]
    return code, unpack


_CODE, _UNPACK = _pack_lut()


def pack_frames(obs: np.ndarray) -> np.ndarray:
    """Pack uint8 frames of the values 0/128/255, 4 pixels a byte along the last axis."""
    obs = np.asarray(obs, dtype=np.uint8)
    if obs.shape[-1] % 4:
        raise ConfigError(f"packed frames need a width divisible by 4, got {obs.shape[-1]}")
    c = _CODE[obs].reshape(obs.shape[:-1] + (obs.shape[-1] // 4, 4))
    return (c[..., 0] | (c[..., 1] << 2) | (c[..., 2] << 4) | (c[..., 3] << 6)).astype(np.uint8)


def unpack_frames(packed: np.ndarray) -> np.ndarray:
    """The inverse of :func:`pack_frames`."""
    out = _UNPACK[packed]
    return out.reshape(packed.shape[:-1] + (packed.shape[-1] * 4,))


class ObservationStore:
    """A ring of ``rows`` observations of one shape; :meth:`add` returns the rows written.

    ``packed=True`` (uint8 frames of 0/128/255) stores 2 bits a pixel.  :meth:`fetch`
    gives a float32 batch for the network: vectors as stored, frames as ``x/128 − 1``.
    """

    def __init__(self, rows: int, shape: Sequence[int], dtype=np.float32, packed: bool = False) -> None:
        self.rows = int(rows)
        self.shape = tuple(int(s) for s in shape)
        self.packed = bool(packed)
        self.frames = np.dtype(dtype) == np.uint8
        if self.packed and not self.frames:
            raise ConfigError("only uint8 frames can be packed")
        stored = self.shape[:-1] + (self.shape[-1] // 4,) if self.packed else self.shape
        self.data = np.zeros((self.rows,) + stored, dtype=np.uint8 if self.frames else np.float32)
        self._next = 0
        self.written = 0

    @property
    def nbytes(self) -> int:
        return int(self.data.nbytes)

    def add(self, obs: np.ndarray) -> np.ndarray:
        """Write a batch ``(n,) + shape``; returns its rows (int64)."""
        obs = np.asarray(obs)
        if obs.shape[1:] != self.shape:
            raise ConfigError(f"observation shape {obs.shape[1:]} does not match the store's {self.shape}")
        n = len(obs)
        rows = (self._next + np.arange(n)) % self.rows
        self.data[rows] = pack_frames(obs) if self.packed else obs
        self._next = int((self._next + n) % self.rows)
        self.written += n
        return rows.astype(np.int64)

    def get(self, rows) -> np.ndarray:
        """The stored observations of ``rows`` as they were given (uint8 frames unpacked)."""
        data = self.data[np.asarray(rows, dtype=np.int64)]
        return unpack_frames(data) if self.packed else data

    def fetch(self, rows: torch.Tensor) -> torch.Tensor:
        """Network input for ``rows`` (LongTensor): float32, frames scaled ``x/128 − 1``."""
        data = self.get(rows.numpy())
        x = torch.from_numpy(np.ascontiguousarray(data))
        if self.frames:
            return x.float().div_(128.0).sub_(1.0)
        return x


def _he_normal(weight: torch.Tensor, generator: torch.Generator) -> None:
    fan_in = weight[0].numel()
    with torch.no_grad():
        weight.normal_(0.0, math.sqrt(2.0 / fan_in), generator=generator)


class ConvQNetwork(nn.Module):
    """Seed 004's network (see the module docstring) on ``(B, C, H, W)`` inputs in [−1, 1]."""

    def __init__(self, shape: Sequence[int], n_actions: int, generator: torch.Generator,
                 hidden: int = 512) -> None:
        super().__init__()
        c, h, w = (int(v) for v in shape)
        self.convs = nn.ModuleList([nn.Conv2d(c, 32, 8, 4), nn.Conv2d(32, 64, 4, 2), nn.Conv2d(64, 64, 3, 1)])
        for kernel, stride in ((8, 4), (4, 2), (3, 1)):
            h, w = (h - kernel) // stride + 1, (w - kernel) // stride + 1
            if h < 1 or w < 1:
                raise ConfigError(f"image size {list(shape)[1:]} is too small for the seed004 network "
                                  "(its convolutions need at least 36 x 36 pixels)")
        flat = 64 * h * w
        self.value_hidden = nn.Linear(flat, hidden)
        self.advantage_hidden = nn.Linear(flat, hidden)
        for layer in list(self.convs) + [self.value_hidden, self.advantage_hidden]:
            _he_normal(layer.weight, generator)
            with torch.no_grad():
                layer.bias.zero_()
        self.value = _linear(hidden, 1, generator)
        self.advantage = _linear(hidden, n_actions, generator)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        for conv in self.convs:
            x = F.relu(conv(x))
        x = x.flatten(1)
        v = self.value(F.relu(self.value_hidden(x)))
        a = self.advantage(F.relu(self.advantage_hidden(x)))
        return v + a - a.mean(dim=1, keepdim=True)


class StoreNetwork(nn.Module):
    """A Q-network called with store rows: fetches the observations, then runs ``core``.

    The store is not part of the ``state_dict`` (a plain attribute), so checkpoints hold
    weights only.
    """

    def __init__(self, core: nn.Module, store: ObservationStore, features: bool) -> None:
        super().__init__()
        self.core = core
        self.store = store
        self._features = features          # a QNetwork: call forward_features

    def forward(self, rows: torch.Tensor) -> torch.Tensor:
        return self.q_of(self.store.fetch(rows))

    def q_of(self, x: torch.Tensor) -> torch.Tensor:
        """Q-values of observations given directly (network input, already scaled), on the CPU.

        The network may live on a GPU: the batch goes there and the ``(B, n_actions)``
        values come back (autograd follows), so the rest of the agent stays on the CPU.
        """
        device = next(self.core.parameters()).device
        x = x.to(device, non_blocking=True)
        q = self.core.forward_features(x) if self._features else self.core(x)
        return q if device.type == "cpu" else q.cpu()


def pick_device(name: str) -> torch.device:
    """The device of option ``device``: ``auto`` is ``cuda`` when torch sees a GPU, else ``cpu``."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cuda" and not torch.cuda.is_available():
        raise ConfigError("DQN option device='cuda', but torch sees no CUDA device here (use auto or cpu)")
    return torch.device(name)


def store_rows(config: DQNConfig, actors: int, max_steps: int) -> int:
    """Rows enough that no transition in the replay buffer names an overwritten row."""
    c = config
    return int(c.buffer_size + math.ceil(c.buffer_size / max(1, int(max_steps))) + actors * (c.n_step + 2) + 2)


class ObservationDQNAgent(DQNAgent):
    """:class:`~.agent.DQNAgent` over an :class:`ObservationStore` (see the module docstring).

    ``obs_shape``/``obs_dtype``: one observation; ``actors``: how many arenas feed it at
    once; ``max_steps``: the episode cap (sizes the store).  Acting and storing::

        rows = agent.store.add(obs)                      # (K,) rows of the observations
        actions = agent.act_batch(rows, agent.epsilon)
        agent.observe(s_row, a, r, s2_row, terminated, truncated, actor=k)
    """

    def __init__(self, obs_shape: Sequence[int], obs_dtype, n_actions: int,
                 config: DQNConfig | dict | None = None, *, seed: int = 0, actors: int = 1,
                 max_steps: int = 1000) -> None:
        self.obs_shape = tuple(int(s) for s in obs_shape)
        self.obs_dtype = np.dtype(obs_dtype)
        config = config if isinstance(config, DQNConfig) else make_config(config)
        pixels = self.obs_dtype == np.uint8
        if config.network == "conv" and not pixels:
            raise ConfigError(f"DQN option network='conv' needs pixel observations, these are {self.obs_shape}")
        if config.network == "mlp" and pixels:
            raise ConfigError("pixel observations need DQN option network='conv' (the seed004 preset)")
        self.actors, self._max_steps = int(actors), int(max_steps)
        self.store: ObservationStore | None = None
        super().__init__(store_rows(config, self.actors, self._max_steps), n_actions, config,
                         world=None, seed=seed, count_states=False)

    def _encoding_table(self) -> np.ndarray:
        return np.zeros((1, int(np.prod(self.obs_shape)) if self.config.network == "mlp" else 1), dtype=np.float32)

    def _build(self) -> None:
        c = self.config
        rows = store_rows(c, self.actors, self._max_steps)
        if self.store is None or self.store.rows != rows:
            pixels = self.obs_dtype == np.uint8
            packed = pixels and self.obs_shape[-1] % 4 == 0
            per_value = 0.25 if packed else 1 if pixels else 4                      # bytes: 2-bit, uint8, float32
            check_memory(f"DQN buffer_size={c.buffer_size} with {self.actors} actors: a store of {rows:,} observations "
                         f"of shape {self.obs_shape}", rows * math.prod(self.obs_shape) * per_value)
            self.store = ObservationStore(rows, self.obs_shape, self.obs_dtype, packed=packed)
        self.n_states = rows
        super()._build()
        gen = torch.Generator().manual_seed(self.seed)
        nets = []
        for _ in range(2):
            if c.network == "conv":
                nets.append(StoreNetwork(ConvQNetwork(self.obs_shape, self.n_actions, gen), self.store, False))
            else:
                core = QNetwork(self.table, self.n_actions, c.hidden, c.activation, c.dueling, gen, c.bias, c.init)
                nets.append(StoreNetwork(core, self.store, True))
        self.device = pick_device(c.device)
        self.online, self.target = (net.to(self.device) for net in nets)
        self.target.load_state_dict(self.online.state_dict())
        self.target.requires_grad_(False)
        self.optimizer = _adam(self.online.parameters(), c.lr)
        # no (state, action) counts: rows are not states (the ``optimism`` option is off)
        self.counts = np.zeros((1, self.n_actions), dtype=np.float32)
        self._weights = np.ones_like(self.counts)
        self._weights_t = torch.from_numpy(self._weights)
        self._all_states = torch.zeros(0, dtype=torch.long)

    def _count(self, s: int, a: int) -> None:
        """Rows are not states: nothing to count (the ``optimism`` option is off)."""

    def q_obs(self, obs: np.ndarray) -> np.ndarray:
        """Q-values ``(B, n_actions)`` of observations given directly (not stored)."""
        obs = np.asarray(obs)
        x = torch.from_numpy(np.ascontiguousarray(obs))
        x = x.float().div_(128.0).sub_(1.0) if self.store.frames else x.float()
        with torch.inference_mode():
            return self.online.q_of(x.reshape((-1,) + self.obs_shape)).double().numpy()

    def greedy_obs(self, obs: np.ndarray) -> np.ndarray:
        """Greedy actions of observations ``(B,) + obs_shape`` (ties: the lowest action)."""
        return self.q_obs(obs).argmax(axis=1)

    def q_values(self) -> np.ndarray:
        raise ConfigError("an observation DQN has no table of states to list Q-values for (use q_obs)")

    def checkpoint(self, include_replay: bool = False) -> dict[str, Any]:
        """Weights, optimizer, counters and generators; with ``include_replay`` (a run's checkpoint) the
        replay buffer and the store rows it names too, never in a policy file (:meth:`save`).
        """
        state = super().checkpoint(include_replay=include_replay)
        state["observation"] = {"shape": list(self.obs_shape), "dtype": str(self.obs_dtype),
                                "max_steps": self._max_steps}
        if include_replay:
            store, n = self.store, min(self.store.written, self.store.rows)
            data = store.data if n == store.rows else store.data[:n].copy()     # torch saves a view's whole storage
            state["store"] = {"data": torch.from_numpy(data), "next": store._next, "written": store.written}
        return state

    def save(self, path, include_replay: bool = False) -> None:
        super().save(path, include_replay=False)

    def load_state(self, state: dict[str, Any], source: str = "checkpoint") -> None:
        saved = state.get("observation")
        if not isinstance(saved, dict) or list(saved.get("shape", [])) != list(self.obs_shape):
            raise ConfigError(f"{source!r} is not a checkpoint for observations of shape {list(self.obs_shape)}")
        state = dict(state)
        state["n_states"] = self.n_states            # store rows: sized by this run, not saved
        if "store" not in state:
            state.pop("replay", None)
        super().load_state(state, source)
        if "store" in state:
            data = state["store"]["data"].numpy()
            if data.shape[1:] != self.store.data.shape[1:] or len(data) > self.store.rows:
                raise ConfigError(f"{source!r} holds {len(data)} stored observations of shape {list(data.shape[1:])}; "
                                  f"this store takes {self.store.rows} of {list(self.store.data.shape[1:])}")
            self.store.data[:len(data)] = data
            self.store._next, self.store.written = int(state["store"]["next"]), int(state["store"]["written"])


__all__ = ["ACTIVATIONS", "ConvQNetwork", "ObservationDQNAgent", "ObservationStore", "StoreNetwork",
           "pack_frames", "pick_device", "store_rows", "unpack_frames"]
