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

"""The navigation world's settings (:class:`NavConfig`, each option documented on its field) and its rewards.

The defaults are TurtleBot3's (ROBOTIS turtlebot3_machine_learning, the ROS 1 stages; the burger's limits);
what each number is, where it comes from and where we differ: docs/nav.md.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..base.errors import ConfigError, check_range
from ..base.schema import coerce_options, setting
from .stages import STAGES, Stage

ROBOTS = ("diff_drive", "ssmr")
ACTIONS = ("discrete", "continuous")
REWARDS = ("tb3", "progress")
#: The bounds of the options (a length or speed in metres and seconds; a reward).
MAX_LENGTH, MAX_REWARD, MAX_BEAMS, MAX_YAW_ACTIONS, MAX_IMAGE = 1e4, 1e9, 3600, 1000, 2048
#: The progress reward's goal and collision rewards, unless given.
PROGRESS_GOAL, PROGRESS_COLLISION = 10.0, -10.0


@dataclass(frozen=True)
class NavConfig:
    """The navigation world's options; the defaults are TB3's stage 1 (see the module docstring)."""

    stage: str = setting("nav_stage1", "str", "the world: a TB3 stage, or a map file (YAML + PGM, or text) with "
                         "random goals on its free space", choices=tuple(STAGES), closed=False)
    robot: str = setting("diff_drive", "str", "kinematics: diff_drive (TB3's) or ssmr (seed 003's skid-steer, "
                         "with its lateral slip)", choices=ROBOTS)
    actions: str = setting("discrete", "str", "discrete: yaw_actions yaw rates at forward_speed; continuous: "
                           "(v, ω) within the speed limits", choices=ACTIONS)
    reward: str = setting("tb3", "str", "tb3: TB3's goal, collision and heading/distance shaping; progress: "
                          "progress_gain per metre closer", choices=REWARDS)
    dt: float = setting(0.2, "float", "seconds a command is held: one step (TB3: one 5 Hz scan)")
    forward_speed: float = setting(0.15, "float", "discrete: the forward speed (m/s; TB3's 0.15)")
    turn_rate: float = setting(1.5, "float", "discrete: the fastest yaw rate (rad/s; TB3's 1.5)")
    yaw_actions: int = setting(5, "int", "discrete: yaw rates from +turn_rate to -turn_rate, evenly (TB3's 5)")
    max_speed: float = setting(0.22, "float", "the robot's top speed (m/s; the TB3 burger's 0.22)")
    min_speed: float = setting(0.0, "float", "continuous: the lowest speed (m/s; below 0: reversing)")
    max_yaw_rate: float = setting(2.84, "float", "the robot's top yaw rate (rad/s; the burger's 2.84)")
    robot_radius: float = setting(0.13, "float", "collision: the robot's disc (m; TB3 ends at a range under 0.13)")
    beams: int = setting(24, "int", "laser beams over 360 degrees, the first straight ahead (TB3's 24; at most 3600)")
    max_range: float = setting(3.5, "float", "laser range limit (m; the LDS-01's 3.5)")
    laser_noise: float = setting(0.0, "float", "seeded Gaussian noise on each range (m, its std; TB3's Gazebo: 0.01)")
    goal_radius: float = setting(0.2, "float", "success: the goal within this distance (m; TB3's 0.2)")
    max_steps: int = setting(500, "int", "steps before an episode is truncated (TB3's 500)")
    goal_reward: float | None = setting(None, "float", "reward at the goal",
                                        unset="tb3: the stage's (200; stage 4: 1000); progress: 10")
    collision_reward: float | None = setting(None, "float", "reward of a collision",
                                             unset="tb3: the stage's (-200; stage 4: -500); progress: -10")
    progress_gain: float = setting(10.0, "float", "progress: reward per metre closer to the goal")
    random_start: bool = setting(False, "bool", "each episode starts on a seeded candidate goal, at a seeded "
                                 "heading (TB3: at the stage's start)")
    random_phase: bool = setting(False, "bool", "the moving cylinders begin each episode at a seeded point of "
                                 "their loop (TB3: at its start)")
    start: tuple[float, float] | None = setting(None, "point", "the start (x, y) in metres",
                                                unset="the stage's (a map: its start cell)")
    image_size: int = setting(400, "int", "rgb_array: pixels on the longer side (at most 2048)")

    def __post_init__(self) -> None:
        if self.start is not None:
            object.__setattr__(self, "start", (float(self.start[0]), float(self.start[1])))
        for name, choices in (("robot", ROBOTS), ("actions", ACTIONS), ("reward", REWARDS)):
            if getattr(self, name) not in choices:
                raise ConfigError(f"unknown nav {name} {getattr(self, name)!r} (choose from {', '.join(choices)})")
        for name, high in (("dt", 60.0), ("max_speed", MAX_LENGTH), ("max_yaw_rate", MAX_LENGTH),
                           ("robot_radius", MAX_LENGTH), ("max_range", MAX_LENGTH), ("goal_radius", MAX_LENGTH)):
            check_range(f"nav {name}", getattr(self, name), 0.0, high, low_open=True)
        check_range("nav forward_speed", self.forward_speed, 0.0, self.max_speed, low_open=True)
        check_range("nav min_speed", self.min_speed, -self.max_speed, self.max_speed)
        check_range("nav turn_rate", self.turn_rate, 0.0, self.max_yaw_rate, low_open=True)
        check_range("nav laser_noise", self.laser_noise, 0.0, self.max_range)
        check_range("nav progress_gain", self.progress_gain, -MAX_REWARD, MAX_REWARD)
        for name in ("goal_reward", "collision_reward"):
            if getattr(self, name) is not None:
                check_range(f"nav {name}", getattr(self, name), -MAX_REWARD, MAX_REWARD)
        for name, low, high in (("yaw_actions", 2, MAX_YAW_ACTIONS), ("beams", 1, MAX_BEAMS),
                                ("max_steps", 1, 10 ** 9), ("image_size", 16, MAX_IMAGE)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not low <= v <= high:
                raise ConfigError(f"nav {name}={v!r} must be a whole number in {low}..{high:,}")

    @property
    def continuous(self) -> bool:
        return self.actions == "continuous"

    @property
    def n_actions(self) -> int | None:
        return None if self.continuous else int(self.yaw_actions)

    def yaw_rates(self) -> np.ndarray:
        """The discrete actions' yaw rates, +turn_rate (action 0, the leftmost) to -turn_rate."""
        n = int(self.yaw_actions)
        return self.turn_rate * (1.0 - 2.0 * np.arange(n) / (n - 1))

    def unit_command(self, action) -> np.ndarray:
        """Commands ``(n, 2)`` ``(v, ω)`` of actions in ``[-1, 1]²`` (Gymnasium's normalised box): -1 .. 1 is
        min_speed .. max_speed and -max_yaw_rate .. max_yaw_rate.
        """
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1, 2), -1.0, 1.0)
        v = self.min_speed + (a[:, 0] + 1.0) / 2.0 * (self.max_speed - self.min_speed)
        return np.stack([v, a[:, 1] * self.max_yaw_rate], axis=1)

    def rewards(self, stage: Stage) -> tuple[float, float]:
        """``(goal, collision)`` rewards: the options, else the reward's own (tb3: the stage's)."""
        goal, hit = (stage.goal_reward, stage.collision_reward) if self.reward == "tb3" else \
            (PROGRESS_GOAL, PROGRESS_COLLISION)
        return (goal if self.goal_reward is None else float(self.goal_reward),
                hit if self.collision_reward is None else float(self.collision_reward))

    def obs_size(self) -> int:
        """The observation: the beams, goal distance and angle, the last (v, ω)."""
        return int(self.beams) + 4

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["start"] = None if self.start is None else list(self.start)
        return d


