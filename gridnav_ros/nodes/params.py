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

"""Every parameter of the three nodes, and the one mapping from a parameters file to a run.

The tables here are plain data (no ``rclpy``): the nodes declare them
(:func:`gridnav_ros.nodes.common.declare_parameters`), the launcher and ``gridnav train --config``
check a YAML file against them, and ``docs/ros.md`` lists them (:func:`markdown_tables`; a test
keeps the two equal).  A :class:`ParamSpec` with ``train`` sets that
:class:`~gridnav_ros.core.training.config.TrainConfig` field -- :func:`train_config` (the nodes) and
:func:`load_params_config` (headless) map parameters onto a config through this one table --;
one without is a ROS runtime setting (frames, timeouts, QoS, stepping).  An undeclared key is an
error everywhere, values go through the one coercer (:mod:`gridnav_ros.core.base.values`), and a
bad value is a one-line :class:`~gridnav_ros.core.base.errors.ConfigError` naming it.  Only
``dynamic`` parameters may change while the node runs; the rest are ``read_only``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

from ..core.agents.exploration import EPSILON_FIELDS
from ..core.arena.config import OBSERVATIONS, ArenaConfig, is_arena_world
from ..core.base.errors import ConfigError, unknown_key_hint
from ..core.base.schema import settings_of
from ..core.base.values import coerce, is_null
from ..core.training.config import (MAX_PLANNING_STEPS, PLANNING_MODES, ROBOTS, SETTINGS, TrainConfig, make_config,
                                    read_yaml_mapping)
from ..core.worlds.rewards import REWARD_NAMES

#: Marker default of ``enable_stamped_cmd_vel``: resolved from the ROS distribution at start-up.
DISTRO_DEFAULT = "<by distro>"
#: The key of the parameters every node reads, in a ROS parameters file.
SHARED = "/**"
NODES = ("sim_node", "agent_node", "trainer_node")

KINDS = ("bool", "int", "float", "str", "cell")
#: Parameters rclpy declares on every node itself: accepted in any node's section, never mapped.
ROS_BUILTIN = ("use_sim_time", "start_type_description_service")
#: Other spellings of a parameter in a parameters file or a ``-p`` rule (the command line's names).
ALIASES = {"algo": "algorithm"}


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
    train: str | None = None        # the TrainConfig field this sets; None: a ROS runtime setting
    dynamic: bool = False           # may change at run time (ros2 param set)

    def check(self, value: Any) -> Any:
        """``value`` converted to this parameter's type, or ConfigError naming it."""
        if self.default is DISTRO_DEFAULT and value is DISTRO_DEFAULT:
            from .distro import default_stamped_cmd_vel

            value = default_stamped_cmd_vel()
        if value is None and self.default is not None:
            raise ConfigError(f"parameter {self.name} must be set")
        if self.default is None and is_null(value):
            return None             # unset, however spelt ('null' in a `ros2 param dump` of an unset one)
        value = None if value is None else coerce(value, self.kind, f"parameter {self.name}")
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

    def allowed(self) -> str:
        """The allowed values in words ('' if anything of the type goes)."""
        if self.choices:
            return " | ".join(c if c else "''" for c in self.choices)
        parts = []
        if self.minimum is not None:
            parts.append(f"{'>' if self.exclusive_minimum else '>='} {self.minimum:g}")
        if self.maximum is not None:
            parts.append(f"<= {self.maximum:g}")
        return ", ".join(parts)


def _spec(name, default, kind, description, **kw) -> ParamSpec:
    return ParamSpec(name, default, kind, description, **kw)


# ------------------------------------------------------------- shared blocks

def _world_specs() -> list[ParamSpec]:
    return [
        _spec("world", "maze25", "str", "built-in world name (`gridnav worlds`) or a map file: "
              "ASCII map or map_server YAML", train="world"),
        _spec("seed", 1, "int", "seed of the world's noise and random starts (sim) and of the "
              "agent's generator (agent)", minimum=0, train="seed"),
        _spec("start", None, "cell", "start cell [row, col]; unset: the world's own", train="start"),
        _spec("goal", None, "cell", "goal cell [row, col]; unset: the world's own", train="goal"),
    ]


