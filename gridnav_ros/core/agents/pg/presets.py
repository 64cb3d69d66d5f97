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
  clipping (``clip_range_vf``), the recipe of SB3 and CleanRL;
* ``td3``, ``sac`` -- off-policy, continuous actions only (:mod:`.offpolicy`): twin critics learnt
  from a replay ring (``buffer_size``, ``batch_size``, ``gradient_steps`` per step after
  ``learning_starts``), soft target updates ``tau``; TD3's ``policy_delay``, ``target_noise``,
  ``noise_clip``, ``action_noise``; SAC's temperature ``ent_coef`` (its start with ``ent_auto``).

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
from dataclasses import dataclass
from typing import Any

from ...base.algorithms import PG_ALGORITHMS
from ...base.errors import ConfigError, check_range, check_threads
from ...base.schema import check_choice, coerce_options, setting, settings_of

NETWORKS = ("mlp", "tabular")
ACTIONS = ("auto", "discrete", "gaussian")
SCHEDULES = ("constant", "linear")
#: The most PPO passes over one rollout: a bound on the compute of one update (SB3 and rl-zoo use 1-30).
MAX_EPOCHS = 1_000
ENCODINGS = ("onehot", "coords", "distance", "patch")

#: The largest replay ring of td3/sac (``buffer_size``; its memory is also checked when it is built).
MAX_BUFFER = 100_000_000
#: The most Gymnasium environments stepped at once (``envs``; a Gymnasium run's evaluation: one per episode).
MAX_ENVS = 1024