def make_nav_config(options: dict[str, Any] | None = None) -> NavConfig:
    """A :class:`NavConfig` from plain options (YAML, a command line, Gymnasium keywords); unknown keys and bad
    values are a one-line ConfigError naming them.
    """
    return NavConfig(**coerce_options(NavConfig, options, "nav option", label="nav", noun="nav"))


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to ``[-pi, pi)``."""
    return np.remainder(angle + math.pi, 2.0 * math.pi) - math.pi


def tb3_shaping(config: NavConfig, stage: Stage, heading: np.ndarray, omega: np.ndarray, distance: np.ndarray,
                start_distance: np.ndarray, nearest: np.ndarray) -> np.ndarray:
    """TB3's reward of a step that neither reached the goal nor collided (``environment_stage_N.py``'s
    ``setReward``): ``5 · yaw · 2^(distance / start_distance)``, plus the stage's ``near_penalty`` where the
    ``nearest`` laser range is under its ``near_distance``.

    ``yaw = 1 - 2 |wrap(heading - (pi/8) ω / spacing)| / pi`` is TB3's triangle wave in the goal's ``heading``
    (its angle in the robot's frame) and the action's yaw rate ``ω`` (``spacing``: the discrete actions' step,
    0.75 rad/s; a continuous ω counts the same), in closed form (docs/nav.md).
    """
    n = int(config.yaw_actions)
    spacing = 2.0 * config.turn_rate / (n - 1)
    yaw = 1.0 - 2.0 * np.abs(wrap(heading - (math.pi / 8.0) * omega / spacing)) / math.pi
    reward = 5.0 * yaw * np.exp2(distance / start_distance)
    if stage.near_penalty:
        reward = reward + np.where(nearest < stage.near_distance, stage.near_penalty, 0.0)
    return reward


def step_rewards(config: NavConfig, stage: Stage, goal: np.ndarray, hit: np.ndarray, heading, omega: np.ndarray,
                 distance: np.ndarray, before: np.ndarray, start_distance: np.ndarray, nearest) -> np.ndarray:
    """The rewards of steps that reached the ``goal``, collided (``hit``; the goal wins) or neither (``reward``'s
    shaping: :func:`tb3_shaping`, or ``progress_gain`` per metre from ``before`` to ``distance``).
    """
    if config.reward == "tb3":
        reward = tb3_shaping(config, stage, heading, omega, distance, start_distance, nearest)
    else:
        reward = config.progress_gain * (before - distance)
    win, lose = config.rewards(stage)
    return np.where(goal, win, np.where(hit, lose, reward))


__all__ = ["ACTIONS", "NavConfig", "REWARDS", "ROBOTS", "make_nav_config", "step_rewards", "tb3_shaping", "wrap"]
