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

"""Seed 004's arena behind ROS interfaces, as a pure controller (no rclpy): what ``sim_node`` runs
with ``world: arena`` (or ``arena_random``).

:class:`ArenaSim` owns a :class:`~gridnav_ros.core.arena.vec.VecArena` of one arena, seeded ``seed``
(arena 0 of a headless run with ``--envs 1``), and says what to publish (``/odom``, ``/scan``,
``/bumper``, ``/obstacles``, ``/camera/image_raw``, ``/clock``); ``sim_node``
(:class:`~gridnav_ros.nodes.arena_nodes.ArenaSimNode`) turns that into messages.  One arena pixel is
``arena_scale`` metres and the pixel y axis points down (``x_m = x_px·s``, ``y_m = (size − y_px)·s``);
sim time counts frames.  The topics, their units, stamps and stepping: ``docs/ros.md``, "The arena
worlds".
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..core.arena.config import ACTION_DIRECTIONS, ArenaConfig
from ..core.arena.vec import VecArena

NS_PER_S = 1_000_000_000
#: (linear.x, linear.y) in the nearest of these 8 directions (k·45° from +x, CCW) is this action
DIRECTION_ACTIONS = (3, 2, 1, 8, 7, 6, 5, 4)
STAY = 0
#: a command faster than this many times the robot's speed is not a command (ignored)
HUGE_FACTOR = 100.0


def frames_ns(frames: int, dt: float) -> int:
    """Sim time (ns) of ``frames`` frames."""
    return int(round(frames * dt * NS_PER_S))


def ns_frames(ns: int, dt: float) -> int:
    """Frames of ``ns`` nanoseconds of sim time (the inverse of :func:`frames_ns`)."""
    return int(round(ns / (dt * NS_PER_S)))


def action_velocity(action: int, config: ArenaConfig, scale: float) -> tuple[float, float]:
    """The REP-103 velocity (m/s in odom = base_link axes) of ``action``."""
    dx, dy = ACTION_DIRECTIONS[int(action)]
    v = config.agent_speed * scale
    return (float(dx) * v, -float(dy) * v)


def command_action(vx: float, vy: float, config: ArenaConfig, scale: float) -> int | None:
    """The action of a commanded velocity (m/s in base_link); None: not a command (NaN, inf, huge).

    Below half the robot's speed: 0 (stay); else the nearest of the 8 directions of
    (vx, vy) -- a diff-drive command (linear.x only) is ``right`` (+x) or ``left``.
    """
    if not (math.isfinite(vx) and math.isfinite(vy)):
        return None
    v = config.agent_speed * scale
    speed = math.hypot(vx, vy)
    if speed > HUGE_FACTOR * v:
        return None
    if speed < 0.5 * v:
        return STAY
    k = int(round(math.atan2(vy, vx) / (math.pi / 4.0))) % 8
    return DIRECTION_ACTIONS[k]


def to_metres(x_px: float, y_px: float, config: ArenaConfig, scale: float) -> tuple[float, float]:
    return (float(x_px) * scale, (config.size - float(y_px)) * scale)


def to_pixels(x_m: float, y_m: float, config: ArenaConfig, scale: float) -> tuple[float, float]:
    return (x_m / scale, config.size - y_m / scale)


@dataclass
class ArenaState:
    """What the sim publishes after a step or a reset (see the module docstring)."""

    stamp_ns: int
    x: float                        # m, odom
    y: float
    velocity: tuple[float, float]   # m/s, the commanded one
    contact_ns: int | None          # stamp of the contact frame, None: no contact
    full: bool = True               # realtime: this frame also carries /scan, /obstacles, /bumper
    frames: list = dataclasses.field(default_factory=list)   # uint8 frames to publish


class ArenaSim:
    """One arena, its clock and its episode (see the module docstring)."""

    def __init__(self, config: ArenaConfig, seed: int, scale: float, realtime: bool = False,
                 images: bool = False) -> None:
        self.config = config
        self.scale = float(scale)
        self.realtime = realtime
        self.images = images or config.obs == "pixels"
        inner = dataclasses.replace(config, obs="pixels" if self.images and not realtime else "scan",
                                    frame_skip=1 if realtime else config.frame_skip)
        self.arena = VecArena(inner, 1, seed=seed)
        self.clock = 0                  # frames of sim time since start
        self.episode_start = 0          # clock at the episode's start
        self.started = False            # a first /reset_world came
        self.velocity = (0.0, 0.0)
        self.range_max = np.float32(config.max_range * scale)

    @property
    def stamp_ns(self) -> int:
        return frames_ns(self.clock, self.config.dt)

    @property
    def ended(self) -> bool:
        return bool(self.arena.done[0])

    @property
    def frame(self) -> int:
        """The episode's frame count."""
        return int(self.arena.t[0])

    def reset(self) -> ArenaState:
        """A new episode (one frame of sim time); the start state."""
        self.clock += 1
        self.arena.reset_arenas(np.ones(1, dtype=bool))
        self.episode_start = self.clock
        self.started = True
        self.velocity = (0.0, 0.0)
        frames = [self.arena.render()[0]] * self.config.frame_skip if self.images else []
        return self._state(None, frames)

    def where(self) -> str:
        x, y = self.position()
        px, py = self.arena.agent[0]
        return f"robot at x={x:.3f} y={y:.3f} m (frame odom), arena pixel ({px:.1f}, {py:.1f})"

    def position(self) -> tuple[float, float]:
        return to_metres(self.arena.agent[0, 0], self.arena.agent[0, 1], self.config, self.scale)

    def step(self, action: int) -> ArenaState:
        """Lock-step: one step of ``action`` (``frame_skip`` frames of sim time)."""
        self.velocity = action_velocity(action, self.config, self.scale)
        obs, _, _, _ = self.arena.step(np.array([action], dtype=np.int64))
        self.clock += self.config.frame_skip
        frames = list(obs[0]) if self.images else []
        return self._state(self._contact(), frames)

    def tick(self, action: int | None) -> ArenaState:
        """Realtime: one frame with ``action`` (None: stay); scan-and-bumper frames are ``full``."""
        running = not self.ended
        self.velocity = action_velocity(action or STAY, self.config, self.scale) if running else (0.0, 0.0)
        if running:
            self.arena.step(np.array([action or STAY], dtype=np.int64))
        self.clock += 1
        frames = [self.arena.render()[0]] if self.images and running else []
        full = running and (self.frame % self.config.frame_skip == 0 or self.ended)
        return self._state(self._contact(), frames, full)

    def _contact(self) -> int | None:
        if not self.arena.collided[0]:
            return None
        return frames_ns(self.episode_start + self.frame, self.config.dt)

    def _state(self, contact_ns, frames, full: bool = True) -> ArenaState:
        x, y = self.position()
        return ArenaState(self.stamp_ns, x, y, self.velocity, contact_ns, full, frames)

    def scan_ranges(self) -> np.ndarray:
        """The laser ranges in metres (float32): the arena's normalised scan times range_max."""
        return self.arena.scan([0])[0] * self.range_max

    def obstacles(self) -> np.ndarray:
        """The live obstacles' centres ``(m, 2)`` in metres (odom)."""
        pos, _ = self.arena.obstacles(0)
        s, size = self.scale, self.config.size
        return np.stack([pos[:, 0] * s, (size - pos[:, 1]) * s], axis=1) if len(pos) else np.zeros((0, 2))


__all__ = ["ArenaSim", "ArenaState", "action_velocity", "command_action", "frames_ns", "ns_frames",
           "to_metres", "to_pixels"]
