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

"""The run folder: ``episodes.jsonl``, ``episodes.csv``, ``summary.json`` and ``curves.png``.

:class:`RunLogger` appends one record per episode to both episode files, each record one
write, whole or not at all (:class:`~gridnav_ros.core.base.files.LineFile`), so a crash or a full
disk loses nothing already reported; ``finish`` writes the learning-curve plot and, last, the
summary (a folder with ``summary.json`` is a whole run).  Every file replaces a link in the
run folder rather than writing through it; a write that fails (a full disk) is one ConfigError.
``gridnav train`` and the ROS ``trainer_node`` write the same files through it, and with a
TensorBoard folder (``tensorboard``) the same records as TensorBoard scalars
(:class:`~gridnav_ros.core.records.tensorboard.TensorBoardLog`, imported only then).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any, Iterable, Iterator

import numpy as np

from ..base.files import LineFile, atomic_write_text, check_folder_path
from ..base.errors import ConfigError
from ..base.optional import OptionalPart

CSV_FIELDS = ("episode", "steps", "return", "success", "collisions", "epsilon", "wall_time_s",
              "greedy_steps", "greedy_optimal")


def default_run_dir(base: str | Path, world: str, algo: str, seed: int) -> Path:
    """``base/<world>-<algo>-s<seed>-<UTC timestamp>`` (a new folder per run)."""
    stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
    name = f"{Path(world).stem}-{algo}-s{seed}-{stamp}"
    path = Path(base) / name
    n = 1
    while path.exists():
        n += 1
        path = Path(base) / f"{name}-{n}"
    return path


_PLAIN = (int, str, bool, type(None), dict, list)     # taken as they are (a record's nested values are plain)


def _jsonable(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "item"):
        return value.item()
    return value


def _clean(record: dict[str, Any]) -> dict[str, Any]:
    return {k: v if type(v) in _PLAIN else _jsonable(v) for k, v in record.items()}


#: json.dumps(..., separators=(",", ":")) without building an encoder per line
_compact = json.JSONEncoder(separators=(",", ":")).encode


def dumps(record: dict[str, Any]) -> str:
    """One compact JSON line (NaN/inf as null, numpy scalars as numbers)."""
    return _compact(_clean(record))


def _warn(text: str) -> None:
    print(f"gridnav: warning: {text}", file=sys.stderr, flush=True)


class RunLogger:
    """Writes a run folder; use as a context manager or call :meth:`finish`."""

    def __init__(self, out_dir: str | Path, config: dict[str, Any] | None = None,
                 csv_fields: Iterable[str] = CSV_FIELDS, overwrite: bool = False,
                 keep: Iterable[dict[str, Any]] | None = None, tensorboard: str | Path | None = None,
                 curves: bool = True) -> None:
        """A new run folder; with ``keep`` (resuming: records, streamed), the folder's files restart from those
        records (the old files stay in place until all of them are written).

        ``curves``: each record written also goes into a :class:`Curves`, which :meth:`finish` plots
        (without, it reads them back from ``episodes.jsonl``: the same values, as JSON keeps them).

        ``tensorboard`` (default: ``config["tensorboard"]``; None or '': none) is a folder of
        TensorBoard runs: the records also go, as scalars, to its subfolder named like the run folder.
        """
        self.dir = Path(out_dir)
        if keep is None:
            check_run_dir(self.dir, overwrite)
        if tensorboard is None:
            tensorboard = (config or {}).get("tensorboard")
        self.tensorboard = None
        # an optional part: a writer that fails is switched off, the run goes on
        self.tensorboard_part = OptionalPart("TensorBoard logging", _warn)
        if tensorboard:
            from .tensorboard import check_tensorboard_dir

            check_tensorboard_dir(tensorboard)      # before the run folder is made
        self.episodes = 0
        self.curves = Curves() if curves else None
        self._jsonl = self._csv_file = None
        self._row = io.StringIO()        # one CSV row at a time, written as one line
        self._fields = tuple(csv_fields)
        self._csv = csv.writer(self._row)     # DictWriter's rows (missing fields empty, others left out), faster
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
            self._jsonl = LineFile(self.dir / "episodes.jsonl")
            self._csv_file = LineFile(self.dir / "episodes.csv")
            self._csv_file.write(self._csv_line(None))
            if config is not None:
                write_json(self.dir / "config.json", config)
            if tensorboard:
                from .tensorboard import TensorBoardLog

                algo = (config or {}).get("algo") or (config or {}).get("algorithm")
                try:
                    self.tensorboard = TensorBoardLog(tensorboard, self.dir.name, algo=algo,
                                                      resume=keep is not None, overwrite=overwrite)
                except ImportError as exc:      # the package is there but does not import
                    self.tensorboard_part.switch_off(f"{type(exc).__name__}: {exc}")
            for record in keep or ():
                self._write(record)
                self._to_tensorboard("replay", record)
            self._jsonl.commit()
            self._csv_file.commit()
        except BaseException as exc:
            self.close()
            if isinstance(exc, OSError):
                raise self._error(exc) from None
            raise

    def _error(self, exc: OSError, what: str = "") -> ConfigError:
        """The one line of a write that failed (a full disk, a quota, an I/O error)."""
        return ConfigError(f"cannot write the run folder {str(self.dir)!r}: {exc.strerror or exc}{what}")

    def _csv_line(self, row: dict[str, Any] | None) -> str:
        self._row.seek(0)
        self._row.truncate()
        self._csv.writerow(self._fields if row is None else [row.get(f, "") for f in self._fields])
        return self._row.getvalue()

    def write(self, record: dict[str, Any]) -> None:
        """Append one episode record (and log its TensorBoard scalars)."""
        try:
            self._write(record)
        except OSError as exc:
            raise self._error(exc, f" (at the record of episode {record.get('episode')}: the {self.episodes} "
                                   "before it are whole)") from None
        self._to_tensorboard("write", record)

    def _to_tensorboard(self, method: str, *args: Any) -> None:
        if self.tensorboard is not None:
            self.tensorboard_part.call(getattr(self.tensorboard, method), *args)

    def _write(self, record: dict[str, Any]) -> None:
        clean = _clean(record)        # once, for both files
        self._jsonl.write(_compact(clean) + "\n")
        self._csv_file.write(self._csv_line(clean))
        self.episodes += 1
        if self.curves is not None:
            self.curves.add(clean)

    def finish(self, summary: dict[str, Any], plot: bool = True) -> None:
        """Close the episode files, write (``plot``) ``curves.png`` and, last, ``summary.json``.

        The records are not kept in memory (a long run would grow without bound): the plot is of
        the bounded :class:`Curves` they went into, or else of ``episodes.jsonl`` streamed back into one.
        """
        self.close()
        try:
            if plot and self.episodes:
                records = self.curves if self.curves is not None else iter_records(self.dir / "episodes.jsonl")
                plot_curves(records, self.dir / "curves.png",
                            title=f"{summary.get('world', '')} {summary.get('algo', '')}".strip())
            write_json(self.dir / "summary.json", summary)
        except OSError as exc:
            raise self._error(exc) from None

    def finish_with_policy(self, summary: dict[str, Any], agent, name: str, plot: bool = True) -> None:
        """Save ``agent``'s policy as ``name`` in the run folder, name it and the folder in ``summary``,
        then :meth:`finish`.
        """
        policy = self.dir / name
        try:
            agent.save(policy)
        except OSError as exc:
            raise self._error(exc) from None
        summary["policy"] = str(policy)
        summary["run_dir"] = str(self.dir)
        self.finish(summary, plot=plot)

    def close(self) -> None:
        for fh in (self._jsonl, self._csv_file):
            if fh is not None:
                fh.close()
        self._to_tensorboard("close")

    def __enter__(self) -> "RunLogger":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def check_run_dir(path: str | Path, overwrite: bool = False) -> None:
    """Refuse a run folder that cannot take a new run (ConfigError, one line).

    A file, a folder below a file, or an earlier run's ``episodes.jsonl`` (unless ``overwrite``).
    """
    path = Path(path)
    try:
        check_folder_path(path, "run folder")
        held = os.path.lexists(path / "episodes.jsonl")        # a link too (it is replaced, never followed)
    except OSError as exc:          # e.g. a name too long
        raise ConfigError(f"run folder {str(path)!r} cannot be used: {exc.strerror or exc}") from None
    if not overwrite and held:
        raise ConfigError(f"run folder {str(path)!r} already holds a run (episodes.jsonl): "
                          "choose a new folder, or overwrite it (gridnav train --overwrite)")


def read_run_config(run_dir: str | Path) -> dict[str, Any]:
    """A run folder's ``config.json`` (the run's settings as given): ConfigError, one line naming the folder,
    where there is none or it is not a JSON mapping.
    """
    path = Path(run_dir) / "config.json"
    if not path.is_file():
        raise ConfigError(f"{run_dir}: no config.json there (not a gridnav run folder)")
    return read_json_object(path)


def read_json_object(path: str | Path) -> dict[str, Any]:
    """A JSON file that holds an object (a run's ``config.json`` or ``summary.json``): ConfigError, one
    line naming the file, where it cannot be read, is not JSON or holds something else.
    """
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{str(path)!r} cannot be read as JSON: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{str(path)!r} is not a JSON object")
    return data


def iter_records(path: str | Path) -> Iterator[dict[str, Any]]:
    """The records of an ``episodes.jsonl``, one at a time: a torn last line (from a crash) is skipped, any
    other line that is no JSON object is a ConfigError naming the file and the line.
    """
    bad = None
    with open(path, "rb") as fh:
        for number, line in enumerate(fh, 1):
            if bad is not None:
                raise ConfigError(f"{str(path)!r} line {bad} is not a JSON record")
            try:
                record = json.loads(line)           # bytes: a line that is not UTF-8 is a ValueError too
            except ValueError:
                record = None
            if isinstance(record, dict):
                yield record
            else:
                bad = number


def kept_records(path: str | Path, last: float = math.inf) -> Iterator[dict[str, Any]]:
    """The records of episodes 1..``last`` of an ``episodes.jsonl`` (none if there is none), streamed: what a
    resumed run keeps.  ConfigError (one line) unless they are episodes 1, 2, 3, ... in order.
    """
    path = Path(path)
    n = 0
    for r in iter_records(path) if path.is_file() else ():
        if r.get("episode", 0) <= last:
            n += 1
            if r.get("episode") != n:
                raise ConfigError(f"{str(path)!r} does not hold episodes 1..{n} in order (episode "
                                  f"{r.get('episode')!r} in place of {n})")
            yield r


def read_records(path: str | Path) -> list[dict[str, Any]]:
    """The records of an ``episodes.jsonl`` as a list (:func:`iter_records`)."""
    return list(iter_records(path))


def write_json(path: str | Path, data: dict[str, Any]) -> None:
    """Write JSON atomically (:func:`~gridnav_ros.core.base.files.atomic_write_text`)."""
    atomic_write_text(path, json.dumps({k: _jsonable(v) for k, v in data.items()}, indent=2) + "\n")


def preload_plot() -> None:
    """Import what :func:`plot_curves` draws with, where Pillow is installed (a node does it at start,
    not in the stop that ``ros2 launch`` times).
    """
    try:
        from PIL import Image, ImageDraw, ImageFont  # noqa: F401
    except ImportError:
        pass


CURVES = ("steps", "return", "epsilon", "loss")
"""The record fields :func:`plot_curves` draws: steps, return, and ε (an ε-greedy agent) or else the loss."""


class Curves:
    """The curves of :func:`plot_curves`, fed one record at a time, at a size that does not grow with the run.

    Up to ``bins`` bins of consecutive episodes, each with the mean, min and max of each
    :data:`CURVES` field: one episode a bin while there are at most ``bins`` episodes, then every
    two neighbours merge into one (as often as the run is long).  A missing value (null) is a gap.
    """

    def __init__(self, bins: int = 1024) -> None:
        if bins < 2 or bins % 2:
            raise ValueError(f"Curves needs an even number of bins, not {bins}")
        self.bins, self.width, self.used = bins, 1, 0         # bins; episodes a full bin holds; bins in use
        self.count = np.zeros(bins)                             # records in each bin
        self.episode = np.zeros(bins)                           # the sum of their episode numbers
        shape = (len(CURVES), bins)
        self.sum, self.numbers = np.zeros(shape), np.zeros(shape)       # of the values that are numbers
        self.low, self.high = np.full(shape, np.inf), np.full(shape, -np.inf)
        self.optimal = None                                     # the first optimal_steps given

    def add(self, record: dict[str, Any]) -> None:
        if not self.used or self.count[self.used - 1] == self.width:
            if self.used == self.bins:
                self._merge()
            self.used += 1
        i = self.used - 1
        self.count[i] += 1
        self.episode[i] += record["episode"]
        for k, key in enumerate(CURVES):
            value = record.get(key)
            if value is not None:
                self.sum[k, i] += value
                self.numbers[k, i] += 1
                self.low[k, i] = min(self.low[k, i], value)
                self.high[k, i] = max(self.high[k, i], value)
        if not self.optimal and record.get("optimal_steps"):
            self.optimal = record["optimal_steps"]

    def _merge(self) -> None:
        half = self.bins // 2
        for a, pair, empty in ((self.count, np.add, 0), (self.episode, np.add, 0), (self.sum, np.add, 0),
                               (self.numbers, np.add, 0), (self.low, np.minimum, np.inf),
                               (self.high, np.maximum, -np.inf)):
            a[..., :half] = pair(a[..., 0::2], a[..., 1::2])
            a[..., half:] = empty
        self.used, self.width = half, 2 * self.width

    def series(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(episode, mean, low, high)``: each bin's mean episode, and per curve (rows as :data:`CURVES`)
        its mean, min and max (NaN where it has no value).
        """
        n = self.used
        numbers = self.numbers[:, :n]
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = self.sum[:, :n] / numbers
        missing = numbers == 0
        return (self.episode[:n] / self.count[:n], mean, np.where(missing, np.nan, self.low[:, :n]),
                np.where(missing, np.nan, self.high[:, :n]))


def plot_curves(records: Iterable[dict[str, Any]] | Curves, path: str | Path, title: str = ""):
    """Steps, return and ε per episode, stacked, as a PNG (atomic); returns the drawn
    :class:`~gridnav_ros.core.records.chart.Chart`.  An agent whose ε is 0 throughout (the policy
    agents) gets its last update's loss in the third panel instead.

    ``records`` are streamed into a :class:`Curves` (or given as one): up to its number of bins
    each episode is drawn as it is; a longer run is drawn as the mean of each bin with its
    min-max band.  Drawn with Pillow (:mod:`~gridnav_ros.core.records.chart`): milliseconds, where
    matplotlib's import alone was most of a short run's time.
    """
    from .chart import Chart, Panel, draw

    curves = records
    if not isinstance(curves, Curves):
        curves = Curves()
        for r in records:
            curves.add(r)
    ep, mean, low, high = curves.series()
    panels = [(0, "steps per episode"), (1, "return"), (2, "ε")]
    eps, loss = mean[2][np.isfinite(mean[2])], mean[3][np.isfinite(mean[3])]
    if not np.any(eps) and loss.size:
        panels[2] = (3, "loss (last update)")
    banded = curves.width > 1
    chart = Chart(ep, [Panel(label, mean[k], low[k] if banded else None, high[k] if banded else None)
                       for k, label in panels], title=title, xlabel="episode")
    if curves.optimal:
        chart.panels[0].hline, chart.panels[0].hline_label = curves.optimal, f"optimal ({curves.optimal})"
    return draw(chart, path)