def _cell_specs() -> list[ParamSpec]:
    """The agent's cells over /map: the world it learns on, which the trainer scores (both read them)."""
    return [
        _spec("cell_size", 0.0, "float", "metres per agent cell: /map downsampled to coarse cells "
              "(a whole multiple of its resolution; realtime only); 0: the map's own cells",
              minimum=0.0, train="cell_size"),
        _spec("robot_radius", 0.0, "float", "metres: an agent cell is blocked when an obstacle lies "
              "within this of its area (costmap-style inflation)", minimum=0.0, train="robot_radius"),
        _spec("unknown_blocked", True, "bool", "unknown (-1) map cells are obstacles",
              train="unknown_blocked"),
    ]


def _robot_specs() -> list[ParamSpec]:
    return [
        _spec("robot", "holonomic", "str", "robot model: holonomic (Twist linear.x/linear.y, one "
              "cell per command) or ssmr (skid-steer: linear.x and angular.z)",
              choices=ROBOTS, train="robot"),
        _spec("heading_bins", 8, "int", "ssmr: number of discrete headings", minimum=2,
              train="heading_bins"),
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
        _spec("episodes", TrainConfig.episodes, "int", "episodes to run", minimum=1, train="episodes"),
        _spec("max_steps", 0, "int", "steps before an episode is truncated; 0: the world's own "
              "(maze25: 500)", minimum=0, train="max_steps"),
        _spec("reward", "", "str", "reward function; '': the world's own",
              choices=("",) + tuple(REWARD_NAMES), train="reward"),
    ]


def _meaning(name: str) -> str:
    """What TrainConfig's setting ``name`` means (its documented line; where unset, what applies)."""
    info = SETTINGS[name]
    return info.help + (f"; unset: {info.unset}" if info.unset else "")


def _hyper_specs() -> list[ParamSpec]:
    d = TrainConfig()
    unit = dict(minimum=0.0, maximum=1.0)
    ranges = {"epsilon": unit, "epsilon_min": unit, "epsilon_decay": unit, "epsilon_decay_episodes": dict(minimum=1)}
    out = [
        _spec("alpha", d.alpha, "float", _meaning("alpha"), minimum=0.0, exclusive_minimum=True, maximum=1.0,
              train="alpha"),
        _spec("gamma", None, "float", _meaning("gamma"), minimum=0.0, maximum=1.0, train="gamma"),
    ]
    for name in EPSILON_FIELDS:         # unset: the algorithm family's own (core.agents.exploration)
        if SETTINGS[name].kind == "str":
            out.append(_spec(name, "", "str", _meaning(name).replace("; unset:", "; '':"),
                             choices=("",) + SETTINGS[name].allowed(), train=name))
        else:
            out.append(_spec(name, None, SETTINGS[name].kind, _meaning(name), train=name, **ranges[name]))
    return out + [
        _spec("planning_steps", d.planning_steps, "int", _meaning("planning_steps"), minimum=0,
              maximum=MAX_PLANNING_STEPS, train="planning_steps"),
        _spec("planning", d.planning, "str", _meaning("planning"), choices=PLANNING_MODES, train="planning"),
        _spec("q_init", d.q_init, "float", _meaning("q_init"), train="q_init"),
        _spec("dqn_options", "", "str", "DQN options as a YAML/JSON mapping, e.g. "
              "'{double: true, lr: 5.0e-4}' (see core.agents.dqn.presets)", train="dqn"),
        _spec("pg_options", "", "str", "policy-gradient options (reinforce, actor_critic, a2c, ppo) as a "
              "YAML/JSON mapping, e.g. '{preset: grid, clip_range: 0.1}' (see docs/policy_gradient.md)",
              train="pg"),
    ]


def _algorithms() -> tuple[str, ...]:
    from ..core.base.algorithms import ALGORITHMS

    return tuple(ALGORITHMS)


#: Metres per arena pixel: the 400 px arena is 4 m, its 200 px laser range 2.0 m (a power of
#: two, so the scan's ranges go through float32 metres and back bit-exact).
ARENA_SCALE = 0.01
ARENA_PREFIX = "arena_"


