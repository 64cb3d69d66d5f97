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

"""Seed 004's arena: its settings (:class:`ArenaConfig`, each option documented on its field), its worlds,
its actions and the rules of a step's reward and end (:func:`step_outcome`), which the simulator
(:mod:`.vec`) and the ROS agent (from the stamps) both apply.  The specification: ``docs/arena.md``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..base.errors import ConfigError
from ..base.schema import coerce_options, setting, settings_of

OBSERVATIONS = ("pixels", "scan", "state")
ACTION_NAMES = ("stay", "up", "up-right", "right", "down-right", "down", "down-left", "left", "up-left")
_DIAG = math.sqrt(2.0) / 2.0
# (dx, dy) per action in the arena's pixel frame (y down): 1 up is -y.
ACTION_DIRECTIONS = np.array([(0, 0), (0, -1), (_DIAG, -_DIAG), (1, 0), (_DIAG, _DIAG), (0, 1),
                              (-_DIAG, _DIAG), (-1, 0), (-_DIAG, -_DIAG)], dtype=np.float64)
N_ACTIONS = len(ACTION_NAMES)
WAVE = 16                      # obstacles per spawn: 8 directions x 2 speeds
#: The largest value of the options whose cost is paid every step (the options' help says it too).
MAXIMA = {"frame_skip": 1000, "image_size": 1024, "beams": 3600, "stack": 64, "nearest": 1024}
#: The largest length, speed, time or reward an option may have (px, px/s, s, frames): squares stay finite.
MAX_MAGNITUDE = 1e9


@dataclass(frozen=True)
class ArenaConfig:
    """The arena's parameters; the defaults are seed 004's world (see the module docstring)."""

    size: float = setting(400.0, "float", "side of the square area (px)")
    dt: float = setting(1.0 / 60.0, "float", "seconds of one frame")
    max_frames: int = setting(3600, "int", "frames before an episode is truncated (the seed's 3600 = 60 s)")
    frame_skip: int = setting(3, "int", "frames of one step (the action repeats; at most 1000)")
    spawn_every: int = setting(12, "int", "frames between waves of 16 obstacles")
    fast_speed: float = setting(90.0, "float", "speed of the fast obstacles (px/s)")
    slow_speed: float = setting(60.0, "float", "speed of the slow obstacles (px/s)")
    offset_period: float = setting(1440.0, "float", "frames of one turn of the spray pattern")
    radius: float = setting(5.0, "float", "radius of the agent and of every obstacle (px; ours)")
    agent_speed: float = setting(120.0, "float", "the agent's speed (px/s; ours)")
    start: tuple[float, float] = setting((200.0, 300.0), "point", "agent start (x, y) in px, y down (ours)")
    survive_reward: float = setting(0.1, "float", "reward per frame survived")
    collision_reward: float = setting(-1.0, "float", "reward of a collision before max_frames (once)")
    random_start: bool = setting(False, "bool", "a seeded uniform start at least start_clearance from the centre")
    start_clearance: float = setting(100.0, "float", "random_start: distance from the centre (px)")
    random_phase: bool = setting(False, "bool", "the spray pattern starts at a seeded random phase")
    speed_jitter: float = setting(0.0, "float", "each obstacle's speed x U(1 - j, 1 + j), [0, 1)")
    action_noise: float = setting(0.0, "float", "probability that a step's action is replaced by a random one")
    obs: str = setting("scan", "str", "the agent's observation", choices=OBSERVATIONS, noun="arena observation")
    image_size: int = setting(160, "int", "pixels: side of the frames (at most 1024)")
    beams: int = setting(32, "int", "scan: rays over 360 degrees (at most 3600)")
    max_range: float = setting(200.0, "float", "scan: range clip (px)")
    stack: int = setting(2, "int", "scan: the last N steps' scans in one observation (at most 64)")
    nearest: int = setting(8, "int", "state: obstacles listed (at most 1024)")
    time_feature: bool = setting(False, "bool", "scan, state: end with the remaining time 1 - t / max_frames")

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", tuple(float(v) for v in self.start))
        if self.obs not in OBSERVATIONS:
            raise ConfigError(f"unknown arena observation {self.obs!r} (choose from {', '.join(OBSERVATIONS)})")
        for name in ("size", "dt", "fast_speed", "slow_speed", "offset_period", "radius", "agent_speed",
                     "max_range"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 < v <= MAX_MAGNITUDE):
                raise ConfigError(f"arena {name}={v!r} must be a positive number, at most {MAX_MAGNITUDE:g}")
        for name in ("survive_reward", "collision_reward", "start_clearance"):
            if not abs(getattr(self, name)) <= MAX_MAGNITUDE:
                raise ConfigError(f"arena {name}={getattr(self, name)!r} must be at most {MAX_MAGNITUDE:g} in size")
        for name in ("max_frames", "frame_skip", "spawn_every", "image_size", "beams", "stack", "nearest"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 1:
                raise ConfigError(f"arena {name}={v!r} must be a whole number of at least 1")
            if v > MAXIMA.get(name, MAX_MAGNITUDE):
                raise ConfigError(f"arena {name}={v!r} must be at most {MAXIMA.get(name, MAX_MAGNITUDE):g}")
        if not 0.0 <= float(self.speed_jitter) < 1.0:
            raise ConfigError(f"arena speed_jitter={self.speed_jitter!r} must lie in [0, 1)")
        if not 0.0 <= float(self.action_noise) <= 1.0:
            raise ConfigError(f"arena action_noise={self.action_noise!r} must lie in [0, 1]")
        if 2 * self.radius >= self.size:
            raise ConfigError(f"arena radius={self.radius!r} leaves no room in a {self.size:g} px area")
        x, y = self.start
        lo, hi = self.radius, self.size - self.radius
        if not (lo <= x <= hi and lo <= y <= hi):
            raise ConfigError(f"arena start={list(self.start)!r} puts the agent outside the area "
                              f"(x and y in [{lo:g}, {hi:g}])")
        if self.random_start and self.start_clearance >= self.size / 2 * math.sqrt(2) - self.radius:
            raise ConfigError(f"arena start_clearance={self.start_clearance!r} leaves no start position")

    @property
    def centre(self) -> tuple[float, float]:
        return (self.size / 2.0, self.size / 2.0)

    @property
    def max_steps(self) -> int:
        """Steps in an episode that reaches the frame cap (1200)."""
        return -(-self.max_frames // self.frame_skip)

    @property
    def obs_shape(self) -> tuple[int, ...]:
        if self.obs == "pixels":
            return (self.frame_skip, self.image_size, self.image_size)
        extra = 1 if self.time_feature else 0
        if self.obs == "scan":
            return (self.stack * self.beams + 2 + extra,)
        return (2 + 5 * self.nearest + extra,)

    @property
    def obs_dtype(self):
        return np.uint8 if self.obs == "pixels" else np.float32

    def lifetime_frames(self) -> int:
        """Frames an obstacle can live at most (the slowest, along a diagonal), plus one."""
        slowest = self.slow_speed * (1.0 - self.speed_jitter) * self.dt
        return int(math.ceil(self.size / 2.0 * math.sqrt(2.0) / slowest)) + 1

    def slots(self) -> int:
        """Obstacle slots per arena: the waves that can be alive at once, 16 each."""
        return (self.lifetime_frames() // self.spawn_every + 2) * WAVE

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["start"] = list(self.start)
        return d


def remaining_time(frames, max_frames: int) -> np.ndarray:
    """The ``time_feature``: the part of the episode still to run, ``1 - frames / max_frames``, float32."""
    return (1.0 - np.asarray(frames, dtype=np.float64) / max_frames).astype(np.float32)


ARENA_OPTIONS = tuple(settings_of(ArenaConfig))
#: The arena worlds (``gridnav train --world``): each one's ArenaConfig options over the defaults.
ARENA_WORLDS: dict[str, dict[str, Any]] = {
    "arena": {},
    "arena_random": {"random_start": True, "random_phase": True, "speed_jitter": 0.2},
}


def is_arena_world(world: Any) -> bool:
    """Whether ``world`` names an arena world."""
    return world in ARENA_WORLDS


def coerce_arena_options(options: dict[str, Any] | None) -> dict[str, Any]:
    """Arena options (YAML, ``--arena KEY=VALUE``, the ROS ``arena_*`` parameters) as ArenaConfig values:
    an unknown key or a bad value is a ConfigError naming it (the one coercer).
    """
    return coerce_options(ArenaConfig, options, "arena parameter", label="arena")


def make_arena_config(options: dict[str, Any] | None = None) -> ArenaConfig:
    """An :class:`ArenaConfig` from plain options (YAML/command line); unknown keys raise ConfigError."""
    return ArenaConfig(**coerce_arena_options(options))


def survival_reward(config: ArenaConfig, frames: int) -> float:
    """``survive_reward`` for each of ``frames`` frames survived, summed frame by frame."""
    reward = 0.0
    for _ in range(int(frames)):
        reward += config.survive_reward
    return reward


def step_outcome(config: ArenaConfig, start_frame: int, end_frame: int,
                 contact_frame: int | None = None) -> tuple[float, bool, bool]:
    """``(reward, terminated, truncated)`` of one step from its frames (counted from the episode's start):
    the rule :meth:`VecArena.step` applies to all arenas at once, for one step told by its frames
    (the ROS agent reads them from the stamps).

    ``survive_reward`` per frame survived (a collision's own frame is not), then
    ``collision_reward`` on a collision unless the step would have ended at or after
    ``max_frames``; truncated when the episode reached ``max_frames`` without one.
    """
    last = end_frame if contact_frame is None else contact_frame - 1
    reward = survival_reward(config, max(0, last - start_frame))
    if contact_frame is not None:
        if start_frame + config.frame_skip < config.max_frames:
            reward += config.collision_reward
        return reward, True, False
    return reward, False, end_frame >= config.max_frames


def arena_seeds(seed, num_envs: int) -> list[list[int]]:
    """Arena ``k``'s seed: ``[seed, k]`` (an int ``seed``), or ``[*seed, k]`` (a tuple of ints)."""
    base = [int(v) for v in seed] if isinstance(seed, (tuple, list)) else [int(seed)]
    return [base + [k] for k in range(int(num_envs))]


__all__ = ["ACTION_DIRECTIONS", "ACTION_NAMES", "ARENA_OPTIONS", "ARENA_WORLDS", "ArenaConfig", "N_ACTIONS",
           "OBSERVATIONS", "arena_seeds", "coerce_arena_options", "is_arena_world", "make_arena_config",
           "remaining_time", "step_outcome", "survival_reward"]
