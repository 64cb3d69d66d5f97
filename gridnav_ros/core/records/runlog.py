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

:class:`RunLogger` appends one record per episode to both episode files and
flushes them at once, so a crash loses nothing already reported; ``finish``
writes the summary and the learning-curve plot.  ``gridnav train`` and the
ROS ``trainer_node`` write the same files through it, and with a TensorBoard
folder (``tensorboard``) the same records as TensorBoard scalars
(:class:`~gridnav_ros.core.records.tensorboard.TensorBoardLog`, imported only then).
"""

from __future__ import annotations

import csv
import json
import math
import time
from pathlib import Path
from typing import Any, Iterable

from ..base.files import atomic_write_text, check_folder_path
from ..base.errors import ConfigError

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


def _jsonable(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "item"):
        return value.item()
    return value


def _clean(record: dict[str, Any]) -> dict[str, Any]:
    return {k: _jsonable(v) for k, v in record.items()}


def _compact(clean: dict[str, Any]) -> str:
    return json.dumps(clean, separators=(",", ":"))


def dumps(record: dict[str, Any]) -> str:
    """One compact JSON line (NaN/inf as null, numpy scalars as numbers)."""
    return _compact(_clean(record))


class RunLogger:
    """Writes a run folder; use as a context manager or call :meth:`finish`."""

    def __init__(self, out_dir: str | Path, config: dict[str, Any] | None = None,
                 csv_fields: Iterable[str] = CSV_FIELDS, overwrite: bool = False,
                 keep: list[dict[str, Any]] | None = None, tensorboard: str | Path | None = None) -> None:
        """A new run folder; with ``keep`` (resuming), the folder's files restart from those records.

        ``tensorboard`` (default: ``config["tensorboard"]``; None or '': none) is a folder of
        TensorBoard runs: the records also go, as scalars, to its subfolder named like the run folder.
        """
        self.dir = Path(out_dir)
        if keep is None:
            check_run_dir(self.dir, overwrite)
        if tensorboard is None:
            tensorboard = (config or {}).get("tensorboard")
        self.tensorboard = None
        if tensorboard:
            from .tensorboard import check_tensorboard_dir

            check_tensorboard_dir(tensorboard)      # before the run folder is made
        self.episodes = 0
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
            self._jsonl = open(self.dir / "episodes.jsonl", "w")
            self._csv_file = open(self.dir / "episodes.csv", "w", newline="")
        except OSError as exc:
            raise ConfigError(f"cannot write the run folder {str(self.dir)!r}: {exc.strerror or exc}") from None
        self._csv = csv.DictWriter(self._csv_file, fieldnames=list(csv_fields), extrasaction="ignore")
        self._csv.writeheader()
        if config is not None:
            write_json(self.dir / "config.json", config)
        if tensorboard:
            from .tensorboard import TensorBoardLog

            algo = (config or {}).get("algo") or (config or {}).get("algorithm")
            self.tensorboard = TensorBoardLog(tensorboard, self.dir.name, algo=algo, resume=keep is not None,
                                              overwrite=overwrite)
        for record in keep or ():
            self._write(record)
            if self.tensorboard is not None:
                self.tensorboard.replay(record)

    def write(self, record: dict[str, Any]) -> None:
        """Append one episode record (and log its TensorBoard scalars)."""
        self._write(record)
        if self.tensorboard is not None:
            self.tensorboard.write(record)

    def _write(self, record: dict[str, Any]) -> None:
        self.episodes += 1
        clean = _clean(record)        # once, for both files
        self._jsonl.write(_compact(clean) + "\n")
        self._jsonl.flush()
        self._csv.writerow(clean)
        self._csv_file.flush()

    def finish(self, summary: dict[str, Any], plot: bool = True) -> None:
        """Close the episode files, write ``summary.json`` and (``plot``) ``curves.png``.

        The records are not kept in memory (a long run would grow without bound):
        the plot reads them back from ``episodes.jsonl``.
        """
        self.close()
        write_json(self.dir / "summary.json", summary)
        if plot and self.episodes:
            plot_curves(read_records(self.dir / "episodes.jsonl"), self.dir / "curves.png",
                        title=f"{summary.get('world', '')} {summary.get('algo', '')}".strip())

    def finish_with_policy(self, summary: dict[str, Any], agent, name: str, plot: bool = True) -> None:
        """Save ``agent``'s policy as ``name`` in the run folder, name it and the folder in ``summary``,
        then :meth:`finish`.
        """
        policy = self.dir / name
        agent.save(policy)
        summary["policy"] = str(policy)
        summary["run_dir"] = str(self.dir)
        self.finish(summary, plot=plot)

    def close(self) -> None:
        for fh in (self._jsonl, self._csv_file):
            if not fh.closed:
                fh.close()
        if self.tensorboard is not None:
            self.tensorboard.close()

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
        held = (path / "episodes.jsonl").exists()
    except OSError as exc:          # e.g. a name too long
        raise ConfigError(f"run folder {str(path)!r} cannot be used: {exc.strerror or exc}") from None
    if not overwrite and held:
        raise ConfigError(f"run folder {str(path)!r} already holds a run (episodes.jsonl): "
                          "choose a new folder, or overwrite it (gridnav train --overwrite)")


def read_records(path: str | Path) -> list[dict[str, Any]]:
    """The records of an ``episodes.jsonl`` (a torn last line, from a crash, is skipped)."""
    out = []
    with open(path) as fh:
        for line in fh:
            try:
                out.append(json.loads(line))
            except ValueError:
                continue
    return out


def write_json(path: str | Path, data: dict[str, Any]) -> None:
    """Write JSON atomically (:func:`~gridnav_ros.core.base.files.atomic_write_text`)."""
    atomic_write_text(path, json.dumps({k: _jsonable(v) for k, v in data.items()}, indent=2) + "\n")


def plot_curves(records: list[dict[str, Any]], path: str | Path, title: str = "") -> None:
    """Steps, return and ε per episode, stacked, as a PNG.

    matplotlib is imported here, only when a plot is written (its import is most of a short
    run's time: ``plot: false`` / ``gridnav train --no-plot`` skips it).  The figure is drawn
    without pyplot (no global figure state), with fixed margins (no layout pass) and a fast
    PNG compression.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    ep = [r["episode"] for r in records]
    fig = Figure(figsize=(8, 7))
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True)
    for ax, key, label in zip(axes, ("steps", "return", "epsilon"),
                              ("steps per episode", "return", "ε")):
        ax.plot(ep, [r[key] for r in records], lw=0.8)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    opt = next((r.get("optimal_steps") for r in records if r.get("optimal_steps")), None)
    if opt:
        axes[0].axhline(opt, color="tab:green", ls="--", lw=0.8, label=f"optimal ({opt})")
        axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("episode")
    if title:
        axes[0].set_title(title)
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.07, top=0.95 if title else 0.98, hspace=0.08)
    fig.savefig(path, dpi=100, pil_kwargs={"compress_level": 1})
