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

"""A report: markdown text, tables and PNG plots in a folder (a study's, or ``gridnav compare``'s).

:class:`Report` collects sections while a study runs and writes
``report.md`` at the end; every plot is a PNG next to it, drawn with
matplotlib's Agg backend (no display needed).  Learning curves are
:func:`plot_curves`: the mean over seeds and its 95 % bootstrap band
(:mod:`.stats`), the figure ``gridnav compare`` draws too; :func:`fmt` writes
the table cells of both.  Paths over a grid map are :meth:`Report.plot_paths`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from .stats import DEFAULT_CONFIDENCE, DEFAULT_RESAMPLES, DEFAULT_SEED, bootstrap_band


def fmt(value: Any, digits: int = 3) -> str:
    """A number (or None, a bool, a string) as a short table cell."""
    if value is None:
        return "—"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not math.isfinite(v):
            return "diverged" if math.isnan(v) else ("∞" if v > 0 else "−∞")
        if v != 0 and (abs(v) >= 10 ** 6 or abs(v) < 10 ** -digits):
            return f"{v:.{digits}g}"
        if abs(v) >= 100:
            return f"{v:.1f}"
        return f"{v:.{digits}g}" if abs(v) < 1 else f"{v:.{digits}f}".rstrip("0").rstrip(".")
    return str(value)


def mean_std(values: Iterable[float | None], digits: int = 3) -> str:
    """``mean ± std`` over seeds (``k/n`` none when some runs have no value)."""
    vals = list(values)
    got = [float(v) for v in vals if v is not None and not (isinstance(v, float) and math.isnan(v))]
    if not got:
        return "—"
    text = fmt(float(np.mean(got)), digits)
    if len(got) > 1:
        text += f" ± {fmt(float(np.std(got)), digits)}"
    if len(got) < len(vals):
        text += f" ({len(vals) - len(got)}/{len(vals)} none)"
    return text


def mean_or_none(values: Iterable[float | None]) -> float | None:
    got = [float(v) for v in values if v is not None]
    return float(np.mean(got)) if got else None


def cell(value: Any) -> str:
    """A table cell: text as it is, per-seed values (a list, tuple or array) as ``mean ± std``."""
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple, np.ndarray)):
        return mean_std(value)
    return fmt(value)


def smooth(y: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average along the last axis (the first points average what exists)."""
    y = np.asarray(y, dtype=np.float64)
    if window <= 1 or y.shape[-1] < 2:
        return y
    c = np.cumsum(np.insert(y, 0, 0.0, axis=-1), axis=-1)
    n = y.shape[-1]
    idx = np.arange(1, n + 1)
    lo = np.maximum(0, idx - window)
    return (c[..., idx] - c[..., lo]) / (idx - lo)


def curve_bands(curves: Mapping[str, np.ndarray], window: int = 1, confidence: float = DEFAULT_CONFIDENCE,
                resamples: int = DEFAULT_RESAMPLES, seed: int = DEFAULT_SEED,
                ) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """What :func:`plot_curves` draws: per label, ``(mean, low, high)`` over runs of the smoothed rows.

    Each value of ``curves`` is a ``(runs, points)`` array (one row per seed); each
    row is smoothed first (:func:`smooth`, a trailing moving average over
    ``window``), then :func:`~gridnav_ros.core.records.stats.bootstrap_band` gives the mean
    across runs and its pointwise ``confidence`` percentile-bootstrap interval
    (seeded: the same curves give the same band; one run: ``low == high == mean``).
    """
    out = {}
    for label, arr in curves.items():
        ys = smooth(np.atleast_2d(np.asarray(arr, dtype=np.float64)), window)
        out[label] = bootstrap_band(ys, confidence=confidence, resamples=resamples, seed=seed)
    return out


