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

"""Running studies: one by name, or all of them with an index."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

from ..core.base.errors import ConfigError
from ..core.records.report import Report, fmt
from .common import runs_reported_to
from .study import Study, StudyContext, available, headline_of


@dataclass
class StudyResult:
    """What one study run produced."""

    name: str
    out_dir: Path
    report: Path
    headline: dict[str, Any]            # the computed headline dataclass, as plain data
    elapsed_s: float
    skipped: str | None = None          # why it did not run (a missing optional dependency)
    plots: list[Path] = field(default_factory=list)
    computed: Any = None                # what the study's compute returned (None if skipped)


def list_studies() -> tuple[Study, ...]:
    """Every study, in the order ``run all`` runs them."""
    from .registry import STUDIES

    return STUDIES


def get_study(name: str) -> Study:
    """The study called ``name`` (ConfigError naming it if there is none)."""
    for study in list_studies():
        if study.name == name:
            return study
    names = ", ".join(s.name for s in list_studies())
    raise ConfigError(f"unknown study {name!r} (choose from {names}, or all)")


def _check_seeds(seeds: Sequence[int] | None) -> tuple[int, ...] | None:
    if seeds is None:
        return None
    try:
        out = tuple(int(s) for s in seeds)
    except (TypeError, ValueError):
        raise ConfigError(f"seeds={seeds!r} must be integers") from None
    if not out:
        raise ConfigError("seeds=[] is empty: give at least one seed")
    if any(s < 0 for s in out):
        raise ConfigError(f"seeds={list(out)!r} must not be negative")
    return out


def compute_study(name: str, smoke: bool = False, seeds: Sequence[int] | None = None) -> Any:
    """Study ``name``'s computed result (its figures; nothing written): what its ``compute`` returns."""
    study = get_study(name)
    return study.compute(_context(study, smoke, seeds))


def _context(study: Study, smoke: bool, seeds: Sequence[int] | None) -> StudyContext:
    seeds = _check_seeds(seeds) or (study.smoke_seeds if smoke else study.seeds)
    return StudyContext(bool(smoke), seeds)


def run_study(name: str, out_dir: str | Path, smoke: bool = False, seeds: Sequence[int] | None = None,
              on_run: Callable[[str], None] | None = None) -> StudyResult:
    """Run study ``name`` (compute, then render); writes ``out_dir/name/{report.md, results.json, *.png}``.

    ``on_run(line)`` hears of each of its training runs as it ends; results.json counts them (``runs``).
    """
    study = get_study(name)
    ctx = _context(study, smoke, seeds)
    folder = Path(out_dir) / study.name
    report = Report(folder, f"{study.title} (seed {study.seed_doc})")
    missing = [m for m in study.needs if not available(m)]
    if missing:
        report.text(f"Skipped: this study needs {', '.join(f'`{m}`' for m in missing)}, not installed.")
        return StudyResult(study.name, folder, report.write({"study": study.name, "skipped": missing}), {},
                           0.0, skipped=f"needs {', '.join(missing)}")
    report.text(f"Study `{study.name}`, size {'smoke' if smoke else 'full'}, seeds {list(ctx.seeds)}.  "
                f"Regenerate with `gridnav experiment run {study.name}"
                f"{' --smoke' if smoke else ''}`.")
    t0 = time.perf_counter()
    runs: list[str] = []

    def ended(line: str) -> None:
        runs.append(line)
        if on_run is not None:
            on_run(line)

    with runs_reported_to(ended):
        computed = study.compute(ctx)
    study.render(computed, report)
    elapsed = time.perf_counter() - t0
    report.text(f"Wall time: {elapsed:.1f} s.")
    headline = headline_of(computed)
    path = report.write({"study": study.name, "seed": study.seed_doc, "size": "smoke" if smoke else "full",
                         "seeds": list(ctx.seeds), "elapsed_s": elapsed, "runs": len(runs), "headline": headline})
    return StudyResult(study.name, folder, path, headline, elapsed, plots=list(report.plots),
                       computed=computed)


def expected_runs(name: str, out_dir: str | Path, smoke: bool = False,
                  seeds: Sequence[int] | None = None) -> int | None:
    """How many training runs study ``name`` made the last time it ran into ``out_dir`` at this size and with these
    seeds (its results.json), or None.
    """
    import json

    study = get_study(name)
    seeds = list(_context(study, smoke, seeds).seeds)
    try:
        data = json.loads((Path(out_dir) / study.name / "results.json").read_text())
        same = data["size"] == ("smoke" if smoke else "full") and data["seeds"] == seeds
        return int(data["runs"]) if same else None
    except (OSError, ValueError, TypeError, KeyError):
        return None