def _arena_specs() -> list[ParamSpec]:
    """The arena worlds' parameters (``arena``, ``arena_random``; see :mod:`gridnav_ros.core.arena.vec`).

    ``arena_<option>`` sets :class:`~gridnav_ros.core.arena.config.ArenaConfig`'s ``<option>`` (start:
    ``arena_start_x``, ``arena_start_y``) when it is set; unset, the world has its own value
    (``arena_random``: random start and phase, ±20 % speeds; the table shows the ``arena``
    world's).  Ignored in the grid worlds.
    """
    d = ArenaConfig()
    kinds = {name: info.kind for name, info in settings_of(ArenaConfig).items()}
    px = "(px; one px is arena_scale m)"
    rows = [
        ("size", "float", "side of the square arena " + px, dict(minimum=0.0, exclusive_minimum=True)),
        ("dt", "float", "seconds of one frame (sim time; realtime: the timer period)",
         dict(minimum=0.0, exclusive_minimum=True)),
        ("max_frames", "int", "frames before an episode is truncated (the seed's 3600 = 60 s)", dict(minimum=1)),
        ("frame_skip", "int", "frames of one step (one command repeated)", dict(minimum=1)),
        ("spawn_every", "int", "frames between waves of 16 obstacles", dict(minimum=1)),
        ("fast_speed", "float", "speed of the fast obstacles (px/s)", dict(minimum=0.0, exclusive_minimum=True)),
        ("slow_speed", "float", "speed of the slow obstacles (px/s)", dict(minimum=0.0, exclusive_minimum=True)),
        ("offset_period", "float", "frames of one turn of the spray pattern",
         dict(minimum=0.0, exclusive_minimum=True)),
        ("radius", "float", "radius of the robot and of every obstacle " + px,
         dict(minimum=0.0, exclusive_minimum=True)),
        ("agent_speed", "float", "the robot's speed (px/s)", dict(minimum=0.0, exclusive_minimum=True)),
        ("start_x", "float", "start x " + px + ", from the left edge", {}),
        ("start_y", "float", "start y " + px + ", from the TOP edge (the arena's y points down)", {}),
        ("survive_reward", "float", "reward per frame survived", {}),
        ("collision_reward", "float", "reward of a collision before max_frames", {}),
        ("random_start", "bool", "a seeded uniform start at least start_clearance from the centre", {}),
        ("start_clearance", "float", "random_start: distance from the centre " + px, dict(minimum=0.0)),
        ("random_phase", "bool", "the spray pattern starts at a seeded random phase", {}),
        ("speed_jitter", "float", "each obstacle's speed x U(1 - j, 1 + j), [0, 1)", dict(minimum=0.0, maximum=1.0)),
        ("action_noise", "float", "probability that a step's command is replaced by a random one of the 9 "
         "(the arena's seeded draw)", dict(minimum=0.0, maximum=1.0)),
        ("image_size", "int", "side of the camera frames (pixels)", dict(minimum=1)),
        ("beams", "int", "laser beams over 360 degrees", dict(minimum=1)),
        ("max_range", "float", "laser range " + px, dict(minimum=0.0, exclusive_minimum=True)),
        ("stack", "int", "obs scan: the last N scans in one observation", dict(minimum=1)),
        ("nearest", "int", "obs state: obstacles listed", dict(minimum=1)),
        ("time_feature", "bool", "obs scan/state: end the observation with the remaining time 1 - t/max_frames", {}),
    ]
    out = [
        _spec("obs", "scan", "str", "arena worlds: the agent's observation (scan: /scan + /odom; pixels: "
              "/camera/image_raw; state: the obstacles' true state, headless only)",
              choices=tuple(OBSERVATIONS), train="obs"),
        _spec("arena_scale", ARENA_SCALE, "float", "arena worlds: metres per arena pixel (REP-103 metres "
              "on every topic)", minimum=0.0, exclusive_minimum=True),
    ]
    for name, kind, text, kw in rows:
        value = d.start[0] if name == "start_x" else d.start[1] if name == "start_y" else getattr(d, name)
        kind = kinds.get(name, kind)
        shown = str(value).lower() if isinstance(value, bool) else repr(float(value)) if kind == "float" else value
        out.append(_spec(ARENA_PREFIX + name, None, kind, f"arena worlds: {text}; unset: the world's own "
                         f"(arena: {shown})", train="arena." + name, **kw))
    return out


def arena_options(p: Mapping[str, Any]) -> dict[str, Any]:
    """The ``cfg.arena`` options of checked parameters: every arena_* value that is set (the start from
    ``arena_start_x`` and ``arena_start_y``, the arena's default for the one not set).
    """
    out: dict[str, Any] = {}
    start = list(ArenaConfig().start)
    for name, value in p.items():
        if not name.startswith(ARENA_PREFIX) or name == "arena_scale" or value is None:
            continue
        option = name[len(ARENA_PREFIX):]
        if option in ("start_x", "start_y"):
            start["xy".index(option[-1])] = float(value)
            out["start"] = start
        else:
            out[option] = value
    return out


