"""Every parameter of the three nodes: name, default, meaning and validation.

The tables here are plain data (no ``rclpy``), so the nodes declare them
(:func:`gridnav_ros.nodes.common.declare_parameters`), the launcher checks a
YAML file against them before it starts anything, and ``docs/ros.md`` lists
them.  A bad value raises :class:`~gridnav_ros.core.errors.ConfigError` with a
one-line message naming the parameter; the nodes print it and exit with
status 2.

Values are declared with dynamic typing and checked here, so ``1`` is a valid
``control_period`` (an int where a double is expected) and ``seed: "abc"`` is
reported as "parameter seed='abc' must be an integer" instead of an rclpy
traceback.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping

from ..core.config import TrainConfig
from ..core.errors import ConfigError
from ..core.rewards import REWARD_NAMES

#: Marker default of ``enable_stamped_cmd_vel``: resolved from the ROS distribution at start-up.
DISTRO_DEFAULT = "<by distro>"

KINDS = ("bool", "int", "float", "str", "cell")


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: ``kind`` is bool | int | float | str | cell ([row, col] or unset)."""

    name: str
    default: Any
    kind: str
    description: str
    choices: tuple[str, ...] = ()
    minimum: float | None = None
    exclusive_minimum: bool = False
    maximum: float | None = None

    def check(self, value: Any) -> Any:
        """``value`` converted to this parameter's type, or ConfigError naming it."""
        value = _coerce(self, value)
        if value is None:
            return None
        if self.choices and value not in self.choices:
            shown = ", ".join(repr(c) if c == "" else c for c in self.choices)
            raise ConfigError(f"parameter {self.name}={value!r} is not one of: {shown}")
        if self.kind in ("int", "float"):
            low, high = self.minimum, self.maximum
            if low is not None and (value <= low if self.exclusive_minimum else value < low):
                raise ConfigError(f"parameter {self.name}={value!r} must be "
                                  f"{'>' if self.exclusive_minimum else '>='} {low:g}")
            if high is not None and value > high:
                raise ConfigError(f"parameter {self.name}={value!r} must be <= {high:g}")
        return value


def _coerce(spec: ParamSpec, value: Any) -> Any:
    name, kind = spec.name, spec.kind
    if value is None:
        if spec.default is None:
            return None
        raise ConfigError(f"parameter {name} must be set")
    if kind == "bool":
        if isinstance(value, bool):
            return value
        raise ConfigError(f"parameter {name}={value!r} must be true or false")
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"parameter {name}={value!r} must be an integer")
        if isinstance(value, float) and not value.is_integer():
            raise ConfigError(f"parameter {name}={value!r} must be an integer")
        return int(value)
    if kind == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"parameter {name}={value!r} must be a number")
        if not math.isfinite(value):
            raise ConfigError(f"parameter {name}={value!r} must be finite")
        return float(value)
    if kind == "str":
        if isinstance(value, str):
            return value
        raise ConfigError(f"parameter {name}={value!r} must be a string")
    if kind == "cell":
        try:
            cell = [v for v in value]
        except TypeError:
            cell = None
        if not cell:
            if cell == []:
                return None
            raise ConfigError(f"parameter {name}={value!r} must be a cell [row, col]")
        if len(cell) != 2 or any(isinstance(v, bool) or not isinstance(v, int) or v < 0 for v in cell):
            raise ConfigError(f"parameter {name}={list(cell)!r} must be a cell [row, col] "
                              "of two non-negative integers")
        return [int(cell[0]), int(cell[1])]
    raise AssertionError(f"unknown parameter kind {kind!r}")


def _spec(name, default, kind, description, **kw) -> ParamSpec:
    return ParamSpec(name, default, kind, description, **kw)


# ------------------------------------------------------------- shared blocks

def _world_specs() -> list[ParamSpec]:
    return [
        _spec("world", "maze25", "str", "built-in world name (`gridnav worlds`) or a map file: "
              "ASCII map or map_server YAML"),
        _spec("seed", 1, "int", "seed of the world's noise and random starts (sim) and of the "
              "agent's generator (agent)", minimum=0),
        _spec("start", None, "cell", "start cell [row, col]; unset: the world's own"),
        _spec("goal", None, "cell", "goal cell [row, col]; unset: the world's own"),
    ]


def _robot_specs() -> list[ParamSpec]:
    return [
        _spec("robot", "holonomic", "str", "robot model: holonomic (Twist linear.x/linear.y, one "
              "cell per command) or ssmr (skid-steer: linear.x and angular.z)",
              choices=("holonomic", "ssmr")),
        _spec("heading_bins", 8, "int", "ssmr: number of discrete headings", minimum=2),
        _spec("control_period", 1.0, "float", "seconds one action takes: one grid move or one "
              "heading bin (sim time in lockstep)", minimum=0.0, exclusive_minimum=True),
        _spec("stepping", "lockstep", "str", "lockstep: each /cmd_vel is one control period "
              "of sim time; realtime: a timer applies the latest command every control period",
              choices=("lockstep", "realtime")),
        _spec("enable_stamped_cmd_vel", DISTRO_DEFAULT, "bool", "/cmd_vel is TwistStamped "
              "instead of Twist (default: true from Kilted on, false on Jazzy and older)"),
        _spec("base_frame", "base_link", "str", "robot body frame (REP-105)"),
    ]


