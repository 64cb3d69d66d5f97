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
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Sequence

from ..core.base.errors import ConfigError
from ..core.records.report import Report, fmt
from ..runmany.task import Outcome, Task
from .common import relay_runs, runs_reported_to
from .study import Study, StudyContext, as_part_task, available, headline_of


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


def _part_values(outcomes: Sequence[Outcome]) -> list[Any]:
    """The parts' values, in order (the first failed part's error raised)."""
    for o in outcomes:
        if o.status != "done":
            raise RuntimeError(f"part {o.key!r} failed: {o.error}")
    return [o.result["value"] for o in outcomes]


def _pool_runner(workers: int) -> Callable[[list[Task]], list[Any]]:
    """Runs a study's parts on a pool of ``workers`` processes, telling each part's runs as it ends."""
    def run(parts: list[Task]) -> list[Any]:
        from ..runmany import run_tasks

        def ended(o: Outcome) -> None:
            if o.status == "done":
                relay_runs(o.result["lines"])

        tasks = [as_part_task(p.key, p) for p in parts]
        return _part_values(run_tasks(tasks, workers=workers, on_outcome=ended))
    return run


def _given_runner(done: dict[str, dict[str, Any]]) -> Callable[[list[Task]], list[Any]]:
    """Hands a study the values its parts returned elsewhere (``done``: part key -> :func:`part_task`'s dict)."""
    def run(parts: list[Task]) -> list[Any]:
        keys = [p.key for p in parts]
        if sorted(keys) != sorted(done):
            raise RuntimeError(f"the study's parts {keys} are not those run: {sorted(done)}")
        for k in keys:
            relay_runs(done[k]["lines"])
        return [done.pop(k)["value"] for k in keys]
    return run


def run_study(name: str, out_dir: str | Path, smoke: bool = False, seeds: Sequence[int] | None = None,
              on_run: Callable[[str], None] | None = None, workers: int = 1,
              parts: dict[str, dict[str, Any]] | None = None) -> StudyResult:
    """Run study ``name`` (compute, then render); writes ``out_dir/name/{report.md, results.json, *.png}``.

    ``on_run(line)`` hears of each of its training runs as it ends; results.json counts them (``runs``).
    A study with parts (:attr:`Study.parts`) runs them on ``workers`` processes, or takes their
    values from ``parts`` (what ``run all``'s pool computed: part key -> :func:`~.study.part_task`'s dict);
    then its time (``elapsed_s``) is its own plus its parts'.
    """
    study = get_study(name)
    ctx = _context(study, smoke, seeds)
    if parts is not None:
        ctx = replace(ctx, runner=_given_runner(dict(parts)))
    elif workers > 1 and study.parts is not None:
        ctx = replace(ctx, runner=_pool_runner(workers))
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
    if parts:           # its parts ran elsewhere: count their time too
        in_parts = sum(float(p["elapsed_s"]) for p in parts.values())
        elapsed += in_parts
        report.text(f"Time: {elapsed:.1f} s, {in_parts:.1f} s of it in its {len(parts)} parts on the pool's "
                    "workers.")
    else:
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
               report=None, parts: dict[str, dict[str, Any]] | None = None) -> dict[str, Any]:
    """One study as a run-many task (:mod:`gridnav_ros.runmany`): runs it (with its ``parts``' values, if
    computed by other tasks), returns its result as plain data.
    """
    res = run_study(name, out_dir, smoke=smoke, seeds=seeds, parts=parts)
    return {"name": res.name, "out_dir": str(res.out_dir), "report": str(res.report), "headline": res.headline,
            "elapsed_s": res.elapsed_s, "skipped": res.skipped, "plots": [str(p) for p in res.plots]}


def _result_of(data: dict[str, Any]) -> StudyResult:
    return StudyResult(data["name"], Path(data["out_dir"]), Path(data["report"]), data["headline"],
                       data["elapsed_s"], skipped=data["skipped"], plots=[Path(p) for p in data["plots"]])


