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

"""Seed 004's own environment loop, object by object, as the seed designs it (§3.1.1-3.1.2).

A reference for :mod:`gridnav_ros.core.arena.vec` (``test/test_arena_seedloop.py``
checks that the two agree) and the baseline of ``bench/arena_fps.py``: the
seed's classes ``EnvObject`` / ``Agent`` / ``Obstacle`` and an ``Environment``
keeping a Python list of obstacles, with its ``_generate_obstacles`` (Figure
3-6), ``_update`` (obstacles, agent, collision by a loop over the list
(Figure 3-8), time), ``reset`` (Figure 3-9), ``render`` (§3.1.2 d) and
``step`` (Figure 3-11), in plain Python and numpy.  One frame, in the seed's
order: spawn (when ``time % 12 == 0`` and not done) -> every obstacle moves and
is deleted once its centre leaves [0, 400] -> the agent moves -> collision ->
``time += 1``.

Where we differ from the seed's text, and why
---------------------------------------------
* No ``cv2`` needed (the project does not install it): :func:`circle` fills the
  pixels ``cv2.circle(img, (int(x), int(y)), r, value, -1)`` fills (OpenCV's
  midpoint ``Circle``, which LINE_8, thickness -1 and shift 0 select), as one
  numpy assignment on the circle's bounding box; :func:`resize` is
  ``cv2.resize(img, (160, 160))``'s default INTER_LINEAR for uint8 (half-pixel
  centres, 11-bit weights, the rounding of OpenCV's SIMD vertical pass).  Both
  gave the same bytes as opencv-python-headless 5.1 on random images and on
  rendered frames (the test checks it where cv2 is importable).  With
  ``use_cv2=True`` the environment calls cv2 itself; the numpy resize is about
  4x slower than cv2's, so numpy rendering understates the seed's speed.
* ``step`` does not write every frame with ``cv2.imwrite``.
* ``reset`` does not run the seed's extra ``step(0)``: it returns the start
  frame three times, as :class:`~gridnav_ros.core.arena.vec.VecArena` does.
* What the seed leaves open takes ArenaConfig's defaults: radius ``R`` 5 px for
  every object, agent speed 120 px/s, start (200, 300), a move refused when the
  agent's circle would leave the area, the episode done after 3600 frames.  The
  image is uint8 (the seed's ``np.full((400, 400), 128)`` would be int64, which
  cv2 cannot draw on).
* Like the seed's ``_update`` (only ``_generate_obstacles`` looks at ``done``),
  the frames of a step after a collision still move the obstacles and the agent
  and count ``time``; VecArena freezes an ended arena instead.  The two agree
  up to the collision frame.

    from seed004_loop import Environment      # with bench/ on sys.path
    env = Environment(render=True)            # use_cv2=True: draw and resize with cv2 itself
    obs = env.reset()                         # (1, 160, 160, 3) uint8; None with render=False
    obs, reward, done = env.step(3)
"""

from __future__ import annotations

import math

import numpy as np

# The seed's globals (R and dt) and the values it leaves open (ArenaConfig's defaults).
R = 5
dt = 1.0 / 60.0
SIZE = 400
IMAGE = 160
AGENT_SPEED = 120.0
START = (200.0, 300.0)
MAX_FRAMES = 3600
FRAME_SKIP = 3
BACKGROUND, OBSTACLE, AGENT = 128, 0, 255
# Figure 3-7: 0 stay, 1 up, 2 up-right, 3 right, 4 down-right, 5 down, 6 down-left, 7 left, 8 up-left (y down).
MOVES = ((0, 0), (0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1))


class EnvObject:
    """Figure 3-3: the common base class (position, radius, existing time)."""

    def __init__(self):
        self.x = 0
        self.y = 0
        self.r = R
        self.time = 0

    def update(self):
        self.time += 1


class Agent(EnvObject):
    """Figure 3-4: the agent, which remembers its initial position."""

    def __init__(self, init_x, init_y):
        super(Agent, self).__init__()
        self.x = init_x
        self.y = init_y
        self.init_x = init_x
        self.init_y = init_y

    def reset(self):
        self.x = self.init_x
        self.y = self.init_y


class Obstacle(EnvObject):
    """Figure 3-5: an obstacle, moved by its velocity each update."""

    def __init__(self):
        super(Obstacle, self).__init__()
        self.vx = 0
        self.vy = 0

    def update(self):
        self.x += self.vx * dt
        self.y += self.vy * dt
        self.time += 1


# ------------------------------------------------------------------ drawing
_DISCS: dict[int, np.ndarray] = {}


