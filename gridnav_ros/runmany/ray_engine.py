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


"""The ``ray`` engine of :func:`~gridnav_ros.runmany.engine.run_tasks`: every task one Ray Tune trial.

Ray is imported here only (``pip install -r requirements-ray.txt``, or the
package's ``ray`` extra).  The cluster is ``address`` (``auto``: the one this
machine belongs to, ``ray://HOST:PORT``: a Ray client connection, or a GCS
``HOST:PORT``), or a local Ray started for the run with ``workers`` CPUs (and
shut down after it).  Each trial is a function trainable that runs its task with
a ``report`` hook handing the task's intermediate metrics to ``tune.report``, so
a scheduler (ASHA) can stop it; its last report carries the task's result as
JSON.  A trial's config is its task's ``params`` (a sweep trial's swept values) and
``trial``, the task's key, so ``ResultGrid.get_best_result().config`` names the best
hyper-parameters.  A task's files go where its arguments say (a sweep trial's run folder is
an absolute path: on a cluster it lands on the node that ran it, so give a
folder the nodes share), and trials run in the driver's working directory
where the node has it.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from typing import Any, Callable, Sequence

from ..core.base.errors import ConfigError
from .task import Interrupted, Outcome, Task, call, default_workers

RESULT = "result_json"
#: The key of a trial's config that names its task.
TRIAL = "trial"


def _trainable(config: dict[str, Any], tasks: Sequence[Task] = (), cwd: str | None = None) -> None:
    from ray import tune

    if cwd and os.path.isdir(cwd):
        os.chdir(cwd)                  # Tune starts a trial in its own folder; a task's paths are the driver's
    task = next(t for t in tasks if t.key == config[TRIAL])
    pending: dict[str, Any] = {}
    t0 = time.perf_counter()

    def report(metrics: dict[str, Any]) -> None:
        # each report goes to Tune when the next one comes, the last one with the result: a scheduler
        # that stops the trial at its last episode (ASHA at max_t) still gets the result
        if pending:
            tune.report(dict(pending))
        pending.clear()
        pending.update(metrics)

    result = call(task, report=report)
    tune.report({**pending, "task_elapsed_s": time.perf_counter() - t0, RESULT: json.dumps(result)})


def param_space(tasks: Sequence[Task]) -> dict[str, Any]:
    """Tune's search space of ``tasks``: one trial per task, its config ``{"trial": key, **task.params}``.

    The trials are the tasks' (a grid search over their keys); each param is looked up from its
    task's, so Tune records the hyper-parameters a trial ran with (None where a task has none of that name).
    """
    from ray import tune

    table = {t.key: dict(t.params) for t in tasks}
    names = list(dict.fromkeys(name for t in tasks for name in t.params))
    if TRIAL in names:
        raise ConfigError(f"a task param may not be called {TRIAL!r} (the key of a Tune trial's task)")
    space: dict[str, Any] = {TRIAL: tune.grid_search([t.key for t in tasks])}
    for name in names:
        space[name] = tune.sample_from(lambda config, name=name: table[config[TRIAL]].get(name))
    return space


def _outcome(index: int, key: str, metrics: dict[str, Any] | None, error: Any) -> Outcome:
    metrics = dict(metrics or {})
    elapsed = float(metrics.get("task_elapsed_s", metrics.get("time_total_s", 0.0)) or 0.0)
    if error is not None:
        return Outcome(index, key, "error", error=f"{type(error).__name__}: {error}", elapsed_s=elapsed,
                       last=metrics)
    if RESULT in metrics:
        result = json.loads(metrics.pop(RESULT))
        return Outcome(index, key, "done", result=result, elapsed_s=elapsed, last=metrics)
    return Outcome(index, key, "stopped", elapsed_s=elapsed, last=metrics)


def run_ray(tasks: Sequence[Task], workers: int | None, address: str | None,
            on_outcome: Callable[[Outcome], None] | None, settings: dict[str, Any]) -> list[Outcome]:
    """Run ``tasks`` as Tune trials (at most ``workers`` at a time, None: no limit); their outcomes as they finish."""
    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")          # no Tune tables on the console
    try:
        import ray
        from ray import tune
    except ImportError:
        raise ConfigError("--engine ray needs Ray Tune: pip install -r requirements-ray.txt") from None
    import logging

    started = False
    if not ray.is_initialized():
        kwargs: dict[str, Any] = {"logging_level": logging.WARNING, "log_to_driver": False}
        if address:
            ray.init(address=address, **kwargs)
        else:
            ray.init(num_cpus=workers or default_workers(), include_dashboard=False, **kwargs)
        started = True
    seen: dict[int, Outcome] = {}

    class Finished(tune.Callback):
        """Hands each trial's outcome on as it ends (its state stays here: Tune pickles its callbacks)."""

        def __init__(self, keys, listener, store) -> None:
            self.keys, self.listener, self.store = keys, listener, store

        def __getstate__(self):
            return {"keys": self.keys, "listener": None, "store": {}}

        def _done(self, trial, error=None) -> None:
            index = self.keys.index(trial.config[TRIAL])
            if index in self.store:
                return
            self.store[index] = _outcome(index, self.keys[index], trial.last_result, error)
            if self.listener:
                self.listener(self.store[index])

        def on_trial_complete(self, iteration, trials, trial, **info):
            self._done(trial)

        def on_trial_error(self, iteration, trials, trial, **info):
            self._done(trial, error=getattr(trial, "error_msg", None) or "the trial failed")

    scratch = None
    storage = settings.get("storage")
    if not storage:
        scratch = tempfile.mkdtemp(prefix="gridnav-tune-")
        storage = scratch
    scheduler = None
    metric = mode = None
    if settings.get("scheduler") == "asha":
        from ray.tune.schedulers import ASHAScheduler

        metric, mode = settings["metric"], settings["mode"]
        scheduler = ASHAScheduler(time_attr=settings.get("time_attr", "training_iteration"),
                                  max_t=settings["max_t"], grace_period=settings["grace_period"],
                                  reduction_factor=settings["reduction_factor"])
    trainable = tune.with_resources(tune.with_parameters(_trainable, tasks=list(tasks), cwd=os.getcwd()),
                                    {"cpu": 1})
    tuner = tune.Tuner(
        trainable,
        param_space=param_space(tasks),
        tune_config=tune.TuneConfig(metric=metric, mode=mode, scheduler=scheduler,
                                    max_concurrent_trials=workers or None, reuse_actors=False),
        run_config=tune.RunConfig(name=settings.get("name", "gridnav"), storage_path=os.path.abspath(storage),
                                  verbose=0, callbacks=[Finished([t.key for t in tasks], on_outcome, seen)],
                                  failure_config=tune.FailureConfig(max_failures=0)))
    try:
        grid = tuner.fit()
        keys = [t.key for t in tasks]
        for res in grid:
            index = keys.index(res.config[TRIAL])
            if index not in seen:
                seen[index] = _outcome(index, tasks[index].key, res.metrics, res.error)
                if on_outcome:
                    on_outcome(seen[index])
    except KeyboardInterrupt:
        raise Interrupted(list(seen.values())) from None
    finally:
        if started:
            ray.shutdown()
        if scratch:
            import shutil

            shutil.rmtree(scratch, ignore_errors=True)
    unfinished = [o for o in seen.values() if o.status == "stopped" and not settings.get("scheduler")]
    if unfinished or len(seen) < len(tasks):     # Tune stopped on Ctrl-C: what finished is kept
        raise Interrupted([o for o in seen.values() if o.status != "stopped" or settings.get("scheduler")])
    return list(seen.values())
