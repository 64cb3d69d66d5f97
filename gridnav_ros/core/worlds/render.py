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

"""Images of the worlds (numpy only), and a live window for them (matplotlib).

:class:`GridTrail` draws an episode of a grid world as ``(H, W, 3)`` uint8 images -- free cells, walls,
holes, cliffs, the start and the goal, the path driven so far and the robot (with its heading, for a
skid-steer robot): the grid environments' ``rgb_array`` frames and ``gridnav play``'s video frames.  Its
:class:`Trail` (a path drawn a segment at a time) also draws the arena agent's.
:class:`LiveView` shows frames in a window as they come (``render_mode="human"``, ``gridnav play --render``).
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np

from ..base.errors import ConfigError
from ..robots.ssmr import bin_heading
from .grid import GridMap

#: The colours (RGB) of the images.
COLORS = {"free": (245, 245, 245), "wall": (45, 45, 45), "hole": (40, 70, 150), "cliff": (205, 85, 60),
          "start": (250, 225, 140), "goal": (60, 175, 75), "lines": (215, 215, 215), "path": (70, 130, 230),
          "robot": (235, 110, 30), "heading": (30, 30, 30)}
_CELLS = np.array([COLORS[k] for k in ("free", "wall", "hole", "cliff")], dtype=np.uint8)   # by cell code


def cell_pixels(shape: tuple[int, int]) -> int:
    """Pixels per cell: a multiple of 16 (video codecs' blocks) with the longer side at least 256 px, for maps
    up to 64 cells across; fewer (the image at most 1024 px) beyond.
    """
    n = max(shape)
    return 16 * max(1, 256 // (16 * n)) if n <= 64 else max(1, 1024 // n)


def fill_disc(img: np.ndarray, x: float, y: float, r: float, color) -> None:
    """Fill the pixels whose centres lie within ``r`` of ``(x, y)`` (x: column, y: row, in pixels)."""
    h, w = img.shape[:2]
    r0, r1, c0, c1 = max(0, int(y - r)), min(h, int(y + r) + 1), max(0, int(x - r)), min(w, int(x + r) + 1)
    if r0 >= r1 or c0 >= c1:
        return
    yy, xx = np.ogrid[r0:r1, c0:c1]
    img[r0:r1, c0:c1][(xx + 0.5 - x) ** 2 + (yy + 0.5 - y) ** 2 <= r * r] = color


def fill_segment(img: np.ndarray, p, q, width: float, color) -> None:
    """Fill the pixels whose centres lie within ``width / 2`` of the segment ``p``-``q`` (``(x, y)`` pixels)."""
    (x0, y0), (x1, y1), r = p, q, width / 2.0
    h, w = img.shape[:2]
    r0, r1 = max(0, int(min(y0, y1) - r)), min(h, int(max(y0, y1) + r) + 1)
    c0, c1 = max(0, int(min(x0, x1) - r)), min(w, int(max(x0, x1) + r) + 1)
    if r0 >= r1 or c0 >= c1:
        return
    yy, xx = np.ogrid[r0:r1, c0:c1]
    dx, dy = x1 - x0, y1 - y0
    t = np.clip(((xx + 0.5 - x0) * dx + (yy + 0.5 - y0) * dy) / max(dx * dx + dy * dy, 1e-12), 0.0, 1.0)
    img[r0:r1, c0:c1][(xx + 0.5 - x0 - t * dx) ** 2 + (yy + 0.5 - y0 - t * dy) ** 2 <= r * r] = color


class Trail:
    """A path drawn as it grows: :attr:`mask` marks the pixels of its polyline (``width`` wide), one segment
    for each point :meth:`add` gets (``(x, y)`` pixels); a step longer than ``max_jump`` (a wrap across the
    map, a cliff's return to the start) is left out.
    """

    def __init__(self, shape: tuple[int, int], width: float = 1.0, max_jump: float | None = None) -> None:
        self.mask = np.zeros(shape[:2], dtype=bool)
        self.width, self.max_jump = float(width), max_jump
        self.last: tuple[float, float] | None = None

    def add(self, point) -> None:
        point = (float(point[0]), float(point[1]))
        if self.last is not None and (self.max_jump is None or math.dist(self.last, point) <= self.max_jump):
            fill_segment(self.mask, self.last, point, self.width, True)
        self.last = point


def _map(grid: GridMap, px: int) -> np.ndarray:
    """The map alone: cells by their kind, the start and the goal, grid lines between cells of 8 px or more."""
    cells = _CELLS[grid.cells]
    cells[grid.start] = COLORS["start"]
    cells[grid.goal] = COLORS["goal"]
    img = np.repeat(np.repeat(cells, px, axis=0), px, axis=1)
    if px >= 8:
        img[::px, :] = COLORS["lines"]
        img[:, ::px] = COLORS["lines"]
    return img


def _centre(cell: tuple[int, int], px: int) -> tuple[float, float]:
    return (cell[1] + 0.5) * px, (cell[0] + 0.5) * px


def _path_trail(shape, px: int) -> Trail:
    """The path through cell centres: a sixth of a cell wide, no line across a jump (a wrap, a cliff)."""
    return Trail(shape, width=max(1.0, px / 6), max_jump=1.5 * px)


def _robot(img: np.ndarray, cell: tuple[int, int], heading: float | None, px: int) -> None:
    """The robot on ``cell`` (a disc), with a line towards ``heading`` (radians, counter-clockwise from east)."""
    x, y = _centre(cell, px)
    fill_disc(img, x, y, max(0.5, 0.35 * px), COLORS["robot"])
    if heading is not None:
        tip = (x + 0.45 * px * math.cos(heading), y - 0.45 * px * math.sin(heading))
        fill_segment(img, (x, y), tip, max(1.0, px / 8), COLORS["heading"])


class GridTrail:
    """One episode of a grid ``world`` as images: :meth:`begin` after its reset, :meth:`add` after each step,
    :meth:`image` the map with the path so far and the robot (and its heading, in a kinematic world), at
    :func:`cell_pixels` pixels a cell.  ``add(state)`` and ``image(state)`` draw a path of given states instead
    of the world's own.
    """

    def __init__(self, world) -> None:
        self.world = world
        self.px = cell_pixels(world.grid.shape)
        self.map = _map(world.grid, self.px)
        self.path: list[tuple[int, int]] = []
        self.trail = _path_trail(self.map.shape, self.px)

    def _cell(self, state: int | None = None) -> tuple[int, int]:
        r, c = self.world.cell_of(self.world.state if state is None else state)
        return int(r), int(c)

    def begin(self) -> None:
        self.path, self.trail = [], _path_trail(self.map.shape, self.px)
        self.add()

    def add(self, state: int | None = None) -> None:
        self.path.append(self._cell(state))
        self.trail.add(_centre(self.path[-1], self.px))

    def image(self, state: int | None = None) -> np.ndarray:
        w = self.world
        s = w.state if state is None else state
        img = self.map.copy()
        img[self.trail.mask] = COLORS["path"]
        heading = bin_heading(w.heading_of(s), w.heading_bins) if hasattr(w, "heading_of") else None
        _robot(img, self.path[-1] if self.path else self._cell(s), heading, self.px)
        return img


class LiveView:
    """Frames shown in a matplotlib window as they come, ``fps`` a second.

    A machine without a display, or a matplotlib backend that opens no window (``MPLBACKEND=Agg``), is a
    one-line ConfigError when the view is made.
    """

    def __init__(self, title: str = "gridnav", fps: float = 4.0) -> None:
        if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise ConfigError("render_mode 'human' (gridnav play --render) opens a window and this machine has no "
                              "display (DISPLAY is not set): use rgb_array frames (gridnav play --video FILE.gif)")
        import matplotlib.pyplot as plt
        from matplotlib.backends import BackendFilter, backend_registry

        backend = plt.get_backend()
        if backend.lower() in backend_registry.list_builtin(BackendFilter.NON_INTERACTIVE):
            raise ConfigError(f"render_mode 'human' (gridnav play --render) opens a window and matplotlib's backend "
                              f"here is {backend!r}, which opens none: set MPLBACKEND=TkAgg (or QtAgg), or use "
                              "rgb_array frames (gridnav play --video FILE.gif)")
        self.plt, self.pause = plt, 1.0 / float(fps)
        self.fig, self.ax = plt.subplots(num=title)
        self.ax.set_axis_off()
        self.image = None

    def show(self, frame: np.ndarray) -> None:
        if self.image is None:
            self.image = self.ax.imshow(frame)
        else:
            self.image.set_data(frame)
        self.plt.pause(self.pause)

    def close(self) -> None:
        self.plt.close(self.fig)


__all__ = ["COLORS", "GridTrail", "LiveView", "Trail", "cell_pixels", "fill_disc", "fill_segment"]
