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

"""``gridnav experiment``: list the studies, run one, or run them all.

::

    gridnav experiment list
    gridnav experiment run s003_table43 [--out runs/experiments] [--smoke] [--seeds 1 2 3]
    gridnav experiment run all [--engine local|ray] [--workers N] [--address A] [--exclude NAME ...]
    gridnav experiment run s000_cliff s003_maps --workers 2

Each study writes ``report.md``, ``results.json`` and its PNG plots into
``OUT/NAME/``; ``run all`` (or several names) adds ``OUT/index.md``.  ``run all`` runs the
studies on a process pool of ``--workers`` (default the core count; ``--workers 1``:
one after another in this process) or, with ``--engine ray``, as Ray Tune trials;
each study is seeded by its own seeds alone, so the results are the serial run's.
A study with parts (its training runs; :attr:`~.study.Study.parts`) spreads them over
the pool's workers, in ``run all`` and in ``run NAME`` alike.
"""

from __future__ import annotations

import argparse
import time

DEFAULT_OUT = "runs/experiments"
#: The --help epilog (test/test_cli.py runs or parses each).
EXAMPLES = ("gridnav experiment list",
            "gridnav experiment run s003_table43 --smoke --out runs/smoke",
            "gridnav experiment run all --exclude s004_avoidance --workers 2")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``list`` / ``run NAME|all`` and their options to the ``experiment`` parser."""
    parser.add_argument("action", choices=("list", "run"), help="list the studies, or run one (or all)")
    parser.add_argument("name", nargs="*", help="the study to run (or several), or 'all'")
    parser.add_argument("--out", default=DEFAULT_OUT, help=f"folder for the reports (default {DEFAULT_OUT})")
    parser.add_argument("--smoke", action="store_true", help="a tiny size (seconds), as the tests run")
    parser.add_argument("--seeds", type=int, nargs="+", metavar="SEED",
                        help="seeds to average over (default: each study's own)")
    parser.add_argument("--exclude", nargs="+", default=[], metavar="NAME", help="studies run all leaves out")
    parser.add_argument("--no-progress", action="store_true",
                        help="run NAME: no line per finished training run on stderr, no progress bar (its total: "
                             "the runs of the study's last run into --out)")
    from ..runmany.cli import add_engine_arguments

    add_engine_arguments(parser)


def run_cli(args: argparse.Namespace) -> int:
    """Carry out ``gridnav experiment ...``; returns the exit status."""
    from ..core.base.errors import ConfigError
    from . import list_studies, run_all, run_study

    if args.action == "list":
        for s in list_studies():
            print(f"{s.name:<22} seed {s.seed_doc:<4} {s.title}")
        return 0
    if not args.name:
        raise ConfigError("experiment run needs a study name or 'all' (see: gridnav experiment list)")

    def show(res) -> None:
        state = res.skipped or f"{res.elapsed_s:6.1f} s"
        print(f"{res.name:<22} {state}  {res.report}", flush=True)

    from ..runmany.engine import check_engine

    names = list(args.name)
    workers = check_engine(args.engine, args.workers, args.address)
    if names == ["all"] or len(names) > 1:
        if "all" in names and len(names) > 1:
            raise ConfigError("give study names or 'all', not both")
        engine = "serial" if args.engine == "local" and workers == 1 else args.engine
        t0 = time.perf_counter()
        results = run_all(args.out, smoke=args.smoke, seeds=args.seeds, on_result=show, engine=engine,
                          workers=args.workers, address=args.address, names=None if names == ["all"] else names,
                          exclude=args.exclude)
        print(f"total {time.perf_counter() - t0:.1f} s wall ({sum(r.elapsed_s for r in results):.1f} s of studies, "
              f"{engine}{'' if engine == 'serial' else f', {workers} workers'}); index: {args.out}/index.md")
        return 0
    if args.exclude:
        raise ConfigError("--exclude goes with run all")
    if args.engine == "ray":
        run_all(args.out, smoke=args.smoke, seeds=args.seeds, on_result=show, engine="ray",
                workers=args.workers, address=args.address, names=names)
        return 0
    from ..runmany.cli import RunsProgress
    from .runner import expected_runs

    progress = RunsProgress(expected_runs(names[0], args.out, args.smoke, args.seeds), "runs",
                            enabled=not args.no_progress)
    try:
        res = run_study(names[0], args.out, smoke=args.smoke, seeds=args.seeds, workers=workers,
                        on_run=lambda line: progress.show(f"{names[0]} run {progress.n + 1}: {line}"))
    finally:
        progress.close()
    show(res)
    return 0