def _executor_spec() -> ParamSpec:
    return _spec("executor", "events", "str", "events: rclpy's EventsExecutor (C++ dispatch, "
                 "about twice as fast; experimental in rclpy), falls back to single_threaded "
                 "where missing", choices=("events", "single_threaded"))


# ---------------------------------------------------------------- the nodes

def sim_specs() -> list[ParamSpec]:
    """Parameters of ``sim_node``."""
    return _world_specs() + _robot_specs() + [
        _spec("random_start", False, "bool", "/reset_world puts the robot in a random free cell",
              train="random_start"),
        _spec("cmd_vel_timeout", 0.5, "float", "realtime: a command older than this (s) stops "
              "the robot", minimum=0.0, exclusive_minimum=True, dynamic=True),
        _spec("max_linear_speed", 0.0, "float", "speed cap (m/s); 0: twice one cell per "
              "control period", minimum=0.0, dynamic=True),
        _spec("max_angular_speed", 0.0, "float", "yaw-rate cap (rad/s); 0: twice one heading "
              "bin per control period", minimum=0.0, dynamic=True),
        _spec("map_frame", "map", "str", "frame of /map, /goal_pose and /initialpose"),
        _spec("odom_frame", "odom", "str", "frame of /odom"),
        _spec("publish_tf", True, "bool", "publish /tf and /tf_static (when tf2_msgs is installed)"),
        _spec("publish_clock", True, "bool", "publish /clock (sim time) so nodes can use_sim_time"),
        _spec("publish_image", False, "bool", "arena worlds: publish every frame as a mono8 "
              "sensor_msgs/Image on /camera/image_raw"),
        _spec("episode_seeds", "play", "str", "nav worlds: play: episode i seeded seed + i (gridnav play's "
              "episodes); train: one sequence seeded seed (gridnav train's)", choices=("play", "train")),
        _spec("recorder_wait", 0.0, "float", "lock-step: the first reset waits at most this many seconds "
              "(refused: call again) until /odom reaches recorder_node's subscription, so that its bag holds "
              "the first odometry (what gridnav_launch --record and record:=DIR set); 0: do not wait",
              minimum=0.0),
        _executor_spec(),
    ] + _arena_specs()


