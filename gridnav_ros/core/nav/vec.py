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

"""Laser goal navigation, K worlds at once (numpy, or a compiled kernel): TurtleBot3's four stages, or any map.

A robot (a disc of ``robot_radius``, diff-drive or seed 003's skid-steer kinematics) drives among walls and
cylinders, some of them moving, to a goal drawn each episode; it sees a 2-D laser of ``beams`` beams, the goal's
distance and angle in its own frame and its last command.  A step holds a command for ``dt`` seconds; the
episode ends at the goal (terminated, the success), in a collision (terminated) or after ``max_steps`` steps
(truncated).  The stages, the observations, the rewards and the goal rules, with TB3's numbers and where we
differ: docs/nav.md.  Where a C compiler is found, the robots move, cast their laser and test for collisions in
``nav_kernel.c`` (beside this file; built at first use by :mod:`~gridnav_ros.core.base.cbuild`), with the numpy
path's results bit for bit.
"""

from __future__ import annotations

import ctypes
import math
from pathlib import Path

import numpy as np

from ..base.cbuild import Kernel
from ..base.cbuild import address as _ptr
from ..base.errors import ConfigError, check_memory
from ..robots.ssmr import SSMRParams, arc_step, body_velocity, wheel_speeds, wrap_angle
from ..worlds.render import COLORS, Trail, fill_disc, fill_segment
from .config import NavConfig, step_rewards, wrap
from .geometry import cast, circle_distance2, segment_distance2
from .stages import Stage, make_stage


def _declare(lib: ctypes.CDLL) -> None:
    p, i64, f64 = ctypes.c_void_p, ctypes.c_int64, ctypes.c_double
    lib.gridnav_nav_drive.restype = lib.gridnav_nav_cast.restype = None
    lib.gridnav_nav_drive.argtypes = [i64, p, p, p, p, f64, i64, f64, f64, f64]
    lib.gridnav_nav_cast.argtypes = [i64, p, i64, i64, i64, p, p, p, p, f64, p, p, f64, f64]


_KERNEL = Kernel(Path(__file__).with_name("nav_kernel.c"), "the compiled nav kernel",
                 "VecNav takes its numpy path (the same results, slower)", _declare)


def kernel_available() -> bool:
    """Whether the compiled nav kernel can run here (built or loaded; not switched off)."""
    return _KERNEL.available()


