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

"""Grid maps: parsing, files, ROS map_server maps, BFS and the maze generator.

A map is a rectangle of cells written as text, one string per row, row 0 on
top (as printed):

====  ===========================================================
char  cell
====  ===========================================================
``.``  free
``#``  obstacle (blocks motion; bumping it leaves the robot in place)
``S``  start (free)
``G``  goal (free, ends the episode)
``H``  hole (ends the episode as a failure, FrozenLake's holes)
``C``  cliff (penalty, robot is sent back to the start)
====  ===========================================================

Cells are addressed ``(row, col)``; the flat state index is ``row * cols + col``.
ROS map_server maps (a YAML file naming a PGM image) load too; the YAML may
carry ``start: [row, col]`` and ``goal: [row, col]`` (gridnav extensions),
otherwise start and goal must be given by the caller.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from ..base.errors import ConfigError, MissingEndpoint, check_range
from ..base.values import to_cell

FREE, WALL, HOLE, CLIFF = 0, 1, 2, 3
CHAR_CODE = {".": FREE, "S": FREE, "G": FREE, "#": WALL, "H": HOLE, "C": CLIFF}
CODE_CHAR = {FREE: ".", WALL: "#", HOLE: "H", CLIFF: "C"}

Cell = tuple[int, int]
#: The most cells of a grid a tabular learner is built on (a 1000 x 1000 grid).
MAX_CELLS = 1_000_000


@dataclass(frozen=True)
class GridMap:
    """An immutable occupancy grid with a start and a goal cell.

    ``cells`` is an ``(rows, cols)`` uint8 array of FREE/WALL/HOLE/CLIFF codes.
    ``resolution`` (metres per cell) and ``origin`` (x, y of the lower-left
    corner, metres) only matter to ROS adapters; the core works in cells.
    """

    cells: np.ndarray
    start: Cell
    goal: Cell
    resolution: float = 0.16
    origin: tuple[float, float] = (0.0, 0.0)
    name: str = "map"
    _key: bytes = field(default=b"", compare=False, repr=False)

    def __post_init__(self) -> None:
        cells = np.asarray(self.cells, dtype=np.uint8)
        if cells.ndim != 2 or cells.size == 0:
            raise ConfigError(f"a map needs rows and columns of cells, not shape {cells.shape}")
        if cells.size > MAX_CELLS:
            raise ConfigError(f"the map is {cells.shape[0]}x{cells.shape[1]} = {cells.size:,} cells, more than "
                              f"{MAX_CELLS:,} for a tabular learner: learn on coarser cells (agent_node's "
                              "cell_size, gridnav train --cell-size)")
        cells.setflags(write=False)
        object.__setattr__(self, "cells", cells)
        object.__setattr__(self, "_shape", (int(cells.shape[0]), int(cells.shape[1])))     # read per step
        for label, cell in (("start", self.start), ("goal", self.goal)):
            r, c = cell
            if not (0 <= r < self.rows and 0 <= c < self.cols):
                raise ConfigError(f"{label} {cell} is outside the {self.rows}x{self.cols} map")
            if cells[r, c] == WALL:
                raise ConfigError(f"{label} {cell} is inside an obstacle")
        object.__setattr__(self, "start", (int(self.start[0]), int(self.start[1])))
        object.__setattr__(self, "goal", (int(self.goal[0]), int(self.goal[1])))

    @property
    def rows(self) -> int:
        return self._shape[0]

    @property
    def cols(self) -> int:
        return self._shape[1]

    @property
    def shape(self) -> tuple[int, int]:
        return self._shape

    def index(self, cell: Cell) -> int:
        return cell[0] * self.cols + cell[1]

    def cell(self, index: int) -> Cell:
        return divmod(int(index), self.cols)

    def free_cells(self) -> list[Cell]:
        """Cells a robot may stand on at the start of an episode (not wall/hole/cliff)."""
        rr, cc = np.nonzero(self.cells == FREE)
        return [(int(r), int(c)) for r, c in zip(rr, cc) if (r, c) != self.goal]

    def with_endpoints(self, start: Cell | None = None, goal: Cell | None = None) -> "GridMap":
        return GridMap(self.cells, tuple(start or self.start), tuple(goal or self.goal),
                       self.resolution, self.origin, self.name)

    def to_strings(self) -> list[str]:
        rows = []
        for r in range(self.rows):
            chars = [CODE_CHAR[int(v)] for v in self.cells[r]]
            if r == self.start[0]:
                chars[self.start[1]] = "S"
            if r == self.goal[0]:
                chars[self.goal[1]] = "G"
            rows.append("".join(chars))
        return rows

    def __str__(self) -> str:
        return "\n".join(self.to_strings())


def parse_map(rows: Sequence[str] | str, name: str = "map", **kwargs) -> GridMap:
    """Parse a map given as a list of strings (or one newline-separated string)."""
    if isinstance(rows, str):
        rows = rows.split("\n")
    rows = [r.strip() for r in rows if r.strip() and not r.strip().startswith(";")]
    if not rows:
        raise ConfigError(f"map {name!r} is empty")
    width = len(rows[0])
    cells = np.zeros((len(rows), width), dtype=np.uint8)
    start = goal = None
    for r, line in enumerate(rows):
        if len(line) != width:
            raise ConfigError(f"map {name!r} has ragged rows: row {r} has {len(line)} "
                              f"cells, row 0 has {width}")
        for c, ch in enumerate(line):
            if ch not in CHAR_CODE:
                raise ConfigError(f"map {name!r} has an unknown character {ch!r} at row {r}, col {c}")
            cells[r, c] = CHAR_CODE[ch]
            if ch == "S":
                if start is not None:
                    raise ConfigError(f"map {name!r} has two starts: {start} and {(r, c)}")
                start = (r, c)
            elif ch == "G":
                if goal is not None:
                    raise ConfigError(f"map {name!r} has two goals: {goal} and {(r, c)}")
                goal = (r, c)
    start = kwargs.pop("start", None) or start
    goal = kwargs.pop("goal", None) or goal
    if start is None:
        raise MissingEndpoint(f"map {name!r} has no start (S)")
    if goal is None:
        raise MissingEndpoint(f"map {name!r} has no goal (G)")
    return GridMap(cells, tuple(start), tuple(goal), name=name, **kwargs)


def load_map(path: str | Path, start: Cell | None = None, goal: Cell | None = None,
             unknown_blocked: bool = True) -> GridMap:
    """Load an ASCII map (any text file) or a ROS map_server map (``.yaml``; its unknown cells are
    obstacles unless ``unknown_blocked`` is false).
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"map file {str(path)!r} {'is a folder' if p.is_dir() else 'does not exist'}")
    if p.suffix in (".yaml", ".yml"):
        return _load_map_server(p, start, goal, unknown_blocked)
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read map file {str(path)!r}: {exc}") from None
    kwargs = {}
    if start is not None:
        kwargs["start"] = tuple(start)
    if goal is not None:
        kwargs["goal"] = tuple(goal)
    return parse_map(text, name=p.stem, **kwargs)