def agent_specs() -> list[ParamSpec]:
    """Parameters of ``agent_node``."""
    return _world_specs() + _robot_specs() + _episode_specs() + [
        _spec("algorithm", TrainConfig.algo, "str", "learning algorithm (also spelled algo, as gridnav train's "
              "--algo)", choices=_algorithms(),
              train="algo"),
        _spec("mode", "train", "str", "train: learn ε-greedily; eval: follow the loaded policy "
              "greedily without learning", choices=("train", "eval")),
        _spec("use_world", True, "bool", "take holes, cliffs, noise, reward and step limit from "
              "parameter world when its walls match /map (an OccupancyGrid cannot carry them)"),
    ] + _cell_specs() + [
        _spec("pose_topic", "odom", "str", "where the robot's pose comes from: nav_msgs/Odometry, "
              "geometry_msgs/PoseStamped or PoseWithCovarianceStamped (amcl_pose), the type its "
              "publishers have (pose_type auto)"),
        _spec("pose_type", "auto", "str", "message type of pose_topic; auto: the publishers' type",
              choices=("auto", "odometry", "pose_stamped", "pose_with_covariance")),
        _spec("map_frame", "map", "str", "the frame of /map the agent drives in: poses and goals in "
              "another frame are transformed by TF where tf2_ros is installed (an odom pose with no "
              "TF is taken as map pose, with a warning), goals refused otherwise"),
        _spec("reset_mode", "wait_for_goal", "str", "without a reset service, between episodes: "
              "wait_for_goal (the next /goal_pose starts one where the robot stands) or "
              "drive_to_start (drive to the start cell -- a random free one with random_start -- "
              "along the agent's own grid, then begin)", choices=("wait_for_goal", "drive_to_start")),
        _spec("random_start", False, "bool", "reset_mode drive_to_start: drive to a random free "
              "cell (seeded) instead of the start cell", train="random_start"),
    ] + _hyper_specs() + [
        _spec("policy", "", "str", "policy file to start from (.npz Q-table; .pt DQN); "
              "required in eval mode", train="policy"),
        _spec("policy_out", "", "str", "where to save the policy; '': the trainer's run folder "
              "(q_table.npz / policy.pt), else runs/policy-<world>-<algorithm>-s<seed>.npz"),
        _spec("save_every", 0, "int", "also save every N episodes (0: only at the end)", minimum=0,
              dynamic=True),
        _spec("checkpoint_every", 10, "int", "train, tabular: write checkpoint.npz (Q, Dyna-Q model, "
              "generators, episode count) every N episodes and on a stop signal; removed when the run "
              "completes (0: never)", minimum=0, dynamic=True),
        _spec("resume", True, "bool", "train: a checkpoint left by a killed run (in the trainer's run "
              "folder, or beside policy_out) is resumed: the episode count, ε and the generators go on"),
        _spec("odom_timeout", 1.0, "float", "odometry older than this (s, steady clock) stops "
              "the robot", minimum=0.0, exclusive_minimum=True, dynamic=True),
        _spec("reset_service", "reset_world", "str", "Trigger service that restarts an episode; "
              "'': none (real robot: one episode per /goal_pose)"),
        _spec("reset_wait", 5.0, "float", "seconds to wait for the reset service before "
              "running one episode per goal", minimum=0.0),
        _spec("recorder_wait", 0.0, "float", "before the first episode, wait at most this many seconds for "
              "recorder_node's recorder/ready, so that its bag holds the run from the start (what gridnav_launch "
              "--record and record:=DIR set); 0: do not wait", minimum=0.0),
        _spec("position_tolerance", 0.05, "float", "realtime: a move is done within this "
              "fraction of a cell of its target", minimum=0.0, exclusive_minimum=True, maximum=0.5),
        _spec("heading_tolerance", 0.05, "float", "realtime: a turn is done within this "
              "fraction of a heading bin", minimum=0.0, exclusive_minimum=True, maximum=0.5),
        _spec("step_timeout", 0.0, "float", "realtime: seconds (ROS time) before an unfinished "
              "move counts as blocked; 0: 5 control periods (more under a speed cap)", minimum=0.0,
              dynamic=True),
        _spec("execution", "model", "str", "realtime: how a grid action is driven -- model: the "
              "robot model's commands (holonomic: linear.x/linear.y; ssmr: skid-steer); diff_drive: "
              "turn to the next cell, then drive to it (linear.x and angular.z only: a TurtleBot-like "
              "base runs a holonomic-grid policy)", choices=("model", "diff_drive")),
        _spec("max_linear_speed", 0.0, "float", "realtime: the base's speed limit (m/s); 0: one cell "
              "per control period", minimum=0.0),
        _spec("max_angular_speed", 0.0, "float", "realtime: the base's yaw-rate limit (rad/s); 0: one "
              "heading bin (diff_drive: a quarter turn) per control period", minimum=0.0),
        _spec("max_linear_accel", 0.0, "float", "realtime: acceleration limit (m/s²); 0: none",
              minimum=0.0),
        _spec("max_angular_accel", 0.0, "float", "realtime: angular acceleration limit (rad/s²); "
              "0: none", minimum=0.0),
        _spec("stuck_after", 3, "int", "realtime: the same move timing out without progress this "
              "many times in a row ends the episode as stuck (in eval also the same move the map blocks; "
              "0: never)", minimum=0, dynamic=True),
        _spec("status_period", 5.0, "float", "seconds between 'still waiting for ...' messages "
              "while the agent cannot start; 0: never", minimum=0.0, dynamic=True),
        _spec("visualize", True, "bool", "publish /policy_markers, /value_map, /greedy_path (at an "
              "episode's end) and /trajectory (while it runs) for RViz", dynamic=True),
        _spec("viz_period", 1.0, "float", "at most one policy view and one /trajectory per this many "
              "seconds (steady clock); the last episode's is always published", minimum=0.0, dynamic=True),
        _executor_spec(),
    ] + _arena_specs()