def _previous_times(out_dir: Path) -> dict[str, float]:
    """Each study's wall time in the last ``run all`` into ``out_dir`` (its index.json), if there was one,
    and each part's (``study/part``).
    """
    import json

    try:
        data = json.loads((out_dir / "index.json").read_text())
        return {str(k): float(v) for key in ("elapsed_s", "parts_s") for k, v in data.get(key, {}).items()}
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
    ``address``); on the local pool a study with parts (:attr:`Study.parts`) is
    split: each part is a task, and the study's own task (the rest of its compute,
    and its report) follows when they are done.  Every study and part is seeded by its
    own arguments alone, so each ``results.json`` is the serial run's.  The longest
    studies and parts of the previous ``run all`` into ``out_dir`` (its index.json)
    start first; without one, registry order.
    """
    studies = select_studies(names, exclude)
    _check_seeds(seeds)
    out = Path(out_dir)
    t0 = time.perf_counter()
    part_times: dict[str, float] = {}
    if engine == "serial":
        results = []
        for study in studies:
            res = run_study(study.name, out, smoke=smoke, seeds=seeds)
            results.append(res)
            if on_result:
                on_result(res)
    else:
        from ..runmany import run_tasks

        split = engine == "local" and (workers or 0) != 1
        tasks, pending = _all_tasks(studies, out, smoke, seeds, split)
        done: dict[str, dict[str, Any]] = {}

        def then(o: Outcome) -> list[Task]:
            study, sep, key = o.key.partition("/")
            if not sep or o.status != "done":
                return []
            part_times[o.key] = o.elapsed_s
            done.setdefault(study, {})[key] = o.result
            if len(done[study]) < pending[study]:
                return []
            return [_study_as_task(study, out, smoke, seeds, parts=done.pop(study))]

        def finished(o: Outcome) -> None:
            if o.status == "done" and on_result and "/" not in o.key:
                on_result(_result_of(o.result))

        outcomes = run_tasks(tasks, engine=engine, workers=workers, address=address, on_outcome=finished,
                             then=then if split else None)
        failed = [o for o in outcomes if o.status != "done"]
        if failed:
            what = "part" if "/" in failed[0].key else "study"
            raise RuntimeError(f"{what} {failed[0].key} failed: {failed[0].error}")
        by_name = {o.key: _result_of(o.result) for o in outcomes if "/" not in o.key}
        results = [by_name[s.name] for s in studies]
    total = time.perf_counter() - t0
    _write_index(out, results, total, smoke, part_times)
    return results


def _study_as_task(name: str, out: Path, smoke: bool, seeds: Sequence[int] | None,
                   parts: dict[str, dict[str, Any]] | None = None) -> Task:
    kwargs = {"name": name, "out_dir": str(out.resolve()), "smoke": bool(smoke),
              "seeds": None if seeds is None else [int(x) for x in seeds]}
    if parts is not None:
        kwargs["parts"] = parts
    return Task(name, "gridnav_ros.experiments.runner:study_task", kwargs)


def _all_tasks(studies: Sequence[Study], out: Path, smoke: bool, seeds: Sequence[int] | None,
               split: bool) -> tuple[list[Task], dict[str, int]]:
    """``run all``'s first tasks, the longest first by the last run's times (index.json), else in registry
    order: each study as one task, or (``split``) its parts as tasks ``study/part``, its own task once they
    are done.  Also how many parts each split study waits for.
    """
    before = _previous_times(out)
    weighted: list[tuple[float, Task]] = []
    pending: dict[str, int] = {}
    for study in studies:
        if split and study.parts is not None and all(available(m) for m in study.needs):
            parts = study.parts(_context(study, smoke, seeds))
            pending[study.name] = len(parts)
            share = before.get(study.name, 0.0) / max(1, len(parts))
            weighted += [(before.get(f"{study.name}/{p.key}", share), as_part_task(f"{study.name}/{p.key}", p))
                         for p in parts]
        else:
            weighted.append((before.get(study.name, 0.0), _study_as_task(study.name, out, smoke, seeds)))
    weighted.sort(key=lambda wt: -wt[0])         # stable: registry order among equals
    return [t for _, t in weighted], pending


def _write_index(out_dir: Path, results: list[StudyResult], total: float, smoke: bool,
                 part_times: dict[str, float]) -> Path:
    report = Report(out_dir, "gridnav studies")
    report.text(f"Size {'smoke' if smoke else 'full'}; total wall time {total:.1f} s.")
    studies = {s.name: s for s in list_studies()}
    report.table(["study", "seed", "title", "time (s)", "report"],
                 [[r.name, studies[r.name].seed_doc, studies[r.name].title,
                   r.skipped or fmt(r.elapsed_s), f"[report]({r.name}/report.md)"] for r in results])
    return report.write({"total_s": total, "studies": {r.name: r.headline for r in results},
                         "elapsed_s": {r.name: r.elapsed_s for r in results}, "parts_s": part_times}, name="index")
