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

"""Seed 004's arena: dodge circles sprayed from the centre, K arenas at once (numpy, or a compiled kernel).

A ``size`` x ``size`` area (400 px) of frames of ``dt = 1/60`` s: every ``spawn_every`` frames 16 obstacles
leave the centre along a rotating pattern; the agent has 9 actions (stay and 8 directions) at ``agent_speed``;
one step repeats the action for ``frame_skip`` frames (+0.1 a frame survived, −1.0 for a collision); an episode
ends on a collision (terminated) or at ``max_frames`` (truncated).  Observations ``pixels`` (the seed's stacked
frames), ``scan`` (a 2D laser plus the position) or ``state`` (the position and the nearest obstacles); seeded
variants ``random_start``, ``random_phase``, ``speed_jitter`` and ``action_noise``; an optional time feature.

:class:`VecArena` keeps every arena in arrays, so a step of K arenas is a fixed number of numpy calls; where a C
compiler is found it steps, scans, lists and draws in ``arena_kernel.c`` (beside this file; built at first use
by :mod:`~gridnav_ros.core.base.cbuild`) with the numpy path's results bit for bit
(``GRIDNAV_KERNEL=python`` or ``VecArena(..., kernel=False)``: numpy).  The world's rules as the seed states
them, what it leaves open and our values, the observations and both simulators' algorithms are specified in
``docs/arena.md``.
"""

from __future__ import annotations

import ctypes
import math
from pathlib import Path

import numpy as np

from ..base.cbuild import Kernel
from ..base.cbuild import address as _ptr
from ..base.errors import ConfigError, check_memory
from ..worlds.render import COLORS, Trail
from .config import ACTION_DIRECTIONS, N_ACTIONS, WAVE, ArenaConfig, remaining_time, survival_reward

BACKGROUND, OBSTACLE, AGENT = 128, 0, 255       # the pixel frames' grey levels (seed 004)

_NARROW = 4096         # above this many slots (K x S), a step checks only its candidate obstacles each frame
_DENSE_SCAN = 2048     # up to this many (obstacle, beam) pairs, a scan tries every beam on every obstacle
_ANGLE_MARGIN = 1e-6   # [rad] added to an obstacle's half-angle when choosing the beams it may cross


def _declare(lib: ctypes.CDLL) -> None:
    p, i64, f64 = ctypes.c_void_p, ctypes.c_int64, ctypes.c_double
    lib.gridnav_arena_render.restype = None
    lib.gridnav_arena_render.argtypes = [i64, p, i64, p, p, p, p, p, i64, i64, f64, f64, i64, i64, p, i64, i64]
    lib.gridnav_arena_advance.restype = None
    lib.gridnav_arena_advance.argtypes = (
        [i64, i64, i64, p, p, p, p]                       # K, S, frames, done, collided, agent, velocity
        + [p] * 6                                         # px, py, vx, vy, alive, ran
        + [i64] + [p] * 5                                 # the waves
        + [f64] * 7                                       # dt, size, agent bounds, hit2, centre
        + [p, p, i64, f64, f64, i64, i64])                # the frames, their copy and their drawing
    lib.gridnav_arena_scan.restype = None
    lib.gridnav_arena_scan.argtypes = ([i64, p, i64, i64] + [p] * 8 + [f64] * 3 + [p, i64, i64, i64])
    lib.gridnav_arena_state.restype = None
    lib.gridnav_arena_state.argtypes = [i64, i64, i64, i64] + [p] * 6 + [f64, f64, p]


_KERNEL = Kernel(Path(__file__).with_name("arena_kernel.c"), "the compiled arena kernel",
                 "VecArena takes its numpy path (the same results, slower)", _declare)


def kernel_available() -> bool:
    """Whether the compiled arena kernel can run here (built or loaded; not switched off)."""
    return _KERNEL.available()


def check_arena_memory(config: ArenaConfig, num_envs: int) -> None:
    """Refuse ``num_envs`` arenas of ``config`` whose arrays would not fit in this machine's memory (one line
    naming the options of the largest of them), before any is allocated.
    """
    c = config
    lifetime = c.size / 2.0 * math.sqrt(2.0) / (c.slow_speed * (1.0 - c.speed_jitter) * c.dt)   # as slots() counts
    parts = {"obstacle slots (size, dt, slow_speed, spawn_every)": 65.0 * WAVE * (lifetime / c.spawn_every + 3),
             f"max_frames={c.max_frames} / spawn_every={c.spawn_every} waves":
                 8.0 * WAVE * (c.max_frames / c.spawn_every + 2),
             f"max_frames={c.max_frames} noise draws": 16.0 * c.max_steps if c.action_noise > 0 else 0.0,
             f"frame_skip={c.frame_skip} frames of image_size={c.image_size}":
                 float(c.frame_skip * c.image_size ** 2) if c.obs == "pixels" else 0.0,
             f"stack={c.stack} x beams={c.beams} scans": 4.0 * c.stack * c.beams if c.obs == "scan" else 0.0}
    most = max(parts, key=parts.get)
    check_memory(f"{num_envs} arena(s) (mostly {most})", num_envs * sum(parts.values()))