def trainer_specs() -> list[ParamSpec]:
    """Parameters of ``trainer_node``."""
    return _world_specs() + _cell_specs() + [
        _spec("robot", "holonomic", "str", "robot model of the sim (for optimal_steps)",
              choices=ROBOTS, train="robot"),
        _spec("heading_bins", 8, "int", "ssmr: number of discrete headings", minimum=2,
              train="heading_bins"),
        _spec("episodes", TrainConfig.episodes, "int", "stop after this many episodes", minimum=1,
              train="episodes"),
        _spec("algorithm", TrainConfig.algo, "str", "algorithm name for the run folder and "
              "records (the agent's own report wins)", choices=_algorithms(), train="algo"),
        _spec("window", 100, "int", "moving window of success_rate and mean_return", minimum=1,
              train="window"),
        _spec("out", "runs", "str", "base folder of run folders", train="out"),
        _spec("run_dir", "", "str", "run folder; '': <out>/<world>-<algorithm>-s<seed>-<UTC time>",
              train="run_dir"),
        _spec("plot", True, "bool", "write curves.png at the end (needs Pillow)", train="plot",
              dynamic=True),
        _spec("tensorboard", "", "str", "folder of TensorBoard runs: the records also go, as scalars "
              "(docs/tensorboard.md), to <tensorboard>/<run folder name>; '': none", train="tensorboard"),
        _spec("print_stats", True, "bool", "print each /episode_stats JSON line on stdout",
              dynamic=True),
        _spec("idle_timeout", 300.0, "float", "give up (exit 1, naming the node that went quiet) "
              "after this many seconds without an episode result; 0: wait forever (a robot waiting "
              "for goals)", minimum=0.0, dynamic=True),
        _spec("finish_timeout", 10.0, "float", "seconds to wait for the agent to save its policy",
              minimum=0.0, dynamic=True),
        _spec("resume", False, "bool", "continue the records already in run_dir (a trainer killed and "
              "started again) instead of refusing the folder"),
        _executor_spec(),
    ] + _arena_specs()[:1]


NODE_SPECS = {"sim_node": sim_specs, "agent_node": agent_specs, "trainer_node": trainer_specs}


def validate(specs: Iterable[ParamSpec], values: Mapping[str, Any], node: str = "",
             unknown: bool = False) -> dict[str, Any]:
    """Checked values of every parameter in ``specs`` (defaults fill what ``values`` lacks).

    With ``unknown`` true, a key of ``values`` that no spec declares is an error.  A key may be
    an alias (:data:`ALIASES`: ``algo`` for ``algorithm``).
    """
    specs = list(specs)
    names = {s.name for s in specs}
    values = canonical_params(values)
    if unknown:
        for key in values:
            if key not in names and key not in ROS_BUILTIN:
                where = f" of {node}" if node else ""
                raise ConfigError(f"unknown parameter {key!r}{where}{unknown_key_hint(key, names)}")
    for key in ROS_BUILTIN:
        if key in values:
            coerce(values[key], "bool", f"parameter {key}")
    return {s.name: s.check(values.get(s.name, s.default)) for s in specs}


def canonical_params(values: Mapping[str, Any]) -> dict[str, Any]:
    """``values`` with every alias (:data:`ALIASES`) replaced by its parameter's name; an alias and its
    parameter given different values is a ConfigError.
    """
    out: dict[str, Any] = {}
    for key, value in values.items():
        name = ALIASES.get(key, key)
        if name != key and name in values and values[name] != value:
            raise ConfigError(f"parameter {key}={value!r} and {name}={values[name]!r} name the same parameter")
        out[name] = value
    return out


def train_config(p: Mapping[str, Any], specs: Iterable[ParamSpec] | None = None) -> TrainConfig:
    """The :class:`TrainConfig` a node's checked parameters describe (validated).

    Every spec with a ``train`` field sets it when set; ROS's "unset" spellings (None,
    ``''``, and ``0`` for ``max_steps`` and ``cell_size``) leave the setting unset.
    """
    return make_config(_options_parsed(_train_values(p, specs)))


def world_family(world: Any) -> str:
    """``arena``, ``nav`` or ``grid``: the family of nodes that run ``world`` (a map or a built-in grid world: grid)."""
    from ..core.nav.stages import STAGES

    return "arena" if is_arena_world(world) else "nav" if world in STAGES else "grid"


