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

:func:`grid_image` draws a map as an ``(H, W, 3)`` uint8 image -- free cells, walls, holes, cliffs, the
start and the goal -- with the path driven and the robot on its last cell (with its heading, for a
skid-steer robot); :class:`GridTrail` keeps an episode's path.  They are the grid environments'
``rgb_array`` frames and ``gridnav play``'s video frames; :func:`draw_path` also draws the arena's trail.
:class:`LiveView` shows frames in a window as they come (``render_mode="human"``, ``gridnav play --render``).
"""

from __future__ import annotations

import math
import os
import sys
from typing import Sequence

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


def _disc(img: np.ndarray, x: float, y: float, r: float, color) -> None:
    """Fill the pixels whose centres lie within ``r`` of ``(x, y)`` (x: column, y: row, in pixels)."""
    h, w = img.shape[:2]
    r0, r1, c0, c1 = max(0, int(y - r)), min(h, int(y + r) + 1), max(0, int(x - r)), min(w, int(x + r) + 1)
    if r0 >= r1 or c0 >= c1:
        return
    yy, xx = np.ogrid[r0:r1, c0:c1]
    img[r0:r1, c0:c1][(xx + 0.5 - x) ** 2 + (yy + 0.5 - y) ** 2 <= r * r] = color


def _segment(img: np.ndarray, p, q, width: float, color) -> None:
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


def draw_path(img: np.ndarray, points: Sequence, color, width: float = 1.0, max_jump: float | None = None) -> None:
    """Draw the polyline through ``points`` (``(x, y)`` pixels) into ``img``; a step longer than ``max_jump``
    (a wrap across the map, a cliff's return to the start) is left out.
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    for p, q in zip(pts[:-1], pts[1:]):
        if max_jump is None or math.dist(p, q) <= max_jump:
            _segment(img, p, q, width, color)


def grid_image(grid: GridMap, path: Sequence[tuple[int, int]] = (), heading: float | None = None,
               cell_px: int | None = None) -> np.ndarray:
    """``grid`` as an ``(H, W, 3)`` uint8 image, ``cell_px`` pixels a cell (default :func:`cell_pixels`).

    ``path``: the cells ``(row, col)`` driven, the robot on the last one; ``heading``: the robot's heading
    (radians, counter-clockwise from east: the skid-steer robot's), drawn as a line from its centre.
    """
    px = int(cell_px or cell_pixels(grid.shape))
    cells = _CELLS[grid.cells]
    cells[grid.start] = COLORS["start"]
    cells[grid.goal] = COLORS["goal"]
    img = np.repeat(np.repeat(cells, px, axis=0), px, axis=1)
    if px >= 8:
        img[::px, :] = COLORS["lines"]
        img[:, ::px] = COLORS["lines"]
    if not path:
        return img
    centres = [((c + 0.5) * px, (r + 0.5) * px) for r, c in path]
    draw_path(img, centres, COLORS["path"], width=max(1.0, px / 6), max_jump=1.5 * px)
    x, y = centres[-1]
    _disc(img, x, y, max(0.5, 0.35 * px), COLORS["robot"])
    if heading is not None:
        tip = (x + 0.45 * px * math.cos(heading), y - 0.45 * px * math.sin(heading))
        _segment(img, (x, y), tip, max(1.0, px / 8), COLORS["heading"])
    return img


class GridTrail:
    """One episode of a grid ``world`` as images: :meth:`begin` after its reset, :meth:`add` after each step,
    :meth:`image` the map with the path so far and the robot (and its heading, in a kinematic world).
    """

    def __init__(self, world) -> None:
        self.world = world
        self.path: list[tuple[int, int]] = []

    def _cell(self) -> tuple[int, int]:
        r, c = self.world.cell_of(self.world.state)
        return int(r), int(c)

    def begin(self) -> None:
        self.path = [self._cell()]

    def add(self) -> None:
        self.path.append(self._cell())

    def image(self) -> np.ndarray:
        w = self.world
        heading = bin_heading(w.heading_of(w.state), w.heading_bins) if hasattr(w, "heading_of") else None
        return grid_image(w.grid, self.path or [self._cell()], heading)


class LiveView:
    """Frames shown in a matplotlib window as they come, ``fps`` a second.

    A machine without a display, or a matplotlib backend that opens no window (``MPLBACKEND=Agg``), is a
    one-line ConfigError when the view is made.
    """

    def __init__(self, title: str = "gridnav", fps: float = 4.0) -> None:
        if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise ConfigError("render_mode 'human' opens a window and this machine has no display (DISPLAY is not "
                              "set): use rgb_array frames (gridnav play --video FILE.gif)")
        import matplotlib.pyplot as plt
        from matplotlib.backends import BackendFilter, backend_registry

        backend = plt.get_backend()
        if backend.lower() in backend_registry.list_builtin(BackendFilter.NON_INTERACTIVE):
            raise ConfigError(f"render_mode 'human' opens a window and matplotlib's backend here is {backend!r}, "
                              "which opens none (set MPLBACKEND=TkAgg or QtAgg), or use rgb_array frames "
                              "(gridnav play --video FILE.gif)")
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


__all__ = ["COLORS", "GridTrail", "LiveView", "cell_pixels", "draw_path", "grid_image"]
