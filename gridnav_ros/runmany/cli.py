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


"""``gridnav sweep``: train over a YAML search space on a local process pool or Ray Tune.

::

    gridnav sweep config/sweeps/learning_rate.yaml                     # every core of this machine
    gridnav sweep config/sweeps/planning_steps.yaml --workers 2 --out runs/sweeps/n
    gridnav sweep space.yaml --engine ray --asha --metric mean_return --mode max
    gridnav sweep space.yaml --engine ray --address auto               # a running Ray cluster

One line per finished trial and a progress bar go to stderr; the sweep folder
gets the trials' run folders and results.csv/.md, best.yaml/.json, plot.png.
Ctrl-C stops the trials that are running and keeps (and reports) the finished ones.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from ..core.base.errors import ConfigError
from ..core.base.files import atomic_write_text
from .engine import ENGINES, check_engine
from .task import Interrupted, Outcome

DEFAULT_OUT = "runs/sweeps"
#: The --help epilog (test/test_cli.py runs or parses each).
EXAMPLES = ("gridnav sweep config/sweeps/learning_rate.yaml --dry-run",
            "gridnav sweep config/sweeps/planning_steps.yaml --workers 2 --out runs/sweeps/planning",
            "gridnav sweep config/sweeps/random_search.yaml --engine ray --asha --grace-period 20")


def add_engine_arguments(parser: argparse.ArgumentParser) -> None:
    """``--engine local|ray``, ``--workers N``, ``--address A`` (the sweep's and the studies')."""
    g = parser.add_argument_group("engine")
    g.add_argument("--engine", choices=ENGINES, default="local",
                   help="local: a process pool on this machine (default); ray: Ray Tune (pip install "
                        "-r requirements-ray.txt)")
    g.add_argument("--workers", type=int, metavar="N", help="runs at a time (default: the core count)")
    g.add_argument("--address", metavar="A",
                   help="with --engine ray: the cluster (auto, or ray://HOST:PORT); default: a local Ray "
                        "started for the run")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the sweep's arguments to the ``sweep`` parser."""
    from .sweep import HIGHER_IS_BETTER, LOWER_IS_BETTER, METRIC_ALIASES, Sweep

    parser.add_argument("space", help="the sweep file (YAML: base, space, samples, metric, mode, seed)")
    parser.add_argument("--samples", type=int, metavar="N", help="draws of the random kinds per grid point")
    parser.add_argument("--metric", help=f"summary figure to rank by: {' | '.join(LOWER_IS_BETTER + HIGHER_IS_BETTER)}"
                                         f" ({', '.join(f'{a}: {m}' for a, m in METRIC_ALIASES.items())}; default: "
                                         f"the file's, else {Sweep.metric})")
    parser.add_argument("--mode", choices=("min", "max"), help="better is smaller or larger (default: by metric)")
    parser.add_argument("--seed", type=int, help="seed of the random draws (default: the file's, or 0)")
    parser.add_argument("--out", help=f"the sweep folder (default {DEFAULT_OUT}/<file>-<time>)")
    parser.add_argument("--overwrite", action="store_true", help="reuse a sweep folder that holds a sweep")
    parser.add_argument("--dry-run", action="store_true", help="list the trials and stop")
    parser.add_argument("--no-progress", action="store_true", help="no per-trial lines, no progress bar")
    add_engine_arguments(parser)
    g = parser.add_argument_group("ASHA (with --engine ray)")
    g.add_argument("--asha", action="store_true", help="stop bad trials early with Tune's ASHA scheduler")
    g.add_argument("--grace-period", type=int, default=None, metavar="EPISODES",
                   help="episodes before ASHA may stop a trial (default: a tenth of the episodes)")
    g.add_argument("--reduction-factor", type=float, default=3.0, help="ASHA's reduction factor (default 3)")
    g.add_argument("--report-every", type=int, default=1, metavar="EPISODES",
                   help="report to Tune every this many episodes (default 1)")