def _train_values(p: Mapping[str, Any], specs: Iterable[ParamSpec] | None = None) -> dict[str, Any]:
    by_name = {s.name: s for s in (specs if specs is not None else _all_specs())}
    out: dict[str, Any] = {}
    arena = is_arena_world(p.get("world"))
    if arena:
        options = arena_options({k: v for k, v in p.items() if k in by_name})
        if options:
            out["arena"] = options
    for name, value in p.items():
        spec = by_name.get(name)
        if spec is None or spec.train is None or spec.train.startswith("arena."):
            continue
        if spec.train == "obs" and not arena:
            continue            # a setting of the arena worlds only
        if spec.train != "world" and (value is None or value == "" or
                                      (name in ("max_steps", "cell_size") and value == 0)):
            continue            # unset: the config's default applies
        out[spec.train] = value
    return out


def _options_parsed(values: Mapping[str, Any]) -> dict[str, Any]:
    """The settings with ``dqn_options`` and ``pg_options`` read as YAML mappings."""
    import yaml

    values = dict(values)
    for key, param in (("dqn", "dqn_options"), ("pg", "pg_options")):
        if key in values and isinstance(values[key], str):
            try:
                opts = yaml.safe_load(values[key])
            except yaml.YAMLError:
                opts = None
            if not isinstance(opts, dict):
                raise ConfigError(f"parameter {param}={values[key]!r} must be a YAML mapping")
            values[key] = opts
    return values


def _all_specs() -> list[ParamSpec]:
    seen: dict[str, ParamSpec] = {}
    for factory in NODE_SPECS.values():
        for s in factory():
            seen.setdefault(s.name, s)
    return list(seen.values())


# ------------------------------------------------------------ parameter files

def params_file_mapping(path: str | Path) -> dict[str, Any]:
    """The top-level mapping of a ROS parameters file; ConfigError if it is unreadable, not YAML, not a
    mapping or empty (``gridnav train --config`` and every node refuse such a file alike).
    """
    data = read_yaml_mapping(path)
    if not data:
        raise ConfigError(f"config file {str(path)!r} is empty: not a ROS parameters file")
    return data


def read_params_file(path: str | Path, nodes: Iterable[str] | None = NODES) -> dict[str, dict[str, Any]]:
    """``{node or '/**': {param: value}}`` of a ROS parameters file.

    Every top-level entry must hold exactly one ``ros__parameters`` mapping.
    With ``nodes`` (default: the three gridnav nodes), a section for any other
    node is an error; with ``nodes=None`` other sections are kept as they are
    (a robot's shared file may configure other nodes too).  A node name may be
    written with or without its leading ``/``.
    """
    data = params_file_mapping(path)
    known = None if nodes is None else tuple(nodes)
    out: dict[str, dict[str, Any]] = {}
    for name, section in data.items():
        key = str(name).lstrip("/") or SHARED
        key = SHARED if key in ("**", SHARED) else key
        if not isinstance(section, dict) or set(section) != {"ros__parameters"} or \
                not isinstance(section["ros__parameters"], dict):
            raise ConfigError(f"config file {str(path)!r}: {name!r} must hold only a "
                              "ros__parameters mapping (is it a ROS parameters file?)")
        if known is not None and key != SHARED and key not in known:
            raise ConfigError(f"config file {str(path)!r}: unknown node {name!r} "
                              f"(nodes: {', '.join(known)}, or /** for all)")
        try:
            out.setdefault(key, {}).update(canonical_params(section["ros__parameters"]))
        except ConfigError as exc:
            raise ConfigError(f"config file {str(path)!r}: {name!r}: {exc}") from None
    return out


def effective(params: Mapping[str, Mapping[str, Any]], node: str) -> dict[str, Any]:
    """What ``node`` gets from a parameters file: the /** values it declares, then its own section."""
    declared = {s.name for s in NODE_SPECS[node]()} | set(ROS_BUILTIN)
    out = {k: v for k, v in params.get(SHARED, {}).items() if k in declared}
    out.update(params.get(node, {}))
    return out


