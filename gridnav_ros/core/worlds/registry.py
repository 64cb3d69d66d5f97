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

"""The built-in worlds and :func:`make_world`, which builds any world by name or file.

``gridnav worlds`` lists them.  A world name can also be a path to an ASCII
map or a ROS map_server YAML; such a file gets the default dynamics
(bounded edges, no noise, the thesis's reward) unless overridden.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from .gridworld import GridWorld
from ..base.errors import ConfigError
from .grid import GridMap, generate_maze, load_map, parse_map, read_map_server

#: Seed and density of the default 25x25 maze (checked into maps/maze25.txt too).
MAZE25_SEED = 7
MAZE25_DENSITY = 0.25


def _open(rows: int, cols: int) -> list[str]:
    lines = [["."] * cols for _ in range(rows)]
    lines[0][0] = "S"
    lines[-1][-1] = "G"
    return ["".join(line) for line in lines]


@dataclass(frozen=True)
class WorldSpec:
    """How to build one named world."""

    name: str
    description: str
    source: str
    grid: Callable[[], GridMap]
    options: dict[str, Any] = field(default_factory=dict)
    kinematic: bool = False


def _rows(rows: list[str], name: str) -> Callable[[], GridMap]:
    return lambda: parse_map(rows, name=name)


BUILTIN_WORLDS: dict[str, WorldSpec] = {}


def _register(spec: WorldSpec) -> None:
    BUILTIN_WORLDS[spec.name] = spec


_register(WorldSpec(
    "linear4", "4-state linear track, actions left/right, -1 per move, +2 at the end",
    "seed 000", _rows(["S..G"], "linear4"),
    dict(actions=("left", "right"), reward="step", reward_params={"goal": 2.0}, max_steps=100)))
_register(WorldSpec(
    "grid3", "3x3 open grid, -1 per move, +100 at the goal", "seed 000",
    _rows(_open(3, 3), "grid3"), dict(reward="step", max_steps=1000)))
_register(WorldSpec(
    "grid20", "20x20 open grid, -1 per move, +100 at the goal", "seed 000",
    _rows(_open(20, 20), "grid20"), dict(reward="step", max_steps=1000)))
_register(WorldSpec(
    "wrap5", "5x5 grid with wrapping edges ('pacman'), -1 per move, +100 at the goal",
    "seed 000", _rows(_open(5, 5), "wrap5"), dict(edges="wrap", reward="step", max_steps=1000)))
_register(WorldSpec(
    "windy5", "5x5 grid, wind pushes one cell right with p=0.5 in the middle columns",
    "seed 000", _rows(_open(5, 5), "windy5"),
    dict(reward="step", wind=[[0.0, 0.5, 0.5, 0.5, 0.0]] * 5, max_steps=1000)))
_register(WorldSpec(
    "cliff", "4x12 cliff walk: -1 per move, -100 and back to start on the cliff",
    "seed 000 (Sutton & Barto ex. 6.6)",
    _rows(["............", "............", "............", "SCCCCCCCCCCG"], "cliff"),
    dict(reward="step", reward_params={"goal": 0.0}, max_steps=500)))
_register(WorldSpec(
    "grid4", "4x4 grid, +1 for a move closer to the goal, -1 otherwise", "seed 001",
    _rows(_open(4, 4), "grid4"), dict(reward="closer", max_steps=100)))
_register(WorldSpec(
    "frozenlake4", "4x4 FrozenLake, slippery (1/3 intended, 1/3 each side), +1 at the goal",
    "seed 002", _rows(["S...", ".H.H", "...H", "H..G"], "frozenlake4"),
    dict(reward="sparse", slip=2.0 / 3.0, max_steps=100)))
_register(WorldSpec(
    "dyna_maze", "Sutton & Barto's 6x9 Dyna maze (example 8.1), +1 at the goal",
    "Sutton & Barto fig. 8.2",
    _rows([".......#G", "..#....#.", "S.#....#.", "..#......", ".....#...", "........."],
          "dyna_maze"), dict(reward="sparse", max_steps=2000)))
_register(WorldSpec(
    "maze25", f"25x25 obstacle maze (seed {MAZE25_SEED}, density {MAZE25_DENSITY}), thesis shaping",
    "seed 003", lambda: generate_maze(25, MAZE25_DENSITY, MAZE25_SEED, name="maze25"),
    dict(reward="thesis", max_steps=500)))
_register(WorldSpec(
    "ssmr_maze25", "maze25 driven by the skid-steer robot: state = (cell, heading bin)",
    "seed 003 (section 3.1.3, table 4.8)",
    lambda: generate_maze(25, MAZE25_DENSITY, MAZE25_SEED, name="maze25"),
    dict(reward="thesis", max_steps=800), kinematic=True))

WORLD_NAMES = tuple(BUILTIN_WORLDS)


def map_path(name: str) -> str:
    """A map file's path: as given when it exists, else the package's own copy of a relative
    ``maps/...`` path (the source tree's, or the installed ``share/gridnav_ros``), so
    config/robot.yaml's ``world: maps/maze25.yaml`` works from any folder.
    """
    p = Path(name)
    if p.exists() or p.is_absolute() or not p.parts or p.parts[0] != "maps":
        return name
    candidates = [Path(__file__).resolve().parents[3] / p]
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory("gridnav_ros")) / p)
    except Exception:  # noqa: BLE001 - no ament index, or the package is not installed in it
        pass
    return next((str(c) for c in candidates if c.is_file()), name)


def world_grid(name: str, start=None, goal=None, cell_size: float | None = None,
               robot_radius: float = 0.0, unknown_blocked: bool = True) -> GridMap:
    """The map of a built-in world or a map file, with optional new endpoints.

    With ``cell_size`` (metres, other than the map's resolution) the grid is
    the map's coarse agent cells (:func:`gridnav_ros.core.worlds.coarse.coarse_grid`,
    inflated by ``robot_radius``); ``start`` and ``goal`` are then cells of
    that coarse grid, a map YAML's own ``start``/``goal`` cells of its image.
    """
    if not name:
        raise ConfigError("no world given (world is ''): name a built-in world "
                          f"({', '.join(WORLD_NAMES)}) or a map file")
    if name not in BUILTIN_WORLDS:
        name = map_path(name)
    is_yaml = name not in BUILTIN_WORLDS and Path(name).suffix in (".yaml", ".yml")
    if (cell_size or robot_radius) and is_yaml:
        from .coarse import coarse_grid

        values, meta = read_map_server(name)
        resolution = float(meta["resolution"])
        return coarse_grid(values, resolution, meta["origin"][:2], cell_size or resolution, robot_radius,
                           unknown_blocked, fine_start=meta.get("start"), fine_goal=meta.get("goal"),
                           start=start, goal=goal, name=Path(name).stem)
    if name in BUILTIN_WORLDS:
        grid = BUILTIN_WORLDS[name].grid()
    elif Path(name).suffix or Path(name).exists():
        grid = load_map(name, start=start, goal=goal, unknown_blocked=unknown_blocked)
    else:
        raise ConfigError(f"unknown world {name!r} (choose from {', '.join(WORLD_NAMES)} or give a map file)")
    if cell_size or robot_radius:
        from .coarse import coarse_world_grid

        return coarse_world_grid(grid, cell_size or grid.resolution, robot_radius, unknown_blocked, start, goal)
    if start is not None or goal is not None:
        grid = grid.with_endpoints(start, goal)
    return grid


def make_world(name: str, *, reward: str | None = None, reward_params: dict | None = None,
               max_steps: int | None = None, seed: int | None = None, start=None, goal=None,
               cell_size: float | None = None, robot_radius: float = 0.0, unknown_blocked: bool = True,
               **overrides: Any) -> GridWorld:
    """Build a world by built-in name or map path.

    Keyword arguments override the world's own options (``edges``, ``slip``,
    ``wind``, ``random_start``, ``cliff_penalty``, ...).
    """
    from .rewards import make_reward

    spec = BUILTIN_WORLDS.get(name)
    grid = world_grid(name, start, goal, cell_size, robot_radius, unknown_blocked)
    options = dict(spec.options) if spec else {}
    params = dict(options.pop("reward_params", {}))
    if reward is not None and reward != options.get("reward"):
        params = {}
    params.update(reward_params or {})
    options["reward"] = make_reward(reward or options.get("reward", "thesis"), **params)
    if max_steps is not None:
        options["max_steps"] = max_steps
    options.update(overrides)
    if spec is not None and spec.kinematic:
        from .kinematic import KinematicGridWorld

        return KinematicGridWorld(grid, seed=seed, name=name, **options)
    return GridWorld(grid, seed=seed, name=name if spec else grid.name, **options)