class VecArena:
    """``num_envs`` arenas stepped together (the numpy state of all of them).

    ``reset(seeds)`` starts every arena (``seeds``: one per arena, an int for
    ``seed, seed+1, ...``, or None to keep the generators); ``reset_arenas(mask)``
    restarts some; ``step(actions)`` advances every running arena one step
    (``frame_skip`` frames) and returns ``(obs, rewards, terminated, truncated)``.
    Arenas already ended stay frozen until reset.  ``observe()`` gives the
    current observations.

    ``px, py, vx, vy`` (views of ``(2, K, S)`` arrays) and ``alive`` are the
    obstacles; they may be written between steps.  ``speed_bound`` [px/s] is
    what a step assumes no obstacle exceeds (per axis) when it picks its
    collision and exit candidates: the spawn's fastest, raise it before writing
    faster obstacles into ``vx``/``vy`` (the compiled kernel tries every live slot
    and needs no bound).

    ``kernel``: None (the default) steps, scans, lists and draws in the compiled
    kernel (``arena_kernel.c``, see the module docstring) where it is available
    (a C compiler, ``GRIDNAV_KERNEL`` not ``python``), else in numpy; False always
    in numpy; True requires the kernel (RuntimeError where it is not available).
    Both give the same results; ``uses_kernel`` says which one runs.
    """

    def __init__(self, config: ArenaConfig | None = None, num_envs: int = 1, seed: int | None = None,
                 kernel: bool | None = None) -> None:
        self.config = config if config is not None else ArenaConfig()
        if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool) or num_envs < 1:
            raise ConfigError(f"num_envs={num_envs!r} must be a whole number of at least 1 (K arenas)")
        self._lib = None if kernel is False else _KERNEL.load()
        if kernel is True and self._lib is None:
            raise RuntimeError("the compiled arena kernel is not available (no C compiler, or GRIDNAV_KERNEL=python)")
        self._want_kernel = kernel
        c = self.config
        check_arena_memory(c, int(num_envs))
        self.num_envs = K = int(num_envs)
        self.n_slots = S = c.slots()
        self.waves = S // WAVE
        self.t = np.zeros(K, dtype=np.int64)
        self.done = np.ones(K, dtype=bool)
        self.collided = np.zeros(K, dtype=bool)
        self.agent = np.zeros((K, 2))
        self._pos, self._vel = np.zeros((2, K, S)), np.zeros((2, K, S))
        self.px, self.py = self._pos                                # obstacle centres [px]
        self.vx, self.vy = self._vel                                # and velocities [px/s]
        self._dpos = np.zeros((2, K, S))                            # a step's move per frame: vel * dt, 0 if ended
        self._tmp = np.empty((2, K, S))
        self.alive = np.zeros((K, S), dtype=bool)
        self.phase = np.zeros(K)
        self.speed_bound = max(c.fast_speed, c.slow_speed) * (1.0 + c.speed_jitter)
        self.episode_waves = -(-c.max_frames // c.spawn_every) + 1
        self.jitter = np.ones((K, self.episode_waves, WAVE))
        if c.action_noise > 0:                      # action_noise: each episode's draws, one per step
            self._noise_u = np.ones((K, c.max_steps))
            self._noise_a = np.zeros((K, c.max_steps), dtype=np.int64)
        self._rngs = [np.random.default_rng(None if seed is None else [int(seed), k]) for k in range(K)]
        self._frames = np.zeros((K, c.frame_skip, c.image_size, c.image_size), dtype=np.uint8) \
            if c.obs == "pixels" else None
        self._scans = np.zeros((K, c.stack, c.beams), dtype=np.float32) if c.obs == "scan" else None
        angles = 2.0 * np.pi * np.arange(c.beams) / c.beams
        self.beam_dirs = np.stack([np.cos(angles), -np.sin(angles)], axis=1)   # pixel frame (y down)
        self._beam_dirs_c = np.ascontiguousarray(self.beam_dirs, dtype=np.float64)
        # the wall a beam meets on each axis, x/y = (wall - p) / dir (inf where dir is 0: the added term)
        dirs = self.beam_dirs
        self._wall = np.where(dirs > 0, c.size, 0.0).T.copy()                  # (2, B)
        self._wall_div = np.where(dirs != 0, dirs, 1.0).T.copy()
        self._wall_inf = np.where(dirs != 0, 0.0, np.inf).T.copy()
        base = np.repeat(2.0 * np.pi * np.arange(8) / 8.0, 2)                 # o1, o2 for each i
        self._wave_base, self._wave_sign = base, np.tile([1.0, -1.0], 8)
        self._wave_speed = np.tile([c.fast_speed, c.slow_speed], 8)
        self._survive = np.array([survival_reward(c, n) for n in range(c.frame_skip + 1)])
        self._all = np.ones(K, dtype=bool)
        self._arange = np.arange(K, dtype=np.int64)
        self._fresh: np.ndarray | None = None       # the kernel's copy of the step's frames, for its observation
        self._c_cache: tuple | None = None           # see _c_state
        self._scan_c_args = self._scan_args()
        self._draw_params: dict[int, tuple[float, float, int, int]] = {}
        self._no_waves = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64),
                          np.zeros((0, WAVE)), np.zeros((0, WAVE)))

    def _scan_args(self) -> tuple:
        """The kernel scan's constant arguments: beam directions, wall terms, max_range, (max_range + r)², r²."""
        c = self.config
        return (_ptr(self._beam_dirs_c), _ptr(self._wall), _ptr(self._wall_div), _ptr(self._wall_inf),
                c.max_range, (c.max_range + c.radius) ** 2, c.radius ** 2)

    @property
    def uses_kernel(self) -> bool:
        """Whether these arenas run in the compiled kernel (else in numpy)."""
        return self._lib is not None

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_lib"] = None                       # a loaded library does not pickle: loaded again
        state["_c_cache"] = state["_scan_c_args"] = state["_fresh"] = None     # nor do addresses
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._scan_c_args = self._scan_args()
        if self._want_kernel is not False:
            self._lib = _KERNEL.load()

    # ----------------------------------------------------------------- reset
    def seed(self, seeds) -> None:
        """Re-seed every arena's generator: an int (arena k gets ``[seed, k]``) or one seed per arena
        (an int, a list of ints as numpy's ``SeedSequence`` takes, or None).
        """
        if isinstance(seeds, (int, np.integer)):
            self._rngs = [np.random.default_rng([int(seeds), k]) for k in range(self.num_envs)]
        else:
            seeds = list(seeds)
            if len(seeds) != self.num_envs:
                raise ConfigError(f"{len(seeds)} seeds for {self.num_envs} arenas")
            self._rngs = [np.random.default_rng(None if s is None else
                                                [int(v) for v in s] if isinstance(s, (list, tuple)) else int(s))
                          for s in seeds]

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
        self.agent[idx] = c.start
        self.phase[idx] = 0.0
        if c.random_start or c.random_phase or c.speed_jitter > 0 or c.action_noise > 0:
            for k in idx:        # per reset, not per frame: each arena's own generator
                rng = self._rngs[k]
                if c.random_start:
                    self.agent[k] = self._draw_start(rng)
                if c.random_phase:
                    self.phase[k] = rng.uniform(0.0, c.offset_period)
                if c.speed_jitter > 0:
                    self.jitter[k] = rng.uniform(1.0 - c.speed_jitter, 1.0 + c.speed_jitter,
                                                 size=(self.episode_waves, WAVE))
                if c.action_noise > 0:          # the episode's draws, one per step
                    self._noise_u[k] = rng.random(c.max_steps)
                    self._noise_a[k] = rng.integers(N_ACTIONS, size=c.max_steps)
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
        """Advance every running arena by ``frame_skip`` frames, the action repeated in each."""
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,) or not np.issubdtype(actions.dtype, np.integer):
            raise ConfigError(f"actions must be {self.num_envs} integers, got {actions!r}")
        if actions.min() < 0 or actions.max() >= N_ACTIONS:
            raise ConfigError(f"actions must lie in 0..{N_ACTIONS - 1}, got {actions.tolist()!r}")
        return self._step(ACTION_DIRECTIONS[actions])

    def step_velocity(self, commands) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`step` with a continuous command per arena instead of one of the 9 actions.

        ``commands`` ``(K, 2)``: the velocity ``(vx, vy)`` in units of the agent's speed (x right,
        y down, as the area's pixels); a command longer than 1 is scaled to length 1, so the agent
        is never faster than with the discrete actions.  A move out of the area is refused as there.
        """
        v = np.asarray(commands, dtype=np.float64)
        if v.shape != (self.num_envs, 2) or not np.all(np.isfinite(v)):
            raise ConfigError(f"commands must be {self.num_envs} finite (vx, vy) pairs, got {np.asarray(commands)!r}")
        norm = np.hypot(v[:, 0], v[:, 1])
        return self._step(v * np.where(norm > 1.0, 1.0 / np.maximum(norm, 1e-12), 1.0)[:, None])

    def _step(self, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        c = self.config
        if c.action_noise > 0:
            s = np.minimum(self.t // c.frame_skip, c.max_steps - 1)[:, None]
            noisy = np.take_along_axis(self._noise_u, s, axis=1)[:, 0] < c.action_noise
            random_dir = ACTION_DIRECTIONS[np.take_along_axis(self._noise_a, s, axis=1)[:, 0]]
            directions = np.where(noisy[:, None], random_dir, directions)
        running = ~self.done
        step_end = self.t + c.frame_skip            # the frame the step would end at
        self._fresh = None
        ran = self._advance(directions * (c.agent_speed * c.dt), c.frame_skip, render=True)
        terminated = running & self.collided
        rewards = self._survive[ran - terminated]     # the collision frame earns nothing
        truncated = running & ~self.collided & (self.t >= c.max_frames)
        self.done |= truncated
        rewards += np.where(terminated & (step_end < c.max_frames), c.collision_reward, 0.0)   # step_outcome's rule
        if self._scans is not None:
            if self._lib is not None:
                idx = None if running.all() else np.flatnonzero(running)
                self._scan_c(idx, self._scans, c.stack * c.beams, c.stack - 1, True)
            elif running.all():
                self._scans[:, 1:] = self._scans[:, :-1].copy()
                self._scans[:, 0] = self.scan()
            else:
                idx = np.flatnonzero(running)
                self._scans[idx] = np.roll(self._scans[idx], 1, axis=1)
                self._scans[idx, 0] = self.scan(idx)
        obs, self._fresh = (self.observe() if self._fresh is None else self._fresh), None
        return obs, rewards, terminated, truncated

    def _frame(self, velocity: np.ndarray) -> None:
        """One frame of every running arena, in the seed's order (``velocity``: the agent's move, px per frame)."""
        self._advance(velocity, 1)

    def _advance(self, velocity: np.ndarray, frames: int, render: bool = False) -> np.ndarray:
        """``frames`` frames of every running arena, the agents moving ``velocity`` (px per frame) in each.

        Returns the frames each arena ran (``frames``, the frame of its collision
        counted, or 0 where it had ended).  See the module docstring for how the
        obstacles that can collide or leave in these frames are found.
        """
        if self._lib is not None:
            return self._advance_c(velocity, frames, render)
        c = self.config
        S = self.n_slots
        running = ~self.done
        ran = np.where(running, frames, 0)
        if not ran.any():
            return ran
        everyone = bool(running.all())
        path = self._agent_path(velocity * running[:, None], frames)      # (frames + 1, 2, K)
        dpos = self._dpos
        np.multiply(self._vel, c.dt, out=dpos)
        if not everyone:
            dpos[:, ~running] = 0.0                                     # ended arenas stay as they ended
        reach, cand = self._candidates(running, everyone, path[0], float(np.abs(velocity).max()), frames)
        owner = cand // S
        live = np.ones(len(cand), dtype=bool)
        pos2, alive = self._pos.reshape(2, -1), self.alive.reshape(-1)
        hit2 = (2.0 * c.radius) ** 2
        rem = (-self.t) % c.spawn_every                   # frames until each arena's next wave
        due = np.bincount(rem[running], minlength=c.spawn_every)
        for f in range(frames):
            if due[f % c.spawn_every]:
                idx = np.flatnonzero((rem == f % c.spawn_every) & ~self.done)
                if len(idx):
                    slots = self._spawn(idx, self.t[idx] + f)                   # (n, 16) flat slot indices
                    near = np.abs(path[0, :, idx] - np.array(c.centre)).max(axis=1) <= reach
                    if near.any():
                        new = slots[near].reshape(-1)
                        cand = np.concatenate([cand, new])
                        owner = np.concatenate([owner, new // S])
                        live = np.concatenate([live, np.ones(len(new), dtype=bool)])
            np.add(self._pos, dpos, out=self._pos)
            if len(cand):
                xy = pos2[:, cand]                                              # (2, n)
                gone = (xy.min(axis=0) < 0.0) | (xy.max(axis=0) > c.size)
                gone &= live
                if gone.any():
                    alive[cand[gone]] = False
                    live &= ~gone
                xy -= path[f + 1][:, owner]
                xy *= xy
                hit = (xy[0] + xy[1] <= hit2) & live
                if hit.any():
                    k = owner[hit]
                    k = k[~self.done[k]]
                    if len(k):
                        self.collided[k] = True
                        self.done[k] = True
                        ran[k] = f + 1
                        dpos[:, k] = 0.0
                        path[f + 2:, :, k] = path[f + 1][:, k]              # the agent stops too
            if render and self._frames is not None:
                self._render_frame(f, running, path[f + 1])
        self.agent[:] = path[frames].T
        self.t += ran
        return ran

    def _advance_c(self, velocity: np.ndarray, frames: int, render: bool) -> np.ndarray:
        """The compiled kernel's :meth:`_advance` (the same results).

        The waves due in these frames are worked out here (their velocities by
        :meth:`_wave_velocity`, numpy's ``sin``/``cos``) for every running arena; the
        kernel skips those of an arena that collides before their frame.
        """
        c = self.config
        K, S, se = self.num_envs, self.n_slots, c.spawn_every
        running = ~self.done
        if not running.any():
            return np.zeros(K, dtype=np.int64)
        rem = (-self.t) % se                              # frames until each arena's next wave
        if frames <= se:
            idx = np.flatnonzero(running & (rem < frames))
            at = rem[idx]
        else:
            fs = rem[:, None] + se * np.arange(-(-frames // se))
            idx, j = np.nonzero((fs < frames) & running[:, None])
            at = fs[idx, j]
        if len(idx):
            t = self.t[idx] + at
            wvx, wvy = self._wave_velocity(idx, t)
            waves = (idx.astype(np.int64), at.astype(np.int64), (t // se % self.waves) * WAVE,
                     np.ascontiguousarray(wvx, dtype=np.float64), np.ascontiguousarray(wvy, dtype=np.float64))
        else:
            waves = self._no_waves
        velocity = np.ascontiguousarray(velocity, dtype=np.float64)
        done, collided, agent, alive, px, py, vx, vy = self._c_state()
        ran = np.empty(K, dtype=np.int64)
        frames_out = self._frames if render and self._frames is not None and frames == c.frame_skip else None
        if frames_out is not None:           # and a copy for the step's observation (written as they are drawn)
            self._fresh = np.empty_like(frames_out)
            draw = (_ptr(frames_out), _ptr(self._fresh), c.image_size, *self._draw_for(c.image_size))
        else:
            draw = (None, None, 0, 1.0, 0.0, 0, 0)
        cx, cy = c.centre
        self._lib.gridnav_arena_advance(
            K, S, frames, done, collided, agent, _ptr(velocity), px, py, vx, vy, alive, _ptr(ran),
            len(waves[0]), *(_ptr(a) for a in waves),
            c.dt, c.size, c.radius, c.size - c.radius, (2.0 * c.radius) ** 2, cx, cy, *draw)
        self.t += ran
        return ran

    _C_ARRAYS = (("t", np.int64), ("done", np.bool_), ("collided", np.bool_), ("agent", np.float64),
                 ("alive", np.bool_), ("_pos", np.float64), ("_vel", np.float64))

    def _c_state(self) -> tuple[int, ...]:
        """The addresses of the arrays the kernel reads and writes: done, collided, agent, alive, px, py, vx, vy.

        Each is made C-contiguous of its type first where a caller replaced it; the
        addresses are kept while the arrays stay the same objects.
        """
        arrays = (self.t, self.done, self.collided, self.agent, self.alive, self._pos, self._vel)
        hit = self._c_cache
        if hit is not None and all(a is b for a, b in zip(hit[0], arrays)):
            return hit[1]
        for name, dtype in self._C_ARRAYS:
            a = getattr(self, name)
            if not (a.flags.c_contiguous and a.dtype == dtype):
                setattr(self, name, np.ascontiguousarray(a, dtype=dtype))
                if name in ("_pos", "_vel"):
                    self.px, self.py = self._pos
                    self.vx, self.vy = self._vel
        arrays = (self.t, self.done, self.collided, self.agent, self.alive, self._pos, self._vel)
        pos, vel = self._pos, self._vel
        addresses = (_ptr(self.done), _ptr(self.collided), _ptr(self.agent), _ptr(self.alive),
                     _ptr(pos), _ptr(pos[1]), _ptr(vel), _ptr(vel[1]))
        self._c_cache = (arrays, addresses)
        return addresses

    def _draw_for(self, size: int) -> tuple[float, float, int, int]:
        """The kernel's drawing parameters for frames of ``size``: scale, (radius · scale)², the pixel offsets."""
        hit = self._draw_params.get(size)
        if hit is None:
            scale = size / self.config.size
            r = self.config.radius * scale
            hit = (scale, r * r, math.ceil(-0.5 - r - 1e-9), math.floor(0.5 + r + 1e-9))
            self._draw_params[size] = hit
        return hit

    def _scan_c(self, idx: np.ndarray | None, out: np.ndarray, stride: int, shift: int, by_arena: bool) -> None:
        """The kernel's scan of arenas ``idx`` (None: all) into ``out``, float32 rows of ``stride``.

        Arena ``idx[i]``'s row is ``out``'s row ``idx[i]`` (``by_arena``) or ``i``; the
        ``shift`` older scans at its start move down one scan first.
        """
        c = self.config
        _, _, agent, alive, px, py, _, _ = self._c_state()
        n = self.num_envs if idx is None else len(idx)
        if idx is not None:
            idx = np.ascontiguousarray(idx, dtype=np.int64)
        self._lib.gridnav_arena_scan(
            n, None if idx is None else _ptr(idx), self.n_slots, c.beams, px, py, alive, agent,
            *self._scan_c_args, _ptr(out), stride, shift, int(by_arena))

    def _agent_path(self, velocity: np.ndarray, frames: int) -> np.ndarray:
        """The agents' positions before and after each of ``frames`` frames, ``(frames + 1, 2, K)``.

        The agent does not depend on the obstacles: it moves by ``velocity`` every
        frame unless the move would take it out of the area, and then it stays
        (the same move from the same place is refused in every later frame).
        The sums are the frame-by-frame ``x += v`` of the seed.
        """
        c = self.config
        path = np.empty((frames + 1, 2, self.num_envs))
        path[0] = self.agent.T
        path[1:] = velocity.T
        np.add.accumulate(path, axis=0, out=path)
        ok = (path.min(axis=1) >= c.radius) & (path.max(axis=1) <= c.size - c.radius)    # (frames + 1, K)
        ok[0] = True
        moves = np.logical_and.accumulate(ok, axis=0).sum(axis=0) - 1
        if moves.min() < frames:
            at = np.minimum(np.arange(frames + 1)[:, None], moves[None, :])
            path = np.take_along_axis(path, at[:, None, :], axis=0)
        return path

    def _candidates(self, running: np.ndarray, everyone: bool, agent: np.ndarray, agent_step: float,
                    frames: int) -> tuple[float, np.ndarray]:
        """The live obstacles (flat slot indices) that can leave the area or hit the agent in ``frames`` frames.

        Per axis an obstacle moves at most ``speed_bound * dt`` a frame, the agent
        at most ``agent_step``: only an obstacle within ``reach`` = 2 radius +
        frames x both (on each axis) of the agent can touch it, only one within
        frames x the obstacle's of a wall can leave.  With few slots in all, every
        live obstacle is a candidate.  Returns ``(reach, candidates)``; a wave
        spawned during the frames is a candidate where its centre is within reach.
        """
        c = self.config
        live = self.alive if everyone else self.alive & running[:, None]
        step = self.speed_bound * c.dt
        if self.num_envs * self.n_slots <= _NARROW:
            return np.inf, np.flatnonzero(live)
        reach = 2.0 * c.radius + frames * (step + agent_step) + 1e-6
        edge = frames * step + 1e-6
        if edge >= c.size / 2.0:                 # even a new wave can leave: every spawned obstacle is one
            reach = np.inf
        px, py = self.px, self.py
        ax, ay = agent[0][:, None], agent[1][:, None]
        d = np.subtract(px, ax, out=self._tmp[0])
        np.abs(d, out=d)
        near = d <= reach
        d = np.subtract(py, ay, out=self._tmp[1])
        np.abs(d, out=d)
        near &= d <= reach
        near |= px < edge
        near |= px > c.size - edge
        near |= py < edge
        near |= py > c.size - edge
        near &= live
        return reach, np.flatnonzero(near)

    def _wave_velocity(self, idx: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The velocities ``(vx, vy)`` [px/s], ``(n, 16)`` each, of waves spawned in arenas ``idx`` at frames ``t``."""
        c = self.config
        offset = np.sin((t.astype(np.float64) + self.phase[idx]) / c.offset_period * 2.0 * np.pi) * 2.0 * np.pi
        angles = self._wave_base + self._wave_sign * offset[:, None]          # (n, 16)
        wave = t // c.spawn_every
        speeds = self._wave_speed * self.jitter[idx, np.minimum(wave, self.episode_waves - 1)] \
            if c.speed_jitter > 0 else self._wave_speed
        return np.cos(angles) * speeds, np.sin(angles) * speeds

    def _spawn(self, idx: np.ndarray, t: np.ndarray) -> np.ndarray:
        """A wave in arenas ``idx`` at frames ``t``; returns its flat slot indices ``(n, 16)``."""
        c = self.config
        wave = t // c.spawn_every
        slots = idx[:, None] * self.n_slots + ((wave % self.waves) * WAVE)[:, None] + np.arange(WAVE)
        pos, vel = self._pos.reshape(2, -1), self._vel.reshape(2, -1)
        pos[0, slots], pos[1, slots] = c.centre
        vx, vy = self._wave_velocity(idx, t)
        vel[0, slots], vel[1, slots] = vx, vy
        dpos = self._dpos.reshape(2, -1)
        dpos[0, slots], dpos[1, slots] = vx * c.dt, vy * c.dt
        self.alive.reshape(-1)[slots] = True
        return slots

    # ----------------------------------------------------------- observations
    def observe(self) -> np.ndarray:
        """The current observation of every arena (``(K,) + config.obs_shape``)."""
        c = self.config
        if c.obs == "pixels":
            return self._frames.copy()
        if c.obs == "scan":
            K = self.num_envs
            parts = [self._scans.reshape(K, -1), (self.agent / c.size).astype(np.float32)]
        else:
            parts = [self.state()]
        if c.time_feature:
            parts.append(remaining_time(self.t, c.max_frames)[:, None])
        return np.concatenate(parts, axis=1) if len(parts) > 1 else parts[0]

    def scan(self, idx=None) -> np.ndarray:
        """Laser ranges ``(n, beams)`` from the agent's centre, clipped at max_range, / max_range.

        A beam's range is the nearest of its walls and of the obstacles it meets
        (the ray ``b`` along the beam, ``perp`` off it: a hit where ``perp <= r``,
        at ``b - sqrt(r² - perp²)``).  With many obstacles in range only the beams
        within an obstacle's half-angle ``asin(r / d)`` (plus a margin) of its
        bearing are tried; the others cannot meet it.
        """
        c = self.config
        if self._lib is not None:
            idx = None if idx is None else self._arange[np.asarray(idx)]      # checked, as numpy indexing checks
            out = np.empty((self.num_envs if idx is None else len(idx), c.beams), dtype=np.float32)
            self._scan_c(idx, out, c.beams, 0, False)
            return out
        B, r2 = c.beams, c.radius ** 2
        if idx is None:
            p, px, py, alive = self.agent, self.px, self.py, self.alive
        else:
            idx = np.asarray(idx)
            p, px, py, alive = self.agent[idx], self.px[idx], self.py[idx], self.alive[idx]
        ranges = (self._wall[0] - p[:, 0:1]) / self._wall_div[0] + self._wall_inf[0]      # (n, B)
        ty = (self._wall[1] - p[:, 1:2]) / self._wall_div[1] + self._wall_inf[1]
        np.minimum(ranges, ty, out=ranges)
        np.minimum(ranges, c.max_range, out=ranges)
        dx = px - p[:, 0:1]                                   # (n, S)
        dy = py - p[:, 1:2]
        d2 = dx * dx
        d2 += dy * dy
        near = d2 <= (c.max_range + c.radius) ** 2
        near &= alive
        flat = np.flatnonzero(near)
        if len(flat):
            rows = flat // self.n_slots
            dx, dy, d2 = dx.reshape(-1)[flat], dy.reshape(-1)[flat], d2.reshape(-1)[flat]
            dirs = self.beam_dirs
            if len(flat) * B <= _DENSE_SCAN:                   # every beam on every obstacle
                which, beam = np.repeat(np.arange(len(flat)), B), np.tile(np.arange(B), len(flat))
            else:                                             # the beams near each obstacle's bearing
                with np.errstate(divide="ignore"):
                    half = np.arcsin(np.minimum(c.radius / np.sqrt(d2), 1.0))
                half += _ANGLE_MARGIN
                bearing = np.arctan2(-dy, dx)                 # REP 103: y up
                width = 2.0 * np.pi / B
                lo = np.ceil((bearing - half) / width).astype(np.int64)
                count = np.floor((bearing + half) / width).astype(np.int64) - lo + 1
                close = d2 <= r2 * (1.0 + 1e-6)               # (nearly) touching: any beam may meet it
                lo[close], count[close] = 0, B
                which = np.repeat(np.arange(len(flat)), count)
                start = np.cumsum(count) - count
                beam = (np.arange(len(which)) + (lo - start)[which]) % B
            b = dx[which] * dirs[beam, 0] + dy[which] * dirs[beam, 1]
            perp2 = d2[which] - b * b
            half = np.sqrt(np.maximum(r2 - perp2, 0.0))
            hit = (perp2 <= r2) & (b + half > 0)
            dist = np.maximum(b[hit] - half[hit], 0.0)
            np.minimum.at(ranges.reshape(-1), rows[which[hit]] * B + beam[hit], dist)
        return (ranges / c.max_range).astype(np.float32)

    def state(self) -> np.ndarray:
        """The ``state`` observation ``(K, 2 + 5·nearest)`` (see the module docstring)."""
        c = self.config
        K, k = self.num_envs, c.nearest
        if self._lib is not None:
            _, _, agent, alive, px, py, vx, vy = self._c_state()
            out = np.empty((K, 2 + 5 * k), dtype=np.float32)
            self._lib.gridnav_arena_state(K, self.n_slots, k, min(k, self.n_slots), px, py, vx, vy, alive, agent,
                                          c.size, c.fast_speed, _ptr(out))
            return out
        dx = self.px - self.agent[:, 0:1]
        dy = self.py - self.agent[:, 1:2]
        d2 = dx * dx
        d2 += dy * dy
        np.copyto(d2, np.inf, where=~self.alive)
        kk = min(k, self.n_slots)
        rows = np.arange(K)[:, None]
        if K <= 4:                            # a sort is one call; the nearest one by one scan every slot kk times
            order = np.argsort(d2, axis=1, kind="stable")[:, :kk]
            present = np.isfinite(d2[rows, order])
        else:                                 # argmin: the first of equals, as the stable sort
            order, present = np.empty((K, kk), dtype=np.int64), np.empty((K, kk), dtype=bool)
            for j in range(kk):
                o = d2.argmin(axis=1)
                order[:, j] = o
                present[:, j] = np.isfinite(d2[rows[:, 0], o])
                d2[rows[:, 0], o] = np.inf
        out = np.zeros((K, 2 + 5 * k), dtype=np.float32)
        out[:, :2] = self.agent / c.size
        feats = out[:, 2:].reshape(K, k, 5)
        for j, (arr, scale) in enumerate(((dx, c.size), (dy, c.size), (self.vx, c.fast_speed),
                                          (self.vy, c.fast_speed))):
            feats[:, :kk, j] = np.where(present, arr[rows, order] / scale, 0.0)
        feats[:, :kk, 4] = present
        return out

    def render(self, idx=None, size: int | None = None) -> np.ndarray:
        """Greyscale frames ``(n, size, size)`` uint8 of arenas ``idx`` (default image_size)."""
        c = self.config
        idx = np.arange(self.num_envs) if idx is None else np.asarray(idx)
        size = c.image_size if size is None else int(size)
        n = len(idx)
        if self._lib is not None:
            img = np.empty((n, size, size), dtype=np.uint8)
            if n:
                _, _, agent, alive, px, py, _, _ = self._c_state()
                idx = self._arange[idx]
                self._lib.gridnav_arena_render(n, _ptr(idx), self.n_slots, px, py, alive, agent, agent + 8, 2, size,
                                               *self._draw_for(size), _ptr(img), size * size, 0)
            return img
        img = np.full((n, size, size), BACKGROUND, dtype=np.uint8)
        if n:
            self._paint(img.reshape(-1), np.arange(n) * (size * size), idx, self.agent[idx].T, size)
        return img

    def trail(self, size: int | None = None) -> Trail:
        """A :class:`~gridnav_ros.core.worlds.render.Trail` for :meth:`render_rgb` frames of ``size`` pixels."""
        size = self.config.image_size if size is None else int(size)
        return Trail((size, size), width=max(1.0, 2.0 * size / self.config.size))

    def follow(self, trail: Trail, k: int = 0) -> None:
        """Extend ``trail`` to arena ``k``'s agent, where it stands now."""
        trail.add(self.agent[k] * (trail.mask.shape[0] / self.config.size))

    def render_rgb(self, k: int = 0, trail: Trail | None = None) -> np.ndarray:
        """Arena ``k``'s frame (:meth:`render`) as RGB ``(size, size, 3)`` uint8, ``trail``'s size (default
        image_size), the trail (:meth:`follow`) drawn on the background, under the obstacles and the agent.
        """
        frame = self.render([k], None if trail is None else trail.mask.shape[0])[0]
        img = np.repeat(frame[:, :, None], 3, axis=2)
        if trail is not None:
            img[trail.mask & (frame == BACKGROUND)] = COLORS["path"]
        return img

    def _render_frame(self, f: int, running: np.ndarray, agent: np.ndarray) -> None:
        """Frame ``f`` of this step into the frame stack of the ``running`` arenas (``agent``: ``(2, K)``)."""
        c = self.config
        F, size = c.frame_skip, c.image_size
        if self._lib is not None:
            _, _, _, alive, px, py, _, _ = self._c_state()
            k = np.ascontiguousarray(np.flatnonzero(running), dtype=np.int64)
            agent = np.ascontiguousarray(agent, dtype=np.float64)
            self._lib.gridnav_arena_render(len(k), _ptr(k), self.n_slots, px, py, alive,
                                           _ptr(agent), _ptr(agent[1]), 1, size, *self._draw_for(size),
                                           _ptr(self._frames[0, f]), F * size * size, 1)
            return
        if running.all():
            self._frames[:, f] = BACKGROUND
            idx, k = None, np.arange(self.num_envs)
        else:
            idx = k = np.flatnonzero(running)
            self._frames[idx, f] = BACKGROUND
        self._paint(self._frames.reshape(-1), (k * F + f) * (size * size), idx, agent[:, k], size)

    def _paint(self, buf: np.ndarray, base: np.ndarray, idx: np.ndarray | None, agent: np.ndarray,
               size: int) -> None:
        """Draw arenas ``idx``'s obstacles (None: all arenas), then their agents ``(2, n)``, at ``buf[base:]``."""
        scale = size / self.config.size
        live = np.flatnonzero(self.alive if idx is None else self.alive[idx])
        rows = live // self.n_slots
        cols = live if idx is None else idx[rows] * self.n_slots + live % self.n_slots
        self._draw(buf, base[rows], self._pos.reshape(2, -1)[:, cols], OBSTACLE, scale, size)
        self._draw(buf, base, agent, AGENT, scale, size)

    def _draw(self, buf: np.ndarray, base: np.ndarray, centres: np.ndarray, value: int, scale: float,
              size: int) -> None:
        """Fill discs of ``radius`` (scaled) at ``centres`` (``(2, m)`` px) into the frames at ``buf[base:]``.

        A pixel ``(i, j)`` belongs to a disc when its centre ``((j + .5), (i + .5)) / scale``
        lies within the radius of the disc's centre, and so does the pixel holding the
        disc's centre (a disc smaller than a pixel still shows).  The test is separable:
        ``(j + .5 - cx)² + (i + .5 - cy)²`` adds a column term to a row term, each
        computed once per disc for the ``w`` columns and rows that can be inside
        (``w`` = 7 for the radius 3.2 of the defaults); columns and rows off the
        frame get an infinite term.
        """
        if not centres.shape[1]:
            return
        r = self.config.radius * scale
        cx, cy = centres[0] * scale, centres[1] * scale
        off = np.arange(math.ceil(-0.5 - r - 1e-9), math.floor(0.5 + r + 1e-9) + 1)
        itype = np.int32 if buf.size < 2 ** 31 else np.int64
        off = off.astype(itype)[:, None]
        j = np.floor(cx).astype(itype) + off                                        # (w, m): m last, long loops
        i = np.floor(cy).astype(itype) + off
        ex = (j + 0.5 - cx) ** 2
        ex[(j < 0) | (j >= size)] = np.inf
        ey = (i + 0.5 - cy) ** 2
        ey[(i < 0) | (i >= size)] = np.inf
        inside = ex[None, :, :] + ey[:, None, :] <= r * r                            # (w, w, m): row, column
        z = int(-off[0, 0])                        # offset 0: the pixel holding the centre is always the disc's
        inside[z, z] |= np.isfinite(ex[z]) & np.isfinite(ey[z])
        flat = (base.astype(itype) + i * size)[:, None, :] + j[None, :, :]
        buf[flat[inside]] = value

    def obstacles(self, k: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Arena ``k``'s live obstacles: positions ``(m, 2)`` and velocities ``(m, 2)`` in px, px/s."""
        live = self.alive[k]
        return (np.stack([self.px[k, live], self.py[k, live]], axis=1),
                np.stack([self.vx[k, live], self.vy[k, live]], axis=1))


__all__ = ["VecArena", "kernel_available"]