def check_params(params: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Every node's checked parameters; ConfigError (one line) on the first bad or unknown one."""
    known = {s.name for s in _all_specs()} | set(ROS_BUILTIN)
    for key in params.get(SHARED, {}):
        if key not in known:
            raise ConfigError(f"unknown parameter {key!r} under /** (no node declares it"
                              f"{unknown_key_hint(key, known)[1:]}")
    checked = {}
    for node in NODES:
        try:
            values = validate(NODE_SPECS[node](), effective(params, node), unknown=True)
            train_config(values, NODE_SPECS[node]())     # what the core checks (ε schedule, ...)
        except ConfigError as exc:
            raise ConfigError(f"{node}: {exc}") from None
        checked[node] = values
    agent, trainer = checked["agent_node"], checked["trainer_node"]
    scored = trainer["world"] and world_family(trainer["world"]) == "grid"    # on the trainer's copy of the world
    for name in [s.name for s in _cell_specs()] if scored else []:
        if agent[name] != trainer[name]:
            raise ConfigError(f"agent_node has {name}={agent[name]!r}, trainer_node {trainer[name]!r}: the trainer "
                              "scores the cells the agent learns on; set it under /**")
    return checked


#: The training settings ``gridnav train`` takes from the simulator and the trainer; the
#: rest are the agent's (the learner the headless run stands in for).
_FROM_NODE = {"random_start": "sim_node", "window": "trainer_node", "out": "trainer_node",
              "run_dir": "trainer_node", "plot": "trainer_node", "tensorboard": "trainer_node"}
#: Settings that every node of a run must agree on, where two nodes are given them.
_AGREE = ("world", "seed", "robot", "heading_bins", "start", "goal", "episodes", "obs")


def training_settings(params: Mapping[str, Mapping[str, Any]], where: str = "") -> dict[str, Any]:
    """The :class:`TrainConfig` settings a ROS parameters file describes, for ``gridnav train``.

    Every node's section is checked (:func:`check_params`: an unknown key is an
    error), then each training setting is taken from the agent's parameters
    (the learner), except the simulator's ``random_start`` and the trainer's
    run-folder settings.  Two nodes given different values of a setting they
    must share (``seed`` under sim_node and agent_node, say) are an error: a
    headless run has one world and one agent.  ROS runtime parameters (frames,
    timeouts, stepping, ...) do not change what is learned and are not mapped.
    """
    checked = check_params(params)
    for name in _AGREE:
        given = {node: effective(params, node)[name] for node in NODES
                 if name in effective(params, node)}
        if len({repr(_agreement_key(name, v)) for v in given.values()}) > 1:
            shown = ", ".join(f"{node} {v!r}" for node, v in given.items())
            raise ConfigError(f"config file {where!r}: the nodes disagree on {name} ({shown}); "
                              "a headless run has one")
    out = _train_values(checked["agent_node"], NODE_SPECS["agent_node"]())
    for name, node in _FROM_NODE.items():
        values = _train_values(checked[node], NODE_SPECS[node]())
        if name in values:
            out[name] = values[name]
    return out


def _agreement_key(name: str, value: Any) -> Any:
    from ..core.base.schema import coerce_value, defaults_of

    try:
        return coerce_value(SETTINGS[name], value, name, defaults_of(TrainConfig)[name])
    except ConfigError:
        return value


def load_params_config(path: str | Path, overrides: Mapping[str, Any] | None = None) -> TrainConfig:
    """``gridnav train --config``: a flat settings file or a ROS parameters file, then ``overrides``."""
    from ..core.training.config import is_ros_params

    data = read_yaml_mapping(path)
    if is_ros_params(data):
        data = _options_parsed(training_settings(read_params_file(path), str(path)))
    return make_config(data, dict(overrides or {}))


# ----------------------------------------------------------------- the docs

def markdown_tables() -> str:
    """The parameter tables of ``docs/ros.md`` (one per node), generated from the specs."""
    parts = []
    for node, factory in NODE_SPECS.items():
        rows = ["| parameter | type | default | allowed | run time | meaning |",
                "|---|---|---|---|---|---|"]
        for s in factory():
            rows.append(f"| `{s.name}` | {s.kind} | `{_shown_default(s)}` | {s.allowed()} | "
                        f"{'settable' if s.dynamic else 'read-only'} | {s.description} |")
        parts.append(f"### {node}\n\n" + "\n".join(rows))
    return "\n\n".join(parts) + "\n"


def _shown_default(s: ParamSpec) -> str:
    if s.default is DISTRO_DEFAULT:
        return "by distro"
    if s.default is None:
        return "unset"
    if isinstance(s.default, bool):
        return "true" if s.default else "false"
    if isinstance(s.default, float) and math.isfinite(s.default):
        return repr(s.default)
    return str(s.default) if s.default != "" else "''"


if __name__ == "__main__":      # python -m gridnav_ros.nodes.params > tables for docs/ros.md
    print(markdown_tables(), end="")
