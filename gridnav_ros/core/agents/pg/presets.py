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

"""Options of the policy-based agents (:class:`PGConfig`) and their presets.

Four algorithms share one engine (:mod:`.agent`), differing in when they
update and in the policy loss:

* ``reinforce`` -- Monte Carlo policy gradient with a learned baseline: whole
  episodes (``episodes_per_update`` of them), ``A = G − V(s)`` (λ = 1);
* ``actor_critic`` -- one-step actor-critic: an update after every step with the
  TD error ``δ = r + γ V(s') − V(s)`` as advantage (``n_steps`` 1, λ 0).  With
  ``network: tabular`` it is Sutton & Barto's tabular version (§13.5: softmax
  preferences and a TD(0) critic; :mod:`.tabular`);
* ``a2c`` -- K synchronous environments, ``n_steps`` each, n-step advantages
  (λ = 1 by default), entropy bonus, one gradient step per rollout (RMSprop as in
  the A3C paper and SB3);
* ``ppo`` -- the clipped surrogate objective, GAE(λ), ``epochs`` passes over the
  rollout in minibatches of ``batch_size``, advantage normalisation, optional value
  clipping (``clip_range_vf``), the recipe of SB3 and CleanRL.

Each algorithm's defaults are its preset ``default``; ``grid`` is tuned for the grid
worlds, ``arena`` for seed 004's arena (the arena's default); ``cartpole`` and
``pendulum`` hold the rl-baselines3-zoo settings for those Gymnasium tasks.  Options
are set with ``gridnav train --pg KEY=VALUE`` (and ``--pg-preset NAME``) or the
``pg`` mapping of a config file; :func:`make_pg_config` validates them, naming any
bad value.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from typing import Any

from ...base.algorithms import PG_ALGORITHMS
from ...base.errors import ConfigError, check_range, unknown_key_hint
from ...base.values import coerce

NETWORKS = ("mlp", "tabular")
ACTIONS = ("auto", "discrete", "gaussian")
SCHEDULES = ("constant", "linear")


@dataclass
class PGConfig:
    """Every option of the policy-based agents (see the module docstring for what uses which)."""

    algo: str = "ppo"
    network: str = "mlp"                # mlp | tabular (actor_critic on integer-state worlds)
    hidden: list[int] = field(default_factory=lambda: [64, 64])
    activation: str = "tanh"            # tanh | relu
    shared: bool = False                # one body for actor and critic (else two, as SB3's MlpPolicy)
    ortho_init: bool = True             # orthogonal init: body √2, policy 0.01, value 1 (SB3, CleanRL)
    encoding: str = "onehot"            # integer-state worlds: onehot | coords | distance | patch
    action: str = "auto"                # auto (the env's space) | discrete | gaussian
    log_std_init: float = 0.0
    state_dependent_std: bool = False   # log σ from the network (else one learned vector)
    squash: bool = False                # tanh-squash Gaussian actions into the action bounds
    lr: float = 3e-4
    lr_schedule: str = "constant"       # constant | linear (to 0 at total_steps)
    critic_lr: float | None = None      # tabular actor-critic: the critic's step size (None: lr)
    optimizer: str = "adam"             # adam | rmsprop
    gamma: float = 0.99
    gae_lambda: float = 0.95
    envs: int = 1                       # K synchronous environments (Gymnasium runs, the arena)
    n_steps: int = 128                  # steps per environment per update (a2c, ppo)
    episodes_per_update: int = 1        # reinforce
    epochs: int = 10                    # ppo
    batch_size: int = 64                # ppo minibatch
    clip_range: float = 0.2             # ppo
    clip_schedule: str = "constant"     # constant | linear (to 0 at total_steps)
    clip_range_vf: float | None = None  # ppo: clip the value change (None: no clipping)
    normalize_advantage: bool = True
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float | None = 0.5
    total_steps: int | None = None      # env steps the schedules run over (and a run's step budget)
    threads: int = 1                    # torch threads

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def validate(self) -> "PGConfig":
        for name, allowed in (("algo", PG_ALGORITHMS), ("network", NETWORKS), ("action", ACTIONS),
                              ("lr_schedule", SCHEDULES), ("clip_schedule", SCHEDULES),
                              ("activation", ("tanh", "relu")), ("optimizer", ("adam", "rmsprop"))):
            if getattr(self, name) not in allowed:
                raise ConfigError(f"pg option {name}={getattr(self, name)!r} is not one of: {', '.join(allowed)}")
        if self.network == "tabular" and self.algo != "actor_critic":
            raise ConfigError(f"pg option network=tabular is the tabular actor-critic: algo actor_critic, "
                              f"not {self.algo}")
        check_range("lr", self.lr, 0.0, math.inf, low_open=True)
        if self.critic_lr is not None:
            check_range("critic_lr", self.critic_lr, 0.0, math.inf, low_open=True)
        check_range("gamma", self.gamma, 0.0, 1.0)
        check_range("gae_lambda", self.gae_lambda, 0.0, 1.0)
        if not self.clip_range > 0 or not math.isfinite(self.clip_range):
            raise ConfigError(f"pg option clip_range={self.clip_range!r} must be a number > 0")
        if self.clip_range_vf is not None and not (self.clip_range_vf > 0 and math.isfinite(self.clip_range_vf)):
            raise ConfigError(f"pg option clip_range_vf={self.clip_range_vf!r} must be a number > 0 (or null)")
        for name in ("ent_coef", "vf_coef"):
            check_range(name, getattr(self, name), 0.0, math.inf)
        if self.max_grad_norm is not None:
            check_range("max_grad_norm", self.max_grad_norm, 0.0, math.inf, low_open=True)
        check_range("log_std_init", self.log_std_init, -20.0, 2.0)
        for name in ("envs", "n_steps", "episodes_per_update", "epochs", "batch_size", "threads"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"pg option {name}={getattr(self, name)!r} must be at least 1")
        if any(int(h) < 1 for h in self.hidden):
            raise ConfigError(f"pg option hidden={self.hidden!r}: every layer needs at least 1 unit")
        if self.total_steps is not None and int(self.total_steps) < 1:
            raise ConfigError(f"pg option total_steps={self.total_steps!r} must be at least 1")
        if self.total_steps is None:
            for name in ("lr_schedule", "clip_schedule"):
                if getattr(self, name) == "linear":
                    raise ConfigError(f"pg option {name}=linear needs total_steps (the steps it runs over)")
        return self


OPTION_NAMES = tuple(f.name for f in fields(PGConfig))
_KINDS = {"algo": "str", "network": "str", "activation": "str", "shared": "bool", "ortho_init": "bool",
          "encoding": "str", "action": "str", "log_std_init": "float", "state_dependent_std": "bool",
          "squash": "bool", "lr": "float", "lr_schedule": "str", "critic_lr": "float", "optimizer": "str",
          "gamma": "float", "gae_lambda": "float", "envs": "int", "n_steps": "int",
          "episodes_per_update": "int", "epochs": "int", "batch_size": "int", "clip_range": "float",
          "clip_schedule": "str", "clip_range_vf": "float", "normalize_advantage": "bool",
          "ent_coef": "float", "vf_coef": "float", "max_grad_norm": "float", "total_steps": "int",
          "threads": "int"}
_OPTIONAL = {"critic_lr", "clip_range_vf", "max_grad_norm", "total_steps"}

#: Each algorithm's own defaults (over PGConfig's).
ALGO_DEFAULTS: dict[str, dict[str, Any]] = {
    "reinforce": {"lr": 1e-3, "gae_lambda": 1.0, "normalize_advantage": False, "ent_coef": 0.0},
    "actor_critic": {"lr": 1e-3, "n_steps": 1, "gae_lambda": 0.0, "normalize_advantage": False, "epochs": 1},
    "a2c": {"lr": 7e-4, "optimizer": "rmsprop", "n_steps": 5, "gae_lambda": 1.0, "normalize_advantage": False,
            "ent_coef": 0.0, "epochs": 1, "envs": 8},
    "ppo": {"envs": 8},
}

#: Named presets: per algorithm, the options over the algorithm's defaults.
PRESETS: dict[str, dict[str, dict[str, Any]]] = {
    "default": {a: {} for a in PG_ALGORITHMS},
    # gridnav's grid worlds (one-hot states, a few hundred cells): larger steps, a little entropy
    "grid": {
        "ppo": {"lr": 3e-3, "n_steps": 64, "batch_size": 64, "epochs": 4, "ent_coef": 0.01},
        "a2c": {"lr": 3e-3, "envs": 1, "n_steps": 8, "ent_coef": 0.01},
        "reinforce": {"lr": 3e-3},
        "actor_critic": {"lr": 1e-3},     # one update per step: larger steps diverge
    },
    # rl-baselines3-zoo (hyperparams/ppo.yml, a2c.yml) for CartPole-v1
    "cartpole": {
        "ppo": {"envs": 8, "n_steps": 32, "batch_size": 256, "gae_lambda": 0.8, "gamma": 0.98, "epochs": 20,
                "ent_coef": 0.0, "lr": 1e-3, "lr_schedule": "linear", "clip_range": 0.2,
                "clip_schedule": "linear", "total_steps": 100_000},
        "a2c": {"envs": 8, "ent_coef": 0.0, "total_steps": 500_000},
        "reinforce": {"lr": 1e-3, "gamma": 0.99},
        "actor_critic": {"lr": 1e-3, "gamma": 0.99},
    },
    # rl-baselines3-zoo for Pendulum-v1 (without gSDE, which gridnav does not implement)
    "pendulum": {
        "ppo": {"envs": 4, "n_steps": 1024, "gae_lambda": 0.95, "gamma": 0.9, "epochs": 10, "ent_coef": 0.0,
                "lr": 1e-3, "clip_range": 0.2, "total_steps": 100_000},
        "a2c": {"envs": 8, "n_steps": 8, "gamma": 0.9, "gae_lambda": 0.9, "lr": 7e-4, "lr_schedule": "linear",
                "ent_coef": 0.0, "vf_coef": 0.4, "normalize_advantage": False, "log_std_init": -2.0,
                "ortho_init": False, "total_steps": 1_000_000},
        "reinforce": {"gamma": 0.9},
        "actor_critic": {"gamma": 0.9},
    },
    # seed 004's arena (scan or state vectors, 9 actions; bench/arena_learning.py): a wider body, long
    # rollouts of many arenas, few large minibatches (a CPU update costs about the same at 64 and 1024)
    "arena": {
        "ppo": {"hidden": [256, 256], "n_steps": 128, "batch_size": 1024, "epochs": 4, "lr": 3e-4,
                "gamma": 0.99, "gae_lambda": 0.95, "ent_coef": 0.01},
        "a2c": {"hidden": [256, 256], "ent_coef": 0.01},
        "reinforce": {"hidden": [256, 256]},
        "actor_critic": {"hidden": [256, 256]},
    },
}


def coerce_option(name: str, value: Any) -> Any:
    """``value`` converted for option ``name`` (ConfigError naming it)."""
    if name not in OPTION_NAMES:
        raise ConfigError(f"unknown pg option {name!r}{unknown_key_hint(name, OPTION_NAMES + ('preset',))}")
    if name == "hidden":
        if isinstance(value, int) and not isinstance(value, bool):
            value = [value]
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"pg option hidden={value!r} must be a list of layer widths, e.g. [64, 64]")
        return [coerce(v, "int", "hidden") for v in value]
    if name in _OPTIONAL and (value is None or (isinstance(value, str) and value.lower() in ("null", "none"))):
        return None
    return coerce(value, _KINDS[name], name)


def make_pg_config(algo: str, options: dict[str, Any] | None = None) -> PGConfig:
    """The validated options of ``algo``: PGConfig ← the algorithm's defaults ← the preset
    ``options["preset"]`` (``default``) ← the other ``options``.
    """
    if algo not in PG_ALGORITHMS:
        raise ConfigError(f"unknown policy-based algorithm {algo!r} (choose from {', '.join(PG_ALGORITHMS)})")
    options = dict(options or {})
    preset = options.pop("preset", "default")
    if preset not in PRESETS:
        raise ConfigError(f"unknown pg preset {preset!r} (choose from {', '.join(PRESETS)})")
    cfg = PGConfig(algo=algo)
    for layer in (ALGO_DEFAULTS[algo], PRESETS[preset][algo], options):
        for key, value in layer.items():
            setattr(cfg, key, coerce_option(key, value))
    if cfg.algo != algo:
        raise ConfigError(f"pg option algo={cfg.algo!r} contradicts the run's algorithm {algo!r}")
    return cfg.validate()