def study_task(name: str, out_dir: str, smoke: bool = False, seeds: list[int] | None = None,
               report=None) -> dict[str, Any]:
    """One study as a run-many task (:mod:`gridnav_ros.runmany`): runs it, returns its result as plain data."""
    res = run_study(name, out_dir, smoke=smoke, seeds=seeds)
    return {"name": res.name, "out_dir": str(res.out_dir), "report": str(res.report), "headline": res.headline,
            "elapsed_s": res.elapsed_s, "skipped": res.skipped, "plots": [str(p) for p in res.plots]}


def _result_of(data: dict[str, Any]) -> StudyResult:
    return StudyResult(data["name"], Path(data["out_dir"]), Path(data["report"]), data["headline"],
                       data["elapsed_s"], skipped=data["skipped"], plots=[Path(p) for p in data["plots"]])


def _previous_times(out_dir: Path) -> dict[str, float]:
    """Each study's wall time in the last ``run all`` into ``out_dir`` (its index.json), if there was one."""
    import json

    try:
        data = json.loads((out_dir / "index.json").read_text())
        return {str(k): float(v) for k, v in data.get("elapsed_s", {}).items()}
    except (OSError, ValueError, TypeError, AttributeError):
        return {}


def select_studies(names: Sequence[str] | None = None, exclude: Sequence[str] = ()) -> list[Study]:
    """The studies ``names`` (default: all, in registry order) less ``exclude`` (ConfigError for an unknown one)."""
    chosen = [get_study(n) for n in names] if names else list(list_studies())
    for n in exclude:
        get_study(n)
    return [s for s in chosen if s.name not in set(exclude)]


def run_all(out_dir: str | Path, smoke: bool = False, seeds: Sequence[int] | None = None,
            on_result: Callable[[StudyResult], None] | None = None, engine: str = "serial",
            workers: int | None = None, address: str | None = None,
            names: Sequence[str] | None = None, exclude: Sequence[str] = ()) -> list[StudyResult]:
    """Run every study (or ``names`` less ``exclude``); writes ``out_dir/index.md`` (and ``index.json``).

    ``engine="serial"`` runs them in turn in this process (each result keeps its
    ``computed`` figures).  ``"local"`` and ``"ray"`` run each study as one task of
    :func:`gridnav_ros.runmany.run_tasks` (``workers`` at a time; on Ray at
    ``address``): every study is seeded by its own seeds alone, so its
    ``results.json`` is the serial run's.  The longest studies of the previous
    ``run all`` into ``out_dir`` (its index.json) start first; without one, registry order.
    """
    studies = select_studies(names, exclude)
    _check_seeds(seeds)
    out = Path(out_dir)
    t0 = time.perf_counter()
    if engine == "serial":
        results = []
        for study in studies:
            res = run_study(study.name, out, smoke=smoke, seeds=seeds)
            results.append(res)
            if on_result:
                on_result(res)
    else:
        from ..runmany import Task, run_tasks

        before = _previous_times(out)
        order = sorted(studies, key=lambda s: -before.get(s.name, 0.0))
        tasks = [Task(s.name, "gridnav_ros.experiments.runner:study_task",
                      {"name": s.name, "out_dir": str(out.resolve()), "smoke": bool(smoke),
                       "seeds": None if seeds is None else [int(x) for x in seeds]}) for s in order]

        def finished(o) -> None:
            if o.status == "done" and on_result:
                on_result(_result_of(o.result))

        outcomes = run_tasks(tasks, engine=engine, workers=workers, address=address, on_outcome=finished)
        failed = [o for o in outcomes if o.status != "done"]
        if failed:
            raise RuntimeError(f"study {failed[0].key} failed: {failed[0].error}")
        by_name = {o.key: _result_of(o.result) for o in outcomes}
        results = [by_name[s.name] for s in studies]
    total = time.perf_counter() - t0
    _write_index(out, results, total, smoke)
    return results


def _write_index(out_dir: Path, results: list[StudyResult], total: float, smoke: bool) -> Path:
    report = Report(out_dir, "gridnav studies")
    report.text(f"Size {'smoke' if smoke else 'full'}; total wall time {total:.1f} s.")
    studies = {s.name: s for s in list_studies()}
    report.table(["study", "seed", "title", "time (s)", "report"],
                 [[r.name, studies[r.name].seed_doc, studies[r.name].title,
                   r.skipped or fmt(r.elapsed_s), f"[report]({r.name}/report.md)"] for r in results])
    return report.write({"total_s": total, "studies": {r.name: r.headline for r in results},
                         "elapsed_s": {r.name: r.elapsed_s for r in results}}, name="index")
