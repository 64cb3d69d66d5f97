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
    gridnav experiment run all

Each study writes ``report.md``, ``results.json`` and its PNG plots into
``OUT/NAME/``; ``run all`` adds ``OUT/index.md``.
"""

from __future__ import annotations

import argparse

DEFAULT_OUT = "runs/experiments"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``list`` / ``run NAME|all`` and their options to the ``experiment`` parser."""
    parser.add_argument("action", choices=("list", "run"), help="list the studies, or run one (or all)")
    parser.add_argument("name", nargs="?", help="the study to run, or 'all'")
    parser.add_argument("--out", default=DEFAULT_OUT, help=f"folder for the reports (default {DEFAULT_OUT})")
    parser.add_argument("--smoke", action="store_true", help="a tiny size (seconds), as the tests run")
    parser.add_argument("--seeds", type=int, nargs="+", metavar="SEED",
                        help="seeds to average over (default: each study's own)")


def run_cli(args: argparse.Namespace) -> int:
    """Carry out ``gridnav experiment ...``; returns the exit status."""
    from ..core.errors import ConfigError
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

    if args.name == "all":
        results = run_all(args.out, smoke=args.smoke, seeds=args.seeds, on_result=show)
        print(f"total {sum(r.elapsed_s for r in results):.1f} s; index: {args.out}/index.md")
        return 0
    show(run_study(args.name, args.out, smoke=args.smoke, seeds=args.seeds))
    return 0
