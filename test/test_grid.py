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

"""Maps: parsing, files, map_server maps, BFS and the seeded maze generator."""

import re
from pathlib import Path

import numpy as np
import pytest

from gridnav_ros.core.base.errors import ConfigError
from gridnav_ros.core.worlds.grid import (WALL, bfs_distances, generate_maze, load_map, parse_map, save_map_server,
                                          shortest_path_length)
from gridnav_ros.core.worlds.registry import MAZE25_DENSITY, MAZE25_SEED, world_grid

MAPS = Path(__file__).resolve().parents[1] / "maps"


def test_parse_roundtrip():
    rows = ["S.#", ".H.", "C.G"]
    g = parse_map(rows)
    assert g.start == (0, 0) and g.goal == (2, 2)
    assert g.cells[0, 2] == WALL
    assert g.to_strings() == rows


@pytest.mark.parametrize("rows, message", [
    (["S.x", "..G"], "unknown character 'x' at row 0, col 2"),
    (["S..", ".G"], "ragged rows: row 1 has 2 cells"),
    (["...", "..G"], "no start"),
    (["S..", "..."], "no goal"),
    (["S.S", "..G"], "two starts"),
    ([], "empty"),
])
def test_parse_errors_name_the_bad_value(rows, message):
    with pytest.raises(ConfigError, match=message):
        parse_map(rows)


def test_bfs_and_unreachable():
    g = parse_map(["S#G", ".#.", "..."])
    assert shortest_path_length(g) == 6
    blocked = parse_map(["S#G", "##.", "..."])
    assert shortest_path_length(blocked) is None
    wrapped = parse_map(["S.#G"])
    assert shortest_path_length(wrapped, wrap=True) == 1     # left off the edge enters G
    d = bfs_distances(g, g.goal)
    assert d[g.start] == 6 and d[0, 1] == -1


def test_generator_is_seeded_and_solvable():
    a = generate_maze(15, 0.3, seed=3)
    b = generate_maze(15, 0.3, seed=3)
    c = generate_maze(15, 0.3, seed=4)
    assert np.array_equal(a.cells, b.cells) and a.start == b.start and a.goal == b.goal
    assert not np.array_equal(a.cells, c.cells)
    for seed in range(20):
        g = generate_maze(12, 0.35, seed=seed)
        assert shortest_path_length(g) is not None and shortest_path_length(g) >= 12


def test_maze25_is_the_checked_in_map():
    g = world_grid("maze25")
    assert g.shape == (25, 25)
    assert g.to_strings() == (MAPS / "maze25.txt").read_text().split()
    assert g.to_strings() == generate_maze(25, MAZE25_DENSITY, MAZE25_SEED).to_strings()


def test_map_server_yaml_roundtrip(tmp_path):
    g = world_grid("maze25")
    save_map_server(g, tmp_path / "m.yaml")
    back = load_map(tmp_path / "m.yaml")
    assert np.array_equal(back.cells, g.cells)
    assert (back.start, back.goal, back.resolution) == (g.start, g.goal, g.resolution)
    shipped = load_map(MAPS / "maze25.yaml")
    assert np.array_equal(shipped.cells, g.cells)


def test_map_server_without_endpoints_needs_them(tmp_path):
    g = world_grid("grid3")
    save_map_server(g, tmp_path / "m.yaml")
    text = (tmp_path / "m.yaml").read_text().split("start:")[0]
    (tmp_path / "m.yaml").write_text(text)
    with pytest.raises(ConfigError, match="needs a start and a goal"):
        load_map(tmp_path / "m.yaml")
    assert load_map(tmp_path / "m.yaml", start=(0, 0), goal=(2, 2)).goal == (2, 2)


def bad_map_server(tmp_path, line: str) -> Path:
    """maze25's map_server YAML with ``line`` (``key: value``) in place of its own ``key``."""
    key = line.split(":")[0]
    keep = [k for k in (MAPS / "maze25.yaml").read_text().splitlines() if not k.startswith(f"{key}:")]
    path = tmp_path / "bad.yaml"
    path.write_text("\n".join(keep).replace("maze25.pgm", str(MAPS / "maze25.pgm")) + f"\n{line}\n")
    return path


@pytest.mark.parametrize("line, message", [
    ("start: [0, 0, 0]", "start=[0, 0, 0] must be a cell [row, col]"),
    ("start: [a, b]", "start=['a', 'b'] must be a cell"),
    ("start: 5", "start=5 must be a cell"),
    ("goal: [1.5, 2]", "goal=[1.5, 2] must be a cell"),
    ("goal: [10, true]", "goal=[10, True] must be a cell"),
    ("start: '10,20'", "start='10,20' must be a cell"),
    ("occupied_thresh: x", "occupied_thresh must be a number, got 'x'"),
    ("occupied_thresh: 1e400", "occupied_thresh='1e400' is outside [0.0, 1.0]"),
    ("free_thresh: .nan", "free_thresh=nan is outside"),
    ("free_thresh: -0.1", "free_thresh=-0.1 is outside"),
    ("negate: x", "negate 'x': it must be 0 or 1"),
])
def test_bad_map_server_values_are_one_line_errors_naming_the_file(tmp_path, line, message):
    path = bad_map_server(tmp_path, line)
    for build in (lambda: load_map(path), lambda: world_grid(str(path), cell_size=0.32)):
        with pytest.raises(ConfigError, match=re.escape(message)) as err:
            build()
        assert str(path) in str(err.value)


def test_ascii_map_file(tmp_path):
    (tmp_path / "m.txt").write_text("S..\n.#.\n..G\n")
    g = load_map(tmp_path / "m.txt")
    assert shortest_path_length(g) == 4
    with pytest.raises(ConfigError, match="does not exist"):
        load_map(tmp_path / "missing.txt")
    (tmp_path / "folder.yaml").mkdir()
    with pytest.raises(ConfigError, match="folder.yaml' is a folder"):
        load_map(tmp_path / "folder.yaml")
