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

"""DQN options (:class:`DQNConfig`) and the named presets ``default`` and ``thesis``.

Every option, its meaning and its ``default``-preset value
==========================================================

Representation and network
    ``encoding`` (``onehot``)         state encoding, see :mod:`.encodings`
    ``patch_radius`` (2)              half-width of the ``patch`` encoding
    ``hidden`` ([64])                 hidden layer sizes
    ``activation`` (``relu``)         ``relu``, ``tanh`` or ``elu``
    ``dueling`` (False)               dueling head ``Q = V + A − mean(A)``
    ``bias`` (True)                   give every layer a bias
    ``network`` (``mlp``)             ``mlp``, or ``conv``: seed 004's convolutional
                                      network, for pixel observations only
                                      (:mod:`.observations`)
Learning
    ``lr`` (0.003)                    Adam learning rate (TrainConfig.alpha is *not* used)
    ``gamma`` (0.95)                  discount factor
    ``loss`` (``huber``)              ``mse`` or ``huber`` (``huber_delta``, 1.0)
    ``grad_clip`` (10.0)              max gradient L2 norm; 0 = no clipping
    ``double`` (True)                 Double DQN target: the online network picks
                                      ``a'``, the target network evaluates it
    ``n_step`` (1)                    n-step returns, cut at episode ends.  Uncorrected
                                      n-step returns follow the exploring behaviour, so
                                      they are biased low where random actions are costly
                                      (maze25: −10 per bump); hence 1 by default
Replay
    ``buffer_size`` (50000)           ring capacity, in transitions
    ``batch_size`` (64)               transitions per gradient update
    ``warmup`` (500)                  transitions stored before the first update
    ``train_freq`` (1)                env steps per learning phase ("replay"); 0 =
                                      one learning phase at the end of every episode
    ``gradient_steps`` (1)            gradient updates per learning phase
    ``sequential_fit`` (False)        apply each sampled batch as ``batch_size``
                                      one-transition updates in a row (seed 003's
                                      Keras ``fit`` per sample); targets are
                                      computed once for the whole batch
    ``prioritized`` (False)           prioritized replay (sum tree)
    ``per_alpha`` (0.6), ``per_eps`` (0.001)   priority ``(|δ| + eps)^alpha``
    ``per_beta`` (0.4), ``per_beta_updates`` (20000)   importance exponent β,
                                      annealed linearly to 1 over that many updates
Target network
    ``target_update`` (100)           hard copy every N learning phases (used when tau = 0)
    ``tau`` (0.0)                     soft update ``θ' ← (1 − τ) θ' + τ θ`` after
                                      every gradient update when > 0
Exploration (ε-greedy on the integer state, ε set per episode)
    ``epsilon`` (1.0), ``epsilon_min`` (0.02), ``epsilon_decay`` (0.9),
    ``epsilon_schedule`` (``exponential``), ``epsilon_decay_episodes`` (100) --
    as :class:`~gridnav_ros.core.agents.tabular.EpsilonSchedule`
    ``epsilon_decay_steps`` (0)       observation agents (the arena): ε falls linearly
                                      from ``epsilon`` to ``epsilon_min`` over this many
                                      transitions (seed 004's schedule); 0 = per episode
    ``optimism`` (0.0)                count-based optimistic values, the network
                                      counterpart of a Q-table's ``q_init``: acting and
                                      the bootstrap use ``Q⁺(s,a) = Q + κ^N (q_opt − Q)``
                                      with ``q_opt`` = this value, ``N(s,a)`` the times
                                      the pair was tried and ``κ`` = ``optimism_decay``
                                      (0.5), so an untried pair is worth ``q_opt`` and the
                                      network's own estimate takes over as it is tried.
                                      ``None`` = off (plain ε-greedy).  ``greedy`` and
                                      ``q_values`` use Q⁺ too (as a Q-table keeps q_init in
                                      untried entries).  Without it ε-greedy DQN often never
                                      finds the maze25 goal (a shared network has no
                                      untried-action optimism; see bench/bench_dqn.py).
                                      Ignored by agents built without a world (their state
                                      numbers need not name states, e.g. observation rows)
Episodes and runtime
    ``max_steps`` (None)              episode step limit the preset wants; applied to the
                                      world by ``make_dqn_agent`` unless the run sets its own
    ``threads`` (1)                   ``torch.set_num_threads`` (process-wide); 0 = leave as is
    ``deterministic`` (True)          ``torch.use_deterministic_algorithms`` (process-wide)
    ``device`` (``auto``)             observation agents (the arena): where the networks
                                      run -- ``auto`` picks ``cuda`` when torch sees a GPU,
                                      else ``cpu``; ``cuda`` without one is an error

Presets
=======
``default`` -- our tuned settings above (bench/bench_dqn.py: maze25's BFS-optimal
greedy path in ~15-20 episodes, ~10 s on 2 CPU cores).

``thesis`` -- seed 003's DQN hyper-parameters: one-hot input, 625 tanh → 32
tanh → linear outputs (Glorot-uniform weights, zero biases, as Keras), Adam
lr 0.001, MSE loss, γ 0.98 (appendix code), replay memory 20000 (table 3.2),
batch 128, target network copied every 10 replays, ε from 1 by ×0.9 per
episode down to 0.001, up to 2000 steps per episode, plain DQN targets (no
Double, Dueling, PER or n-step).  Two things differ from the appendix code
because without them the agent never reaches the maze25 goal in our runs
(0 successes in 150 episodes): a replay (one batch update) after every step
instead of one per episode, and ``optimism`` 0.0 (the thesis's Q-tables
start at 0 too).

``thesis_literal`` -- ``thesis`` with the appendix code's schedule: a
2000-transition memory and one replay per episode, 128 sampled transitions
fitted one at a time (Keras ``fit`` per sample), no optimism.  (Where that
code's ``fit`` also pulls the untaken actions' outputs towards the target
network's values, we fit the taken action only, like every DQN.)

``seed004`` -- seed 004's DQN (Table 4-1 and §3.2) for the arena's pixels: its
convolutional dueling network (``network: conv``, He-normal), MSE, Adam 1e-4,
γ 0.99, 4-step returns, prioritized replay α 0.6, Double targets, batch 32, a
200 000-transition replay, ε linear 1 → 0.1 over 6 000 000 steps.  The seed
leaves open the target update (it describes soft updates, "usually 0.01 or
0.001"): τ 0.001 after every update; and when learning starts: after 10 000
transitions, one update per transition.

``arena`` -- ours, for the arena's ``scan`` and ``state`` vectors on a CPU: a
256-256 ReLU dueling MLP, Huber loss, Adam 5e-4, γ 0.99, 3-step Double
targets, uniform replay of 300 000, large batches of 512 and one update per
16 transitions (one per step of 16 arenas: a CPU update costs about the same
at batch 128 and 512, so few large ones learn more per second), after 5000,
τ 0.005, ε linear 1 → 0.02 over 300 000 transitions (bench/arena_learning.py).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from typing import Any

from ..tabular import EpsilonSchedule
from ...base.errors import ConfigError, check_range
from ...base.values import coerce, is_null, to_bool, to_float, to_int
from .encodings import ENCODINGS
from .network import ACTIVATIONS

LOSSES = ("mse", "huber")
NETWORKS = ("mlp", "conv")
DEVICES = ("auto", "cpu", "cuda")


@dataclass(frozen=True)
class DQNConfig:
    """Validated DQN options (see the module docstring); values are plain Python types."""

    preset: str = "default"
    encoding: str = "onehot"
    patch_radius: int = 2
    hidden: tuple[int, ...] = (64,)
    activation: str = "relu"
    dueling: bool = False
    bias: bool = True
    network: str = "mlp"
    lr: float = 3e-3
    gamma: float = 0.95
    loss: str = "huber"
    huber_delta: float = 1.0
    grad_clip: float = 10.0
    double: bool = True
    n_step: int = 1
    buffer_size: int = 50_000
    batch_size: int = 64
    warmup: int = 500
    train_freq: int = 1
    gradient_steps: int = 1
    sequential_fit: bool = False
    optimism: float | None = 0.0
    optimism_decay: float = 0.5
    prioritized: bool = False
    per_alpha: float = 0.6
    per_beta: float = 0.4
    per_beta_updates: int = 20_000
    per_eps: float = 1e-3
    target_update: int = 100
    tau: float = 0.0
    epsilon: float = 1.0
    epsilon_min: float = 0.02
    epsilon_decay: float = 0.9
    epsilon_schedule: str = "exponential"
    epsilon_decay_episodes: int = 100
    epsilon_decay_steps: int = 0
    max_steps: int | None = None
    threads: int = 1
    deterministic: bool = True
    device: str = "auto"

    def __post_init__(self) -> None:
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        _choice("preset", self.preset, tuple(PRESETS))
        _choice("encoding", self.encoding, ENCODINGS)
        _choice("activation", self.activation, tuple(ACTIVATIONS))
        _choice("loss", self.loss, LOSSES)
        _choice("network", self.network, NETWORKS)
        _choice("device", self.device, DEVICES)
        if not self.hidden or min(self.hidden) < 1:
            raise ConfigError(f"hidden={list(self.hidden)!r} must list at least one layer size, each at least 1")
        for name in ("lr", "huber_delta", "per_eps"):
            if not float(getattr(self, name)) > 0:
                raise ConfigError(f"{name}={getattr(self, name)!r} must be positive")
        check_range("gamma", self.gamma, 0.0, 1.0)
        check_range("tau", self.tau, 0.0, 1.0)
        check_range("optimism_decay", self.optimism_decay, 0.0, 1.0)
        if self.optimism is not None and not math.isfinite(float(self.optimism)):
            raise ConfigError(f"optimism={self.optimism!r} must be a finite number or None")
        check_range("per_alpha", self.per_alpha, 0.0, 1.0)
        check_range("per_beta", self.per_beta, 0.0, 1.0)
        if float(self.grad_clip) < 0:
            raise ConfigError(f"grad_clip={self.grad_clip!r} must not be negative (0 = off)")
        for name in ("n_step", "buffer_size", "batch_size", "gradient_steps", "target_update",
                     "per_beta_updates"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"{name}={getattr(self, name)!r} must be at least 1")
        for name in ("warmup", "train_freq", "patch_radius", "threads", "epsilon_decay_steps"):
            if int(getattr(self, name)) < 0:
                raise ConfigError(f"{name}={getattr(self, name)!r} must not be negative")
        if self.max_steps is not None and int(self.max_steps) < 1:
            raise ConfigError(f"max_steps={self.max_steps!r} must be at least 1")
        self.epsilon_schedule_obj()

    def epsilon_schedule_obj(self) -> EpsilonSchedule:
        return EpsilonSchedule(self.epsilon_schedule, self.epsilon, self.epsilon_min,
                               self.epsilon_decay, self.epsilon_decay_episodes)

    def replace(self, **changes: Any) -> "DQNConfig":
        return make_config({**self.to_dict(), **changes})

    def to_dict(self) -> dict[str, Any]:
        """Plain ``dict``/``str``/``int``/``float``/``bool``/``list`` values (safe for ``weights_only``)."""
        d = dataclasses.asdict(self)
        d["hidden"] = list(self.hidden)
        return d


def _choice(name: str, value: Any, options: tuple[str, ...]) -> None:
    if value not in options:
        raise ConfigError(f"unknown {name} {value!r} (choose from {', '.join(options)})")


PRESETS: dict[str, dict[str, Any]] = {
    "default": {},
    "thesis": dict(
        encoding="onehot", hidden=[625, 32], activation="tanh", dueling=False, bias=True,
        lr=0.001, gamma=0.98, loss="mse", grad_clip=0.0, double=False, n_step=1,
        buffer_size=20_000, batch_size=128, warmup=128, train_freq=1, gradient_steps=1,
        sequential_fit=False, prioritized=False, target_update=10, tau=0.0,
        epsilon=1.0, epsilon_min=0.001, epsilon_decay=0.9, epsilon_schedule="exponential",
        optimism=0.0, max_steps=2000),
}
PRESETS["thesis_literal"] = dict(PRESETS["thesis"], buffer_size=2000, train_freq=0,
                                 sequential_fit=True, optimism=None)
PRESETS["seed004"] = dict(
    network="conv", dueling=True, loss="mse", grad_clip=0.0, lr=1e-4, gamma=0.99, n_step=4, double=True,
    prioritized=True, per_alpha=0.6, batch_size=32, buffer_size=200_000, warmup=10_000, train_freq=1,
    gradient_steps=1, tau=0.001, epsilon=1.0, epsilon_min=0.1, epsilon_decay_steps=6_000_000,
    optimism=None)
PRESETS["arena"] = dict(
    network="mlp", hidden=[256, 256], activation="relu", dueling=True, loss="huber", grad_clip=10.0,
    lr=5e-4, gamma=0.99, n_step=3, double=True, prioritized=False, batch_size=512, buffer_size=300_000,
    warmup=5_000, train_freq=16, gradient_steps=1, tau=0.005, epsilon=1.0, epsilon_min=0.02,
    epsilon_decay_steps=300_000, optimism=None)

OPTION_NAMES = tuple(f.name for f in fields(DQNConfig))
_FIELD_TYPES = {f.name: f for f in fields(DQNConfig)}


def _coerce(name: str, value: Any) -> Any:
    """Turn strings (command-line ``key=value``, ROS parameters) into the option's type
    (the one coercer, :mod:`gridnav_ros.core.base.values`).
    """
    default = getattr(DQNConfig(), name)
    label = f"DQN option {name}"
    if name == "hidden":
        if isinstance(value, str):
            value = [v for v in value.replace("[", "").replace("]", "").split(",") if v.strip()]
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{label}={value!r} must be a list of layer sizes")
        return tuple(to_int(v, label) for v in value)
    if name in ("max_steps", "optimism"):
        if is_null(value) or (isinstance(value, str) and value.strip().lower() == "off"):
            return None
        return to_int(value, label) if name == "max_steps" else to_float(value, label)
    if isinstance(default, bool):
        return to_bool(value, label)
    if isinstance(default, int):
        return to_int(value, label)
    if isinstance(default, float):
        return to_float(value, label)
    return coerce(value, "str", label)


def make_config(options: dict[str, Any] | None = None) -> DQNConfig:
    """A :class:`DQNConfig` from a preset (``options["preset"]``, default ``default``)
    overridden by the other keys of ``options``.  Unknown keys raise ConfigError.
    """
    options = dict(options or {})
    preset = options.get("preset", "default")
    _choice("preset", preset, tuple(PRESETS))
    merged = {**PRESETS[preset], **options, "preset": preset}
    values = {}
    for key, value in merged.items():
        if key not in _FIELD_TYPES:
            raise ConfigError(f"unknown DQN option {key!r}")
        values[key] = _coerce(key, value)
    return DQNConfig(**values)


__all__ = ["DQNConfig", "LOSSES", "OPTION_NAMES", "PRESETS", "make_config"]
