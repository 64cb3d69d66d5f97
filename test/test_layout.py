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

"""The package's layout is its architecture: layers that import only downwards, and no import circle.

Every import in ``gridnav_ros`` counts, the ones inside functions included (a lazy import is still a
dependency).  The layers, lowest first; a module may import its own layer and the ones below it:

* the core's subpackages, in this order: base, robots, worlds, arena, nav, records, agents, training;
* then the adapters over the core (gym, compare, bag), the ROS nodes, the run-many layer, the studies,
  the command line and the launcher.
"""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "gridnav_ros"

#: The layers, lowest first: each a tuple of module-name prefixes (below ``gridnav_ros.``).
LAYERS = (
    ("core.base",),
    ("core.robots",),
    ("core.worlds",),
    ("core.arena",),
    ("core.nav",),
    ("core.records",),
    ("core.agents",),
    ("core.training",),
    ("core",),
    ("gym", "compare", "bag"),
    ("nodes",),
    ("runmany",),
    ("experiments",),
    ("cli",),
    ("launcher", "__main__", ""),
)


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _imports(modules: dict[str, Path]) -> dict[str, set[str]]:
    """Each module's imports of other package modules (``from pkg import submodule`` names the submodule)."""
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        found: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                    module = ".".join(base + ([node.module] if node.module else []))
                else:
                    module = node.module or ""
                targets = [f"{module}.{a.name}" if f"{module}.{a.name}" in modules else module for a in node.names]
            else:
                continue
            found.update(t for t in targets if t in modules and t != name)
        graph[name] = found
    return graph


def _layer(module: str) -> int:
    rest = module.removeprefix("gridnav_ros").removeprefix(".")
    best, index = -1, None
    for i, prefixes in enumerate(LAYERS):
        for p in prefixes:
            if (rest == p or rest.startswith(p + ".") or p == "") and len(p) > best:
                best, index = len(p), i
    return index


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_module_imports_a_layer_above_its_own():
    graph = _imports(_modules())
    upward = sorted(f"{m} (layer {_layer(m)}) imports {t} (layer {_layer(t)})"
                    for m, targets in graph.items() for t in targets if _layer(t) > _layer(m))
    assert not upward, "imports that run upwards:\n" + "\n".join(upward)


def test_there_is_no_import_circle():
    cycles = _cycles(_imports(_modules()))
    assert not cycles, "import circles:\n" + "\n".join(" -> ".join(c) for c in cycles)


def test_the_walker_finds_a_circle_and_an_upward_import_when_there_is_one():
    graph = {"gridnav_ros.core.base.a": {"gridnav_ros.core.training.b"}, "gridnav_ros.core.training.b":
             {"gridnav_ros.core.base.a"}, "gridnav_ros.cli": set()}
    assert _cycles(graph) == [["gridnav_ros.core.base.a", "gridnav_ros.core.training.b"]]
    assert _layer("gridnav_ros.core.base.a") < _layer("gridnav_ros.core.training.b") < _layer("gridnav_ros.cli")
    modules = _modules()
    assert "gridnav_ros.core.training.loop" in modules and "gridnav_ros.core.agents.dqn" in modules
    # a lazy import inside a function counts: factory builds the observation DQN on demand
    assert "gridnav_ros.core.agents.dqn.observations" in _imports(modules)["gridnav_ros.core.training.factory"]
