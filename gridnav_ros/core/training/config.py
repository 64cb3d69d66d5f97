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

"""Training configuration: one validated dataclass shared by the CLI, YAML files and ROS nodes.

Every field has the thesis's default (seed 003, table 3.1).  :func:`load_config`
merges, in order: the defaults, settings from a file, then explicit overrides
such as command-line flags.  Values are converted by the one coercer
(:mod:`gridnav_ros.core.base.values`); unknown keys and out-of-range values raise
:class:`~gridnav_ros.core.base.errors.ConfigError` naming them.

A settings file is either *flat* (``world: maze25``, ``alpha: 0.5``: the field
names below, plus the aliases ``algorithm`` and ``n_planning``) or a ROS 2
parameters file (``<node>: {ros__parameters: {...}}``).  A ROS file is read by
:func:`gridnav_ros.nodes.params.load_params_config` -- the same table of node
parameters the nodes declare and the launcher checks -- so that a key a node
would honour is never silently dropped by ``gridnav train``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from ..base.errors import ConfigError, check_range, unknown_key_hint
from ..base.values import coerce, is_null

ROBOTS = ("holonomic", "ssmr")
#: The most Dyna-Q planning steps per real step (vectorised planning holds arrays of this length).
MAX_PLANNING_STEPS = 1_000_000


@dataclass
class TrainConfig:
    """Settings of one training run (headless or over ROS)."""

    world: str = "maze25"
    algo: str = "dyna_q"
    episodes: int = 1000
    seed: int = 1
    robot: str | None = None            # holonomic: grid moves; ssmr: the skid-steer robot; None: the world's own
    heading_bins: int = 8               # ssmr: discrete headings
    reward: str | None = None           # None: the world's own reward
    max_steps: int | None = None        # None: the world's own limit (maze25: 500)
    random_start: bool = False
    start: list[int] | None = None
    goal: list[int] | None = None
    cell_size: float | None = None      # metres per agent cell over the map (None: the map's resolution)
    robot_radius: float = 0.0           # metres: obstacles inflated by it (with cell_size)
    unknown_blocked: bool = True        # map_server maps: unknown cells are obstacles
    alpha: float = 0.8
    gamma: float = 0.9
    epsilon: float = 0.7
    epsilon_min: float = 0.01
    epsilon_decay: float = 0.9
    epsilon_schedule: str = "exponential"
    epsilon_decay_episodes: int = 100
    planning_steps: int = 100
    planning: str = "vectorized"
    q_init: float = 0.0
    window: int = 100                   # moving window of success_rate / mean_return
    out: str | None = None              # base folder of run folders (default runs/)
    run_dir: str | None = None          # the run folder itself (default: a new one under out)
    plot: bool = True                   # write curves.png
    tensorboard: str | None = None      # a folder of TensorBoard runs: this run's scalars (core.tensorboard)
    policy: str | None = None           # a Q-table / checkpoint to start from
    dqn: dict[str, Any] = field(default_factory=dict)   # DQN options (see core.dqn)
    pg: dict[str, Any] = field(default_factory=dict)    # policy-gradient options (see core.pg)
    env: str | None = None              # a Gymnasium environment id instead of a world
    obs: str | None = None              # arena worlds: pixels | scan | state (None: scan)
    arena: dict[str, Any] = field(default_factory=dict)   # arena parameters (see core.arena)
    num_envs: int = 16                  # arena worlds: arenas stepped together
    workers: int = 0                    # arena worlds: processes stepping them (0: this process)
    eval_episodes: int = 100            # arena worlds: greedy evaluation episodes after training

    def validate(self) -> "TrainConfig":
        from ..agents.tabular import EpsilonSchedule

        if self.robot is not None and self.robot not in ROBOTS:
            raise ConfigError(f"robot={self.robot!r} is not one of: {', '.join(ROBOTS)}")
        if int(self.heading_bins) < 2:
            raise ConfigError(f"heading_bins={self.heading_bins!r} must be at least 2")
        check_range("alpha", self.alpha, 0.0, 1.0, low_open=True)
        check_range("gamma", self.gamma, 0.0, 1.0)
        EpsilonSchedule(self.epsilon_schedule, self.epsilon, self.epsilon_min,
                        self.epsilon_decay, self.epsilon_decay_episodes)
        for name in ("episodes", "window"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"{name}={getattr(self, name)!r} must be at least 1")
        if int(self.planning_steps) < 0:
            raise ConfigError(f"planning_steps={self.planning_steps!r} must not be negative")
        if int(self.planning_steps) > MAX_PLANNING_STEPS:
            raise ConfigError(f"planning_steps={self.planning_steps!r} is more than {MAX_PLANNING_STEPS:,} "
                              "(each real step would plan that many updates)")
        if self.start is not None and self.goal is not None and list(self.start) == list(self.goal):
            raise ConfigError(f"start={list(self.start)} is the goal: an episode would end before it began")
        if self.cell_size is not None:
            check_range("cell_size", self.cell_size, 0.0, math.inf, low_open=True)
        check_range("robot_radius", self.robot_radius, 0.0, math.inf)
        if self.max_steps is not None and int(self.max_steps) < 1:
            raise ConfigError(f"max_steps={self.max_steps!r} must be at least 1")
        if (self.obs is not None or self.arena) and self.world not in ("arena", "arena_random"):
            what = "obs" if self.obs is not None else "arena"
            raise ConfigError(f"{what} is a setting of the arena worlds (arena, arena_random), not of {self.world!r}")
        if int(self.num_envs) < 1:
            raise ConfigError(f"num_envs={self.num_envs!r} must be at least 1 (K arenas)")
        if int(self.workers) < 0 or int(self.workers) > int(self.num_envs):
            raise ConfigError(f"workers={self.workers!r} must lie in 0..num_envs ({self.num_envs})")
        if int(self.eval_episodes) < 0:
            raise ConfigError(f"eval_episodes={self.eval_episodes!r} must not be negative")
        if int(self.seed) < 0:
            raise ConfigError(f"seed={self.seed!r} must not be negative")
        from ..agents.pg.presets import make_pg_config
        from ..base.algorithms import PG_ALGORITHMS

        if self.algo in PG_ALGORITHMS:          # the options a node or a run would build its agent from
            make_pg_config(self.algo, pg_options(self))
        return self

    def epsilon_schedule_obj(self):
        from ..agents.tabular import EpsilonSchedule

        return EpsilonSchedule(self.epsilon_schedule, self.epsilon, self.epsilon_min,
                               self.epsilon_decay, self.epsilon_decay_episodes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


#: TrainConfig fields that also mean something to DQN, and the DQN option each sets.
DQN_SHARED_FIELDS = {"gamma": "gamma", "epsilon": "epsilon", "epsilon_min": "epsilon_min",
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
    3. the other keys of ``cfg.dqn`` (any option of :class:`~gridnav_ros.core.agents.dqn.presets.DQNConfig`).

    ``cfg.alpha`` (the tabular step size) is never used: the learning rate is ``dqn["lr"]``.
    """
    base = TrainConfig()
    options: dict[str, Any] = {}
    for field_name, option in DQN_SHARED_FIELDS.items():
        value = getattr(cfg, field_name)
        if value != getattr(base, field_name):
            options[option] = value
    options.update(cfg.dqn or {})
    return options