def _episode_specs() -> list[ParamSpec]:
    return [
        _spec("episodes", TrainConfig.episodes, "int", "episodes to run", minimum=1),
        _spec("max_steps", 0, "int", "steps before an episode is truncated; 0: the world's own "
              "(maze25: 500)", minimum=0),
        _spec("reward", "", "str", "reward function; '': the world's own",
              choices=("",) + tuple(REWARD_NAMES)),
    ]


def _hyper_specs() -> list[ParamSpec]:
    d = TrainConfig()
    return [
        _spec("alpha", d.alpha, "float", "learning rate, (0, 1]", minimum=0.0,
              exclusive_minimum=True, maximum=1.0),
        _spec("gamma", d.gamma, "float", "discount factor, [0, 1]", minimum=0.0, maximum=1.0),
        _spec("epsilon", d.epsilon, "float", "initial exploration rate ε", minimum=0.0, maximum=1.0),
        _spec("epsilon_min", d.epsilon_min, "float", "floor of ε", minimum=0.0, maximum=1.0),
        _spec("epsilon_decay", d.epsilon_decay, "float", "ε factor per episode (exponential)",
              minimum=0.0, maximum=1.0),
        _spec("epsilon_schedule", d.epsilon_schedule, "str", "ε schedule",
              choices=("exponential", "linear", "constant")),
        _spec("epsilon_decay_episodes", d.epsilon_decay_episodes, "int",
              "episodes of the linear schedule", minimum=1),
        _spec("planning_steps", d.planning_steps, "int", "Dyna-Q planning steps per real step",
              minimum=0),
        _spec("planning", d.planning, "str", "Dyna-Q planning: vectorized or sequential",
              choices=("vectorized", "sequential")),
        _spec("q_init", d.q_init, "float", "initial Q value"),
        _spec("dqn_options", "", "str", "DQN options as a YAML/JSON mapping, e.g. "
              "'{double: true, lr: 5.0e-4}' (see core.dqn)"),
    ]


def _algorithms() -> tuple[str, ...]:
    from ..core.factory import ALGORITHMS

    return tuple(ALGORITHMS)


# ---------------------------------------------------------------- the nodes

def sim_specs() -> list[ParamSpec]:
    """Parameters of ``sim_node``."""
    return _world_specs() + _robot_specs() + [
        _spec("random_start", False, "bool", "/reset_world puts the robot in a random free cell"),
        _spec("cmd_vel_timeout", 0.5, "float", "realtime: a command older than this (s) stops "
              "the robot", minimum=0.0, exclusive_minimum=True),
        _spec("max_linear_speed", 0.0, "float", "speed cap (m/s); 0: twice one cell per "
              "control period", minimum=0.0),
        _spec("max_angular_speed", 0.0, "float", "yaw-rate cap (rad/s); 0: twice one heading "
              "bin per control period", minimum=0.0),
        _spec("map_frame", "map", "str", "frame of /map, /goal_pose and /initialpose"),
        _spec("odom_frame", "odom", "str", "frame of /odom"),
        _spec("publish_tf", True, "bool", "publish /tf and /tf_static (when tf2_msgs is installed)"),
        _spec("publish_clock", True, "bool", "publish /clock (sim time) so nodes can use_sim_time"),
        _executor_spec(),
    ]


def agent_specs() -> list[ParamSpec]:
    """Parameters of ``agent_node``."""
    return _world_specs() + _robot_specs() + _episode_specs() + [
        _spec("algorithm", TrainConfig.algo, "str", "learning algorithm", choices=_algorithms()),
        _spec("mode", "train", "str", "train: learn ε-greedily; eval: follow the loaded policy "
              "greedily without learning", choices=("train", "eval")),
        _spec("use_world", True, "bool", "take holes, cliffs, noise, reward and step limit from "
              "parameter world when its walls match /map (an OccupancyGrid cannot carry them)"),
    ] + _hyper_specs() + [
        _spec("policy", "", "str", "policy file to start from (.npz Q-table; .pt DQN); "
              "required in eval mode"),
        _spec("policy_out", "", "str", "where to save the policy; '': the trainer's run folder "
              "(q_table.npz / policy.pt), else runs/policy-<world>-<algorithm>-s<seed>.npz"),
        _spec("save_every", 0, "int", "also save every N episodes (0: only at the end)", minimum=0),
        _spec("odom_timeout", 1.0, "float", "odometry older than this (s) stops the robot",
              minimum=0.0, exclusive_minimum=True),
        _spec("reset_service", "reset_world", "str", "Trigger service that restarts an episode; "
              "'': none (real robot: one episode per /goal_pose)"),
        _spec("reset_wait", 5.0, "float", "seconds to wait for the reset service before "
              "running one episode per goal", minimum=0.0),
        _spec("position_tolerance", 0.05, "float", "realtime: a move is done within this "
              "fraction of a cell of its target", minimum=0.0, exclusive_minimum=True, maximum=0.5),
        _spec("heading_tolerance", 0.05, "float", "realtime: a turn is done within this "
              "fraction of a heading bin", minimum=0.0, exclusive_minimum=True, maximum=0.5),
        _spec("step_timeout", 0.0, "float", "realtime: seconds before an unfinished move counts "
              "as blocked; 0: 5 control periods", minimum=0.0),
        _executor_spec(),
    ]