def plot_curves(path: str | Path, curves: Mapping[str, np.ndarray], *, ylabel: str, title: str,
                xlabel: str = "episode", window: int = 1, x: np.ndarray | None = None,
                hlines: Mapping[str, float] | None = None, logy: bool = False,
                ylim: tuple[float, float] | None = None, confidence: float = DEFAULT_CONFIDENCE,
                resamples: int = DEFAULT_RESAMPLES, seed: int = DEFAULT_SEED,
                figsize: tuple[float, float] = (7, 4), dpi: int = 90,
                bands: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None) -> Path:
    """Learning curves as a PNG: per label, the mean over runs (line) and its 95 % bootstrap band.

    The line and band are :func:`curve_bands` of ``curves`` (``bands``: that result,
    computed already); a label with one run has no band.  ``hlines`` are dashed
    reference lines (e.g. the optimum).  ``gridnav compare`` and the studies'
    reports draw their curves here.  matplotlib is imported here only, and drawn
    without pyplot (an Agg canvas: no display, no global figure state).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .axes import integer_ticks, plain_log_axis

    if bands is None:
        bands = curve_bands(curves, window, confidence, resamples, seed)
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    for label, arr in curves.items():
        mean, lo, hi = bands[label]
        xs = np.arange(1, mean.shape[0] + 1) if x is None else x
        line, = ax.plot(xs, mean, label=label, lw=1.4)
        if np.atleast_2d(arr).shape[0] > 1:
            ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.15, lw=0)
    for label, y in (hlines or {}).items():
        ax.axhline(y, ls="--", color="k", lw=0.9, alpha=0.7)
        ax.annotate(label, (0.99, y), xycoords=("axes fraction", "data"), ha="right",
                    va="bottom", fontsize=8)
    if logy:
        ax.set_yscale("log")
        plain_log_axis(ax.yaxis)
    if ylim is not None:
        ax.set_ylim(*ylim)
    if x is None or np.issubdtype(np.asarray(x).dtype, np.integer):
        integer_ticks(ax.xaxis)             # episodes, steps: whole numbers
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel + (f" (moving average over {window})" if window > 1 else ""))
    ax.set_title(title)
    ax.grid(alpha=0.3)
    if len(curves) > 1:
        ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    return path


class Report:
    """Markdown sections plus PNG plots, written to ``out_dir/report.md``."""

    def __init__(self, out_dir: str | Path, title: str) -> None:
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.title = title
        self._parts: list[str] = [f"# {title}\n"]
        self.plots: list[Path] = []

    def text(self, markdown: str) -> None:
        self._parts.append(markdown.strip() + "\n")

    def heading(self, text: str, level: int = 2) -> None:
        self._parts.append(f"{'#' * level} {text}\n")

    def table(self, headers: Sequence[str], rows: Iterable[Sequence[Any]], caption: str | None = None) -> None:
        """A markdown table; each cell as :func:`cell` writes it (a row of another width is a bug: ValueError)."""
        lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
        for row in rows:
            if len(row) != len(headers):
                raise ValueError(f"table row {list(row)[:2]}... has {len(row)} cells for {len(headers)} columns")
            lines.append("| " + " | ".join(cell(c) for c in row) + " |")
        if caption:
            lines.append(f"\n*{caption}*")
        self._parts.append("\n".join(lines) + "\n")

    def claim(self, rows: Iterable[Sequence[Any]]) -> None:
        """The seed-versus-here table: (measure, seed's figure, here, optimum)."""
        self.heading("Headline: the seed's figures beside ours")
        self.table(["measure", "seed", "here (mean ± std over seeds)", "optimum"], rows)

    def code(self, text: str) -> None:
        self._parts.append("```\n" + text.rstrip("\n") + "\n```\n")

    def plot_curves(self, filename: str, curves: Mapping[str, np.ndarray], *, ylabel: str,
                    title: str, xlabel: str = "episode", window: int = 1,
                    x: np.ndarray | None = None, hlines: Mapping[str, float] | None = None,
                    logy: bool = False, ylim: tuple[float, float] | None = None,
                    caption: str | None = None) -> Path:
        """:func:`plot_curves` into ``out_dir/filename``, shown in the report (with ``caption``)."""
        path = plot_curves(self.out_dir / filename, curves, ylabel=ylabel, title=title, xlabel=xlabel,
                           window=window, x=x, hlines=hlines, logy=logy, ylim=ylim)
        return self._shown(path, title, caption)

    def plot_paths(self, filename: str, world, paths: Mapping[str, tuple[Sequence[int], bool]], *, title: str,
                   caption: str) -> Path:
        """Paths over grid ``world``'s map side by side, each ``label: (states, reaches the goal)`` a panel
        (:class:`~gridnav_ros.core.worlds.render.GridTrail`'s image), into ``out_dir/filename``; the caption
        ends with each path's length.
        """
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from ..worlds.render import GridTrail

        lengths = {label: f"{len(states) - 1} actions" if reached else "does not reach the goal"
                   for label, (states, reached) in paths.items()}
        fig = Figure(figsize=(3.2 * len(paths), 3.8), layout="constrained")
        FigureCanvasAgg(fig)
        for i, (label, (states, _)) in enumerate(paths.items()):
            trail = GridTrail(world)
            for s in states:
                trail.add(s)
            ax = fig.add_subplot(1, len(paths), i + 1)
            ax.imshow(trail.image(states[-1]))
            ax.set_title(f"{label}\n{lengths[label]}", fontsize=9)
            ax.set_axis_off()
        fig.suptitle(title, fontsize=10)
        fig.savefig(self.out_dir / filename, dpi=90)
        return self._shown(self.out_dir / filename, title,
                           f"{caption}  Lengths: " + "; ".join(f"{k}: {v}" for k, v in lengths.items()) + ".")

    def _shown(self, path: Path, title: str, caption: str | None) -> Path:
        """The figure at ``path`` shown in the report, with ``caption``."""
        self.plots.append(path)
        self._parts.append(f"![{title}]({path.name})\n" + (f"\n*{caption}*\n" if caption else ""))
        return path

    def write(self, results: Mapping[str, Any] | None = None, name: str = "report") -> Path:
        """Write ``<name>.md`` (and ``<name>.json``, or ``results.json`` for a report, with ``results``)."""
        path = self.out_dir / f"{name}.md"
        path.write_text("\n".join(self._parts))
        if results is not None:
            data = self.out_dir / ("results.json" if name == "report" else f"{name}.json")
            data.write_text(json.dumps(_jsonable(results), indent=2) + "\n")
        return path


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    return value