#: TrainConfig fields that also set a pg option when a user set them (differ from TrainConfig's default).
PG_SHARED_FIELDS = {"gamma": "gamma"}


def pg_options(cfg: TrainConfig) -> dict[str, Any]:
    """The pg options of ``cfg``, lowest to highest precedence: the preset ``cfg.pg["preset"]``
    over the algorithm's defaults; ``cfg.gamma`` where it differs from TrainConfig's own
    default (``--gamma 0.95``); the other keys of ``cfg.pg``.  ``cfg.alpha`` and the ε
    settings are not used (the step size is ``pg["lr"]``; the policy explores by sampling).
    """
    base = TrainConfig()
    options: dict[str, Any] = {}
    for field_name, option in PG_SHARED_FIELDS.items():
        if getattr(cfg, field_name) != getattr(base, field_name):
            options[option] = getattr(cfg, field_name)
    options.update(cfg.pg or {})
    return options


FIELD_NAMES = tuple(f.name for f in fields(TrainConfig))
ALIASES = {"algorithm": "algo", "n_planning": "planning_steps"}

#: The value kind of each field (see :mod:`gridnav_ros.core.base.values`); "optional" fields
#: (default None) also take a null.
FIELD_KINDS: dict[str, str] = {
    "world": "str", "algo": "str", "episodes": "int", "seed": "int", "robot": "str",
    "heading_bins": "int", "reward": "str", "max_steps": "int", "random_start": "bool",
    "start": "cell", "goal": "cell", "cell_size": "float", "robot_radius": "float",
    "unknown_blocked": "bool", "alpha": "float", "gamma": "float", "epsilon": "float",
    "epsilon_min": "float", "epsilon_decay": "float", "epsilon_schedule": "str",
    "epsilon_decay_episodes": "int", "planning_steps": "int", "planning": "str",
    "q_init": "float", "window": "int", "out": "str", "run_dir": "str", "plot": "bool", "tensorboard": "str",
    "policy": "str", "dqn": "mapping", "pg": "mapping", "env": "str", "obs": "str", "arena": "mapping",
    "num_envs": "int", "workers": "int", "eval_episodes": "int",
}
_OPTIONAL = frozenset(f.name for f in fields(TrainConfig) if f.default is None)


