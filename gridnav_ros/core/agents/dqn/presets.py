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

"""DQN options (:class:`DQNConfig`, each field documented where it is declared) and the named presets.

Presets: ``default`` (SB3's DQN where it has the option), ``optimistic`` (the default until issue 24),
``thesis`` and ``thesis_literal`` (seed 003's network and schedule), ``seed004`` (seed 004's convolutional
dueling DQN for the arena's pixels) and ``arena`` (ours, for its scan and state vectors).  What each preset
takes from its seed, what it changes and why, and the options that need more than their line (``n_step``,
``sequential_fit``, ``optimism``, ε, ``threads``) are in ``docs/dqn.md``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from ..exploration import EPSILON_DEFAULTS, EpsilonConfig
from ...base.errors import ConfigError, check_range, check_threads
from ...base.schema import check_choice, setting, settings_of
from ...base.schema import coerce_options as _coerce
from .encodings import ENCODINGS

#: The weight initialisations (:func:`gridnav_ros.core.agents.dqn.network._init` applies them).
INITS = ("glorot", "torch")
LOSSES = ("mse", "huber")
NETWORKS = ("mlp", "conv")
DEVICES = ("auto", "cpu", "cuda")
#: The hidden-layer activations (:data:`gridnav_ros.core.agents.dqn.network.ACTIVATIONS` holds their functions).
ACTIVATIONS = ("tanh", "relu", "elu")
#: The most gradient updates per learning phase: a bound on the compute of one step (rl-zoo's
#: off-policy settings use at most a few hundred; 10,000 updates of a small network take seconds).
MAX_GRADIENT_STEPS = 10_000
_EPS = EPSILON_DEFAULTS["dqn"]
_EPS_HELP = settings_of(EpsilonConfig)


def _presets() -> tuple[str, ...]:
    return tuple(PRESETS)


def _eps(name: str) -> Any:
    return setting(getattr(_EPS, name), _EPS_HELP[name].kind, _EPS_HELP[name].help,
                   choices=_EPS_HELP[name].choices)


@dataclass(frozen=True)
class DQNConfig:
    """Validated DQN options; the defaults are the ``default`` preset (see the module docstring)."""

    preset: str = setting("default", "str", "the preset the other options start from", choices=_presets)
    # representation and network
    encoding: str = setting("onehot", "str", "state encoding (see .encodings)", choices=ENCODINGS)
    patch_radius: int = setting(2, "int", "half-width of the patch encoding")
    hidden: tuple[int, ...] = setting((64,), "ints", "hidden layer sizes")
    activation: str = setting("relu", "str", "hidden-layer activation", choices=ACTIVATIONS)
    dueling: bool = setting(False, "bool", "dueling head Q = V + A − mean(A)")
    bias: bool = setting(True, "bool", "give every layer a bias")
    init: str = setting("torch", "str", "weights: glorot (Keras: Glorot-uniform, zero biases) or torch (nn.Linear's, "
                                        "SB3's: weights and biases U(±1/√fan_in))", choices=INITS)
    network: str = setting("mlp", "str", "mlp, or conv: seed 004's convolutional network (pixel observations only)",
                           choices=NETWORKS)
    # learning
    lr: float = setting(3e-3, "float", "Adam learning rate (TrainConfig.alpha is not used)")
    gamma: float = setting(0.95, "float", "discount factor, [0, 1]")
    loss: str = setting("huber", "str", "the TD loss", choices=LOSSES)
    huber_delta: float = setting(1.0, "float", "the Huber loss's δ")
    grad_clip: float = setting(10.0, "float", "max gradient L2 norm; 0 = no clipping")
    double: bool = setting(True, "bool", "Double DQN target: the online network picks a', the target network "
                                         "evaluates it")
    n_step: int = setting(1, "int", "n-step returns, cut at episode ends")
    # replay
    buffer_size: int = setting(50_000, "int", "replay ring capacity, in transitions")
    batch_size: int = setting(64, "int", "transitions per gradient update")
    warmup: int = setting(500, "int", "transitions stored before the first update")
    train_freq: int = setting(1, "int", "env steps per learning phase; 0 = one phase at the end of every episode")
    gradient_steps: int = setting(1, "int", "gradient updates per learning phase")
    sequential_fit: bool = setting(False, "bool", "apply a sampled batch as one-transition updates in a row")
    optimism: float | None = setting(0.0, "float", "count-based optimistic value q_opt",
                                     unset="off: plain ε-greedy")
    optimism_decay: float = setting(0.5, "float", "κ of the optimism, [0, 1]")
    prioritized: bool = setting(False, "bool", "prioritized replay (sum tree)")
    per_alpha: float = setting(0.6, "float", "priority (|δ| + per_eps)^per_alpha, [0, 1]")
    per_beta: float = setting(0.4, "float", "importance exponent β, annealed linearly to 1, [0, 1]")
    per_beta_updates: int = setting(20_000, "int", "updates over which β reaches 1")
    per_eps: float = setting(1e-3, "float", "priority offset")
    # target network
    target_update: int = setting(100, "int", "hard target copy every N learning phases (when tau is 0)")
    tau: float = setting(0.0, "float", "soft target update θ' ← (1 − τ) θ' + τ θ after every update when > 0")
    # exploration: the shared ε settings, the DQN family's defaults
    epsilon: float = _eps("epsilon")
    epsilon_min: float = _eps("epsilon_min")
    epsilon_decay: float = _eps("epsilon_decay")
    epsilon_schedule: str = _eps("epsilon_schedule")
    epsilon_decay_episodes: int = _eps("epsilon_decay_episodes")
    epsilon_decay_steps: int = setting(15_000, "int", "ε linear from epsilon to epsilon_min over this many "
                                                      "transitions; 0 = the episode schedule")
    # episodes and runtime
    max_steps: int | None = setting(None, "int", "episode step limit the preset wants (the run's own wins)",
                                    unset="the world's own")
    threads: int = setting(1, "int", "torch and numpy BLAS threads (process-wide); 0 = leave as is")
    deterministic: bool = setting(True, "bool", "torch.use_deterministic_algorithms (process-wide)")
    device: str = setting("auto", "str", "observation agents: where the networks run (auto: cuda when torch "
                                         "sees a GPU)", choices=DEVICES)

    def __post_init__(self) -> None:
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        check_choice("preset", self.preset, tuple(PRESETS))
        check_choice("encoding", self.encoding, ENCODINGS)
        check_choice("activation", self.activation, ACTIVATIONS)
        check_choice("loss", self.loss, LOSSES)
        check_choice("init", self.init, INITS)
        check_choice("network", self.network, NETWORKS)
        check_choice("device", self.device, DEVICES)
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
        if int(self.gradient_steps) > MAX_GRADIENT_STEPS:
            raise ConfigError(f"gradient_steps={self.gradient_steps!r} must be at most {MAX_GRADIENT_STEPS:,} "
                              "(updates per learning phase; train_freq spaces the phases)")
        for name in ("warmup", "train_freq", "patch_radius", "threads", "epsilon_decay_steps"):
            if int(getattr(self, name)) < 0:
                raise ConfigError(f"{name}={getattr(self, name)!r} must not be negative")
        check_threads("threads", self.threads)
        if self.max_steps is not None and int(self.max_steps) < 1:
            raise ConfigError(f"max_steps={self.max_steps!r} must be at least 1")
        self.epsilon_schedule_obj()

    def epsilon_config(self) -> EpsilonConfig:
        """The shared ε settings of these options."""
        return EpsilonConfig(self.epsilon, self.epsilon_min, self.epsilon_decay, self.epsilon_schedule,
                             self.epsilon_decay_episodes)

    def epsilon_schedule_obj(self):
        return self.epsilon_config().schedule()

    def replace(self, **changes: Any) -> "DQNConfig":
        return make_config({**self.to_dict(), **changes})

    def to_dict(self) -> dict[str, Any]:
        """Plain ``dict``/``str``/``int``/``float``/``bool``/``list`` values (safe for ``weights_only``)."""
        d = dataclasses.asdict(self)
        d["hidden"] = list(self.hidden)
        return d


PRESETS: dict[str, dict[str, Any]] = {
    "default": {},
    "thesis": dict(
        encoding="onehot", hidden=[625, 32], activation="tanh", dueling=False, bias=True, init="glorot",
        lr=0.001, gamma=0.98, loss="mse", grad_clip=0.0, double=False, n_step=1,
        buffer_size=20_000, batch_size=128, warmup=128, train_freq=1, gradient_steps=1,
        sequential_fit=False, prioritized=False, target_update=10, tau=0.0,
        epsilon=1.0, epsilon_min=0.001, epsilon_decay=0.9, epsilon_schedule="exponential", epsilon_decay_steps=0,
        optimism=0.0, max_steps=2000),
}
#: The default until issue 24 (count-based optimism, Double targets, Glorot weights, ε per episode).
PRESETS["optimistic"] = dict(optimism=0.0, double=True, init="glorot", epsilon=1.0, epsilon_decay_steps=0)
PRESETS["thesis_literal"] = dict(PRESETS["thesis"], buffer_size=2000, train_freq=0,
                                 sequential_fit=True, optimism=None)
PRESETS["seed004"] = dict(
    network="conv", dueling=True, loss="mse", grad_clip=0.0, lr=1e-4, gamma=0.99, n_step=4, double=True,
    prioritized=True, per_alpha=0.6, batch_size=32, buffer_size=200_000, warmup=10_000, train_freq=1,
    gradient_steps=1, tau=0.001, epsilon=1.0, epsilon_min=0.1, epsilon_decay_steps=6_000_000,
    optimism=None)
PRESETS["arena"] = dict(
    network="mlp", hidden=[256, 256], activation="relu", dueling=True, loss="huber", grad_clip=10.0, init="glorot",
    lr=5e-4, gamma=0.99, n_step=3, double=True, prioritized=False, batch_size=512, buffer_size=300_000,
    warmup=5_000, train_freq=16, gradient_steps=1, tau=0.005, epsilon=1.0, epsilon_min=0.02,
    epsilon_decay_steps=300_000, optimism=None)

OPTION_NAMES = tuple(settings_of(DQNConfig))
#: The settings of the episode schedule: given without ``epsilon_decay_steps`` (where the preset sets none),
#: they select it (``epsilon_decay_steps`` 0).
_EPISODE_SCHEDULE = {"epsilon_decay", "epsilon_schedule", "epsilon_decay_episodes"}


def coerce_options(options: dict[str, Any] | None) -> dict[str, Any]:
    """DQN options (YAML, ``--dqn KEY=VALUE``, ROS ``dqn_options``) as field values: unknown keys and
    bad values are a ConfigError naming them (the one coercer; ``optimism: off`` is None).
    """
    options = dict(options or {})
    if isinstance(options.get("optimism"), str) and options["optimism"].strip().lower() == "off":
        options["optimism"] = None
    return _coerce(DQNConfig, options, "DQN option", label="DQN option", noun="DQN")


def make_config(options: dict[str, Any] | None = None) -> DQNConfig:
    """A :class:`DQNConfig` from a preset (``options["preset"]``, default ``default``)
    overridden by the other keys of ``options``.  Unknown keys raise ConfigError.  An episode-schedule
    setting given where neither ``options`` nor the preset sets ``epsilon_decay_steps`` makes that 0.
    """
    values = coerce_options(options)
    preset = values.get("preset", "default")
    chosen = coerce_options(PRESETS[preset])
    if "epsilon_decay_steps" not in {**chosen, **values} and _EPISODE_SCHEDULE & set(values):
        values["epsilon_decay_steps"] = 0           # an episode schedule asked for is the one used
    return DQNConfig(**{**chosen, **values, "preset": preset})


__all__ = ["ACTIVATIONS", "DQNConfig", "LOSSES", "OPTION_NAMES", "PRESETS", "coerce_options", "make_config"]
