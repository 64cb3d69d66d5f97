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

"""State encodings: how a world's integer state becomes the Q-network's input vector.

Each is a float32 table ``(n_states, n_features)`` computed once per world (a batch is one index):
``onehot``, ``coords``, ``distance`` and ``patch`` (:data:`ENCODINGS`); a heading is appended in the
kinematic world; without a grid only ``onehot``.  The features of each are listed in ``docs/dqn.md``.
"""

from __future__ import annotations

import math

import numpy as np

from ...base.errors import ConfigError, check_memory
from ...worlds.grid import CLIFF, HOLE, WALL

ENCODINGS = ("onehot", "coords", "distance", "patch")

_NEIGHBOURS = ((-1, 0), (1, 0), (0, -1), (0, 1))    # up, down, left, right


def encoding_table(world, name: str = "onehot", *, n_states: int | None = None,
                   patch_radius: int = 2) -> np.ndarray:
    """The ``(n_states, n_features)`` float32 table of encoding ``name`` for ``world``."""
    if name not in ENCODINGS:
        raise ConfigError(f"unknown encoding {name!r} (choose from {', '.join(ENCODINGS)})")
    if int(patch_radius) < 0:
        raise ConfigError(f"patch_radius={patch_radius!r} must not be negative")
    if world is None or not hasattr(world, "grid"):
        n = int(n_states if n_states is not None else getattr(world, "n_states", 0))
        if name != "onehot" or n < 1:
            raise ConfigError(f"encoding {name!r} needs a grid world")
        return np.eye(n, dtype=np.float32)
    grid = world.grid
    features = {"onehot": grid.rows * grid.cols, "patch": (2 * int(patch_radius) + 1) ** 2}.get(name, 0) + 8
    check_memory(f"DQN encoding={name} over {grid.rows}x{grid.cols} cells"
                 + (f" (patch_radius={patch_radius})" if name == "patch" else ""), 12 * world.n_states * features)
    per_cell = {"onehot": lambda: np.eye(grid.rows * grid.cols),
                "coords": lambda: _coords(grid),
                "distance": lambda: _distance(grid, _wraps(world)),
                "patch": lambda: _patch(grid, _wraps(world), int(patch_radius))}[name]()
    states = np.arange(world.n_states)
    cells = np.array([grid.index(world.cell_of(int(s))) for s in states], dtype=np.int64)
    parts = [per_cell[cells]]
    bins = getattr(world, "heading_bins", None)
    if bins:
        parts.append(_heading(np.array([world.heading_of(int(s)) for s in states]), int(bins),
                              trig=name != "onehot"))
    return np.ascontiguousarray(np.concatenate(parts, axis=1), dtype=np.float32)


def _wraps(world) -> bool:
    return bool(getattr(world, "wrap", False))


def _cell_grid(grid) -> tuple[np.ndarray, np.ndarray]:
    rr, cc = np.indices(grid.shape)
    return rr.reshape(-1), cc.reshape(-1)


def _coords(grid) -> np.ndarray:
    rr, cc = _cell_grid(grid)
    return np.stack([rr / max(1, grid.rows - 1), cc / max(1, grid.cols - 1)], axis=1)


def _goal_offset(grid) -> np.ndarray:
    rr, cc = _cell_grid(grid)
    scale = max(1, max(grid.rows, grid.cols) - 1)
    return np.stack([(grid.goal[0] - rr) / scale, (grid.goal[1] - cc) / scale], axis=1)


def _distance(grid, wrap: bool) -> np.ndarray:
    rr, cc = np.indices(grid.shape)
    d = np.hypot(rr - grid.goal[0], cc - grid.goal[1])
    g = 1.0 - d / max(float(d.max()), 1.0)
    blocked = grid.cells == WALL
    feats = [g.reshape(-1)]
    for dr, dc in _NEIGHBOURS:
        feats.append(_shifted(g, blocked, dr, dc, wrap, fill=-1.0).reshape(-1))
    return np.concatenate([np.stack(feats, axis=1), _goal_offset(grid)], axis=1)


def _shifted(values: np.ndarray, blocked: np.ndarray, dr: int, dc: int, wrap: bool,
             fill: float) -> np.ndarray:
    """``out[r, c] = values[r + dr, c + dc]``, ``fill`` where that cell is blocked or off the map."""
    rows, cols = values.shape
    rr, cc = np.indices(values.shape)
    r2, c2 = rr + dr, cc + dc
    if wrap:
        r2, c2 = r2 % rows, c2 % cols
        inside = np.ones(values.shape, dtype=bool)
    else:
        inside = (r2 >= 0) & (r2 < rows) & (c2 >= 0) & (c2 < cols)
        r2, c2 = np.clip(r2, 0, rows - 1), np.clip(c2, 0, cols - 1)
    ok = inside & ~blocked[r2, c2]
    return np.where(ok, values[r2, c2], fill)


def _patch(grid, wrap: bool, k: int) -> np.ndarray:
    occ = np.zeros(grid.shape)
    occ[grid.cells == WALL] = 1.0
    occ[(grid.cells == HOLE) | (grid.cells == CLIFF)] = -1.0
    rows, cols = grid.shape
    mode = "wrap" if wrap else "constant"
    padded = np.pad(occ, k, mode=mode, **({} if wrap else {"constant_values": 1.0}))
    rr, cc = _cell_grid(grid)
    offsets = np.arange(-k, k + 1)
    win_r = (rr[:, None, None] + k + offsets[None, :, None])
    win_c = (cc[:, None, None] + k + offsets[None, None, :])
    patch = padded[win_r, win_c].reshape(rows * cols, -1)
    off = _goal_offset(grid)
    norm = np.linalg.norm(off, axis=1, keepdims=True)
    unit = np.divide(off, norm, out=np.zeros_like(off), where=norm > 0)
    return np.concatenate([patch, off, unit], axis=1)


def _heading(bins_of_states: np.ndarray, bins: int, trig: bool) -> np.ndarray:
    onehot = np.eye(bins)[bins_of_states]
    if not trig:
        return onehot
    theta = bins_of_states * (2.0 * math.pi / bins)
    return np.concatenate([onehot, np.cos(theta)[:, None], np.sin(theta)[:, None]], axis=1)


def sparse_rows(table: np.ndarray, max_nonzeros: int = 8) -> tuple[np.ndarray, np.ndarray] | None:
    """``(index, value)`` arrays of shape ``(n_states, k)`` listing each row's non-zeros,
    or None when some row has more than ``max_nonzeros`` (pads with index 0, value 0).
    """
    nnz = (table != 0).sum(axis=1)
    k = int(nnz.max()) if len(nnz) else 0
    if k == 0 or k > max_nonzeros or k * 4 > table.shape[1]:
        return None
    order = np.argsort(table == 0, axis=1, kind="stable")[:, :k]
    values = np.take_along_axis(table, order, axis=1)
    order = np.where(values != 0, order, 0)
    return order.astype(np.int64), values.astype(np.float32)
