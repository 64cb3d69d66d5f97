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


"""Benchmark: one sweep, or a set of studies, serial vs the local process pool (vs Ray Tune).

    python bench/bench_sweep.py [--sweep config/sweeps/planning_steps.yaml] [--workers 2] [--ray]
    python bench/bench_sweep.py --studies s000_cliff s003_maps [--smoke] [--workers 2] [--ray]
    python bench/bench_sweep.py --studies all --exclude s004_avoidance --workers 2
    python bench/bench_sweep.py --studies all --exclude s004_avoidance --serial-from DIR --longest-first

Runs the same trials (or studies) one after another in this process, then on
``--workers`` pool processes (and with ``--ray`` as Ray Tune trials on a local Ray
of ``--workers`` CPUs), prints each engine's wall time and the speed-up over
serial, and checks that every engine wrote the same results (the trials'
summary figures and episode records, or the studies' results.json, less
timings: ``elapsed_s`` and headline figures such as ``time_s``).  Prints figures; asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gridnav_ros.core.records.metrics import RESULT_FIELDS  # noqa: E402
from gridnav_ros.runmany import default_workers  # noqa: E402


def sweep_results(folder: Path) -> dict:
    """Each trial's summary figures and episode records, less the timings."""
    out = {}
    for t in sorted((folder / "trials").iterdir()):
        summary = json.loads((t / "summary.json").read_text())
        recs = [json.loads(line) for line in (t / "episodes.jsonl").read_text().splitlines()]
        for r in recs:
            r.pop("wall_time_s", None)
        out[t.name] = ({k: summary[k] for k in RESULT_FIELDS}, recs)
    return out


def untimed(value):
    """``value`` less every timing (a key ending in ``time_s``, ``elapsed_s`` or ``wall_s``, as a headline's time_s)."""
    if isinstance(value, dict):
        return {k: untimed(v) for k, v in value.items() if not str(k).endswith(("time_s", "elapsed_s", "wall_s"))}
    if isinstance(value, list):
        return [untimed(v) for v in value]
    return value


def study_results(folder: Path, names: list[str]) -> dict:
    """Each study's results.json, less its timings."""
    return {name: untimed(json.loads((folder / name / "results.json").read_text())) for name in names}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sweep", default="config/sweeps/planning_steps.yaml")
    ap.add_argument("--studies", nargs="+", metavar="NAME", help="time these studies (or all) instead")
    ap.add_argument("--exclude", nargs="+", default=[], metavar="NAME")
    ap.add_argument("--smoke", action="store_true", help="the studies at smoke size")
    ap.add_argument("--workers", type=int, default=default_workers())
    ap.add_argument("--ray", action="store_true", help="also time --engine ray (a local Ray)")
    ap.add_argument("--out", help="keep the runs here (default: a temporary folder)")
    ap.add_argument("--serial-from", metavar="DIR", help="studies: take the serial phase from an earlier run of this "
                    "benchmark (DIR/serial: its results.json files and index.json's total) instead of running it")
    ap.add_argument("--longest-first", action="store_true",
                    help="studies: give the pooled runs the serial run's index.json, so that they start the "
                         "longest studies first (as a repeated `run all` into the same folder does)")
    args = ap.parse_args(argv)
    root = Path(args.out or tempfile.mkdtemp(prefix="bench-sweep-"))
    engines = [("serial", 1), ("local", args.workers)] + ([("ray", args.workers)] if args.ray else [])
    times, results = {}, {}
    if args.studies:
        from gridnav_ros.experiments.runner import run_all, select_studies

        names = None if args.studies == ["all"] else args.studies
        chosen = [s.name for s in select_studies(names, args.exclude)]
        print(f"studies ({'smoke' if args.smoke else 'full'} size): {' '.join(chosen)}")
        serial = Path(args.serial_from) / "serial" if args.serial_from else root / "serial"
        for engine, workers in engines:
            folder = root / engine
            if engine == "serial" and args.serial_from:
                times[engine] = json.loads((serial / "index.json").read_text())["total_s"]
                results[engine] = study_results(serial, chosen)
                print(f"{engine:<7} {workers} worker(s)  {times[engine]:7.1f} s  (from {serial})", flush=True)
                continue
            if engine != "serial" and args.longest_first:
                folder.mkdir(parents=True, exist_ok=True)
                (folder / "index.json").write_text((serial / "index.json").read_text())
            t0 = time.perf_counter()
            run_all(folder, smoke=args.smoke, names=chosen, engine=engine, workers=workers)
            times[engine] = time.perf_counter() - t0
            results[engine] = study_results(folder, chosen)
            print(f"{engine:<7} {workers} worker(s)  {times[engine]:7.1f} s", flush=True)
    else:
        from gridnav_ros.cli import main as gridnav

        for engine, workers in engines:
            folder = root / engine
            argv = ["sweep", args.sweep, "--out", str(folder), "--overwrite", "--no-progress",
                    "--workers", str(workers)] + (["--engine", "ray"] if engine == "ray" else [])
            t0 = time.perf_counter()
            rc = gridnav(argv)
            times[engine] = time.perf_counter() - t0
            results[engine] = sweep_results(folder)
            print(f"{engine:<7} {workers} worker(s)  {times[engine]:7.1f} s  (exit {rc})", flush=True)
    for engine, _ in engines[1:]:
        same = results[engine] == results["serial"]
        print(f"{engine}: {times['serial'] / times[engine]:.2f}x the serial speed; "
              f"results {'identical to' if same else 'DIFFERENT from'} serial")
    print(f"runs kept in {root}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