@dataclass(frozen=True)
class PGConfig:
    """Every option of the policy-based agents (see the module docstring for what uses which)."""

    algo: str = setting("ppo", "str", "the algorithm (set by the run)", choices=PG_ALGORITHMS, noun="algorithm")
    network: str = setting("mlp", "str", "mlp, or tabular: the tabular actor-critic (integer-state worlds)",
                           choices=NETWORKS)
    hidden: tuple[int, ...] = setting((64, 64), "ints", "hidden layer sizes")
    activation: str = setting("tanh", "str", "hidden-layer activation", choices=("tanh", "relu"))
    shared: bool = setting(False, "bool", "one body for actor and critic (else two, as SB3's MlpPolicy)")
    ortho_init: bool = setting(True, "bool", "orthogonal init: body √2, policy 0.01, value 1 (SB3, CleanRL)")
    encoding: str = setting("onehot", "str", "integer-state worlds: the state encoding", choices=ENCODINGS)
    action: str = setting("auto", "str", "auto (the env's action space), discrete, or gaussian", choices=ACTIONS)
    log_std_init: float = setting(0.0, "float", "Gaussian actions: initial log σ, [-20, 2]")
    state_dependent_std: bool = setting(False, "bool", "log σ from the network (else one learned vector)")
    use_sde: bool = setting(False, "bool", "a2c, ppo, Gaussian actions: generalized state-dependent exploration "
                            "(gSDE, SB3's use_sde): the noise is the policy's last hidden features times a random "
                            "matrix of learned scale exp(log_std_init ...), drawn anew every sde_sample_freq steps")
    sde_sample_freq: int = setting(-1, "int", "gSDE: steps of each environment between new noise matrices "
                                   "(-1: once per rollout)")
    squash: bool = setting(False, "bool", "tanh-squash Gaussian actions into the action bounds")
    lr: float = setting(3e-4, "float", "learning rate (TrainConfig.alpha is not used)")
    lr_schedule: str = setting("constant", "str", "constant, or linear to 0 at total_steps", choices=SCHEDULES)
    critic_lr: float | None = setting(None, "float", "tabular actor-critic: the critic's step size", unset="lr")
    optimizer: str = setting("adam", "str", "the optimizer", choices=("adam", "rmsprop"))
    gamma: float = setting(0.99, "float", "discount factor, [0, 1]")
    gae_lambda: float = setting(0.95, "float", "GAE λ, [0, 1] (1: Monte Carlo advantages)")
    envs: int = setting(1, "int", f"K synchronous environments (Gymnasium runs, the arena; at most {MAX_ENVS})")
    n_steps: int = setting(128, "int", "a2c, ppo: steps per environment per update")
    episodes_per_update: int = setting(1, "int", "reinforce: episodes per update")
    epochs: int = setting(10, "int", "ppo: passes over each rollout")
    batch_size: int = setting(64, "int", "ppo: minibatch size")
    clip_range: float = setting(0.2, "float", "ppo: the surrogate's clip range, > 0")
    clip_schedule: str = setting("constant", "str", "constant, or linear to 0 at total_steps", choices=SCHEDULES)
    clip_range_vf: float | None = setting(None, "float", "ppo: clip the value change, > 0", unset="no clipping")
    normalize_advantage: bool = setting(True, "bool", "normalise the advantages of each batch")
    ent_coef: float = setting(0.0, "float", "entropy bonus coefficient")
    vf_coef: float = setting(0.5, "float", "value loss coefficient")
    max_grad_norm: float | None = setting(0.5, "float", "gradient norm clip, > 0", unset="no clipping")
    total_steps: int | None = setting(None, "int", "env steps the schedules run over (and a run's step budget)",
                                      unset="none")
    threads: int = setting(1, "int", "torch and numpy BLAS threads (process-wide)")
    buffer_size: int = setting(1_000_000, "int", f"td3, sac: the replay ring's transitions (at most {MAX_BUFFER:,})")
    learning_starts: int = setting(100, "int", "td3, sac: uniform random actions for the first steps, then learning")
    tau: float = setting(0.005, "float", "td3, sac: soft target update rate, (0, 1]")
    gradient_steps: int = setting(1, "int", "td3, sac: gradient steps per (batched) environment step")
    policy_delay: int = setting(2, "int", "td3: critic updates per actor and target update")
    target_noise: float = setting(0.2, "float", "td3: target policy smoothing noise σ (actions in [-1, 1])")
    noise_clip: float = setting(0.5, "float", "td3: the smoothing noise's clip, >= 0")
    action_noise: float = setting(0.1, "float", "td3: Gaussian exploration noise σ (actions in [-1, 1])")
    ent_auto: bool = setting(True, "bool", "sac: learn ent_coef toward the target entropy -dim(actions)")

    def __post_init__(self) -> None:
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        for name, info in settings_of(PGConfig).items():
            if info.allowed():
                value = getattr(self, name)
                if value not in info.allowed():
                    raise ConfigError(f"pg option {name}={value!r} is not one of: {', '.join(info.allowed())}")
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
        if self.algo == "sac":
            check_range("ent_coef", self.ent_coef, 0.0, math.inf, low_open=True)
        if self.max_grad_norm is not None:
            check_range("max_grad_norm", self.max_grad_norm, 0.0, math.inf, low_open=True)
        check_range("log_std_init", self.log_std_init, -20.0, 2.0)
        if self.use_sde:
            if self.algo not in ("a2c", "ppo"):
                raise ConfigError(f"pg option use_sde is for a2c and ppo, not {self.algo}")
            for name in ("state_dependent_std", "squash"):
                if getattr(self, name):
                    raise ConfigError(f"pg option use_sde does not combine with {name}=true")
        if self.sde_sample_freq != -1 and self.sde_sample_freq < 1:
            raise ConfigError(f"pg option sde_sample_freq={self.sde_sample_freq!r} must be -1 (once per rollout) "
                              "or at least 1")
        check_range("tau", self.tau, 0.0, 1.0, low_open=True)
        for name in ("target_noise", "noise_clip", "action_noise"):
            check_range(name, getattr(self, name), 0.0, 10.0)
        check_range("learning_starts", self.learning_starts, 0, MAX_BUFFER)
        check_range("buffer_size", self.buffer_size, 1, MAX_BUFFER)
        for name in ("envs", "n_steps", "episodes_per_update", "epochs", "batch_size", "threads", "gradient_steps",
                     "policy_delay"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"pg option {name}={getattr(self, name)!r} must be at least 1")
        check_threads("pg option threads", self.threads)
        if self.epochs > MAX_EPOCHS:
            raise ConfigError(f"pg option epochs={self.epochs!r} must be at most {MAX_EPOCHS:,} "
                              "(passes over a rollout)")
        if self.envs > MAX_ENVS:
            raise ConfigError(f"pg option envs={self.envs!r} is more than {MAX_ENVS} (environments stepped in turn)")
        if not self.hidden or min(self.hidden) < 1:
            raise ConfigError(f"pg option hidden={list(self.hidden)!r}: every layer needs at least 1 unit")
        if self.total_steps is not None and int(self.total_steps) < 1:
            raise ConfigError(f"pg option total_steps={self.total_steps!r} must be at least 1")
        if self.total_steps is None:
            for name in ("lr_schedule", "clip_schedule"):
                if getattr(self, name) == "linear":
                    raise ConfigError(f"pg option {name}=linear needs total_steps (the steps it runs over)")

    def to_dict(self) -> dict[str, Any]:
        """Plain values (``hidden`` a list), safe for ``weights_only`` checkpoints."""
        d = dataclasses.asdict(self)
        d["hidden"] = list(self.hidden)
        return d


OPTION_NAMES = tuple(settings_of(PGConfig))


