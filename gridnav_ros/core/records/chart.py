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

"""Line panels stacked over one x axis, drawn with Pillow: a run's ``curves.png`` in milliseconds.

matplotlib's import alone is most of a short run's time (the studies' reports, drawn once after
minutes of training, still use it).  Drawn at twice the size and reduced (antialiased), in
DejaVu Sans where matplotlib's copy of it is installed (found without importing matplotlib),
else Pillow's own font.  The PNG is encoded here (:func:`png_bytes`).
"""

from __future__ import annotations

import math
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..base.files import atomic_open

BLUE, GREEN, GRID, INK = (31, 119, 180), (44, 160, 44), (224, 224, 224), (0, 0, 0)
SCALE = 2                          # drawn at this multiple, then scaled down: antialiased lines and text
FONT_PX = 12
SHOWN = 1e150                      # values beyond are drawn at it


@dataclass
class Panel:
    """One panel: ``y`` over the chart's x (NaN: a gap), an optional ``low``-``high`` band and a
    dashed reference line at ``hline`` named ``hline_label`` in a legend.
    """

    label: str
    y: np.ndarray
    low: np.ndarray | None = None
    high: np.ndarray | None = None
    hline: float | None = None
    hline_label: str = ""
    yticks: list[float] = field(default_factory=list)       # filled in when drawn


@dataclass
class Chart:
    """Panels over ``x``, top to bottom; ``xticks`` whole numbers where ``integer_x``."""

    x: np.ndarray
    panels: list[Panel]
    title: str = ""
    xlabel: str = ""
    integer_x: bool = True
    xticks: list[float] = field(default_factory=list)       # filled in when drawn


def nice_ticks(lo: float, hi: float, count: int = 5, integer: bool = False) -> list[float]:
    """Round ticks (1, 2, 2.5 or 5 times a power of ten apart; whole numbers where ``integer``) within
    ``[lo, hi]``, as close to ``count`` intervals as those steps allow.
    """
    span = hi - lo
    if not span > 0:
        return [lo]
    mag = 10.0 ** math.floor(math.log10(span / count))
    steps = [m * mag for m in (1, 2, 2.5, 5, 10)]
    if integer:
        steps = [st for st in steps if st >= 1 and st == round(st)] or [1.0]
    step = min(steps, key=lambda st: abs(span / st - count))
    first = math.ceil(lo / step - 1e-9)
    return [float((first + i) * step) for i in range(int(math.floor(hi / step + 1e-9)) - first + 1)]


def tick_label(value: float, step: float) -> str:
    """``value`` with the decimals ``step`` needs, a true minus sign, and no ``-0``."""
    if abs(value) >= 1e5:
        text = f"{value:.3g}"
    else:
        digits = max(0, -math.floor(math.log10(step) + 1e-9)) if step > 0 else 0
        if step > 0 and abs(step / 10.0 ** math.floor(math.log10(step) + 1e-9) - 2.5) < 1e-9:
            digits += 1
        text = f"{value:.{digits}f}"
    if text.lstrip("-").strip("0.") == "":
        text = text.lstrip("-")
    return text.replace("-", "\u2212")


def _font(size: int):
    import importlib.util

    from PIL import ImageFont

    spec = importlib.util.find_spec("matplotlib")
    for root in (spec.submodule_search_locations or []) if spec else []:
        path = Path(root) / "mpl-data" / "fonts" / "ttf" / "DejaVuSans.ttf"
        if path.is_file():
            return ImageFont.truetype(str(path), size)
    return ImageFont.load_default(size=size)


def _limits(values: list[np.ndarray], pad: float) -> tuple[float, float]:
    finite = np.concatenate([v[np.isfinite(v)] for v in values]) if values else np.zeros(0)
    if not finite.size:
        return 0.0, 1.0
    lo, hi = float(finite.min()), float(finite.max())
    if hi - lo < 1e-12 * max(1.0, abs(lo)):
        half = max(abs(lo) * 0.05, 0.5)
        return lo - half, hi + half
    return lo - pad * (hi - lo), hi + pad * (hi - lo)


def _shown(values) -> np.ndarray:
    """``values`` as floats within ±1e150 (a diverged loss of 1e308 would overflow the axis; NaN stays a gap)."""
    return np.clip(np.asarray(values, dtype=float), -SHOWN, SHOWN)


