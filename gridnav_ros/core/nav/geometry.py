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

"""The navigation worlds' geometry: walls as segments, a laser cast against segments and circles, clearances.

A wall is a set of segments ``(x1, y1, x2, y2)`` in metres: a box's four edges (:func:`box_segments`, TB3's
stage walls) or the boundary between free and occupied cells of a map (:func:`grid_segments`).  Every function
is a fixed sequence of elementwise numpy operations (no dot products, no sums: only ``min``), so a compiled
kernel doing the same operations in the same order gives the same bits.
"""

from __future__ import annotations

import numpy as np


def box_segments(boxes) -> np.ndarray:
    """The edges ``(4 n, 4)`` of ``n`` boxes ``(cx, cy, length, thickness, yaw)`` (an SDF box link's pose and size)."""
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 5)
    cx, cy, hx, hy, yaw = b[:, 0:1], b[:, 1:2], b[:, 2:3] / 2.0, b[:, 3:4] / 2.0, b[:, 4:5]
    lx, ly = np.array([[1.0, -1.0, -1.0, 1.0]]) * hx, np.array([[1.0, 1.0, -1.0, -1.0]]) * hy
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = cx + (c * lx - s * ly), cy + (s * lx + c * ly)                 # (n, 4) corners, counter-clockwise
    return np.stack([x, y, np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)], axis=2).reshape(-1, 4)


def _runs(edges: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(line, first, end)`` of each run of true values along the rows of ``edges`` (``end`` exclusive)."""
    d = np.diff(np.pad(edges.astype(np.int8), ((0, 0), (1, 1))), axis=1)
    line, first = np.nonzero(d == 1)
    _, end = np.nonzero(d == -1)
    return line, first, end


def grid_segments(blocked: np.ndarray, resolution: float, origin: tuple[float, float]) -> np.ndarray:
    """The boundary segments ``(S, 4)`` between free and blocked cells of a map (row 0 on top, ``origin`` its
    lower-left corner, outside it blocked), each straight run of cell edges one segment.
    """
    rows, cols = blocked.shape
    pad = np.pad(np.asarray(blocked, dtype=bool), 1, constant_values=True)
    ox, oy, res = float(origin[0]), float(origin[1]), float(resolution)
    i, a, b = _runs(pad[:-1, 1:-1] != pad[1:, 1:-1])             # horizontal: line i lies above map row i
    y = oy + (rows - i) * res
    horizontal = np.stack([ox + a * res, y, ox + b * res, y], axis=1)
    j, a, b = _runs((pad[1:-1, :-1] != pad[1:-1, 1:]).T)          # vertical: line j lies left of map column j
    x = ox + j * res
    vertical = np.stack([x, oy + (rows - b) * res, x, oy + (rows - a) * res], axis=1)
    return np.concatenate([horizontal, vertical]).astype(np.float64)


def cast(origins: np.ndarray, dirs: np.ndarray, segments: np.ndarray, circles: np.ndarray | None,
         max_range: float) -> np.ndarray:
    """Ranges ``(n, B)`` of beams from ``origins`` ``(n, 2)`` along unit ``dirs`` ``(n, B, 2)`` to the nearest
    segment ``(S, 4)`` or circle (``circles``: ``(n, M, 3)`` centres and radii), at most ``max_range``.

    A segment ``p + u e`` meets the beam ``o + t d`` where ``t = (w x e) / (d x e)`` and ``u = (w x d) / (d x e)``
    (``w = p - o``, ``x`` the 2-D cross product) with ``t >= 0``, ``0 <= u <= 1``; a beam parallel to it
    (``d x e = 0``) does not.  A circle meets it at ``b - sqrt(r² - perp²)`` (``b`` along the beam, ``perp``
    off it), 0 from inside it.
    """
    ox, oy = origins[:, 0, None, None], origins[:, 1, None, None]
    dx, dy = dirs[:, :, 0, None], dirs[:, :, 1, None]
    px, py = segments[:, 0], segments[:, 1]
    ex, ey = segments[:, 2] - px, segments[:, 3] - py
    wx, wy = px - ox, py - oy                                      # (n, 1, S)
    den = dx * ey - dy * ex                                        # (n, B, S)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (wx * ey - wy * ex) / den
        u = (wx * dy - wy * dx) / den
    hit = (den != 0.0) & (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
    ranges = np.minimum(np.where(hit, t, np.inf).min(axis=2, initial=np.inf), max_range)
    if circles is not None and circles.shape[1]:
        cx, cy, r2 = circles[:, None, :, 0] - ox, circles[:, None, :, 1] - oy, circles[:, None, :, 2] ** 2
        b = cx * dx + cy * dy                                      # (n, B, M)
        perp2 = (cx * cx + cy * cy) - b * b
        half = np.sqrt(np.maximum(r2 - perp2, 0.0))
        meets = (perp2 <= r2) & (b + half > 0.0)
        np.minimum(ranges, np.where(meets, np.maximum(b - half, 0.0), np.inf).min(axis=2), out=ranges)
    return ranges


def segment_distance2(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Squared distances ``(n, S)`` from ``points`` ``(n, 2)`` to the nearest point of each segment ``(S, 4)``."""
    px, py = segments[:, 0], segments[:, 1]
    ex, ey = segments[:, 2] - px, segments[:, 3] - py
    wx, wy = points[:, 0, None] - px, points[:, 1, None] - py
    t = np.clip((wx * ex + wy * ey) / (ex * ex + ey * ey), 0.0, 1.0)
    qx, qy = wx - t * ex, wy - t * ey
    return qx * qx + qy * qy


def circle_distance2(points: np.ndarray, circles: np.ndarray) -> np.ndarray:
    """Squared distances ``(n, M)`` from ``points`` ``(n, 2)`` to the centres of ``circles`` ``(n, M, 3)``."""
    cx, cy = circles[:, :, 0] - points[:, 0, None], circles[:, :, 1] - points[:, 1, None]
    return cx * cx + cy * cy


def clear_cells(blocked: np.ndarray, resolution: float, radius: float) -> np.ndarray:
    """The cells whose centre lies farther than ``radius`` from every blocked cell and from outside the map
    (a disc of that radius there touches no wall): ``blocked`` dilated by the disc, inverted.
    """
    k = int(np.ceil(radius / resolution)) + 1
    pad = np.pad(np.asarray(blocked, dtype=bool), k, constant_values=True)
    near = pad[k:-k, k:-k].copy()
    rows, cols = blocked.shape
    for di in range(-k, k + 1):
        for dj in range(-k, k + 1):
            gap = np.hypot(max(abs(di) - 0.5, 0.0), max(abs(dj) - 0.5, 0.0)) * resolution
            if gap < radius:                # the nearest point of cell (di, dj) from the centre of cell (0, 0)
                near |= pad[k + di:k + di + rows, k + dj:k + dj + cols]
    return ~near