class RunsProgress:
    """One line per finished run and a bar for all of them, on stderr (where stderr is no terminal, the bar
    every tenth of the runs); with ``total`` None a terminal shows the count, without a bar.
    """

    def __init__(self, total: int | None, noun: str, enabled: bool = True, stream=None) -> None:
        self.total, self.noun, self.enabled, self.stream = total, noun, enabled, stream or sys.stderr
        self.tty = self.stream.isatty()
        self.every = max(1, (total or 10) // 10)
        self.n = 0
        self.t0 = time.perf_counter()

    def show(self, line: str, note: str = "") -> None:
        """One more run finished: its ``line``, then the bar (``note`` after it)."""
        self.n += 1
        if not self.enabled:
            return
        n, total = self.n, self.total
        frac = min(1.0, n / total) if total else 0.0
        bar = (f"[{'#' * int(24 * frac)}{'.' * (24 - int(24 * frac))}] {n}/{total} " if total else f"{n} ") + \
            f"{self.noun}  {time.perf_counter() - self.t0:.1f} s" + (f"  {note}" if note else "")
        if self.tty:
            self.stream.write("\r\033[K" + line + "\n" + bar + ("\n" if n == total else ""))
        else:
            self.stream.write(line + "\n")
            if total and (n % self.every == 0 or n == total):
                self.stream.write(bar + "\n")
        self.stream.flush()

    def close(self) -> None:
        """End a terminal's bar line where fewer runs than ``total`` finished (or no total was known)."""
        if self.enabled and self.tty and self.n and self.n != self.total:
            self.stream.write("\n")
            self.stream.flush()


class SweepProgress(RunsProgress):
    """A sweep's :class:`RunsProgress`: its trials, each line with its values and metric, the bar with the best."""

    def __init__(self, sweep, total: int, enabled: bool = True, stream=None) -> None:
        super().__init__(total, "trials", enabled, stream)
        self.sweep = sweep
        self.done: list[Outcome] = []

    def __call__(self, o: Outcome) -> None:
        from .sweep import describe, metric_of, ranked, ranking_metric

        self.done.append(o)
        if not self.enabled:
            return self.show("")                # counted
        value = metric_of(o, self.sweep.metric)
        what = o.error.splitlines()[0] if o.status == "error" else \
            f"{self.sweep.metric} {'-' if value is None else f'{value:.4g}'}"
        best = ranked(self.done, self.sweep.metric, self.sweep.mode)[0]
        by = ranking_metric(self.done, self.sweep.metric)
        bv = metric_of(best, by)
        self.show(f"{o.key} {o.status:<7} {describe(self.sweep.trials[o.index])}  {what}  ({o.elapsed_s:.1f} s)",
                  f"best {by} {'-' if bv is None else f'{bv:.4g}'} ({best.key})")


def _sweep_dir(args: argparse.Namespace) -> Path:
    if args.out:
        out = Path(args.out)
    else:
        out = Path(DEFAULT_OUT) / f"{Path(args.space).stem}-{time.strftime('%Y%m%d-%H%M%S')}"
    if out.exists() and any(out.iterdir()) and not args.overwrite:
        raise ConfigError(f"sweep folder {str(out)!r} is not empty (give --overwrite or another --out)")
    if out.exists() and args.overwrite:
        import shutil

        trials = out / "trials"
        if trials.is_symlink() or trials.exists() and not trials.is_dir():
            trials.unlink()                     # a link is removed, never followed out of the sweep folder
        else:
            shutil.rmtree(trials, ignore_errors=True)
    out.mkdir(parents=True, exist_ok=True)
    return out


def tune_settings(args: argparse.Namespace, sweep, out: Path) -> dict[str, Any] | None:
    """The Tune settings of a Ray sweep (ASHA's, if asked for); None on the local engine."""
    from .sweep import EPISODE_METRICS, make_trial_config, trial_settings

    if args.asha and args.engine != "ray":
        raise ConfigError("--asha needs --engine ray (Tune's scheduler)")
    if args.report_every < 1:
        raise ConfigError(f"--report-every {args.report_every} must be at least 1")
    if args.engine != "ray":
        return None
    tune: dict[str, Any] = {"metric": sweep.metric, "mode": sweep.mode, "storage": str((out / "ray").resolve()),
                            "name": "tune"}
    if args.asha:
        if sweep.metric not in EPISODE_METRICS:
            raise ConfigError(f"--asha compares trials as they train: metric {sweep.metric!r} has no value before "
                              f"the end (use one of {', '.join(sorted(EPISODE_METRICS))})")
        settings, config_file, _ = trial_settings(sweep.path, {**sweep.base, **sweep.trials[0]})
        episodes = make_trial_config(settings, config_file).episodes
        grace = args.grace_period if args.grace_period is not None else max(1, episodes // 10)
        if grace < 1:
            raise ConfigError(f"--grace-period {grace} must be at least 1")
        if args.reduction_factor <= 1:
            raise ConfigError(f"--reduction-factor {args.reduction_factor:g} must be more than 1")
        tune.update(scheduler="asha", time_attr="episode", max_t=episodes, grace_period=grace,
                    reduction_factor=args.reduction_factor)
    return tune


def run_cli(args: argparse.Namespace) -> int:
    """Carry out ``gridnav sweep ...``; returns the exit status (130 after Ctrl-C, finished trials kept)."""
    from .engine import run_tasks
    from .sweep import (checked_trials, clear_unfinished, describe, finished_outcomes, load_sweep, tasks_of,
                        trial_key, write_report)

    sweep = load_sweep(args.space, samples=args.samples, metric=args.metric, mode=args.mode, seed=args.seed,
                       check=not args.dry_run)
    workers = check_engine(args.engine, args.workers, args.address)
    if args.dry_run:                            # each trial printed as soon as it is checked
        print(f"gridnav sweep: {len(sweep.trials)} trials", file=sys.stderr, flush=True)
        for i, values in checked_trials(sweep):
            print(f"{trial_key(i)}  {describe({**sweep.base, **values})}")
        return 0
    if args.asha and args.engine != "ray":
        raise ConfigError("--asha needs --engine ray (Tune's scheduler)")
    out = _sweep_dir(args)
    tune = tune_settings(args, sweep, out)
    import yaml

    atomic_write_text(out / "sweep.yaml", yaml.safe_dump({
        "base": sweep.base, "space": {p.name: ({p.kind: list(p.values)} if p.values else {p.kind: [p.low, p.high]})
                                      for p in sweep.params},
        "samples": sweep.samples, "metric": sweep.metric, "mode": sweep.mode, "seed": sweep.seed}, sort_keys=False))
    tasks = tasks_of(sweep, out, report_every=args.report_every)
    progress = SweepProgress(sweep, len(tasks), enabled=not args.no_progress)
    at_a_time = "as many as the cluster's CPUs" if args.address and not args.workers else f"{workers}"
    print(f"gridnav sweep: {len(tasks)} trials on {args.engine} ({at_a_time} at a time) into {out}",
          file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    try:
        outcomes = run_tasks(tasks, engine=args.engine, workers=args.workers, address=args.address,
                             on_outcome=progress, tune=tune)
    except Interrupted as stop:
        kept = finished_outcomes(sweep, out, stop.outcomes)     # with those whose report Ctrl-C cut off
        clear_unfinished(out, kept)
        write_report(sweep, out, kept, engine=args.engine, wall_s=time.perf_counter() - t0, interrupted=True)
        print(f"gridnav: interrupted: {len(kept)} of {len(tasks)} trials finished, kept in {out}",
              file=sys.stderr, flush=True)
        return 130
    best = write_report(sweep, out, outcomes, engine=args.engine, wall_s=time.perf_counter() - t0)
    failed = [o for o in outcomes if o.status == "error"]
    if best:
        instead = f" (no trial has a value of {sweep.metric})" if best["metric"] != sweep.metric else ""
        print(f"best {best['trial']} ({describe(best['params'])}): {best['metric']} {best['value']:.4g}{instead}; "
              f"results: {out}/results.md")
    else:
        print(f"no trial has a value of {sweep.metric}; results: {out}/results.md")
    if failed:
        print(f"gridnav sweep: {len(failed)} trial(s) failed: {failed[0].key}: {failed[0].error.splitlines()[0]}",
              file=sys.stderr)
        return 1
    return 0