def _disc(radius: int) -> np.ndarray:
    """The ``(2r+1, 2r+1)`` mask of the pixels OpenCV's filled midpoint ``Circle`` sets (drawing.cpp)."""
    mask = _DISCS.get(radius)
    if mask is None:
        half = np.full(radius + 1, -1)          # half width of the filled span, by row offset
        err, dx, dy, plus, minus = 0, radius, 0, 1, 2 * radius - 1
        while dx >= dy:
            half[dy] = max(half[dy], dx)        # rows cy -+ dy: x in cx -+ dx
            half[dx] = max(half[dx], dy)        # rows cy -+ dx: x in cx -+ dy
            dy += 1
            err += plus
            plus += 2
            if err > 0:
                err -= minus
                dx -= 1
                minus -= 2
        rows = half[np.abs(np.arange(-radius, radius + 1))]
        cols = np.abs(np.arange(-radius, radius + 1))
        mask = cols[None, :] <= rows[:, None]
        _DISCS[radius] = mask
    return mask


def circle(img: np.ndarray, center, radius: int, value: int, thickness: int = -1) -> None:
    """A filled circle, clipped to ``img``: what ``cv2.circle`` with ``thickness=-1`` draws (called alike)."""
    if thickness >= 0:
        raise ValueError("only filled circles (thickness -1) are drawn here")
    cx, cy = center
    h, w = img.shape
    x0, x1, y0, y1 = cx - radius, cx + radius + 1, cy - radius, cy + radius + 1
    if x1 <= 0 or y1 <= 0 or x0 >= w or y0 >= h:
        return
    mask = _disc(radius)
    if x0 >= 0 and y0 >= 0 and x1 <= w and y1 <= h:
        img[y0:y1, x0:x1][mask] = value
        return
    a, b, c, d = max(x0, 0), min(x1, w), max(y0, 0), min(y1, h)
    img[c:d, a:b][mask[c - y0:d - y0, a - x0:b - x0]] = value


_RESIZE: dict[tuple[int, int], tuple] = {}


