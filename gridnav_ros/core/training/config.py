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

"""The training configuration: one frozen, validated :class:`TrainConfig`, the schema every reader shares.

The CLI's flags, flat YAML files, ROS parameters files and the nodes' parameters, sweep files and
a run folder's ``config.json`` all become a TrainConfig through :func:`make_config`, which merges
the defaults and each mapping of settings in turn and checks every value once, before any world
or agent is built (a one-line :class:`~gridnav_ros.core.base.errors.ConfigError`).  Each field is a
:func:`~gridnav_ros.core.base.schema.setting`, from which the flags and help are generated.  The
shared settings ``gamma`` and ε are None unless set ("the agent's own"); how the layers and the
DQN, PG and arena options merge, and the two file forms: docs/config.md.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..agents.dqn.presets import coerce_options as coerce_dqn_options
from ..agents.dqn.presets import make_config as make_dqn_config
from ..agents.exploration import EPSILON_DEFAULTS, EPSILON_FIELDS, EpsilonConfig, epsilon_defaults
from ..agents.pg.presets import MAX_ENVS, coerce_pg_options, make_pg_config
from ..agents.tabular import DEFAULT_PLANNING, PLANNING_MODES
from ..arena.config import ARENA_WORLDS, OBSERVATIONS, ArenaConfig, coerce_arena_options
from ..base.algorithms import ALGORITHMS, PG_ALGORITHMS
from ..base.errors import ConfigError, check_range
from ..base.schema import canonical_key, coerce_value, setting, settings_of
from ..worlds.rewards import REWARD_NAMES

ROBOTS = ("holonomic", "ssmr")
#: The most Dyna-Q planning steps per real step (vectorised planning holds arrays of this length).
MAX_PLANNING_STEPS = 1_000_000
#: The tabular agents' discount when ``gamma`` is not set (the thesis's, seed 003 table 3.1).
TABULAR_GAMMA = 0.9
#: The tabular step size when ``alpha`` is not set: the thesis's, and SARSA's own (its target samples the next
#: action: at 0.8 each sample overwrites the estimate; docs/tabular.md).
TABULAR_ALPHA, SARSA_ALPHA = 0.8, 0.3
#: The option mappings: each is the options of a sub-config, merged key by key over the layers.
OPTION_MAPPINGS = ("dqn", "pg", "arena")
#: The preset a DQN or policy-gradient run starts from where none is given: outside the arena worlds, in them,
#: and in them on pixels.
DEFAULT_PRESETS = {"dqn": ("default", "arena", "seed004"), "pg": ("default", "arena", "arena")}


def _world_names() -> tuple[str, ...]:
    from ..worlds.registry import WORLD_NAMES

    return WORLD_NAMES + tuple(ARENA_WORLDS)


_EPS = settings_of(EpsilonConfig)
_EPS_UNSET = "the algorithm family's: tabular {t}{s}, dqn {d}"


def _eps(name: str) -> Any:
    info = _EPS[name]
    tabular, sarsa, dqn = (getattr(epsilon_defaults(a), name) for a in ("q_learning", "sarsa", "dqn"))
    return setting(None, info.kind, info.help, choices=info.choices, noun=info.noun, group="agent",
                   unset=_EPS_UNSET.format(t=tabular, s="" if sarsa == tabular else f" (sarsa {sarsa})", d=dqn))


@dataclass(frozen=True)
class TrainConfig:
    """Settings of one training run (headless or over ROS); every field is documented where it is declared.

    Made through :func:`make_config` (or directly, with values of the right kinds), it is
    validated when made; the resolved options of its agent and arena are
    :attr:`epsilon_config`, :attr:`step_size`, :attr:`discount`, :attr:`dqn_config`, :attr:`pg_config` and
    :attr:`arena_config` (see the module docstring).
    """

    # the world
    world: str = setting("maze25", "str", "built-in world (gridnav worlds), arena world, or a map file (ASCII "
                         "or map_server YAML)", choices=_world_names, closed=False, group="world")
    env: str | None = setting(None, "str", "a Gymnasium environment id instead of a world (e.g. FrozenLake-v1)",
                              unset="none (a world)", group="world")
    reward: str | None = setting(None, "str", "reward function", choices=REWARD_NAMES, unset="the world's own",
                                 group="world")
    max_steps: int | None = setting(None, "int", "steps per episode before truncation",
                                    unset="the world's own (maze25: 500)", group="world")
    random_start: bool = setting(False, "bool", "start each episode in a random free cell", group="world")
    start: tuple[int, int] | None = setting(None, "cell", "start cell [row, col]", unset="the world's own",
                                            group="world", metavar=("ROW", "COL"))
    goal: tuple[int, int] | None = setting(None, "cell", "goal cell [row, col]", unset="the world's own",
                                           group="world", metavar=("ROW", "COL"))
    robot: str | None = setting(None, "str", "holonomic (grid moves) or ssmr (the skid-steer robot)",
                                choices=ROBOTS, unset="the world's own (holonomic; ssmr_maze25: ssmr)",
                                group="world")
    heading_bins: int = setting(8, "int", "ssmr: discrete headings", group="world")
    cell_size: float | None = setting(None, "float", "learn on coarse cells of M metres over the map (a whole "
                                      "multiple of its resolution), as agent_node's cell_size does",
                                      unset="the map's own cells", group="world", metavar="M")
    robot_radius: float = setting(0.0, "float", "with cell_size: inflate obstacles by the robot's radius (m)",
                                  group="world", metavar="M")
    unknown_blocked: bool = setting(True, "bool", "map_server maps: unknown cells are obstacles",
                                    flag="--unknown-free", group="world")
    # the arena worlds
    obs: str | None = setting(None, "str", "arena worlds: the agent's observation", choices=OBSERVATIONS,
                              unset="scan", noun="arena observation", group="arena")
    arena: dict[str, Any] = setting(None, "mapping", "arena parameters (core.arena.config.ArenaConfig), e.g. "
                                    "--arena radius=6 --arena beams=64", factory=dict, group="arena",
                                    metavar="KEY=VALUE")
    num_envs: int = setting(16, "int", "arena worlds: arenas stepped together", flag="--envs", group="arena",
                            metavar="K")
    workers: int = setting(0, "int", "arena worlds: step the arenas in N worker processes (seed 004's parallel "
                           "actors; 0: in this process)", group="arena", metavar="N")
    eval_episodes: int = setting(100, "int", "arena worlds: greedy evaluation episodes after training (0: none)",
                                 group="arena", metavar="N")
    # the agent
    algo: str = setting("dyna_q", "str", "the learning algorithm", choices=ALGORITHMS, aliases=("algorithm",),
                        noun="algorithm", group="agent")
    episodes: int = setting(1000, "int", "episodes to train", group="agent")
    total_timesteps: int | None = setting(None, "int", "also stop after N env steps, of all the environments "
                                          "together (SB3's total_timesteps), whichever comes first; a tabular agent "
                                          "in one world ends the episode that crosses N", unset="no step budget",
                                          group="agent", metavar="N")
    seed: int = setting(1, "int", "seed of the world and the agent", group="agent")
    alpha: float | None = setting(None, "float", "tabular learning rate, (0, 1]", group="agent",
                                  unset=f"the algorithm's own: {TABULAR_ALPHA}, sarsa {SARSA_ALPHA}")
    gamma: float | None = setting(None, "float", "discount factor, [0, 1]", group="agent",
                                  unset=f"the agent's own: tabular {TABULAR_GAMMA}, DQN and PG their preset's")
    epsilon: float | None = _eps("epsilon")
    epsilon_min: float | None = _eps("epsilon_min")
    epsilon_decay: float | None = _eps("epsilon_decay")
    epsilon_schedule: str | None = _eps("epsilon_schedule")
    epsilon_decay_episodes: int | None = _eps("epsilon_decay_episodes")
    planning_steps: int = setting(100, "int", "Dyna-Q planning steps n per real step", aliases=("n_planning",),
                                  group="agent")
    planning: str = setting(DEFAULT_PLANNING, "str", "Dyna-Q planning order (sequential: the textbook loop)",
                            choices=PLANNING_MODES, group="agent")
    q_init: float | None = setting(None, "float", "initial Q value", group="agent",
                                   unset="dyna_q (with planning steps) and sarsa: optimistic, the largest return "
                                   "the world allows (maze25: 10); q_learning 0")
    policy: str | None = setting(None, "str", "start from this Q-table (.npz) or DQN / policy checkpoint (.pt)",
                                 unset="none", group="agent")
    dqn: dict[str, Any] = setting(None, "mapping", "DQN options (core.agents.dqn.presets), e.g. --dqn double=true "
                                  "--dqn lr=5e-4", factory=dict, group="agent", metavar="KEY=VALUE")
    pg: dict[str, Any] = setting(None, "mapping", "policy-gradient options (docs/policy_gradient.md), e.g. --pg "
                                 "lr=1e-3 --pg clip_range=0.1", factory=dict, group="agent", metavar="KEY=VALUE")
    # the records
    window: int = setting(100, "int", "moving window of success_rate and mean_return", group="output")
    out: str | None = setting(None, "str", "base folder of run folders", unset="runs", flag="", group="output")
    run_dir: str | None = setting(None, "str", "the run folder", flag="--out", group="output",
                                  unset="a new one, <out>/<world>-<algo>-s<seed>-<time>")
    plot: bool = setting(True, "bool", "write curves.png (drawn with Pillow; no: none)",
                         flag="--no-plot", group="output")
    save_replay: bool = setting(True, "bool", "DQN checkpoints hold the replay buffer (no: smaller checkpoints; "
                                "a resumed run refills its replay)", flag="--no-save-replay", group="output")
    tensorboard: str | None = setting(None, "str", "also write TensorBoard scalars (rollout/ep_rew_mean, "
                                      "train/loss, ...) to DIR/<run folder name> (docs/tensorboard.md)",
                                      unset="none", group="output", metavar="DIR")

    def __post_init__(self) -> None:
        for name, info in SETTINGS.items():         # the one coercer: direct construction is checked too
            value = coerce_value(info, getattr(self, name), name, _DEFAULTS[name], info.noun or name)
            if info.kind == "cell" and value is not None:
                value = tuple(value)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "dqn", coerce_dqn_options(self.dqn))
        object.__setattr__(self, "pg", coerce_pg_options(self.pg))
        object.__setattr__(self, "arena", coerce_arena_options(self.arena))
        self._check()
        self._resolve()

    def _check(self) -> None:
        if self.heading_bins < 2:
            raise ConfigError(f"heading_bins={self.heading_bins!r} must be at least 2")
        if self.alpha is not None:
            check_range("alpha", self.alpha, 0.0, 1.0, low_open=True)
        if self.gamma is not None:
            check_range("gamma", self.gamma, 0.0, 1.0)
        for name in ("episodes", "window"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{name}={getattr(self, name)!r} must be at least 1")
        if self.total_timesteps is not None and self.total_timesteps < 1:
            raise ConfigError(f"total_timesteps={self.total_timesteps!r} must be at least 1")
        if self.planning_steps < 0:
            raise ConfigError(f"planning_steps={self.planning_steps!r} must not be negative")
        if self.planning_steps > MAX_PLANNING_STEPS:
            raise ConfigError(f"planning_steps={self.planning_steps!r} is more than {MAX_PLANNING_STEPS:,} "
                              "(each real step would plan that many updates)")
        if self.start is not None and self.goal is not None and self.start == self.goal:
            raise ConfigError(f"start={list(self.start)} is the goal: an episode would end before it began")
        if self.cell_size is not None:
            check_range("cell_size", self.cell_size, 0.0, math.inf, low_open=True)
        check_range("robot_radius", self.robot_radius, 0.0, math.inf)
        if self.max_steps is not None and self.max_steps < 1:
            raise ConfigError(f"max_steps={self.max_steps!r} must be at least 1")
        if (self.obs is not None or self.arena) and self.world not in ARENA_WORLDS:
            what = "obs" if self.obs is not None else "arena"
            raise ConfigError(f"{what} is a setting of the arena worlds ({', '.join(ARENA_WORLDS)}), "
                              f"not of {self.world!r}")
        if self.num_envs < 1:
            raise ConfigError(f"num_envs={self.num_envs!r} must be at least 1 (K arenas)")
        if self.workers < 0 or self.workers > self.num_envs:
            raise ConfigError(f"workers={self.workers!r} must lie in 0..num_envs ({self.num_envs})")
        if self.eval_episodes < 0:
            raise ConfigError(f"eval_episodes={self.eval_episodes!r} must not be negative")
        if self.env is not None and self.eval_episodes > MAX_ENVS:
            raise ConfigError(f"eval_episodes={self.eval_episodes!r} is more than {MAX_ENVS}: a Gymnasium run "
                              "evaluates each episode in an environment of its own, all at once")
        if self.seed < 0:
            raise ConfigError(f"seed={self.seed!r} must not be negative")

    def _resolve(self) -> None:
        """Build (and so validate) every sub-config this run uses, once; options given for an agent
        the run does not use are checked as far as they can be without it.
        """
        given = {k: getattr(self, k) for k in ("gamma",) + EPSILON_FIELDS if getattr(self, k) is not None}
        family = epsilon_defaults(self.algo)
        eps = dataclasses.replace(family or EPSILON_DEFAULTS["tabular"],         # checked, whoever uses it
                                  **{k: v for k, v in given.items() if k != "gamma"})
        if family is None or self.algo == "dqn":
            eps = None                  # DQN's ε is in its options; the policy agents have none
        arena = self._arena_config() if self.world in ARENA_WORLDS else None
        dqn = pg = None
        outside, inside, pixels = DEFAULT_PRESETS["dqn" if self.algo == "dqn" else "pg"]
        preset = outside if arena is None else pixels if arena.obs == "pixels" else inside
        if self.algo == "dqn":
            dqn = make_dqn_config({"preset": preset, **given, **self.dqn})
        elif self.dqn:
            make_dqn_config(self.dqn)
        if self.algo in PG_ALGORITHMS:
            shared = {"gamma": given["gamma"]} if "gamma" in given else {}
            pg = make_pg_config(self.algo, {"preset": preset, **shared, **self.pg})
        for name, value in (("_epsilon", eps), ("_arena", arena), ("_dqn", dqn), ("_pg", pg)):
            object.__setattr__(self, name, value)

    def _arena_config(self) -> ArenaConfig:
        options = {**ARENA_WORLDS[self.world], **self.arena}
        if self.obs is not None:
            options["obs"] = self.obs
        if self.max_steps is not None:
            options["max_frames"] = self.max_steps * int(options.get("frame_skip", ArenaConfig.frame_skip))
        return ArenaConfig(**options)

    @property
    def epsilon_config(self) -> EpsilonConfig | None:
        """The ε settings of a tabular agent (its family's defaults ← the ε settings set); None for the others
        (DQN's are in :attr:`dqn_config`; the policy-based agents have no ε).
        """
        return self._epsilon

    def epsilon_schedule_obj(self):
        """The tabular agent's ε schedule (:attr:`epsilon_config`)."""
        return self._epsilon.schedule()

    @property
    def step_size(self) -> float:
        """The tabular agent's α: ``alpha`` where set, else its own (:data:`TABULAR_ALPHA`, :data:`SARSA_ALPHA`)."""
        if self.alpha is not None:
            return self.alpha
        return SARSA_ALPHA if self.algo == "sarsa" else TABULAR_ALPHA

    @property
    def discount(self) -> float:
        """The discount the agent uses: ``gamma`` where set, else its own (tabular :data:`TABULAR_GAMMA`)."""
        if self._dqn is not None:
            return self._dqn.gamma
        if self._pg is not None:
            return self._pg.gamma
        return TABULAR_GAMMA if self.gamma is None else self.gamma

    @property
    def dqn_config(self):
        """The DQN's options (:class:`~gridnav_ros.core.agents.dqn.presets.DQNConfig`; ``algo: dqn`` only,
        else None).
        """
        return self._dqn

    @property
    def pg_config(self):
        """The policy agent's options (:class:`~gridnav_ros.core.agents.pg.presets.PGConfig`; the policy-based
        algorithms only, else None).
        """
        return self._pg

    @property
    def arena_config(self) -> ArenaConfig | None:
        """The arena of an arena world (:class:`~gridnav_ros.core.arena.config.ArenaConfig`), else None."""
        return self._arena

    def to_dict(self) -> dict[str, Any]:
        """The settings (None where unset), as ``config.json`` holds them; :func:`make_config` reads them back."""
        d = dataclasses.asdict(self)
        for name in ("start", "goal"):
            if d[name] is not None:
                d[name] = list(d[name])
        return d


SETTINGS = settings_of(TrainConfig)
_DEFAULTS = {f.name: (f.default_factory() if f.default is dataclasses.MISSING else f.default)
             for f in dataclasses.fields(TrainConfig)}
FIELD_NAMES = tuple(SETTINGS)


def setting_name(key: Any) -> str:
    """The field a settings key names (a field name, an alias, or ``-`` for ``_``); ConfigError otherwise."""
    return canonical_key(TrainConfig, key, "setting")


def merge_settings(*layers: Mapping[str, Any] | None) -> dict[str, Any]:
    """The mappings of settings, later ones winning key by key (the option mappings too): the keys are
    field names (aliases resolved, unknown keys a ConfigError), a None value leaves the earlier layers'.
    """
    merged: dict[str, Any] = {}
    for layer in layers:
        for key, value in (layer or {}).items():
            name = setting_name(key)
            if value is None:
                continue
            if name in OPTION_MAPPINGS:
                if not isinstance(value, Mapping):
                    raise ConfigError(f"{name}={value!r} must be a mapping of options")
                merged[name] = {**merged.get(name, {}), **value}
            else:
                merged[name] = value
    return merged


def make_config(*layers: Mapping[str, Any] | None) -> TrainConfig:
    """Defaults, then each mapping of settings in turn (see :func:`merge_settings`), validated."""
    return TrainConfig(**merge_settings(*layers))


def is_ros_params(data: dict[str, Any]) -> bool:
    """Whether a YAML mapping is a ROS 2 parameters file (``<node>: {ros__parameters: ...}``)."""
    return any(isinstance(v, dict) and "ros__parameters" in v for v in data.values())


def read_yaml_mapping(path: str | Path) -> dict[str, Any]:
    """The top-level mapping of a YAML file (safe_load), or a one-line ConfigError."""
    import yaml

    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"config file {str(path)!r} {'is a folder' if p.is_dir() else 'does not exist'}")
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
