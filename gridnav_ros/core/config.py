"""Training configuration: one validated dataclass shared by the CLI, YAML files and ROS nodes.

Every field has the thesis's default (seed 003, table 3.1).  :func:`load_config`
merges, in order: the defaults, a YAML file (flat keys, or a ROS
``<node>: {ros__parameters: {...}}`` file), then explicit overrides such as
command-line flags.  Unknown keys and out-of-range values raise
:class:`~gridnav_ros.core.errors.ConfigError` naming them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from .errors import ConfigError, check_range


@dataclass
class TrainConfig:
    """Settings of one training run (headless or over ROS)."""

    world: str = "maze25"
    algo: str = "dyna_q"
    episodes: int = 1000
    seed: int = 1
    reward: str | None = None           # None: the world's own reward
    max_steps: int | None = None        # None: the world's own limit (maze25: 500)
    random_start: bool = False
    start: list[int] | None = None
    goal: list[int] | None = None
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
    out: str | None = None
    policy: str | None = None           # a Q-table / checkpoint to start from
    dqn: dict[str, Any] = field(default_factory=dict)   # DQN options (see core.dqn)
    env: str | None = None              # a Gymnasium environment id instead of a world

    def validate(self) -> "TrainConfig":
        from .agents import EpsilonSchedule

        check_range("alpha", self.alpha, 0.0, 1.0, low_open=True)
        check_range("gamma", self.gamma, 0.0, 1.0)
        EpsilonSchedule(self.epsilon_schedule, self.epsilon, self.epsilon_min,
                        self.epsilon_decay, self.epsilon_decay_episodes)
        for name in ("episodes",):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"{name}={getattr(self, name)!r} must be at least 1")
        if int(self.planning_steps) < 0:
            raise ConfigError(f"planning_steps={self.planning_steps!r} must not be negative")
        if self.max_steps is not None and int(self.max_steps) < 1:
            raise ConfigError(f"max_steps={self.max_steps!r} must be at least 1")
        return self

    def epsilon_schedule_obj(self):
        from .agents import EpsilonSchedule

        return EpsilonSchedule(self.epsilon_schedule, self.epsilon, self.epsilon_min,
                               self.epsilon_decay, self.epsilon_decay_episodes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


FIELD_NAMES = tuple(f.name for f in fields(TrainConfig))
_ALIASES = {"algorithm": "algo", "n_planning": "planning_steps", "planning_steps": "planning_steps"}


def _coerce(name: str, value: Any) -> Any:
    default = getattr(TrainConfig(), name)
    if value is None or isinstance(default, (dict, list)) or default is None:
        return value
    kind = type(default)
    try:
        if kind is bool:
            if isinstance(value, str):
                if value.lower() in ("true", "1", "yes"):
                    return True
                if value.lower() in ("false", "0", "no"):
                    return False
                raise ValueError
            return bool(value)
        if kind is int:
            if isinstance(value, float) and not value.is_integer():
                raise ValueError
            return int(value)
        return kind(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}={value!r} is not a valid {kind.__name__}") from None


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
        data = yaml.safe_load(p.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {str(path)!r} is not valid YAML: {str(exc).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"config file {str(path)!r} must hold a mapping")
    return data


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Flat settings from a YAML file.

    A ROS 2 parameters file (such as ``config/train.yaml``) is flattened, all
    nodes merged, and keeps only the training settings: the nodes' own keys
    (frames, timeouts, ...) are dropped, and ROS's "unset" spellings (``""``,
    and ``0`` for ``max_steps``) become None.  A ``dqn_options`` string is read
    as the YAML mapping of DQN options.
    """
    data = read_yaml_mapping(path)
    if is_ros_params(data):
        flat: dict[str, Any] = {}
        for v in data.values():
            if isinstance(v, dict):
                flat.update(v.get("ros__parameters", {}))
        return _from_ros(flat)
    return data


def _from_ros(flat: dict[str, Any]) -> dict[str, Any]:
    import yaml

    out: dict[str, Any] = {}
    for key, value in flat.items():
        if key == "dqn_options":
            key, value = "dqn", (yaml.safe_load(value) if isinstance(value, str) and value else None)
        name = _ALIASES.get(key, key)
        if name not in FIELD_NAMES:
            continue
        if value is None or value == "" or (name == "max_steps" and value == 0):
            continue            # unset: the default applies
        out[name] = value
    return out


def load_config(path: str | Path | None = None, overrides: dict[str, Any] | None = None,
                ignore_unknown: bool = False) -> TrainConfig:
    """Defaults ← YAML file ← overrides, validated."""
    values: dict[str, Any] = {}
    if path is not None:
        values.update(read_yaml(path))
    values.update({k: v for k, v in (overrides or {}).items() if v is not None})
    cfg = TrainConfig()
    for key, value in values.items():
        name = _ALIASES.get(key, key)
        if name not in FIELD_NAMES:
            if ignore_unknown:
                continue
            raise ConfigError(f"unknown setting {key!r}")
        setattr(cfg, name, _coerce(name, value))
    return cfg.validate()