def _linear_taps(src: int, dst: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """INTER_LINEAR's two source indices and 11-bit weights per destination pixel (resize.cpp, hal::resize)."""
    scale = src / dst
    d = np.arange(dst)
    f = ((d + 0.5) * scale - 0.5).astype(np.float32)
    s = np.floor(f).astype(np.int64)
    f = (f - s).astype(np.float32)
    f = np.where(s < 0, 0.0, f).astype(np.float32)
    s = np.where(s < 0, 0, s)
    last = s >= src - 1
    f = np.where(last, 0.0, f).astype(np.float32)
    s = np.where(last, src - 1, s)
    w1 = np.rint(f.astype(np.float64) * 2048).astype(np.int32)
    w0 = np.rint((np.float32(1.0) - f).astype(np.float64) * 2048).astype(np.int32)
    return s, np.minimum(s + 1, src - 1), w0, w1


def _periodic(src: int, dst: int, taps) -> tuple | None:
    """The taps as ``(p, q, taps of one block)`` when every block of ``p`` source pixels makes ``q`` outputs alike."""
    s, s1, w0, w1 = taps
    g = math.gcd(src, dst)
    p, q = src // g, dst // g
    j = np.arange(dst)
    local, local1 = s - (j // q) * p, s1 - (j // q) * p
    same = all(np.all(a.reshape(g, q) == a[:q]) for a in (local, local1, w0, w1))
    if not same or local.min() < 0 or local1.max() >= p:
        return None
    return p, q, [(int(local[i]), int(local1[i]), int(w0[i]), int(w1[i])) for i in range(q)]


def resize(img: np.ndarray, dsize=(IMAGE, IMAGE), blocks: bool = True) -> np.ndarray:
    """A square uint8 image resized to ``dsize`` as ``cv2.resize`` does, INTER_LINEAR (OpenCV's fixed-point path).

    Horizontal pass (HResizeLinear): ``S = p[sx] * a0 + p[sx + 1] * a1``, exact in int;
    vertical pass (VResizeLinearVec_32s8u, the SIMD one x86 builds run):
    ``((S0 >> 4) * b0 >> 16) + ((S1 >> 4) * b1 >> 16)``, then ``(x + 2) >> 2``, saturated.
    With ``blocks`` (400 -> 160: every 5 source pixels give 2 outputs alike) the
    passes use strided slices instead of gathers; the numbers are the same.
    """
    n, size = img.shape[0], int(dsize[0])
    if img.shape != (n, n) or img.dtype != np.uint8 or tuple(dsize) != (size, size):
        raise ValueError("square uint8 images to square sizes only")
    key = (n, size)
    if key not in _RESIZE:
        taps = _linear_taps(n, size)
        _RESIZE[key] = (taps, _periodic(n, size, taps))
    taps, per = _RESIZE[key]
    if blocks and per is not None:
        p, q, local = per
        g = n // p
        src = img.reshape(n, g, p)
        h = np.empty((n, g, q), dtype=np.int32)
        for j, (a, b, w0, w1) in enumerate(local):
            np.add(src[:, :, a].astype(np.int32) * w0, src[:, :, b].astype(np.int32) * w1, out=h[:, :, j])
        hb = (h.reshape(n, size) >> 4).reshape(g, p, size)
        out = np.empty((g, q, size), dtype=np.int32)
        for i, (a, b, w0, w1) in enumerate(local):
            np.add((hb[:, a] * w0) >> 16, (hb[:, b] * w1) >> 16, out=out[:, i])
        v = out.reshape(size, size)
    else:
        s, s1, w0, w1 = taps
        h = img[:, s].astype(np.int32) * w0 + img[:, s1].astype(np.int32) * w1
        v = (((h[s] >> 4) * w0[:, None]) >> 16) + (((h[s1] >> 4) * w1[:, None]) >> 16)
    return np.clip((v + 2) >> 2, 0, 255).astype(np.uint8)


# -------------------------------------------------------------- environment
class Environment:
    """The seed's ``Environment``: an agent, a Python list of obstacles, time in frames."""

    def __init__(self, render: bool = True, use_cv2: bool = False):
        self.render_frames = bool(render)
        if use_cv2:
            import cv2
            self._circle, self._resize = cv2.circle, cv2.resize
        else:
            self._circle, self._resize = circle, resize
        self.agent = Agent(*START)
        self.obstacles = []
        self.time = 0
        self.done = True
        self.collision_frame = None         # the frame (value of time) of the collision; ours, for the tests
        self.count = 0                      # the seed numbers the frames it writes to disk

    def _generate_obstacles(self):
        if (not self.done) and (self.time % 12 == 0):
            offset = math.sin(self.time / 1440.0 * math.pi * 2) * math.pi * 2
            for i in range(8):
                angle = math.pi * 2 * i / 8 + offset
                o1 = Obstacle()
                o1.x = 200
                o1.y = 200
                o1.vx = math.cos(angle) * 90
                o1.vy = math.sin(angle) * 90
                self.obstacles.append(o1)
                angle = math.pi * 2 * i / 8 - offset
                o2 = Obstacle()
                o2.x = 200
                o2.y = 200
                o2.vx = math.cos(angle) * 60
                o2.vy = math.sin(angle) * 60
                self.obstacles.append(o2)

    def _update(self, action):
        self._generate_obstacles()
        # Obstacles update: move each; delete those outside the area (centre < 0 or > 400).
        kept = []
        for o in self.obstacles:
            o.update()
            if not (o.x < 0 or o.x > SIZE or o.y < 0 or o.y > SIZE):
                kept.append(o)
        self.obstacles = kept
        # Agent update: fixed speed, diagonals x sqrt(2)/2; a move out of the area is invalid (velocity 0).
        ux, uy = MOVES[action]
        vx, vy = ux * AGENT_SPEED, uy * AGENT_SPEED
        if ux and uy:
            vx *= math.sqrt(2) / 2
            vy *= math.sqrt(2) / 2
        a = self.agent
        nx, ny = a.x + vx * dt, a.y + vy * dt
        if nx - a.r < 0 or nx + a.r > SIZE or ny - a.r < 0 or ny + a.r > SIZE:
            vx = vy = 0
        a.x += vx * dt
        a.y += vy * dt
        a.update()
        # Detect collision (Figure 3-8).
        for o in self.obstacles:
            d = (self.agent.x - o.x) ** 2 + (self.agent.y - o.y) ** 2
            if d <= (self.agent.r + o.r) ** 2:
                # End of episode
                if not self.done:
                    self.collision_frame = self.time
                self.done = True
                break
        self.time += 1
        if self.time >= MAX_FRAMES:
            self.done = True

    def reset(self):
        self.time = 0
        self.obstacles = []
        self.done = False
        self.collision_frame = None
        self.agent.reset()
        if not self.render_frames:
            return None
        img = self._resize(self.render(), (IMAGE, IMAGE))
        return np.expand_dims(np.stack([img] * FRAME_SKIP, axis=-1), axis=0)

    def render(self):
        img = np.full((SIZE, SIZE), BACKGROUND, dtype=np.uint8)
        for o in self.obstacles:
            self._circle(img, (int(o.x), int(o.y)), o.r, OBSTACLE, -1)
        self._circle(img, (int(self.agent.x), int(self.agent.y)), self.agent.r, AGENT, -1)
        return img

    def step(self, action):
        frames = []
        reward = 0.0
        for i in range(FRAME_SKIP):
            self._update(action)
            if self.render_frames:
                img = self.render()
                self.count += 1
                img = self._resize(img, (IMAGE, IMAGE))
                frames.append(img)
            if (not self.done):
                reward += 0.1
        if (self.done and (self.time < MAX_FRAMES)):
            reward -= 1.0
        observation = np.expand_dims(np.stack(frames, axis=-1), axis=0) if frames else None
        return observation, reward, self.done
