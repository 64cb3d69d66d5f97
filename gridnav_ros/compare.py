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

"""``gridnav compare``: learning curves and summary figures of several run folders, grouped.

::

    gridnav compare runs/grid4-q_learning-s1-* runs/grid4-sarsa-s1-*    # by algorithm (default)
    gridnav compare runs/sweeps/alpha --by alpha --metric steps --window 20 --out runs/compare/alpha
    gridnav compare runs/ --by algo,planning_steps

A run folder is what ``gridnav train`` and ``trainer_node`` write (``episodes.jsonl``
and ``summary.json``); a folder holding run folders (a sweep, ``runs/``) stands for
all of them.  The runs are grouped by the ``--by`` key(s), looked up in each
run's ``config.json``, then its ``summary.json`` (``world``, ``algo``, ``seed``: the
summary first).  The table (markdown, on stdout
and in ``compare.md``; numbers in ``compare.csv``) has one row per group; the
figure ``compare.png`` has the mean curve of each group and its 95 % bootstrap
band (:func:`gridnav_ros.core.records.report.plot_curves`, the studies' plot),
with the points in ``compare_curves.csv``.  The definitions are in docs/compare.md.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from .core.base.errors import ConfigError
from .core.records.stats import DEFAULT_CONFIDENCE, DEFAULT_RESAMPLES, DEFAULT_SEED, Estimate, estimate, is_exact
from .core.records.runlog import read_json_object

DEFAULT_BY = "algo"
#: The --help epilog (test/test_cli.py runs or parses each).
EXAMPLES = ("gridnav compare runs/sweeps/planning --by planning_steps --metric steps",
            "gridnav compare runs/ --by algo,seed --window 20 --out runs/compare")
DEFAULT_METRIC = "return"
DEFAULT_WINDOW = 10
DEFAULT_OUT = "."
#: --by keys read from summary.json before config.json (the run's identity as the summary names it).
SUMMARY_FIRST = ("world", "algo", "algorithm", "seed")
#: Other names of a --by key (the ROS trainer's config.json says ``algorithm``).
ALIASES = {"algo": ("algorithm",), "algorithm": ("algo",)}
#: The table's columns after the group's: (CSV name, markdown header).
COLUMNS = (
    ("runs", "runs"),
    ("episodes", "episodes"),
    ("converged", "converged"),
    ("convergence_episode", "convergence episode (IQM [95 % CI])"),
    ("final_mean_return", "final mean return [95 % CI]"),
    ("success_rate", "success rate [95 % CI]"),
    ("greedy_steps", "greedy path length"),
    ("optimal_steps", "optimal path length"),
    ("greedy_optimal", "greedy optimal"),
    ("eval_return", "greedy evaluation return [95 % CI]"),
    ("eval_steps", "greedy evaluation steps [95 % CI]"),
    ("wall_time_s", "training time [s] [95 % CI]"),
)
#: The columns that are an estimate with its interval (compare.csv adds ``_low`` and ``_high``).
ESTIMATES = ("convergence_episode", "final_mean_return", "success_rate", "greedy_steps", "eval_return",
             "eval_steps", "wall_time_s")
#: The columns of runs that end with a greedy evaluation (``summary.json``'s ``eval``: Gymnasium ``--env``
#: runs and the arena, where the steps are the survival time): left out of a table where no run has one.
EVAL_COLUMNS = ("eval_return", "eval_steps")


@dataclass
class Run:
    """One run folder: its summary, its configuration (``{}`` if it has no config.json)."""

    path: Path
    summary: dict[str, Any]
    config: dict[str, Any]

    def lookup(self, key: str) -> tuple[bool, Any]:
        """``(found, value)`` of ``key`` in the config, then the summary (``a.b``: key b of mapping a).

        ``world``, ``algo`` and ``seed`` come from the summary first: it names what was
        trained (a Gymnasium ``--env`` is the summary's world, not the config's).
        """
        sources = (self.summary, self.config) if key in SUMMARY_FIRST else (self.config, self.summary)
        for source in sources:
            for name in (key, *ALIASES.get(key, ())):
                found, value = _dig(source, name)
                if found:
                    return True, value
        return False, None


@dataclass
class Group:
    """The runs of one value of the --by key(s), and their figures."""

    label: str
    values: tuple[Any, ...]
    runs: list[Run]
    curves: np.ndarray | None = None             # (runs, episodes): the metric per episode, raw
    figures: dict[str, Any] = field(default_factory=dict)


@dataclass
class Comparison:
    """What ``gridnav compare`` found and wrote."""

    keys: list[str]
    metric: str
    groups: list[Group]
    table: str
    files: list[Path]
    notes: list[str]


def _dig(source: dict[str, Any], key: str) -> tuple[bool, Any]:
    if key in source:
        return True, source[key]
    head, dot, rest = key.partition(".")
    if dot and isinstance(source.get(head), dict):
        return _dig(source[head], rest)
    return False, None


def is_run_dir(path: Path) -> bool:
    """Whether ``path`` is a finished run folder (``episodes.jsonl`` and ``summary.json``)."""
    return (path / "episodes.jsonl").is_file() and (path / "summary.json").is_file()


def load_run(path: Path) -> Run:
    """The run in ``path`` (its summary.json and config.json)."""
    config = read_json_object(path / "config.json") if (path / "config.json").is_file() else {}
    return Run(path, read_json_object(path / "summary.json"), config)


def find_runs(paths: Sequence[str | Path], notes: list[str] | None = None) -> list[Run]:
    """The runs of ``paths``: each a run folder, or a folder searched (recursively) for run folders.

    A run found twice counts once; the runs under a folder come in path order.  A
    folder under a searched one with ``episodes.jsonl`` but no ``summary.json`` (a run
    still going, or killed) is left out, with a note.
    """
    if not paths:
        raise ConfigError("no runs to compare: give run folders (or folders holding them)")
    found: list[Path] = []
    for arg in paths:
        path = Path(arg)
        if not path.exists():
            raise ConfigError(f"{str(arg)!r} does not exist")
        if not path.is_dir():
            raise ConfigError(f"{str(arg)!r} is not a folder (give a run folder or a folder holding run folders)")
        if is_run_dir(path):
            found.append(path)
            continue
        if (path / "episodes.jsonl").is_file():
            raise ConfigError(f"{str(arg)!r} has no summary.json: the run has not finished "
                              "(resume it with gridnav train --resume)")
        inside = []
        for root, dirs, _ in os.walk(path):
            dirs.sort()
            here = Path(root)
            if is_run_dir(here):
                inside.append(here)
                dirs[:] = []                # a run folder's subfolders are its own
            elif (here / "episodes.jsonl").is_file() and notes is not None:
                notes.append(f"left out {str(here)!r}: no summary.json (an unfinished run)")
        if not inside:
            raise ConfigError(f"{str(arg)!r} is not a run folder (no episodes.jsonl and summary.json) "
                              "and holds none")
        found.extend(inside)
    seen, runs = set(), []
    for path in found:
        key = path.resolve()
        if key not in seen:
            seen.add(key)
            runs.append(load_run(path))
    return runs


def parse_keys(by: str) -> list[str]:
    """The --by keys: one, or several separated by commas."""
    keys = [k.strip() for k in str(by).split(",")]
    if not all(keys):
        raise ConfigError(f"--by {by!r}: an empty key")
    return keys


def _label(value: Any) -> str:
    return value if isinstance(value, str) else json.dumps(value, default=str)


def _order(values: tuple[Any, ...]) -> tuple:
    def one(v):
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return (0, float(v), "")
        return (1, 0.0, _label(v))

    return tuple(one(v) for v in values)


def group_runs(runs: Iterable[Run], keys: Sequence[str]) -> list[Group]:
    """The runs grouped by their values of ``keys`` (numbers in numeric order, then text)."""
    groups: dict[str, Group] = {}
    for run in runs:
        values = []
        for key in keys:
            ok, value = run.lookup(key)
            if not ok:
                raise ConfigError(f"--by {key}: the run {str(run.path)!r} has no {key!r} "
                                  "(in config.json or summary.json)")
            values.append(value)
        key = json.dumps(values, sort_keys=True, default=str)     # 1 and "1" are two groups
        label = ", ".join(_label(v) for v in values)
        groups.setdefault(key, Group(label, tuple(values), [])).runs.append(run)
    return sorted(groups.values(), key=lambda g: _order(g.values))


def _number(value: Any) -> float:
    if value is None:
        return math.nan
    return float(value)


def numeric_fields(record: dict[str, Any]) -> list[str]:
    """The fields of an episode record that are numbers (or bools, or null)."""
    return sorted(k for k, v in record.items() if v is None or isinstance(v, (bool, int, float)))


def load_curve(run: Run, metric: str) -> np.ndarray:
    """``metric`` per episode of ``run`` (episodes.jsonl, streamed: 8 bytes an episode; a bool as 0/1, null as NaN)."""
    from .core.records.runlog import iter_records

    records = iter_records(run.path / "episodes.jsonl")
    first = next(records, None)
    if first is None:
        raise ConfigError(f"{str(run.path)!r}: episodes.jsonl holds no episodes")
    if metric not in first:
        raise ConfigError(f"--metric {metric}: not a field of the episode records of {str(run.path)!r} "
                          f"(choose from {', '.join(numeric_fields(first))})")
    try:
        return np.fromiter((_number(r.get(metric)) for r in itertools.chain([first], records)), dtype=np.float64)
    except ConfigError:
        raise                           # a line of the file that is no record (iter_records names it)
    except (TypeError, ValueError):
        raise ConfigError(f"--metric {metric}: not a number in the episode records of {str(run.path)!r} "
                          f"(choose from {', '.join(numeric_fields(first))})") from None


def _span(values: list[Any]) -> Any:
    """One value if all agree, ``low–high`` if they differ, None if none exist."""
    got = sorted({v for v in values if v is not None}, key=lambda v: (isinstance(v, str), v))
    if not got:
        return None
    return got[0] if len(got) == 1 else f"{got[0]}–{got[-1]}"


def group_figures(runs: Sequence[Run], confidence: float = DEFAULT_CONFIDENCE, resamples: int = DEFAULT_RESAMPLES,
                  seed: int = DEFAULT_SEED) -> dict[str, Any]:
    """The figures of a group's row (docs/compare.md defines each) from its runs' summaries."""
    def col(key):           # a figure that is not a number (an edited summary) counts as missing
        return [v if isinstance(v, (int, float)) and not isinstance(v, bool) else None
                for v in (_dig(r.summary, key)[1] for r in runs)]

    def est(key, statistic="mean"):
        return estimate(col(key), statistic, confidence, resamples, seed)

    conv = col("convergence_episode")
    greedy = col("greedy_steps")
    gaps = col("greedy_gap")
    return {
        "runs": len(runs),
        "episodes": _span(col("episodes")),
        "converged": sum(v is not None for v in conv),
        "convergence_episode": est("convergence_episode", "iqm"),
        "final_mean_return": est("final_mean_return"),
        "success_rate": est("success_rate"),
        "greedy_steps": est("greedy_steps"),
        "greedy_reached": sum(v is not None for v in greedy),
        "optimal_steps": _span(col("optimal_steps")),
        "greedy_optimal": sum(g == 0 for g in gaps if g is not None),
        "optimum_known": sum(g is not None for g in gaps),
        "eval_return": est("eval.mean_return"),
        "eval_steps": est("eval.mean_steps"),
        "wall_time_s": est("wall_time_s"),
    }


def fmt_estimate(e: Estimate | None) -> str:
    """``value [low, high]`` (a single run: ``value``; no value: ``—``)."""
    from .core.records.report import fmt

    if e is None:
        return "—"
    if e.n == 1:
        return fmt(e.value)
    return f"{fmt(e.value)} [{fmt(e.low)}, {fmt(e.high)}]"


def row_cells(f: dict[str, Any]) -> list[str]:
    """The markdown cells of a group's figures (after the group's own cell)."""
    from .core.records.report import fmt

    n = f["runs"]
    greedy = "—" if f["greedy_steps"] is None else fmt(f["greedy_steps"].value)
    if f["greedy_reached"] < n:
        greedy += f" ({f['greedy_reached']}/{n} reach the goal)"
    return [
        str(n),
        fmt(f["episodes"]),
        f"{f['converged']}/{n}",
        fmt_estimate(f["convergence_episode"]),
        fmt_estimate(f["final_mean_return"]),
        fmt_estimate(f["success_rate"]),
        greedy,
        fmt(f["optimal_steps"]),
        f"{f['greedy_optimal']}/{n}" if f["optimum_known"] else "—",
        fmt_estimate(f["eval_return"]),
        fmt_estimate(f["eval_steps"]),
        fmt_estimate(f["wall_time_s"]),
    ]


#: The columns that need an exact optimum (a grid world, a Gymnasium model): left out of a table where no
#: run has one (arenas, CartPole), rather than shown empty.
OPTIMUM_COLUMNS = ("converged", "convergence_episode", "greedy_steps", "optimal_steps", "greedy_optimal")


def markdown_table(keys: Sequence[str], groups: Sequence[Group]) -> str:
    """The comparison table: a row per group, the columns of :data:`COLUMNS` (without
    :data:`OPTIMUM_COLUMNS` where no run was scored against an optimum, and each of :data:`EVAL_COLUMNS`
    only where a run has it).
    """
    scored = any(g.figures["optimum_known"] or g.figures["converged"] for g in groups)
    evaluated = {name for name in EVAL_COLUMNS if any(g.figures[name] is not None for g in groups)}
    keep = [i for i, (name, _) in enumerate(COLUMNS) if (scored or name not in OPTIMUM_COLUMNS)
            and (name in evaluated or name not in EVAL_COLUMNS)]
    headers = [", ".join(keys)] + [COLUMNS[i][1] for i in keep]
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    for g in groups:
        cells = row_cells(g.figures)
        lines.append("| " + " | ".join([g.label.replace("|", "\\|")] + [cells[i] for i in keep]) + " |")
    return "\n".join(lines)


def _csv_row(keys: Sequence[str], g: Group) -> dict[str, Any]:
    row: dict[str, Any] = {"group": g.label}
    row.update({_key_column(k): _label(v) if not isinstance(v, (int, float)) or isinstance(v, bool) else v
                for k, v in zip(keys, g.values)})
    f = g.figures
    for name, _ in COLUMNS:
        value = f[name]
        if isinstance(value, Estimate) or (value is None and name in ESTIMATES):
            row[name] = None if value is None else value.value
            row[f"{name}_low"] = None if value is None else value.low
            row[f"{name}_high"] = None if value is None else value.high
        else:
            row[name] = value
    if not f["optimum_known"]:
        row["greedy_optimal"] = None
    row["greedy_reached"] = f["greedy_reached"]
    return row


def _key_column(key: str) -> str:
    """The compare.csv column of a --by key: the key, or ``by_<key>`` where a figure has that name."""
    taken = {"group", "greedy_reached"} | {n for n, _ in COLUMNS}
    taken |= {f"{n}_{end}" for n in ESTIMATES for end in ("low", "high")}
    return f"by_{key}" if key in taken else key


def csv_fields(keys: Sequence[str]) -> list[str]:
    """The columns of compare.csv."""
    out = ["group", *[_key_column(k) for k in keys]]
    for name, _ in COLUMNS:
        out.append(name)
        if name in ESTIMATES:
            out += [f"{name}_low", f"{name}_high"]
    return out + ["greedy_reached"]


def write_csv(path: Path, keys: Sequence[str], groups: Sequence[Group]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=csv_fields(keys), extrasaction="ignore")
        w.writeheader()
        for g in groups:
            w.writerow({k: ("" if v is None else v) for k, v in _csv_row(keys, g).items()})


def _check_options(window: int, confidence: float, resamples: int) -> None:
    if window < 1:
        raise ConfigError(f"--window {window} must be at least 1")
    if not 0.0 < confidence < 1.0:
        raise ConfigError(f"--confidence {confidence} must lie in (0, 1)")
    if resamples < 1:
        raise ConfigError(f"--resamples {resamples} must be at least 1")


def _out_dir(out: str | Path) -> Path:
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"--out {str(out)!r} is a file")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out {str(out)!r}: cannot create the folder: {exc.strerror or exc}") from None
    return path


def compare(paths: Sequence[str | Path], by: str = DEFAULT_BY, metric: str = DEFAULT_METRIC,
            window: int = DEFAULT_WINDOW, out: str | Path = DEFAULT_OUT, plot: bool = True,
            confidence: float = DEFAULT_CONFIDENCE, resamples: int = DEFAULT_RESAMPLES, seed: int = DEFAULT_SEED,
            title: str | None = None) -> Comparison:
    """Group the runs of ``paths`` by ``by``, write compare.md/.csv, compare_curves.csv and (``plot``) compare.png."""
    from .core.records.report import curve_bands, plot_curves

    _check_options(window, confidence, resamples)
    keys = parse_keys(by)
    notes: list[str] = []
    runs = find_runs(paths, notes)
    groups = group_runs(runs, keys)
    for g in groups:
        curves = [load_curve(r, metric) for r in g.runs]
        length = min(len(c) for c in curves)
        if any(len(c) != length for c in curves):
            notes.append(f"group {g.label}: runs of {min(map(len, curves))}–{max(map(len, curves))} episodes; "
                         f"the curve stops at {length}")
        g.curves = np.stack([c[:length] for c in curves])
        g.figures = group_figures(g.runs, confidence, resamples, seed)
    out_dir = _out_dir(out)
    table = markdown_table(keys, groups)
    names = {g.label: f"{g.label} (n={len(g.runs)})" for g in groups}
    curves = {names[g.label]: g.curves for g in groups}
    bands = curve_bands(curves, window, confidence, resamples, seed)
    files = [out_dir / "compare.csv", out_dir / "compare_curves.csv", out_dir / "compare.md"]
    write_csv(files[0], keys, groups)
    with open(files[1], "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["group", "episode", "runs", "mean", "low", "high"])
        for g in groups:
            mean, lo, hi = bands[names[g.label]]
            for i in range(mean.shape[0]):
                w.writerow([g.label, i + 1, len(g.runs)] + ["" if math.isnan(v) else repr(float(v))
                                                            for v in (mean[i], lo[i], hi[i])])
    worlds = sorted({str(r.summary.get("world")) for r in runs})
    title = title or f"{metric} by {', '.join(keys)}" + (f" ({worlds[0]})" if len(worlds) == 1 else "")
    if plot:
        optimal = {r.summary.get("optimal_steps") for r in runs}
        hlines = {f"optimal ({optimal_steps})": optimal_steps for optimal_steps in optimal
                  if optimal_steps is not None and len(optimal) == 1 and metric in ("steps", "greedy_steps")}
        files.append(plot_curves(out_dir / "compare.png", curves, ylabel=metric, title=title, window=window,
                                 hlines=hlines, confidence=confidence, resamples=resamples, seed=seed,
                                 figsize=(8, 4.5), dpi=100, bands=bands))
    files[2].write_text(_markdown(title, keys, metric, window, confidence, resamples, seed, groups, table,
                                  plot, notes))
    return Comparison(keys, metric, groups, table, files, notes)


def _markdown(title: str, keys: Sequence[str], metric: str, window: int, confidence: float, resamples: int,
              seed: int, groups: Sequence[Group], table: str, plot: bool, notes: Sequence[str]) -> str:
    n = sum(len(g.runs) for g in groups)
    most = max(k for k in range(1, 8) if is_exact(k, resamples))
    exact = f"all n^n draws for groups of up to {most} runs" if most > 1 else "none exact"
    parts = [f"# Comparing {n} runs by {', '.join(keys)}\n", table + "\n",
             f"Figures per group across its runs, from each run's summary.json; [a, b]: the "
             f"{confidence:.0%} percentile-bootstrap interval ({resamples} resamples, seed {seed}; "
             f"{exact}); convergence episode: interquartile mean over the runs that converged. "
             f"Definitions: docs/compare.md in gridnav_ros.\n"]
    if plot:
        parts.append(f"![{title}](compare.png)\n\n*{metric} per episode: the mean over each group's runs "
                     f"(each smoothed over {window} episodes first) and its {confidence:.0%} bootstrap band.*\n")
    parts.append("## Runs\n")
    for g in groups:
        parts.append(f"- **{g.label}** ({len(g.runs)}): " + ", ".join(f"`{r.path}`" for r in g.runs))
    if notes:
        parts.append("\n## Notes\n")
        parts.extend(f"- {note}" for note in notes)
    return "\n".join(parts) + "\n"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``gridnav compare``'s arguments to its parser."""
    parser.add_argument("runs", nargs="*", metavar="RUN_DIR",
                        help="run folders (gridnav train's), or folders holding them (a sweep, runs/)")
    parser.add_argument("--by", default=DEFAULT_BY,
                        help="group by this key of config.json / summary.json: algo (default), seed, world, "
                             "alpha, planning_steps, pg.lr, ...; several: algo,alpha")
    parser.add_argument("--metric", default=DEFAULT_METRIC,
                        help="the per-episode field to plot: return (default), steps, success, collisions, "
                             "epsilon, greedy_steps, mean_return, success_rate, ...")
    parser.add_argument("--window", type=int, default=DEFAULT_WINDOW, metavar="N",
                        help=f"smooth each run's curve over N episodes (trailing mean; default {DEFAULT_WINDOW}, "
                             "1: raw)")
    parser.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                        help="write compare.md, compare.csv, compare_curves.csv and compare.png here (default: the "
                             "current folder; the files are replaced)")
    parser.add_argument("--no-plot", dest="plot", action="store_false", help="write no compare.png")
    parser.add_argument("--title", help="the figure's title")
    g = parser.add_argument_group("bootstrap")
    g.add_argument("--confidence", type=float, default=DEFAULT_CONFIDENCE,
                   help=f"of the intervals and bands (default {DEFAULT_CONFIDENCE})")
    g.add_argument("--resamples", type=int, default=DEFAULT_RESAMPLES,
                   help=f"bootstrap resamples (default {DEFAULT_RESAMPLES}; all n^n when fewer)")
    g.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"of the resamples (default {DEFAULT_SEED})")


def run_cli(args: argparse.Namespace) -> int:
    """Carry out ``gridnav compare ...``: the table on stdout, notes and the files written on stderr."""
    result = compare(args.runs, by=args.by, metric=args.metric, window=args.window, out=args.out, plot=args.plot,
                     confidence=args.confidence, resamples=args.resamples, seed=args.seed, title=args.title)
    print(result.table)
    for note in result.notes:
        print(f"gridnav compare: {note}", file=sys.stderr)
    n, k = sum(len(g.runs) for g in result.groups), len(result.groups)
    print(f"gridnav compare: {n} run{'s' * (n != 1)} in {k} group{'s' * (k != 1)}; wrote "
          f"{', '.join(p.name for p in result.files)} in {result.files[0].parent}", file=sys.stderr)
    return 0