def coerce_setting(name: str, value: Any) -> Any:
    """``value`` converted for field ``name`` (ConfigError naming it)."""
    kind = FIELD_KINDS[name]
    if kind == "mapping":
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise ConfigError(f"{name}={value!r} must be a mapping of options")
        return dict(value)
    if name in _OPTIONAL and kind != "cell" and is_null(value):
        return None
    return coerce(value, kind, name)


def is_ros_params(data: dict[str, Any]) -> bool:
    """Whether a YAML mapping is a ROS 2 parameters file (``<node>: {ros__parameters: ...}``)."""
    return any(isinstance(v, dict) and "ros__parameters" in v for v in data.values())


def read_yaml_mapping(path: str | Path) -> dict[str, Any]:
    """The top-level mapping of a YAML file (safe_load), or a one-line ConfigError."""
    import yaml

    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"config file {str(path)!r} does not exist")
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"config file {str(path)!r} cannot be read as text: "
                          f"{type(exc).__name__}") from None
    try:
        data = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {str(path)!r} is not valid YAML: {str(exc).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"config file {str(path)!r} must hold a mapping")
    return data


def make_config(*layers: dict[str, Any] | None) -> TrainConfig:
    """Defaults, then each mapping of settings in turn (later ones win), validated.

    Keys are field names or their aliases; a value of None in a layer leaves
    the field as the earlier layers set it.
    """
    cfg = TrainConfig()
    for layer in layers:
        for key, value in (layer or {}).items():
            name = ALIASES.get(key, key)
            if name not in FIELD_NAMES:
                raise ConfigError(f"unknown setting {key!r}{unknown_key_hint(key, FIELD_NAMES + tuple(ALIASES))}")
            if value is None:
                continue
            setattr(cfg, name, coerce_setting(name, value))
    return cfg.validate()


def load_config(path: str | Path | None = None, overrides: dict[str, Any] | None = None) -> TrainConfig:
    """Defaults ← the flat settings file ``path`` ← ``overrides``.

    A ROS 2 parameters file is refused here: its keys are node parameters, which
    :func:`gridnav_ros.nodes.params.load_params_config` maps (``gridnav train
    --config`` takes either form).
    """
    settings: dict[str, Any] = {}
    if path is not None:
        settings = read_yaml_mapping(path)
        if is_ros_params(settings):
            raise ConfigError(f"config file {str(path)!r} is a ROS parameters file, not flat settings")
    return make_config(settings, overrides)
