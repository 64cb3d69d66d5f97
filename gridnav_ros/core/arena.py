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

"""Seed 004's arena: dodge circles sprayed from the centre, K arenas at once in numpy.

The world (seed 004, §3.1), in pixels and frames
================================================
A ``size`` x ``size`` (400 x 400) area, origin top-left, x right, y down; every
object a circle; one frame is ``dt = 1/60`` s.  While an episode runs, every
``spawn_every`` (12) frames 16 obstacles appear at the centre: for ``i`` in 0..7
one at angle ``2πi/8 + offset`` with speed 90 px/s and one at ``2πi/8 − offset``
with speed 60 px/s, ``offset = sin(t/1440 · 2π) · 2π`` (``t`` the frame).  One
frame, in the seed's order: spawn (when due) → every obstacle moves ``v · dt``
and is deleted once its centre leaves the area → the agent moves → collision
(centre distance ≤ the sum of the radii) → ``t += 1``.  The episode ends on a
collision (terminated) or when ``t`` reaches ``max_frames`` (3600; truncated).

The agent has 9 actions (0 stay, 1 up, 2 up-right, 3 right, 4 down-right, 5 down,
6 down-left, 7 left, 8 up-left) at ``agent_speed`` px/s, diagonals scaled by
√2/2; a move that would take any part of the agent out of the area is refused
(velocity 0, the seed's "invalid action").  One step repeats the action for
``frame_skip`` (3) frames; its reward is +0.1 per frame survived and −1.0 when
the episode ended by a collision and the step would have ended before
``max_frames`` (the seed checks ``time < 3600`` after the step's last frame, so a
collision in the final step goes unpunished).  An ended arena stays frozen (the
seed keeps moving it to the end of the step; only the final observation's
later frames differ).  An episode therefore
lasts at most 3600 / 3 = 1200 steps.  (The seed's ``reset`` also runs one step
of action 0 to fill its first frame stack; here ``reset`` returns the frames of
the start instead, so the agent chooses from frame 0 and all 1200 steps are its.)

What the seed leaves open, and our values (all parameters of :class:`ArenaConfig`)
-------------------------------------------------------------------------------
``radius`` 8 px (agent and obstacles: the seed's ``EnvObject`` gives every object
the same radius ``R``).  8 px is 3.2 px in the 160 x 160 frames, so every circle
covers whole pixels there; with it a uniformly random policy survives about as
long as the seed's random row (Table 4-2: 7 to 82 recorded steps, 20 more
counting the 60 frames it does not record).  ``agent_speed`` 120 px/s: faster
than the fastest obstacle (90 px/s), so dodging is possible, not so fast that
it is trivial.  ``start`` (200, 300): 100 px below the centre, so the first
wave arrives after about one second -- the seed's remark that nothing is near
the agent in the first 60 frames.

Seeded variants (so a policy has to generalise): ``random_start`` (a uniform
start at least ``start_clearance`` px from the centre), ``random_phase`` (the
spawn pattern starts at a random ``t`` offset in [0, 1440)), ``speed_jitter``
``j`` (each obstacle's speed × U(1 − j, 1 + j)).  Each arena draws them from its
own generator at reset, so K arenas equal K single ones with the same seeds.

Observations (``obs``)
----------------------
``pixels``  the seed's: greyscale frames, background 128, obstacles 0, the agent
            255, the ``frame_skip`` frames of the step stacked, ``image_size``
            square (160), uint8 ``(3, H, W)``.  Drawn directly at that size: a
            pixel is an object's when its centre lies within the radius (scaled),
            so a frame holds exactly the three values (the seed draws at 400 and
            resizes, which blurs edges).
``scan``    a 2D laser at the agent's centre: ``beams`` (32) rays, beam ``j`` at
            angle ``2πj/beams`` counter-clockwise from +x with y *up* (REP 103:
            the arena's y axis flipped), the range to the nearest obstacle edge or
            wall, clipped at ``max_range`` (200 px), divided by it; the scans of
            the last ``stack`` (2) steps, newest first, then the agent's position
            (x, y) / size.  float32.
``state``   the agent's position / size, then the nearest ``nearest`` (8)
            obstacles' relative position / size and velocity / 90 px/s, nearest
            first, each with a presence flag (0 rows when fewer exist).  float32.

:class:`VecArena` keeps every arena in arrays -- obstacle slots ``(K, S)``, one
slot ring per arena (a wave overwrites the slots of one that has surely left) --
so a step of K arenas is a fixed number of numpy calls, with no Python loop over
arenas or obstacles.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import ConfigError, unknown_key_hint
from .values import to_bool, to_float, to_int

OBSERVATIONS = ("pixels", "scan", "state")
ACTION_NAMES = ("stay", "up", "up-right", "right", "down-right", "down", "down-left", "left", "up-left")
_DIAG = math.sqrt(2.0) / 2.0
# (dx, dy) per action in the arena's pixel frame (y down): 1 up is -y.
ACTION_DIRECTIONS = np.array([(0, 0), (0, -1), (_DIAG, -_DIAG), (1, 0), (_DIAG, _DIAG), (0, 1),
                              (-_DIAG, _DIAG), (-1, 0), (-_DIAG, -_DIAG)], dtype=np.float64)
N_ACTIONS = len(ACTION_NAMES)
BACKGROUND, OBSTACLE, AGENT = 128, 0, 255
WAVE = 16                      # obstacles per spawn: 8 directions x 2 speeds


@dataclass(frozen=True)
class ArenaConfig:
    """The arena's parameters; the defaults are seed 004's world (see the module docstring)."""

    size: float = 400.0               # side of the square area [px]
    dt: float = 1.0 / 60.0            # one frame [s]
    max_frames: int = 3600            # episode cap (truncation)
    frame_skip: int = 3               # frames per step (the action repeats)
    spawn_every: int = 12             # frames between waves
    fast_speed: float = 90.0          # obstacle speeds [px/s]
    slow_speed: float = 60.0
    offset_period: float = 1440.0     # frames of one turn of the spray pattern
    radius: float = 8.0               # every object's radius [px] (ours)
    agent_speed: float = 120.0        # [px/s] (ours)
    start: tuple[float, float] = (200.0, 300.0)   # agent start (x, y) [px] (ours)
    survive_reward: float = 0.1       # per frame survived
    collision_reward: float = -1.0    # once, on a collision before max_frames
    random_start: bool = False
    start_clearance: float = 100.0    # random_start: at least this far from the centre [px]
    random_phase: bool = False
    speed_jitter: float = 0.0         # obstacle speed x U(1 - j, 1 + j)
    obs: str = "scan"
    image_size: int = 160             # pixels: side of the frames
    beams: int = 32                   # scan: rays over 360 degrees
    max_range: float = 200.0          # scan: clip [px]
    stack: int = 2                    # scan: steps of scans in one observation
    nearest: int = 8                  # state: obstacles listed

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", tuple(float(v) for v in self.start))
        if self.obs not in OBSERVATIONS:
            raise ConfigError(f"unknown arena observation {self.obs!r} (choose from {', '.join(OBSERVATIONS)})")
        for name in ("size", "dt", "fast_speed", "slow_speed", "offset_period", "radius", "agent_speed",
                     "max_range"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"arena {name}={v!r} must be a positive number")
        for name in ("max_frames", "frame_skip", "spawn_every", "image_size", "beams", "stack", "nearest"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 1:
                raise ConfigError(f"arena {name}={v!r} must be a whole number of at least 1")
        if not 0.0 <= float(self.speed_jitter) < 1.0:
            raise ConfigError(f"arena speed_jitter={self.speed_jitter!r} must lie in [0, 1)")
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
        if self.obs == "scan":
            return (self.stack * self.beams + 2,)
        return (2 + 5 * self.nearest,)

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


ARENA_OPTIONS = tuple(f.name for f in dataclasses.fields(ArenaConfig))


def make_arena_config(options: dict[str, Any] | None = None) -> ArenaConfig:
    """An :class:`ArenaConfig` from plain options (YAML/command line); unknown keys raise ConfigError."""
    options = dict(options or {})
    values: dict[str, Any] = {}
    defaults = ArenaConfig()
    for key, value in options.items():
        if key not in ARENA_OPTIONS:
            raise ConfigError(f"unknown arena parameter {key!r}{unknown_key_hint(key, ARENA_OPTIONS)}")
        default = getattr(defaults, key)
        label = f"arena {key}"
        if key == "start":
            if not isinstance(value, (list, tuple)) or len(value) != 2:
                raise ConfigError(f"arena start={value!r} must be two numbers (x, y) in px")
            value = tuple(to_float(v, label) for v in value)
        elif isinstance(default, bool):
            value = to_bool(value, label)
        elif isinstance(default, int):
            value = to_int(value, label)
        elif isinstance(default, float):
            value = to_float(value, label)
        values[key] = value
    return ArenaConfig(**values)


class VecArena:
    """``num_envs`` arenas stepped together (the numpy state of all of them).

    ``reset(seeds)`` starts every arena (``seeds``: one per arena, an int for
    ``seed, seed+1, ...``, or None to keep the generators); ``reset_arenas(mask)``
    restarts some; ``step(actions)`` advances every running arena one step
    (``frame_skip`` frames) and returns ``(obs, rewards, terminated, truncated)``.
    Arenas already ended stay frozen until reset.  ``observe()`` gives the
    current observations.
    """

    def __init__(self, config: ArenaConfig | None = None, num_envs: int = 1, seed: int | None = None) -> None:
        self.config = config if config is not None else ArenaConfig()
        if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool) or num_envs < 1:
            raise ConfigError(f"num_envs={num_envs!r} must be a whole number of at least 1 (K arenas)")
        c = self.config
        self.num_envs = K = int(num_envs)
        self.n_slots = S = c.slots()
        self.waves = S // WAVE
        self.t = np.zeros(K, dtype=np.int64)
        self.done = np.ones(K, dtype=bool)
        self.collided = np.zeros(K, dtype=bool)
        self.agent = np.zeros((K, 2))
        self.px, self.py = np.zeros((K, S)), np.zeros((K, S))        # obstacle centres [px]
        self.vx, self.vy = np.zeros((K, S)), np.zeros((K, S))        # and velocities [px/s]
        self.alive = np.zeros((K, S), dtype=bool)
        self.phase = np.zeros(K)
        self.episode_waves = -(-c.max_frames // c.spawn_every) + 1
        self.jitter = np.ones((K, self.episode_waves, WAVE))
        self._rngs = [np.random.default_rng(None if seed is None else [int(seed), k]) for k in range(K)]
        self._frames = np.zeros((K, c.frame_skip, c.image_size, c.image_size), dtype=np.uint8) \
            if c.obs == "pixels" else None
        self._scans = np.zeros((K, c.stack, c.beams), dtype=np.float32) if c.obs == "scan" else None
        angles = 2.0 * np.pi * np.arange(c.beams) / c.beams
        self.beam_dirs = np.stack([np.cos(angles), -np.sin(angles)], axis=1)   # pixel frame (y down)
        self._wave_i = np.arange(8)
        self._all = np.ones(K, dtype=bool)

    # ----------------------------------------------------------------- reset
    def seed(self, seeds) -> None:
        """Re-seed every arena's generator: an int (arena k gets ``[seed, k]``) or one seed per arena."""
        if isinstance(seeds, (int, np.integer)):
            self._rngs = [np.random.default_rng([int(seeds), k]) for k in range(self.num_envs)]
        else:
            seeds = list(seeds)
            if len(seeds) != self.num_envs:
                raise ConfigError(f"{len(seeds)} seeds for {self.num_envs} arenas")
            self._rngs = [np.random.default_rng(None if s is None else int(s)) for s in seeds]

    def reset(self, seeds=None) -> np.ndarray:
        """Start a new episode in every arena; returns the observations."""
        if seeds is not None:
            self.seed(seeds)
        self.reset_arenas(self._all)
        return self.observe()

    def reset_arenas(self, mask) -> None:
        """Start a new episode in the arenas where ``mask`` is true (their observations change)."""
        c = self.config
        idx = np.flatnonzero(mask)
        if not len(idx):
            return
        self.t[idx] = 0
        self.done[idx] = False
        self.collided[idx] = False
        self.alive[idx] = False
        for k in idx:        # per reset, not per frame: each arena's own generator
            rng = self._rngs[k]
            self.agent[k] = self._draw_start(rng) if c.random_start else c.start
            self.phase[k] = rng.uniform(0.0, c.offset_period) if c.random_phase else 0.0
            if c.speed_jitter > 0:
                self.jitter[k] = rng.uniform(1.0 - c.speed_jitter, 1.0 + c.speed_jitter,
                                             size=(self.episode_waves, WAVE))
        if self._frames is not None:
            frame = self.render(idx)
            self._frames[idx] = frame[:, None]
        if self._scans is not None:
            self._scans[idx] = self.scan(idx)[:, None]

    def _draw_start(self, rng: np.random.Generator) -> np.ndarray:
        c = self.config
        lo, hi = c.radius, c.size - c.radius
        cx, cy = c.centre
        while True:
            p = rng.uniform(lo, hi, size=2)
            if math.hypot(p[0] - cx, p[1] - cy) >= c.start_clearance:
                return p

    # ------------------------------------------------------------------ step
    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One step (``frame_skip`` frames, the action repeated) of every running arena."""
        c = self.config
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,) or not np.issubdtype(actions.dtype, np.integer):
            raise ConfigError(f"actions must be {self.num_envs} integers, got {actions!r}")
        if actions.min() < 0 or actions.max() >= N_ACTIONS:
            raise ConfigError(f"actions must lie in 0..{N_ACTIONS - 1}, got {actions.tolist()!r}")
        running = ~self.done
        step_end = self.t + c.frame_skip            # the frame the step would end at
        rewards = np.zeros(self.num_envs)
        velocity = ACTION_DIRECTIONS[actions] * (c.agent_speed * c.dt)
        for f in range(c.frame_skip):
            self._frame(velocity)
            rewards += np.where(running & ~self.done, c.survive_reward, 0.0)
            if self._frames is not None:
                self._frames[running, f] = self.render(np.flatnonzero(running))
        terminated = running & self.collided
        truncated = running & ~self.collided & (self.t >= c.max_frames)
        self.done |= truncated
        rewards += np.where(terminated & (step_end < c.max_frames), c.collision_reward, 0.0)
        if self._scans is not None:
            idx = np.flatnonzero(running)
            self._scans[idx] = np.roll(self._scans[idx], 1, axis=1)
            self._scans[idx, 0] = self.scan(idx)
        return self.observe(), rewards, terminated, truncated

    def _frame(self, velocity: np.ndarray) -> None:
        """One frame of every running arena, in the seed's order."""
        c = self.config
        run = ~self.done
        spawn = np.flatnonzero(run & (self.t % c.spawn_every == 0))
        if len(spawn):
            self._spawn(spawn)
        if run.all():
            self.px += self.vx * c.dt
            self.py += self.vy * c.dt
        else:                                   # ended arenas stay as they ended
            step = np.where(run, c.dt, 0.0)[:, None]
            self.px += self.vx * step
            self.py += self.vy * step
        px, py = self.px, self.py
        self.alive &= (px >= 0.0) & (px <= c.size) & (py >= 0.0) & (py <= c.size)
        new = self.agent + velocity * run[:, None]
        lo, hi = c.radius, c.size - c.radius
        inside = (new[:, 0] >= lo) & (new[:, 0] <= hi) & (new[:, 1] >= lo) & (new[:, 1] <= hi)
        self.agent[inside] = new[inside]
        dx = px - self.agent[:, 0:1]
        dy = py - self.agent[:, 1:2]
        d2 = dx * dx + dy * dy
        hit = (self.alive & (d2 <= (2.0 * c.radius) ** 2)).any(axis=1) & run
        self.collided |= hit
        self.done |= hit
        self.t += run

    def _spawn(self, idx: np.ndarray) -> None:
        c = self.config
        t = self.t[idx].astype(np.float64)
        offset = np.sin((t + self.phase[idx]) / c.offset_period * 2.0 * np.pi) * 2.0 * np.pi
        base = 2.0 * np.pi * self._wave_i / 8.0
        fast = base[None, :] + offset[:, None]                 # (n, 8)
        slow = base[None, :] - offset[:, None]
        angles = np.stack([fast, slow], axis=2).reshape(len(idx), WAVE)    # o1, o2 for each i
        speeds = np.tile([c.fast_speed, c.slow_speed], 8)[None, :]
        wave = self.t[idx] // c.spawn_every
        speeds = speeds * self.jitter[idx, np.minimum(wave, self.episode_waves - 1)]
        slots = (wave % self.waves)[:, None] * WAVE + np.arange(WAVE)[None, :]
        rows = idx[:, None]
        self.px[rows, slots], self.py[rows, slots] = c.centre
        self.vx[rows, slots] = np.cos(angles) * speeds
        self.vy[rows, slots] = np.sin(angles) * speeds
        self.alive[rows, slots] = True

    # ----------------------------------------------------------- observations
    def observe(self) -> np.ndarray:
        """The current observation of every arena (``(K,) + config.obs_shape``)."""
        c = self.config
        if c.obs == "pixels":
            return self._frames.copy()
        if c.obs == "scan":
            K = self.num_envs
            pos = (self.agent / c.size).astype(np.float32)
            return np.concatenate([self._scans.reshape(K, -1), pos], axis=1)
        return self.state()

    def scan(self, idx=None) -> np.ndarray:
        """Laser ranges ``(n, beams)`` from the agent's centre, clipped at max_range, / max_range."""
        c = self.config
        idx = np.arange(self.num_envs) if idx is None else np.asarray(idx)
        p = self.agent[idx]                                   # (n, 2)
        dirs = self.beam_dirs                                 # (B, 2)
        with np.errstate(divide="ignore", invalid="ignore"):
            tx = np.where(dirs[None, :, 0] > 0, (c.size - p[:, None, 0]) / dirs[None, :, 0],
                          np.where(dirs[None, :, 0] < 0, -p[:, None, 0] / dirs[None, :, 0], np.inf))
            ty = np.where(dirs[None, :, 1] > 0, (c.size - p[:, None, 1]) / dirs[None, :, 1],
                          np.where(dirs[None, :, 1] < 0, -p[:, None, 1] / dirs[None, :, 1], np.inf))
        ranges = np.minimum(np.minimum(tx, ty), c.max_range)
        dx = self.px[idx] - p[:, 0:1]                         # (n, S)
        dy = self.py[idx] - p[:, 1:2]
        d2 = dx * dx + dy * dy
        near = self.alive[idx] & (d2 <= (c.max_range + c.radius) ** 2)
        if near.any():
            rows, slots = np.nonzero(near)
            b = np.outer(dx[rows, slots], dirs[:, 0]) + np.outer(dy[rows, slots], dirs[:, 1])  # (m, B)
            perp2 = d2[rows, slots][:, None] - b * b
            half = np.sqrt(np.maximum(c.radius ** 2 - perp2, 0.0))
            hit = (perp2 <= c.radius ** 2) & (b + half > 0)
            dist = np.where(hit, np.maximum(b - half, 0.0), np.inf)
            starts = np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])   # rows come sorted
            owners = rows[starts]
            ranges[owners] = np.minimum(ranges[owners], np.minimum.reduceat(dist, starts, axis=0))
        return (ranges / c.max_range).astype(np.float32)

    def state(self) -> np.ndarray:
        """The ``state`` observation ``(K, 2 + 5·nearest)`` (see the module docstring)."""
        c = self.config
        K, k = self.num_envs, c.nearest
        dx = self.px - self.agent[:, 0:1]
        dy = self.py - self.agent[:, 1:2]
        d2 = np.where(self.alive, dx * dx + dy * dy, np.inf)
        kk = min(k, self.n_slots)
        order = np.argsort(d2, axis=1, kind="stable")[:, :kk]
        rows = np.arange(K)[:, None]
        present = np.isfinite(d2[rows, order])
        feats = np.zeros((K, k, 5), dtype=np.float32)
        for j, (arr, scale) in enumerate(((dx, c.size), (dy, c.size), (self.vx, c.fast_speed),
                                          (self.vy, c.fast_speed))):
            feats[:, :kk, j] = np.where(present, arr[rows, order] / scale, 0.0)
        feats[:, :kk, 4] = present
        return np.concatenate([(self.agent / c.size).astype(np.float32), feats.reshape(K, -1)], axis=1)

    def render(self, idx=None, size: int | None = None) -> np.ndarray:
        """Greyscale frames ``(n, size, size)`` uint8 of arenas ``idx`` (default image_size)."""
        c = self.config
        idx = np.arange(self.num_envs) if idx is None else np.asarray(idx)
        size = c.image_size if size is None else int(size)
        n = len(idx)
        img = np.full((n, size, size), BACKGROUND, dtype=np.uint8)
        if n == 0:
            return img
        scale = size / c.size
        rows, slots = np.nonzero(self.alive[idx])
        centres = np.stack([self.px[idx[rows], slots], self.py[idx[rows], slots]], axis=1)
        self._draw(img, rows, centres, OBSTACLE, scale)
        self._draw(img, np.arange(n), self.agent[idx], AGENT, scale)
        return img

    def _draw(self, img: np.ndarray, which: np.ndarray, centres: np.ndarray, value: int, scale: float) -> None:
        """Fill discs of ``radius`` (scaled) at ``centres`` into ``img[which]``, all at once.

        A pixel ``(i, j)`` belongs to a disc when its centre ``((j + .5), (i + .5)) / scale``
        lies within the radius of the disc's centre.
        """
        if not len(which):
            return
        n, size, _ = img.shape
        r = self.config.radius * scale
        cx, cy = centres[:, 0] * scale, centres[:, 1] * scale
        span = int(math.ceil(r)) + 1
        off = np.arange(-span, span + 1)
        j = np.floor(cx).astype(np.int64)[:, None, None] + off[None, None, :]      # (m, 1, w)
        i = np.floor(cy).astype(np.int64)[:, None, None] + off[None, :, None]      # (m, w, 1)
        inside = ((j + 0.5 - cx[:, None, None]) ** 2 + (i + 0.5 - cy[:, None, None]) ** 2 <= r * r)
        inside &= (j >= 0) & (j < size) & (i >= 0) & (i < size)
        m, a, b = np.nonzero(inside)
        flat = (which[m] * size + i[m, a, 0]) * size + j[m, 0, b]
        img.reshape(-1)[flat] = value

    def obstacles(self, k: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Arena ``k``'s live obstacles: positions ``(m, 2)`` and velocities ``(m, 2)`` in px, px/s."""
        live = self.alive[k]
        return (np.stack([self.px[k, live], self.py[k, live]], axis=1),
                np.stack([self.vx[k, live], self.vy[k, live]], axis=1))


__all__ = ["ACTION_DIRECTIONS", "ACTION_NAMES", "ARENA_OPTIONS", "ArenaConfig", "N_ACTIONS", "OBSERVATIONS",
           "VecArena", "make_arena_config"]