def _runs(ok: np.ndarray) -> list[tuple[int, int]]:
    """``[start, stop)`` of each run of True in ``ok``."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
    return list(zip(edges[0::2].tolist(), edges[1::2].tolist()))


def draw(chart: Chart, path: str | Path, size: tuple[int, int] = (800, 700)) -> Chart:
    """Write ``chart`` as a PNG at ``path`` (atomic); returns it with the ticks it was drawn with."""
    from PIL import Image, ImageDraw

    s = SCALE
    width, height = size[0] * s, size[1] * s
    font = _font(FONT_PX * s)
    img = Image.new("RGB", (width, height), "white")
    pen = ImageDraw.Draw(img, "RGBA")           # an alpha colour blends: the band over the grid

    left, right = 88 * s, width - 24 * s
    top, bottom = (34 if chart.title else 14) * s, height - 48 * s
    gap = 8 * s
    n = len(chart.panels)
    panel_h = (bottom - top - gap * (n - 1)) / n
    x = np.asarray(chart.x, dtype=float)
    x0, x1 = _limits([x], 0.02)
    chart.xticks = [t for t in nice_ticks(x0, x1, 8, chart.integer_x) if x0 <= t <= x1]
    xstep = chart.xticks[1] - chart.xticks[0] if len(chart.xticks) > 1 else 1.0

    def px(v):
        return left + (np.asarray(v, dtype=float) - x0) / (x1 - x0) * (right - left)

    for k, panel in enumerate(chart.panels):
        ptop = top + k * (panel_h + gap)
        pbot = ptop + panel_h
        series = [_shown(panel.y)] + [_shown(a) for a in (panel.low, panel.high) if a is not None]
        if panel.hline is not None:
            series.append(np.array([panel.hline], float))
        y0, y1 = _limits(series, 0.05)
        panel.yticks = [t for t in nice_ticks(y0, y1, 5) if y0 <= t <= y1]
        ystep = panel.yticks[1] - panel.yticks[0] if len(panel.yticks) > 1 else 1.0

        def py(v, ptop=ptop, pbot=pbot, y0=y0, y1=y1):
            return pbot - (np.asarray(v, dtype=float) - y0) / (y1 - y0) * (pbot - ptop)

        for t in chart.xticks:
            pen.line([(px(t), ptop), (px(t), pbot)], fill=GRID, width=s)
            if k == n - 1:
                pen.line([(px(t), pbot), (px(t), pbot + 4 * s)], fill=INK, width=s)
                pen.text((px(t), pbot + 6 * s), tick_label(t, xstep), fill=INK, font=font, anchor="mt")
        for t in panel.yticks:
            pen.line([(left, py(t)), (right, py(t))], fill=GRID, width=s)
            pen.line([(left - 4 * s, py(t)), (left, py(t))], fill=INK, width=s)
            pen.text((left - 6 * s, py(t)), tick_label(t, ystep), fill=INK, font=font, anchor="rm")
        if panel.low is not None and panel.high is not None:
            low, high = _shown(panel.low), _shown(panel.high)
            for a, b in _runs(np.isfinite(low) & np.isfinite(high)):
                outline = list(zip(px(x[a:b]), py(high[a:b]))) + list(zip(px(x[a:b][::-1]), py(low[a:b][::-1])))
                if len(outline) > 2:
                    pen.polygon(outline, fill=BLUE + (64,))
        y = series[0]
        for a, b in _runs(np.isfinite(y)):
            points = list(zip(px(x[a:b]), py(y[a:b])))
            if len(points) == 1:
                (cx, cy), r = points[0], s
                pen.ellipse([cx - r, cy - r, cx + r, cy + r], fill=BLUE)
            else:
                pen.line(points, fill=BLUE, width=3, joint="curve")
        if panel.hline is not None:
            yy, dash = float(py(panel.hline)), 6 * s
            for start in np.arange(left, right, 1.6 * dash):
                pen.line([(start, yy), (min(start + dash, right), yy)], fill=GREEN, width=2 * s)
            if panel.hline_label:
                tw = pen.textlength(panel.hline_label, font=font)
                lx, ly = right - tw - 44 * s, ptop + 8 * s
                pen.rectangle([lx - 6 * s, ly - 4 * s, right - 6 * s, ly + 18 * s], fill="white", outline=GRID)
                pen.line([(lx, ly + 7 * s), (lx + 24 * s, ly + 7 * s)], fill=GREEN, width=2 * s)
                pen.text((lx + 30 * s, ly + 7 * s), panel.hline_label, fill=INK, font=font, anchor="lm")
        pen.rectangle([left, ptop, right, pbot], outline=INK, width=s)
        label = Image.new("RGBA", (int(pen.textlength(panel.label, font=font)) + 4 * s, 20 * s), (0, 0, 0, 0))
        ImageDraw.Draw(label).text((2 * s, 10 * s), panel.label, fill=INK, font=font, anchor="lm")
        label = label.rotate(90, expand=True)
        img.paste(label, (16 * s, int((ptop + pbot - label.height) / 2)), label)
    if chart.xlabel:
        pen.text(((left + right) / 2, height - 16 * s), chart.xlabel, fill=INK, font=font, anchor="mb")
    if chart.title:
        pen.text(((left + right) / 2, top - 8 * s), chart.title, fill=INK, font=font, anchor="mb")
    png = png_bytes(np.asarray(img.reduce(s)))
    with atomic_open(path, "wb") as fh:
        fh.write(png)
    return chart


def png_bytes(rgb: np.ndarray) -> bytes:
    """An 8-bit RGB PNG of ``rgb`` (height × width × 3, uint8): each row filtered as the difference from the
    row above (PNG's "Up"), deflated at zlib's fastest level.

    Written here because Pillow's ``save`` first imports five file-format plugins (about 20 ms) and took
    about 17 ms to encode a run's curves where this takes about 5 ms, for a file within 5 % of the size.
    """
    height, width, _ = rgb.shape
    flat = rgb.reshape(height, width * 3)
    rows = np.empty((height, width * 3 + 1), np.uint8)
    rows[:, 0] = 2                                         # filter type Up
    rows[0, 1:] = flat[0]                                  # the row above the first is zeros
    np.subtract(flat[1:], flat[:-1], out=rows[1:, 1:])     # modulo 256, as PNG's filter is

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)      # 8 bits, RGB, deflate, no interlace
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows.tobytes(), 1))
            + chunk(b"IEND", b""))
