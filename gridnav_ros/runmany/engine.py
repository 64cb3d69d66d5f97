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


"""The run-many layer: a list of seeded tasks in, their results out, on one of two engines.

A :class:`Task` names a top-level function (``"package.module:function"``) and its
keyword arguments; every seed a run uses is in those arguments, so a task gives
the same result wherever it runs.  :func:`run_tasks` runs a list of them:

* ``engine="local"`` (the default): a pool of ``workers`` fresh processes on this
  machine (``spawn``; default: the core count).  ``workers=1`` runs them one
  after another in this process, as a plain loop would.
* ``engine="ray"``: Ray Tune trials (:mod:`.ray_engine`; Ray is imported only then),
  on the cluster at ``address`` (``auto``, ``ray://host:port``) or on a local Ray
  started for the run.

The task's function is called as ``fn(**kwargs, report=report)``; ``report``
is None on the local engine and, on Ray, hands intermediate metrics to Tune (its
schedulers, ASHA, may stop the trial there).  It returns a JSON-able dict.

Ctrl-C stops the workers and raises :class:`Interrupted`, which carries the
outcomes of the tasks that had finished.
"""

from __future__ import annotations

import signal
import time
import traceback
from typing import Any, Callable, Sequence

from ..core.base.errors import ConfigError
from .task import Interrupted, Outcome, Task, call, default_workers

ENGINES = ("local", "ray")


def check_engine(engine: str, workers: int | None, address: str | None) -> int:
    """Validate the engine options (ConfigError naming a bad one); returns the worker count."""
    if engine not in ENGINES:
        raise ConfigError(f"--engine {engine!r}: choose local or ray")
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers {workers} must be at least 1")
    if address and engine != "ray":
        raise ConfigError(f"--address {address!r} needs --engine ray")
    if address and not (address == "auto" or address.startswith("ray://") or ":" in address):
        raise ConfigError(f"--address {address!r}: give auto, ray://HOST:PORT or HOST:PORT")
    return workers or default_workers()


def run_tasks(tasks: Sequence[Task], engine: str = "local", workers: int | None = None,
              address: str | None = None, on_outcome: Callable[[Outcome], None] | None = None,
              tune: dict[str, Any] | None = None,
              then: Callable[[Outcome], Sequence[Task]] | None = None) -> list[Outcome]:
    """Run every task on ``engine``; returns their outcomes in the order of ``tasks``.

    ``on_outcome`` is called as each task finishes (in the order they finish).
    ``then(outcome)`` (local engine) returns the tasks that outcome makes ready: they
    run next, before the tasks still waiting, and their outcomes follow the others'.
    ``workers`` defaults to the core count here (on Ray with an ``address``: as many
    as the cluster's CPUs).  ``tune`` (Ray only) holds Tune settings: ``metric``, ``mode``, ``scheduler``
    (``"asha"``), ``grace_period``, ``reduction_factor``, ``max_t``, ``time_attr``,
    ``storage`` (a folder for Tune's own files) and ``name``.
    """
    given = workers
    workers = check_engine(engine, workers, address)
    keys = [t.key for t in tasks]
    if len(set(keys)) != len(keys):
        raise ConfigError("task keys must be unique")
    if tune and engine != "ray":
        raise ConfigError("Tune settings (a scheduler such as ASHA) need --engine ray")
    if then and engine == "ray":
        raise ValueError("then= (tasks made ready by others) runs on the local engine only")
    if engine == "ray":
        from .ray_engine import run_ray

        # on a cluster (--address) without --workers, Tune runs as many trials as the cluster has CPUs
        done = run_ray(tasks, given if address else workers, address, on_outcome, dict(tune or {}))
    elif workers == 1 or len(tasks) <= 1:
        done = _run_here(tasks, on_outcome, then)
    else:
        done = _run_pool(tasks, workers, on_outcome, then)
    return sorted(done, key=lambda o: o.index)


def run_one(index: int, task: Task) -> Outcome:
    """Run ``task`` and wrap what it returns or raises (a ConfigError's message, else the traceback)."""
    t0 = time.perf_counter()
    try:
        result = call(task)
    except ConfigError as exc:
        return Outcome(index, task.key, "error", error=str(exc), elapsed_s=time.perf_counter() - t0)
    except Exception as exc:      # noqa: BLE001 - reported as the task's outcome
        detail = "".join(traceback.format_exception(exc)).strip()
        return Outcome(index, task.key, "error", error=f"{type(exc).__name__}: {exc}\n{detail}",
                       elapsed_s=time.perf_counter() - t0)
    return Outcome(index, task.key, "done", result=result, elapsed_s=time.perf_counter() - t0)


def _release(waiting: list, then, out: Outcome, count: int) -> int:
    """Put the tasks ``then(out)`` makes ready at the front of ``waiting`` (popped from its end), numbered from
    ``count``; returns the next number.
    """
    ready = list(then(out) if then else ())
    waiting.extend(reversed(list(enumerate(ready, count))))
    return count + len(ready)


def _run_here(tasks: Sequence[Task], on_outcome, then=None) -> list[Outcome]:
    done: list[Outcome] = []
    waiting = list(reversed(list(enumerate(tasks))))
    count = len(tasks)
    try:
        while waiting:
            out = run_one(*waiting.pop())
            done.append(out)
            if on_outcome:
                on_outcome(out)
            count = _release(waiting, then, out, count)
    except KeyboardInterrupt:
        raise Interrupted(done) from None
    return done


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)      # the parent stops the pool on Ctrl-C


def _run_indexed(item: tuple[int, Task]) -> Outcome:
    return run_one(*item)


def _run_pool(tasks: Sequence[Task], workers: int, on_outcome,
              then: Callable[[Outcome], Sequence[Task]] | None = None) -> list[Outcome]:
    """Run ``tasks`` on ``workers`` spawned processes, at most ``workers`` at a time, in the order given.

    ``then(outcome)``, called as each task finishes, returns the tasks it makes ready
    (a study's last step once its parts are done): they run before the tasks still waiting,
    and their outcomes' ``index`` follows the ones before.
    """
    import multiprocessing
    import queue

    ctx = multiprocessing.get_context("spawn")
    done: list[Outcome] = []
    waiting = list(enumerate(tasks))
    waiting.reverse()                     # popped from the end: the first task first
    finished: queue.SimpleQueue = queue.SimpleQueue()
    size = max(1, min(workers, len(tasks)))
    pool = ctx.Pool(size, initializer=_ignore_sigint)
    count, running = len(tasks), 0
    try:
        while waiting or running:
            while waiting and running < size:
                index, task = waiting.pop()
                pool.apply_async(_run_indexed, ((index, task),), callback=finished.put,
                                 error_callback=lambda exc, i=index, k=task.key: finished.put(
                                     Outcome(i, k, "error", error=f"{type(exc).__name__}: {exc}")))
                running += 1
            out = finished.get()
            running -= 1
            done.append(out)
            if on_outcome:
                on_outcome(out)
            count = _release(waiting, then, out, count)
    except KeyboardInterrupt:
        pool.terminate()
        pool.join()
        raise Interrupted(done) from None
    except BaseException:
        pool.terminate()
        pool.join()
        raise
    pool.close()
    pool.join()
    return done