def _read_pgm(path: Path) -> tuple[np.ndarray, int]:
    """A binary (P5) or ASCII (P2) PGM image: its pixels (2-D, float) and its maxval."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"cannot read PGM image {str(path)!r}: {exc}") from None
    tokens: list[bytes] = []
    pos = 0
    while len(tokens) < 4:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            while pos < len(data) and data[pos:pos + 1] not in (b"\n", b"\r"):
                pos += 1
            continue
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace():
            pos += 1
        if start == pos:
            raise ConfigError(f"PGM image {str(path)!r} is truncated")
        tokens.append(data[start:pos])
    magic = tokens[0]
    if magic not in (b"P5", b"P2"):
        raise ConfigError(f"image {str(path)!r} is not a PGM (P2/P5) file")
    try:
        width, height, maxval = (int(t) for t in tokens[1:])
    except ValueError:
        raise ConfigError(f"PGM image {str(path)!r} has a bad header {b' '.join(tokens).decode(errors='replace')!r}") \
            from None
    if width < 1 or height < 1 or not 1 <= maxval < 65536:
        raise ConfigError(f"PGM image {str(path)!r} is {width}x{height} with maxval {maxval}: "
                          "it needs at least one pixel and 1 <= maxval < 65536")
    if magic == b"P5":
        dtype = np.dtype(np.uint8) if maxval < 256 else np.dtype(">u2")
        if len(data) - (pos + 1) < width * height * dtype.itemsize:
            raise ConfigError(f"PGM image {str(path)!r} is truncated")
        pixels = np.frombuffer(data, dtype=dtype, count=width * height, offset=pos + 1)
    else:
        try:
            pixels = np.array(data[pos:].split()[: width * height], dtype=np.int64)
        except ValueError:
            raise ConfigError(f"PGM image {str(path)!r} has a pixel that is not a number") from None
    if pixels.size != width * height:
        raise ConfigError(f"PGM image {str(path)!r} is truncated")
    return pixels.reshape(height, width).astype(np.float64), maxval


def read_map_server(path: str | Path) -> tuple[np.ndarray, dict]:
    """The occupancy values (top row first, OccupancyGrid's -1/0..100) and YAML of a map_server map.

    As nav2's map_server publishes them: ``occ`` is the pixel's darkness
    (``1 - v/maxval``, or ``v/maxval`` with ``negate: 1``); ``mode: trinary``
    (the default) gives 100 above ``occupied_thresh``, 0 below ``free_thresh``,
    -1 (unknown) between; ``scale`` gives 0..100 between; ``raw`` the pixel values.
    """
    import yaml

    path = Path(path)
    try:
        meta = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"map YAML {str(path)!r} is not valid YAML: {exc}".splitlines()[0]) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read map YAML {str(path)!r}: {exc}") from None
    if not isinstance(meta, dict):
        raise ConfigError(f"map YAML {str(path)!r} is not a mapping of map_server keys")
    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise ConfigError(f"map YAML {str(path)!r} lacks the key {key!r}")
    res, origin = meta["resolution"], meta["origin"]
    if isinstance(res, bool) or not isinstance(res, (int, float)) or not (math.isfinite(res) and res > 0):
        raise ConfigError(f"map YAML {str(path)!r} has resolution {res!r}: it must be a positive number of metres")
    if not isinstance(origin, (list, tuple)) or len(origin) < 2 or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in origin):
        raise ConfigError(f"map YAML {str(path)!r} has origin {origin!r}: it must be [x, y, yaw] in metres")
    where = f"map YAML {str(path)!r}"
    for key in ("start", "goal"):                      # gridnav's keys: cells [row, col] of the image
        if meta.get(key) is not None:
            meta[key] = to_cell(meta[key], f"{where} {key}")
    thresholds = {key: check_range(f"{where} {key}", meta.get(key, default), 0.0, 1.0)
                  for key, default in (("occupied_thresh", 0.65), ("free_thresh", 0.196))}
    if meta.get("negate", 0) not in (0, 1):
        raise ConfigError(f"{where} has negate {meta['negate']!r}: it must be 0 or 1")
    image = (path.parent / str(meta["image"])).resolve()
    if not image.is_file():
        raise ConfigError(f"map image {str(image)!r} named in {str(path)!r} does not exist")
    pixels, maxval = _read_pgm(image)
    fraction = pixels / maxval
    occ = fraction if meta.get("negate", 0) else 1.0 - fraction
    occ_t, free_t = thresholds["occupied_thresh"], thresholds["free_thresh"]
    mode = meta.get("mode", "trinary")
    if mode == "trinary":
        values = np.where(occ > occ_t, 100, np.where(occ < free_t, 0, -1))
    elif mode == "scale":
        scaled = np.rint(99.0 * (occ - free_t) / max(occ_t - free_t, 1e-9))
        values = np.where(occ > occ_t, 100, np.where(occ < free_t, 0, scaled))
    elif mode == "raw":
        values = np.where(pixels > 100, -1, pixels)
    else:
        raise ConfigError(f"map YAML {str(path)!r} has mode {mode!r}: one of trinary, scale, raw")
    return values.astype(np.int8), meta


def _load_map_server(path: Path, start: Cell | None, goal: Cell | None, unknown_blocked: bool = True) -> GridMap:
    values, meta = read_map_server(path)
    start = start or meta.get("start")
    goal = goal or meta.get("goal")
    if start is None or goal is None:
        raise MissingEndpoint(f"map {str(path)!r} needs a start and a goal (YAML keys 'start', 'goal' or parameters)")
    origin = meta["origin"]
    return GridMap(cells_from_values(values, unknown_blocked), tuple(start), tuple(goal),
                   resolution=float(meta["resolution"]),
                   origin=(float(origin[0]), float(origin[1])), name=path.stem)


def save_map_server(grid: GridMap, yaml_path: str | Path) -> None:
    """Write ``grid`` as a map_server YAML + P5 PGM pair (free 254, occupied 0)."""
    yp = Path(yaml_path)
    pgm = yp.with_suffix(".pgm")
    pixels = np.where(grid.cells == WALL, 0, 254).astype(np.uint8)
    header = f"P5\n{grid.cols} {grid.rows}\n255\n".encode()
    pgm.write_bytes(header + pixels.tobytes())
    yp.write_text(
        f"image: {pgm.name}\nresolution: {grid.resolution}\n"
        f"origin: [{grid.origin[0]}, {grid.origin[1]}, 0.0]\nnegate: 0\n"
        f"occupied_thresh: 0.65\nfree_thresh: 0.196\n"
        f"start: [{grid.start[0]}, {grid.start[1]}]\ngoal: [{grid.goal[0]}, {grid.goal[1]}]\n")


#: Occupancy values at or above this are obstacles (map_server publishes 100 for occupied).
OCCUPIED_THRESHOLD = 50


def grid_values(grid: GridMap) -> np.ndarray:
    """The occupancy values of ``grid``'s cells, top row first: 100 for walls, 0 otherwise."""
    return np.where(grid.cells == WALL, 100, 0).astype(np.int8)


def cells_from_values(values: np.ndarray, unknown_blocked: bool = True) -> np.ndarray:
    """Grid cells (WALL/FREE, uint8) of occupancy ``values`` (any shape)."""
    return np.where(blocked_cells(values, unknown_blocked), WALL, FREE).astype(np.uint8)


def blocked_cells(values: np.ndarray, unknown_blocked: bool = True) -> np.ndarray:
    v = np.asarray(values, dtype=np.int16)
    blocked = v >= OCCUPIED_THRESHOLD
    if unknown_blocked:
        blocked |= v < 0
    return blocked


MOVES = {"up": (-1, 0), "down": (1, 0), "left": (0, -1), "right": (0, 1)}


def neighbours(grid: GridMap, cell: Cell, moves: Iterable[tuple[int, int]], wrap: bool) -> list[Cell]:
    r, c = cell
    out = []
    for dr, dc in moves:
        nr, nc = r + dr, c + dc
        if wrap:
            nr, nc = nr % grid.rows, nc % grid.cols
        elif not (0 <= nr < grid.rows and 0 <= nc < grid.cols):
            continue
        if grid.cells[nr, nc] in (WALL, CLIFF, HOLE):
            continue
        out.append((nr, nc))
    return out


def bfs_distances(grid: GridMap, source: Cell, wrap: bool = False,
                  moves: Iterable[tuple[int, int]] = tuple(MOVES.values())) -> np.ndarray:
    """Steps from ``source`` to every cell avoiding walls, holes and cliffs (-1: unreachable).

    Moves are reversible (the 4-connected set is symmetric), so this is also the
    distance *to* ``source`` from every cell.
    """
    moves = tuple(moves)
    dist = np.full(grid.shape, -1, dtype=np.int64)
    dist[source] = 0
    queue = deque([source])
    while queue:
        cell = queue.popleft()
        for nxt in neighbours(grid, cell, moves, wrap):
            if dist[nxt] < 0:
                dist[nxt] = dist[cell] + 1
                queue.append(nxt)
    return dist


def shortest_path_length(grid: GridMap, wrap: bool = False,
                         moves: Iterable[tuple[int, int]] = tuple(MOVES.values())) -> int | None:
    """BFS-optimal number of steps from start to goal, or None if unreachable."""
    d = int(bfs_distances(grid, grid.goal, wrap, moves)[grid.start])
    return d if d >= 0 else None


def generate_maze(size: int | tuple[int, int] = 25, density: float = 0.25, seed: int = 0,
                  min_distance: int | None = None, name: str | None = None,
                  max_tries: int = 1000) -> GridMap:
    """A seeded random obstacle maze whose goal is reachable from its start.

    Obstacles are placed i.i.d. with probability ``density``; start and goal
    are drawn among free cells at least ``min_distance`` BFS steps apart
    (default: the map's larger side).  Draws that fail are redrawn from the
    same generator, so the result is a pure function of the arguments.
    """
    rows, cols = (size, size) if isinstance(size, int) else size
    if rows < 2 or cols < 2:
        raise ConfigError(f"maze size {size!r} must be at least 2x2")
    if not 0.0 <= density < 0.9:
        raise ConfigError(f"maze density={density!r} is outside [0, 0.9)")
    need = max(rows, cols) if min_distance is None else int(min_distance)
    rng = np.random.default_rng(seed)
    for _ in range(max_tries):
        cells = (rng.random((rows, cols)) < density).astype(np.uint8) * WALL
        free = np.argwhere(cells == FREE)
        if len(free) < 2:
            continue
        start = tuple(int(v) for v in free[rng.integers(len(free))])
        probe = GridMap(cells, start, start)
        dist = bfs_distances(probe, start)
        far = np.argwhere(dist >= need)
        if len(far) == 0:
            continue
        goal = tuple(int(v) for v in far[rng.integers(len(far))])
        return GridMap(cells, start, goal, name=name or f"maze{rows}x{cols}-s{seed}")
    raise ConfigError(f"no solvable maze of size {size!r}, density {density} within {max_tries} draws")
