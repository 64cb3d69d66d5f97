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


"""A task of the run-many layer and what became of it: what every engine (local, ray) shares."""

from __future__ import annotations

import importlib
import os
from dataclasses import dataclass, field
from typing import Any, Callable

from ..core.base.errors import ConfigError


@dataclass(frozen=True)
class Task:
    """One run: ``fn(**kwargs)`` where ``fn`` is ``"module:function"`` (importable on any worker)."""

    key: str                    # unique in a run of tasks: the name of its folder, its Tune trial
    fn: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    #: what sets it apart from the others (a sweep trial's swept values): a Ray Tune trial's config
    params: dict[str, Any] = field(default_factory=dict)


@dataclass
class Outcome:
    """What became of one task: its result, or the error it raised, or where a scheduler stopped it."""

    index: int                  # its place in the list given to run_tasks
    key: str
    status: str                 # "done" | "stopped" (a Tune scheduler stopped it early) | "error"
    result: dict[str, Any] | None = None
    error: str | None = None
    elapsed_s: float = 0.0
    last: dict[str, Any] | None = None     # the last intermediate metrics it reported (Ray)


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`run_tasks`: ``outcomes`` holds the tasks that had finished."""

    def __init__(self, outcomes: list[Outcome]) -> None:
        super().__init__(f"interrupted after {len(outcomes)} finished task(s)")
        self.outcomes = outcomes


def resolve(name: str) -> Callable[..., dict[str, Any]]:
    """The function ``"module:function"`` names."""
    module, sep, attr = name.partition(":")
    if not sep:
        raise ConfigError(f"task function {name!r} is not 'module:function'")
    return getattr(importlib.import_module(module), attr)


def call(task: Task, report: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """Run ``task`` here (what every engine does with it in the end)."""
    return resolve(task.fn)(**task.kwargs, report=report)


def default_workers() -> int:
    """This machine's core count (the CPUs this process may use)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:          # not Linux
        return max(1, os.cpu_count() or 1)