def trainer_specs() -> list[ParamSpec]:
    """Parameters of ``trainer_node``."""
    return _world_specs() + [
        _spec("robot", "holonomic", "str", "robot model of the sim (for optimal_steps)",
              choices=("holonomic", "ssmr")),
        _spec("heading_bins", 8, "int", "ssmr: number of discrete headings", minimum=2),
        _spec("episodes", TrainConfig.episodes, "int", "stop after this many episodes", minimum=1),
        _spec("algorithm", TrainConfig.algo, "str", "algorithm name for the run folder and "
              "records (the agent's own report wins)"),
        _spec("window", 100, "int", "moving window of success_rate and mean_return", minimum=1),
        _spec("out", "runs", "str", "base folder of run folders"),
        _spec("run_dir", "", "str", "run folder; '': <out>/<world>-<algorithm>-s<seed>-<UTC time>"),
        _spec("plot", True, "bool", "write curves.png at the end (needs matplotlib)"),
        _spec("print_stats", True, "bool", "print each /episode_stats JSON line on stdout"),
        _spec("idle_timeout", 0.0, "float", "give up (exit 1) after this many seconds without "
              "an episode result; 0: wait forever", minimum=0.0),
        _spec("finish_timeout", 10.0, "float", "seconds to wait for the agent to save its policy",
              minimum=0.0),
        _executor_spec(),
    ]


def _executor_spec() -> ParamSpec:
    return _spec("executor", "events", "str", "events: rclpy's EventsExecutor (C++ dispatch, "
                 "about twice as fast; experimental in rclpy), falls back to single_threaded "
                 "where missing", choices=("events", "single_threaded"))


NODE_SPECS = {"sim_node": sim_specs, "agent_node": agent_specs, "trainer_node": trainer_specs}


def validate(specs: Iterable[ParamSpec], values: Mapping[str, Any], node: str = "",
             unknown: bool = False) -> dict[str, Any]:
    """Checked values of every parameter in ``specs`` (defaults fill what ``values`` lacks).

    With ``unknown`` true, a key of ``values`` that no spec declares is an error.
    """
    specs = list(specs)
    names = {s.name for s in specs}
    if unknown:
        for key in values:
            if key not in names:
                where = f" of {node}" if node else ""
                raise ConfigError(f"unknown parameter {key!r}{where} (known: {', '.join(sorted(names))})")
    out = {}
    for s in specs:
        value = values.get(s.name, s.default)
        if value is DISTRO_DEFAULT:
            from .distro import default_stamped_cmd_vel

            value = default_stamped_cmd_vel()
        out[s.name] = s.check(value)
    return out


def train_config(p: Mapping[str, Any]) -> TrainConfig:
    """The :class:`TrainConfig` a node's checked parameters describe (validated)."""
    import yaml

    cfg = TrainConfig()
    cfg.world = p["world"]
    cfg.seed = p["seed"]
    cfg.start = p.get("start")
    cfg.goal = p.get("goal")
    cfg.random_start = bool(p.get("random_start", False))
    if "episodes" in p:
        cfg.episodes = p["episodes"]
    if p.get("max_steps"):
        cfg.max_steps = p["max_steps"]
    if p.get("reward"):
        cfg.reward = p["reward"]
    if "algorithm" in p:
        cfg.algo = p["algorithm"]
    for name in ("alpha", "gamma", "epsilon", "epsilon_min", "epsilon_decay", "epsilon_schedule",
                 "epsilon_decay_episodes", "planning_steps", "planning", "q_init"):
        if name in p:
            setattr(cfg, name, p[name])
    if p.get("dqn_options"):
        try:
            opts = yaml.safe_load(p["dqn_options"])
        except yaml.YAMLError:
            opts = None
        if not isinstance(opts, dict):
            raise ConfigError(f"parameter dqn_options={p['dqn_options']!r} must be a YAML mapping")
        cfg.dqn = opts
    if p.get("policy"):
        cfg.policy = p["policy"]
    return cfg.validate()
