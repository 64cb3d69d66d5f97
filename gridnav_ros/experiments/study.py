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

"""The study protocol: a study is *compute* (its figures, as a dataclass) plus *render* (its report).

``compute(ctx)`` trains what it needs and returns a dataclass whose
``headline`` field is another dataclass: one typed field per headline
figure (what ``results.json`` and the index of ``run all`` hold).  Its other
fields are what the report needs besides (curves, table rows of per-seed
values, path maps).  ``render(result, report)`` writes tables, plots and
text from that result alone: it trains nothing and recomputes nothing, so a
study's figures can be tested without reading a report.

``compute`` reads its sizes through :meth:`StudyContext.pick`, so the same
code runs at full size and in the tiny ``smoke`` size the tests use.

A study whose training runs are independent of each other (each seeded by its
own arguments) may name them as *parts*: ``Study.parts(ctx)`` lists them, each
a top-level function and its keyword arguments (:func:`part`), and ``compute``
gets what each returns from :meth:`StudyContext.run`.  Run alone, they run one
after another in this process; ``gridnav experiment run NAME --workers N`` and
``run all`` spread them over the pool's processes.  Either way every part gets
the same arguments, so the study's figures are the same.
"""

from __future__ import annotations

import importlib.util
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Iterable, Sequence

from ..core.records.report import Report
from ..runmany.task import Task, resolve

#: the run-many task that runs one part in a worker (:func:`part_task`)
PART_TASK = "gridnav_ros.experiments.study:part_task"


def available(module: str) -> bool:
    """Whether ``module`` can be imported (without importing it)."""
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):        # a parent missing, or a module blocked in sys.modules
        return False


@dataclass(frozen=True)
class StudyContext:
    """How big a study runs and with which seeds (all that ``compute`` is given)."""

    smoke: bool
    seeds: tuple[int, ...]
    #: runs a list of parts and returns their values in order (None: one after another, here)
    runner: Callable[[list[Task]], list[Any]] | None = field(default=None, compare=False, repr=False)

    def pick(self, full, smoke):
        """``smoke`` in the smoke size, else ``full``."""
        return smoke if self.smoke else full

    def run(self, parts: Sequence[Task]) -> list[Any]:
        """What each of ``parts`` returns, in their order (here, one after another, or by the runner)."""
        parts = list(parts)
        if self.runner is not None:
            return self.runner(parts)
        return [resolve(p.fn)(**p.kwargs) for p in parts]


def part(key: str, fn: Callable[..., Any], **kwargs: Any) -> Task:
    """One part of a study: ``fn(**kwargs)``, where ``fn`` is a module's top-level function and ``kwargs``
    are plain, picklable values holding every seed it uses.
    """
    return Task(key, f"{fn.__module__}:{fn.__qualname__}", kwargs)


def part_task(fn: str, kwargs: dict[str, Any], report=None) -> dict[str, Any]:
    """Run one part (in a pool worker): its value, the lines of the training runs it reported and its time."""
    import time

    from .common import runs_reported_to

    lines: list[str] = []
    t0 = time.perf_counter()
    with runs_reported_to(lines.append):
        value = resolve(fn)(**kwargs)
    return {"value": value, "lines": lines, "elapsed_s": time.perf_counter() - t0}


def as_part_task(key: str, p: Task) -> Task:
    """The run-many task (key ``key``) that runs part ``p`` through :func:`part_task`."""
    return Task(key, PART_TASK, {"fn": p.fn, "kwargs": p.kwargs})


@dataclass(frozen=True)
class Study:
    """One named, seeded study of a seed document: its compute and its render step."""

    name: str
    seed_doc: str                 # "000", "001", ... or "S&B"
    title: str
    compute: Callable[[StudyContext], Any]     # -> a dataclass with a ``headline`` dataclass field
    render: Callable[[Any, Report], None]      # (that result, the report) -> None
    seeds: tuple[int, ...] = (1, 2, 3, 4, 5)
    smoke_seeds: tuple[int, ...] = (1, 2)
    needs: tuple[str, ...] = ()   # optional modules it cannot run without ("torch", "gymnasium")
    #: its independent training runs (``compute`` runs them through ``ctx.run(parts(ctx))``), or None
    parts: Callable[[StudyContext], list[Task]] | None = None


def find(items: Iterable[Any], **fields: Any) -> Any:
    """The one of ``items`` (figures of one setting each) whose ``fields`` have these values."""
    for item in items:
        if all(getattr(item, k) == v for k, v in fields.items()):
            return item
    raise KeyError(f"no figures with {fields}")


def headline_of(result: Any) -> dict[str, Any]:
    """The headline figures of a computed study, as plain data (``results.json``)."""
    return asdict(result.headline)
