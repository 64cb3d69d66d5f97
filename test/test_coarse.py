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

"""Coarse agent cells over fine maps (core.coarse), map_server trinary maps, and the route planner."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gridnav_ros.core.worlds.coarse import coarse_factor, coarsen
from gridnav_ros.core.base.errors import ConfigError
from gridnav_ros.core.worlds.grid import FREE, WALL, read_map_server
from gridnav_ros.core.worlds.registry import world_grid

RES = 0.05


def fine(rows: int, cols: int, occupied=(), unknown=()) -> np.ndarray:
    v = np.zeros((rows, cols), dtype=np.int8)
    for cell in occupied:
        v[cell] = 100
    for cell in unknown:
        v[cell] = -1
    return v


def as_text(cells: np.ndarray) -> list[str]:
    return ["".join("#" if c == WALL else "." for c in row) for row in cells]


def test_one_obstacle_at_0_05_m_downsampled_to_0_25_m_matches_the_hand_computed_grids():
    # 10 x 10 cells of 0.05 m -> 2 x 2 cells of 0.25 m (5 x 5 map cells each).  One obstacle
    # at map cell (2, 6): row 2 from the top lies in the top agent row, column 6 in the right one.
    values = fine(10, 10, occupied=[(2, 6)])
    assert as_text(coarsen(values, RES, 0.25)) == [".#", ".."]
    # radius 0.1 m = 2 map cells: cells up to 2 away (centre to centre) of (2, 6) are blocked,
    # e.g. (2, 4), in the left agent column; the nearest in the bottom agent row, (5, 6), is 3 away
    assert as_text(coarsen(values, RES, 0.25, robot_radius=0.1)) == ["##", ".."]
    # radius 0.15 m = 3 cells: (5, 6) is blocked (bottom right); the bottom left's nearest, (5, 4),
    # is sqrt(13) > 3 away
    assert as_text(coarsen(values, RES, 0.25, robot_radius=0.15)) == ["##", ".#"]


def test_unknown_cells_are_blocked_unless_told_otherwise():
    values = fine(10, 10, unknown=[(9, 0)])          # bottom-left map cell
    assert as_text(coarsen(values, RES, 0.25)) == ["..", "#."]
    assert as_text(coarsen(values, RES, 0.25, unknown_blocked=False)) == ["..", ".."]


def test_a_map_that_is_not_a_whole_number_of_agent_cells_is_padded_with_blocked_cells():
    # 11 rows: the agent grid keeps the map's origin (lower left), so its top row reaches past
    # the map's top edge (it holds one map row) and is blocked; 10 columns divide evenly
    assert as_text(coarsen(fine(11, 10), RES, 0.25)) == ["##", "..", ".."]


def test_cell_size_must_be_a_whole_multiple_of_the_resolution():
    assert coarse_factor(0.05, 0.25) == 5
    assert coarse_factor(np.float32(0.05), 0.25) == 5      # /map carries float32
    with pytest.raises(ConfigError, match=r"cell_size=0.23 m is not a whole multiple .*try 0.2 or 0.25"):
        coarse_factor(0.05, 0.23)
    with pytest.raises(ConfigError, match="cell_size"):
        coarse_factor(0.05, float("nan"))


def write_pgm(path: Path, rows: list[str]) -> None:
    """A P5 PGM as map_saver writes it: '#' occupied (0), '.' free (254), '?' unknown (205)."""
    shade = {"#": 0, ".": 254, "?": 205}
    pixels = bytes(shade[ch] for row in rows for ch in row)
    path.write_bytes(f"P5\n{len(rows[0])} {len(rows)}\n255\n".encode() + pixels)


def slam_map(tmp_path: Path) -> Path:
    rows = ["." * 20 for _ in range(10)]
    grid = [list(r) for r in rows]
    for r in range(10):
        grid[r][9] = "#"                  # a wall down column 9, with a gap in rows 5..9 ...
    for r in range(5, 10):
        grid[r][9] = "."
    grid[0][19] = "?"                     # ... and one unknown cell in the top-right corner
    write_pgm(tmp_path / "slam.pgm", ["".join(r) for r in grid])
    (tmp_path / "slam.yaml").write_text("image: slam.pgm\nresolution: 0.05\norigin: [-1.0, 2.0, 0.0]\n"
                                        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
                                        "start: [7, 1]\ngoal: [7, 18]\n")
    return tmp_path / "slam.yaml"


def test_map_server_maps_load_trinary_like_map_server(tmp_path):
    values, meta = read_map_server(slam_map(tmp_path))
    assert values[0, 9] == 100 and values[0, 0] == 0 and values[0, 19] == -1
    assert meta["resolution"] == 0.05


def test_a_slam_map_at_0_25_m_cells_with_a_robot_radius(tmp_path):
    grid = world_grid(str(slam_map(tmp_path)), cell_size=0.25, robot_radius=0.1)
    # 10 x 20 map cells -> 2 x 4 agent cells of 5 x 5.  The wall (map rows 0..4, column 9) grown
    # by 2 cells covers columns 7..11 of rows 0..4 (agent columns 1 and 2, top row), columns
    # 8..10 of row 5 and column 9 of row 6 (agent columns 1 and 2, bottom row: the gap closes);
    # the unknown corner (0, 19) grown by 2 blocks the top-right agent cell only
    assert as_text(grid.cells) == [".###", ".##."]
    assert grid.resolution == pytest.approx(0.25) and grid.origin == (-1.0, 2.0)
    assert grid.start == (1, 0) and grid.goal == (1, 3)     # map cells (7, 1), (7, 18)
    # without inflation the gap in the wall is open
    assert as_text(world_grid(str(slam_map(tmp_path)), cell_size=0.25).cells) == [".#.#", "...."]


def test_an_endpoint_in_a_blocked_agent_cell_is_an_error_naming_it(tmp_path):
    with pytest.raises(ConfigError, match=r"the goal \(1, 1\) is blocked"):
        world_grid(str(slam_map(tmp_path)), cell_size=0.25, robot_radius=0.1, goal=(1, 1))


def test_gridnav_train_learns_on_the_coarse_grid(tmp_path):
    yaml = slam_map(tmp_path)
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "gridnav_ros", "train", "--world", str(yaml),
                           "--cell-size", "0.25", "--episodes", "20", "--out", str(out), "--json",
                           "--no-progress"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    assert summary["optimal_steps"] == 3           # (1, 0) -> (1, 3) along the open bottom row
    q = np.load(out / "q_table.npz", allow_pickle=False)
    assert q["Q"].shape[0] == 8                     # 2 x 4 agent cells
    bad = subprocess.run([sys.executable, "-m", "gridnav_ros", "train", "--world", str(yaml),
                          "--cell-size", "0.27", "--episodes", "2", "--out", str(tmp_path / "bad")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "cell_size=0.27" in bad.stderr


def test_a_route_to_a_cell_avoids_walls_and_the_goal():
    from gridnav_ros.core.worlds.gridworld import GridWorld
    from gridnav_ros.core.worlds.grid import parse_map
    from gridnav_ros.core.worlds.mdp import shortest_route

    w = GridWorld(parse_map(["S.#", ".G.", "..."]), "thesis")
    moves = [(-1, 0), (1, 0), (0, -1), (0, 1)]

    def successor(s, a):
        r, c = w.cell_of(s)
        r, c = r + moves[a][0], c + moves[a][1]
        if not (0 <= r < 3 and 0 <= c < 3) or w.grid.cells[r, c] == WALL or (r, c) == w.grid.goal:
            return None
        return w.state_of((r, c))

    route = shortest_route(w.state_of((2, 2)), [w.state_of((0, 0))], 4, successor)
    cells, s = [], w.state_of((2, 2))
    for a in route:
        s = successor(s, a)
        cells.append(w.cell_of(s))
    assert cells == [(2, 1), (2, 0), (1, 0), (0, 0)]     # around the goal, not through it
    assert shortest_route(w.state_of((0, 0)), [w.state_of((0, 0))], 4, successor) == []
    assert shortest_route(w.state_of((0, 0)), [w.state_of((0, 2))], 4, successor) is None   # a wall
    assert FREE == 0


def test_the_packages_maps_are_found_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    grid = world_grid("maps/maze25.yaml")             # config/robot.yaml's world, from elsewhere
    assert grid.shape == (25, 25) and grid.start == (10, 20) and grid.goal == (1, 5)
    with pytest.raises(ConfigError, match="does not exist"):
        world_grid("maps/no_such_map.yaml")


def test_a_huge_map_is_refused_with_a_hint_and_coarse_cells_make_it_usable():
    from gridnav_ros.core.worlds.coarse import coarse_grid
    from gridnav_ros.core.worlds.grid import GridMap

    values = np.zeros((2000, 2000), dtype=np.int8)          # a 100 m x 100 m SLAM map at 0.05 m
    with pytest.raises(ConfigError, match=r"4,000,000 cells, more than 1,000,000 .* cell_size"):
        GridMap(np.zeros((2000, 2000), dtype=np.uint8), (0, 0), (1, 1))
    grid = coarse_grid(values, RES, (0.0, 0.0), 0.25, 0.1, fine_start=(1999, 0), fine_goal=(0, 1999))
    assert grid.shape == (400, 400) and grid.start == (399, 0) and grid.goal == (0, 399)


def test_unknown_cells_of_a_map_yaml_without_coarse_cells(tmp_path):
    path = str(slam_map(tmp_path))
    assert world_grid(path).cells[0, 19] == WALL                       # unknown: an obstacle
    assert world_grid(path, unknown_blocked=False).cells[0, 19] == FREE