#: Each algorithm's own defaults (over PGConfig's).
ALGO_DEFAULTS: dict[str, dict[str, Any]] = {
    "reinforce": {"lr": 1e-3, "gae_lambda": 1.0, "normalize_advantage": False, "ent_coef": 0.0},
    "actor_critic": {"lr": 1e-3, "n_steps": 1, "gae_lambda": 0.0, "normalize_advantage": False, "epochs": 1},
    "a2c": {"lr": 7e-4, "optimizer": "rmsprop", "n_steps": 5, "gae_lambda": 1.0, "normalize_advantage": False,
            "ent_coef": 0.0, "epochs": 1, "envs": 8},
    "ppo": {"envs": 8},
    # SB3's TD3 and SAC defaults (stable_baselines3/td3/td3.py, sac/sac.py); TD3's action_noise 0.1 is rl-zoo's
    "td3": {"lr": 1e-3, "hidden": [400, 300], "activation": "relu", "batch_size": 256},
    "sac": {"lr": 3e-4, "hidden": [256, 256], "activation": "relu", "batch_size": 256, "ent_coef": 1.0},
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
        "td3": {}, "sac": {},             # continuous actions only: the grid worlds refuse them
    },
    # rl-baselines3-zoo (hyperparams/ppo.yml, a2c.yml) for CartPole-v1
    "cartpole": {
        "ppo": {"envs": 8, "n_steps": 32, "batch_size": 256, "gae_lambda": 0.8, "gamma": 0.98, "epochs": 20,
                "ent_coef": 0.0, "lr": 1e-3, "lr_schedule": "linear", "clip_range": 0.2,
                "clip_schedule": "linear", "total_steps": 100_000},
        "a2c": {"envs": 8, "ent_coef": 0.0, "total_steps": 500_000},
        "reinforce": {"lr": 1e-3, "gamma": 0.99},
        "actor_critic": {"lr": 1e-3, "gamma": 0.99},
        "td3": {}, "sac": {},             # CartPole's actions are discrete: refused
    },
    # rl-baselines3-zoo for Pendulum-v1, gSDE included (a2c: without the zoo's VecNormalize)
    "pendulum": {
        "ppo": {"envs": 4, "n_steps": 1024, "gae_lambda": 0.95, "gamma": 0.9, "epochs": 10, "ent_coef": 0.0,
                "lr": 1e-3, "clip_range": 0.2, "use_sde": True, "sde_sample_freq": 4, "total_steps": 100_000},
        "a2c": {"envs": 8, "n_steps": 8, "gamma": 0.9, "gae_lambda": 0.9, "lr": 7e-4, "lr_schedule": "linear",
                "ent_coef": 0.0, "vf_coef": 0.4, "normalize_advantage": False, "log_std_init": -2.0,
                "ortho_init": False, "use_sde": True, "total_steps": 1_000_000},
        "reinforce": {"gamma": 0.9},
        "actor_critic": {"gamma": 0.9},
        "td3": {"gamma": 0.98, "buffer_size": 200_000, "learning_starts": 10_000, "total_steps": 20_000},
        "sac": {"lr": 1e-3, "total_steps": 20_000},
    },
    # seed 004's arena (scan or state vectors, 9 actions; bench/arena_learning.py): a wider body, long
    # rollouts of many arenas, few large minibatches (a CPU update costs about the same at 64 and 1024)
    "arena": {
        "ppo": {"hidden": [256, 256], "n_steps": 128, "batch_size": 1024, "epochs": 4, "lr": 3e-4,
                "gamma": 0.99, "gae_lambda": 0.95, "ent_coef": 0.01},
        "a2c": {"hidden": [256, 256], "ent_coef": 0.01},
        "reinforce": {"hidden": [256, 256]},
        "actor_critic": {"hidden": [256, 256]},
        "td3": {"hidden": [256, 256]}, "sac": {"hidden": [256, 256]},
    },
}


def _presets() -> tuple[str, ...]:
    return tuple(PRESETS)


@dataclass(frozen=True)
class PGOptions(PGConfig):
    """The schema of a ``pg`` mapping: PGConfig's options and the preset they start from (never built:
    :func:`make_pg_config` resolves the mapping into a :class:`PGConfig`, whose checkpointed fields
    hold no preset).
    """

    preset: str = setting("default", "str", "the preset the other options start from", choices=_presets,
                          noun="preset")


def coerce_pg_options(options: dict[str, Any] | None) -> dict[str, Any]:
    """A ``pg`` mapping (YAML, ``--pg KEY=VALUE``, ROS ``pg_options``) as option values: unknown keys and
    bad values are a ConfigError naming them (the one coercer).
    """
    return coerce_options(PGOptions, options, "pg option", label="pg option", noun="pg")


def make_pg_config(algo: str, options: dict[str, Any] | None = None) -> PGConfig:
    """The validated options of ``algo``: PGConfig ← the algorithm's defaults ← the preset
    ``options["preset"]`` (``default``) ← the other ``options``.
    """
    check_choice("policy-based algorithm", algo, PG_ALGORITHMS)
    values = coerce_pg_options(options)
    preset = values.pop("preset", "default")
    if values.get("algo", algo) != algo:
        raise ConfigError(f"pg option algo={values['algo']!r} contradicts the run's algorithm {algo!r}")
    layers = {}
    for layer in (ALGO_DEFAULTS[algo], PRESETS[preset][algo]):
        layers.update(coerce_pg_options(layer))
    return PGConfig(**{**layers, **values, "algo": algo})
