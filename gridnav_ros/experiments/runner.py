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

import importlib.util
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

from ..core.errors import ConfigError
from .report import Report, fmt
from .study import Study, StudyContext, headline_of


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


def available(module: str) -> bool:
    """Whether ``module`` can be imported (without importing it)."""
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):        # a parent missing, or a module blocked in sys.modules
        return False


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


def run_study(name: str, out_dir: str | Path, smoke: bool = False,
              seeds: Sequence[int] | None = None) -> StudyResult:
    """Run study ``name`` (compute, then render); writes ``out_dir/name/{report.md, results.json, *.png}``."""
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
    computed = study.compute(ctx)
    study.render(computed, report)
    elapsed = time.perf_counter() - t0
    report.text(f"Wall time: {elapsed:.1f} s.")
    headline = headline_of(computed)
    path = report.write({"study": study.name, "seed": study.seed_doc, "size": "smoke" if smoke else "full",
                         "seeds": list(ctx.seeds), "elapsed_s": elapsed, "headline": headline})
    return StudyResult(study.name, folder, path, headline, elapsed, plots=list(report.plots),
                       computed=computed)


def run_all(out_dir: str | Path, smoke: bool = False, seeds: Sequence[int] | None = None,
            on_result: Callable[[StudyResult], None] | None = None) -> list[StudyResult]:
    """Run every study in turn; writes ``out_dir/index.md`` (and ``index.json``) linking their reports."""
    results = []
    t0 = time.perf_counter()
    for study in list_studies():
        res = run_study(study.name, out_dir, smoke=smoke, seeds=seeds)
        results.append(res)
        if on_result:
            on_result(res)
    total = time.perf_counter() - t0
    _write_index(Path(out_dir), results, total, smoke)
    return results


def _write_index(out_dir: Path, results: list[StudyResult], total: float, smoke: bool) -> Path:
    report = Report(out_dir, "gridnav studies")
    report.text(f"Size {'smoke' if smoke else 'full'}; total wall time {total:.1f} s.")
    studies = {s.name: s for s in list_studies()}
    report.table(["study", "seed", "title", "time (s)", "report"],
                 [[r.name, studies[r.name].seed_doc, studies[r.name].title,
                   r.skipped or fmt(r.elapsed_s), f"[report]({r.name}/report.md)"] for r in results])
    return report.write({"total_s": total, "studies": {r.name: r.headline for r in results}}, name="index")