class VecNav:
    """``num_envs`` navigation worlds of ``config`` stepped together (the numpy state of all of them).

    ``reset(seeds)`` starts every world (``seeds``: one per world -- an int, a list of ints as numpy's
    ``SeedSequence`` takes, None, or a ``numpy.random.Generator`` used as it is --, an int for ``[seed, k]``,
    or None to keep the generators); ``reset_worlds(mask)`` restarts some; ``step(actions)`` advances every
    running world one step and returns ``(obs, rewards, terminated, truncated)``; worlds already ended stay
    frozen until reset.  ``observe()`` gives the current observations; ``success``, ``collided``, ``pose``
    ``(K, 3)``, ``goal`` ``(K, 2)``, ``ranges`` ``(K, beams)`` (metres) and ``circles`` ``(K, M, 3)`` (every
    cylinder's x, y, radius) say where each world stands; ``phase`` ``(K,)`` is how many seconds into their loop
    the moving cylinders begin an episode (``random_phase`` draws it at each reset; it may be written).

    A world's generator draws, at each reset: the moving cylinders' phase (``random_phase``), the start and its
    heading (``random_start``), the goal; at each step its laser noise (``laser_noise``).  Goals follow the
    stage's rule: ``tb3_grid`` (stages 1-3, ``respawnGoal.py``) uniform over the candidates not within a 1 m
    box of the world's previous goal, ``tb3_list`` (stage 4) any of the thirteen but the previous one, ``free``
    (a map) any reachable cell centre; never within ``2 goal_radius`` of the start.

    ``kernel``: None (the default) runs in the compiled kernel where it is available, else in numpy; False always
    in numpy; True requires the kernel (RuntimeError where it is not).  Both give the same results;
    ``uses_kernel`` says which one runs.
    """

    def __init__(self, config: NavConfig | None = None, num_envs: int = 1, seed=None,
                 kernel: bool | None = None) -> None:
        self.config = c = config if config is not None else NavConfig()
        if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool) or num_envs < 1:
            raise ConfigError(f"num_envs={num_envs!r} must be a whole number of at least 1 (K nav worlds)")
        self._want_kernel = kernel
        self._lib = None if kernel is False else _KERNEL.load()
        if kernel is True and self._lib is None:
            raise RuntimeError("the compiled nav kernel is not available (no C compiler, or GRIDNAV_KERNEL=python)")
        self.stage: Stage = make_stage(c.stage, c.robot_radius, c.start)
        s = self.stage
        self.num_envs = K = int(num_envs)
        S, M, B = len(s.segments), s.n_circles, int(c.beams)
        check_memory(f"{K} nav world(s) of {B} beams x {S} wall segments and {M} cylinders", 64.0 * K * B * (S + M + 1))
        self.pose, self.command = np.zeros((K, 3)), np.zeros((K, 2))
        self.goal, self.distance, self.start_distance = np.zeros((K, 2)), np.zeros(K), np.ones(K)
        self.ranges = np.zeros((K, B))
        self.t, self.phase = np.zeros(K, dtype=np.int64), np.zeros(K)
        self.done, self.success, self.collided = np.ones(K, dtype=bool), np.zeros(K, dtype=bool), np.zeros(K, bool)
        self._last = np.tile(np.asarray(s.first_last_goal, dtype=np.float64), (K, 1)) \
            if s.goal_rule == "tb3_grid" else np.full((K, 1), s.first_last_goal, dtype=np.float64)
        radii = [r for *_, r in s.cylinders] + [o[5] for o in s.orbits] + [p.radius for p in s.routes]
        self.circles = np.zeros((K, M, 3))
        self.circles[:, :, 2] = radii
        if s.cylinders:
            self.circles[:, :len(s.cylinders), :2] = [(x, y) for x, y, _ in s.cylinders]
        self._routes = [(np.asarray(p.waypoints + p.waypoints[:1], dtype=np.float64),
                         np.concatenate([[0.0], np.cumsum(p.durations)])) for p in s.routes]
        self._beams = 2.0 * math.pi * np.arange(B) / B
        self._yaw_rates = c.yaw_rates()
        self._ssmr = SSMRParams() if c.robot == "ssmr" else None
        self._segments = np.ascontiguousarray(s.segments, dtype=np.float64)
        self._hit = np.zeros(K, dtype=np.uint8)
        self._c_args = self._kernel_args()
        self._rngs = [np.random.default_rng(None if seed is None else [int(seed), k]) for k in range(K)]
        self._first_last = self._last.copy()
        self._all = np.ones(K, dtype=bool)
        if not self._goal_choices(np.asarray(s.start[:2]), 0).size:
            raise ConfigError(f"nav stage {s.name!r} has no goal {2 * c.goal_radius:g} m or more from its start")

    @property
    def continuous(self) -> bool:
        return self.config.continuous

    @property
    def uses_kernel(self) -> bool:
        """Whether these worlds run in the compiled kernel (else in numpy)."""
        return self._lib is not None

    def _kernel_args(self) -> tuple:
        """The kernel's constant arguments: the drive's (skid-steer, r, c, x_icr), the arrays' addresses."""
        p = self._ssmr or SSMRParams()
        return ((self._ssmr is not None, p.r, p.c, p.x_icr),
                tuple(_ptr(a) for a in (self.pose, self._segments, self.circles, self.ranges, self._hit)))

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_lib": None, "_c_args": None}     # a library and addresses do not pickle

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._lib = None if self._want_kernel is False else _KERNEL.load()
        self._c_args = self._kernel_args()

    # ----------------------------------------------------------------- reset
    def seed(self, seeds) -> None:
        """Re-seed every world's generator (see the class docstring); their goal sequences begin anew."""
        if isinstance(seeds, (int, np.integer)):
            seeds = [[int(seeds), k] for k in range(self.num_envs)]
        seeds = list(seeds)
        if len(seeds) != self.num_envs:
            raise ConfigError(f"{len(seeds)} seeds for {self.num_envs} nav worlds")
        self._rngs = [s if isinstance(s, np.random.Generator) else np.random.default_rng(
            None if s is None else [int(v) for v in s] if isinstance(s, (list, tuple)) else int(s)) for s in seeds]
        self._last[:] = self._first_last

    def reset(self, seeds=None) -> np.ndarray:
        """Start a new episode in every world; returns the observations."""
        if seeds is not None:
            self.seed(seeds)
        self.reset_worlds(self._all)
        return self.observe()

    def reset_worlds(self, mask) -> None:
        """Start a new episode in the worlds where ``mask`` is true (their observations change)."""
        c, s = self.config, self.stage
        idx = np.flatnonzero(mask)
        if not len(idx):
            return
        self.t[idx], self.command[idx] = 0, 0.0
        self.done[idx] = self.success[idx] = self.collided[idx] = False
        for k in idx:
            rng = self._rngs[k]
            if c.random_phase and s.loop_s:
                self.phase[k] = rng.uniform(0.0, s.loop_s)
            self._move_circles(np.array([k]))
            if c.random_start:
                clear = circle_distance2(s.goals, np.repeat(self.circles[k:k + 1], len(s.goals), axis=0))
                ok = np.flatnonzero((clear >= (self.circles[k, :, 2] + c.robot_radius) ** 2).all(axis=1))
                if not ok.size:
                    raise ConfigError(f"nav stage {s.name!r}: random_start finds no candidate clear of the cylinders")
                self.pose[k] = (*s.goals[ok[rng.integers(len(ok))]], rng.uniform(-math.pi, math.pi))
            else:
                self.pose[k] = s.start
            choices = self._goal_choices(self.pose[k, :2], k)
            if not choices.size:
                raise ConfigError(f"nav stage {s.name!r}: no goal {2 * c.goal_radius:g} m or more from the start "
                                  f"{tuple(self.pose[k, :2])}")
            j = choices[rng.integers(len(choices))]
            self.goal[k] = s.goals[j]
            self._last[k] = s.goals[j] if s.goal_rule == "tb3_grid" else j
        self.distance[idx] = self.start_distance[idx] = np.hypot(*(self.goal[idx] - self.pose[idx, :2]).T)
        self._scan(idx)

    def _goal_choices(self, start: np.ndarray, k: int) -> np.ndarray:
        """The candidate goals world ``k`` may draw next from ``start`` (the stage's rule, the class docstring)."""
        s, g = self.stage, self.stage.goals
        ok = (g[:, 0] - start[0]) ** 2 + (g[:, 1] - start[1]) ** 2 >= (2.0 * self.config.goal_radius) ** 2
        if s.goal_rule == "tb3_grid":
            ok &= ~((np.abs(g[:, 0] - self._last[k, 0]) < 1.0) & (np.abs(g[:, 1] - self._last[k, 1]) < 1.0))
        elif s.goal_rule == "tb3_list":
            ok[int(self._last[k, 0])] = False
        return np.flatnonzero(ok)

    # ------------------------------------------------------------------ step
    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One step of every running world: ``actions`` ``(K,)`` action indices, or ``(K, 2)`` commands
        ``(v, ω)`` (continuous; clipped to the speed limits).  Returns ``(obs, rewards, terminated, truncated)``.
        """
        c, K = self.config, self.num_envs
        running = ~self.done
        idx = np.flatnonzero(running)
        v, w = self._commands(actions)
        if self._lib is not None:
            drive, (pose, *_) = self._c_args
            self._lib.gridnav_nav_drive(len(idx), _ptr(idx), pose, _ptr(v), _ptr(w), c.dt, *drive)
        else:
            for k in idx:
                vel = (v[k], 0.0, w[k]) if self._ssmr is None else \
                    body_velocity(*wheel_speeds(v[k], w[k], self._ssmr), self._ssmr)
                x, y, theta = arc_step(tuple(self.pose[k]), vel, c.dt)
                self.pose[k] = (x, y, wrap_angle(theta))
        self.command[idx, 0], self.command[idx, 1] = v[idx], w[idx]
        self.t[idx] += 1
        self._move_circles(idx)
        self._scan(idx)
        before = self.distance.copy()
        self.distance[idx] = np.hypot(*(self.goal[idx] - self.pose[idx, :2]).T)
        if self._lib is not None:
            hit = self._hit[idx] != 0                 # the kernel's, from its cast
        else:
            p = self.pose[idx, :2]
            hit = (segment_distance2(p, self.stage.segments).min(axis=1, initial=np.inf) < c.robot_radius ** 2)
            if self.circles.shape[1]:
                reach = (self.circles[idx, :, 2] + c.robot_radius) ** 2
                hit |= (circle_distance2(p, self.circles[idx]) < reach).any(axis=1)
        goal = self.distance[idx] < c.goal_radius
        rewards = np.zeros(K)
        tb3 = c.reward == "tb3"
        rewards[idx] = step_rewards(c, self.stage, goal, hit, self.heading()[idx] if tb3 else None, w[idx],
                                    self.distance[idx], before[idx], self.start_distance[idx],
                                    self.laser()[idx].min(axis=1) if tb3 else None)
        terminated, truncated = np.zeros(K, dtype=bool), np.zeros(K, dtype=bool)
        self.success[idx], self.collided[idx] = goal, hit & ~goal
        terminated[idx] = goal | hit
        truncated[idx] = ~terminated[idx] & (self.t[idx] >= c.max_steps)
        self.done |= terminated | truncated
        return self.observe(), rewards, terminated, truncated

    def _commands(self, actions) -> tuple[np.ndarray, np.ndarray]:
        """``(v, ω)`` of each world's action."""
        c, K = self.config, self.num_envs
        if c.continuous:
            a = np.asarray(actions, dtype=np.float64).reshape(K, 2)
            return np.clip(a[:, 0], c.min_speed, c.max_speed), np.clip(a[:, 1], -c.max_yaw_rate, c.max_yaw_rate)
        a = np.asarray(actions).reshape(K)
        if not np.issubdtype(a.dtype, np.integer) or a.min() < 0 or a.max() >= c.yaw_actions:
            raise ConfigError(f"nav actions {a.tolist()!r} must be whole numbers in 0..{c.yaw_actions - 1}")
        return np.full(K, c.forward_speed), self._yaw_rates[a]

    def _move_circles(self, idx: np.ndarray) -> None:
        """The moving cylinders of worlds ``idx`` where they stand at their time ``t dt + phase``."""
        s = self.stage
        if not (s.orbits or s.routes):
            return
        time = self.t[idx] * self.config.dt + self.phase[idx]
        j = len(s.cylinders)
        for cx, cy, radius, phase, rate, _ in s.orbits:
            a = phase + rate * time
            self.circles[idx, j, 0], self.circles[idx, j, 1] = cx + radius * np.cos(a), cy + radius * np.sin(a)
            j += 1
        for points, ends in self._routes:
            tau = np.fmod(time, ends[-1])
            leg = np.minimum(np.searchsorted(ends, tau, side="right") - 1, len(ends) - 2)
            f = ((tau - ends[leg]) / (ends[leg + 1] - ends[leg]))[:, None]
            self.circles[idx, j, :2] = points[leg] + f * (points[leg + 1] - points[leg])
            j += 1

    def _scan(self, idx: np.ndarray) -> None:
        """The laser of worlds ``idx`` from where they stand (``ranges``; noise from their generators); the kernel
        also tests them for collisions (``_hit``).
        """
        c = self.config
        a = self.pose[idx, 2:3] + self._beams
        dirs = np.stack([np.cos(a), np.sin(a)], axis=2)
        if self._lib is not None:
            pose, segments, circles, ranges, hit = self._c_args[1]
            self._lib.gridnav_nav_cast(len(idx), _ptr(idx), len(self._beams), len(self._segments),
                                       self.circles.shape[1], pose, _ptr(dirs), segments, circles, c.max_range,
                                       ranges, hit, c.robot_radius, c.robot_radius ** 2)
        else:
            self.ranges[idx] = cast(self.pose[idx, :2], dirs, self.stage.segments, self.circles[idx], c.max_range)
        if c.laser_noise > 0:
            for k in idx:
                noisy = self.ranges[k] + self._rngs[k].normal(0.0, c.laser_noise, len(self._beams))
                self.ranges[k] = np.clip(noisy, 0.0, c.max_range)

    # ----------------------------------------------------------- observations
    def heading(self) -> np.ndarray:
        """The goal's angle in each robot's frame ``(K,)``, in ``[-pi, pi)`` (counter-clockwise: to the left)."""
        d = self.goal - self.pose[:, :2]
        return wrap(np.arctan2(d[:, 1], d[:, 0]) - self.pose[:, 2])

    def laser(self) -> np.ndarray:
        """The ranges ``(K, beams)`` as a laser reports them: float32, as sensor_msgs/LaserScan carries them, so
        that a lock-step run over ROS observes (and is rewarded) bit for bit as the headless one.
        """
        return self.ranges.astype(np.float32).astype(np.float64)

    def observe(self) -> np.ndarray:
        """``(K, beams + 4)`` float32: ranges / max_range, goal distance / max_range, goal angle / pi, the last
        command ``v / max_speed``, ``ω / max_yaw_rate``.
        """
        c = self.config
        return np.concatenate([self.laser() / c.max_range, (self.distance / c.max_range)[:, None],
                               (self.heading() / math.pi)[:, None], self.command / [c.max_speed, c.max_yaw_rate]],
                              axis=1).astype(np.float32)

    def obs_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The observations' lowest and highest values (the goal's distance: the walls' extent's diagonal)."""
        c = self.config
        x0, y0, x1, y1 = self.extent()
        low = np.concatenate([np.zeros(c.beams + 1), [-1.0, min(c.min_speed, 0.0) / c.max_speed, -1.0]])
        high = np.concatenate([np.ones(c.beams), [math.hypot(x1 - x0, y1 - y0) / c.max_range, 1.0, 1.0, 1.0]])
        return low.astype(np.float32), high.astype(np.float32)

    def extent(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the walls (their outer faces)."""
        seg = self.stage.segments
        return (float(min(seg[:, 0].min(), seg[:, 2].min())), float(min(seg[:, 1].min(), seg[:, 3].min())),
                float(max(seg[:, 0].max(), seg[:, 2].max())), float(max(seg[:, 1].max(), seg[:, 3].max())))

    # ----------------------------------------------------------------- images
    def _pixels(self) -> tuple[float, float, float, int, int]:
        """``(scale, xmin, ymax, height, width)``: a point ``(x, y)`` is pixel ``((x - xmin) s, (ymax - y) s)``."""
        x0, y0, x1, y1 = self.extent()
        scale = self.config.image_size / max(x1 - x0, y1 - y0)
        return scale, x0, y1, max(1, round((y1 - y0) * scale)), max(1, round((x1 - x0) * scale))

    def walls_in(self, x0: float, y1: float, scale: float, rows: int, cols: int) -> np.ndarray:
        """Whether the centre of each cell ``(rows, cols)``, ``scale`` cells a metre, lies in a wall (row 0 at the
        top, ``y1``; column 0 at the left, ``x0``): the images' floor and ROS's /map.
        """
        yy, xx = np.mgrid[0:rows, 0:cols]
        x, y = x0 + (xx + 0.5) / scale, y1 - (yy + 0.5) / scale
        wall = np.zeros((rows, cols), dtype=bool)
        for cx, cy, length, thick, yaw in self.stage.boxes:
            u = (x - cx) * math.cos(yaw) + (y - cy) * math.sin(yaw)
            v = (y - cy) * math.cos(yaw) - (x - cx) * math.sin(yaw)
            wall |= (np.abs(u) <= length / 2) & (np.abs(v) <= thick / 2)
        if self.stage.blocked is not None:
            b, (bx0, _, bx1, by1) = self.stage.blocked, self.stage.bounds
            res = (bx1 - bx0) / b.shape[1]
            r = np.clip(((by1 - y) / res).astype(np.int64), 0, b.shape[0] - 1)
            wall |= b[r, np.clip(((x - bx0) / res).astype(np.int64), 0, b.shape[1] - 1)]
        return wall

    def _background(self) -> np.ndarray:
        """The walls on the floor, drawn once."""
        if getattr(self, "_floor", None) is None:
            scale, x0, y1, h, w = self._pixels()
            wall = self.walls_in(x0, y1, scale, h, w)
            self._floor = np.where(wall[:, :, None], np.array(COLORS["wall"], dtype=np.uint8),
                                   np.array(COLORS["free"], dtype=np.uint8))
        return self._floor

    def trail(self) -> Trail:
        """A :class:`~gridnav_ros.core.worlds.render.Trail` for :meth:`render_rgb`'s frames."""
        scale, _, _, h, w = self._pixels()
        return Trail((h, w), width=max(1.0, 0.02 * scale))

    def follow(self, trail: Trail, k: int = 0) -> None:
        """Extend ``trail`` to world ``k``'s robot, where it stands now."""
        scale, x0, y1, _, _ = self._pixels()
        trail.add(((self.pose[k, 0] - x0) * scale, (y1 - self.pose[k, 1]) * scale))

    def render_rgb(self, k: int = 0, trail: Trail | None = None) -> np.ndarray:
        """World ``k`` as RGB ``(H, W, 3)`` uint8: walls, the trail, the goal (its radius), the cylinders, the
        laser's end points and the robot (its disc and heading).
        """
        scale, x0, y1, _, _ = self._pixels()
        img = self._background().copy()

        def at(x, y):
            return (x - x0) * scale, (y1 - y) * scale

        if trail is not None:
            img[trail.mask] = COLORS["path"]
        fill_disc(img, *at(*self.goal[k]), self.config.goal_radius * scale, COLORS["goal"])
        for x, y, r in self.circles[k]:
            fill_disc(img, *at(x, y), r * scale, COLORS["wall"])
        x, y, theta = self.pose[k]
        beams = theta + self._beams
        ends = self.pose[k, :2] + self.ranges[k, :, None] * np.stack([np.cos(beams), np.sin(beams)], axis=1)
        for ex, ey in ends:
            fill_disc(img, *at(ex, ey), max(1.0, 0.02 * scale), COLORS["cliff"])
        fill_disc(img, *at(x, y), self.config.robot_radius * scale, COLORS["robot"])
        tip = at(x + self.config.robot_radius * math.cos(theta), y + self.config.robot_radius * math.sin(theta))
        fill_segment(img, at(x, y), tip, max(1.0, 0.02 * scale), COLORS["heading"])
        return img


__all__ = ["VecNav"]
