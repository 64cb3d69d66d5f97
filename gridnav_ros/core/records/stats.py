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

"""Statistics across runs: the interquartile mean and percentile-bootstrap confidence intervals.

numpy only (no rclpy, no scipy); ``gridnav compare`` and the studies' plots
(:func:`gridnav_ros.core.records.report.plot_curves`) use it.  Definitions
(docs/compare.md repeats them):

* **IQM** (interquartile mean, as rliable's ``scipy.stats.trim_mean(x, 0.25)``):
  sort the n values, drop ``k = floor(n / 4)`` from each end, average the rest.
  With fewer than 4 values nothing is dropped (it is the mean).
* **Bootstrap resamples** of n runs: n draws with replacement from the runs.
  When ``n ** n <= resamples`` every one of the ``n ** n`` equally likely
  draws is taken once (the exact bootstrap distribution: no randomness, so 2, 3
  or 4 runs give the same interval whatever the seed); otherwise ``resamples``
  draws from ``numpy.random.default_rng(seed)``, so the same seed gives the
  same interval.
* **Percentile interval** at confidence c: the ``(1 - c) / 2`` and
  ``(1 + c) / 2`` quantiles (numpy's default, linear interpolation) of the
  statistic over the resamples.  One run gives the degenerate interval [x, x].
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np

#: Resamples of a bootstrap (rliable's default) and the seed of its generator.
DEFAULT_RESAMPLES = 2000
DEFAULT_SEED = 0
DEFAULT_CONFIDENCE = 0.95
#: The statistics :func:`bootstrap_ci` and :func:`estimate` know.
STATISTICS = ("mean", "iqm")

_CHUNK = 1 << 22            # elements of one (resamples x columns) block of a band


def _values(values: Iterable[float]) -> np.ndarray:
    arr = np.asarray(list(values) if not isinstance(values, np.ndarray) else values, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"expected a 1-d sequence of values, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError("no values")
    return arr


def _check(confidence: float, resamples: int) -> None:
    if not 0.0 < float(confidence) < 1.0:       # also refuses NaN
        raise ValueError(f"confidence {confidence} must lie in (0, 1)")
    if int(resamples) < 1:
        raise ValueError(f"resamples {resamples} must be at least 1")


def iqm(values: Iterable[float]) -> float:
    """The interquartile mean: the mean of the sorted values less ``floor(n / 4)`` at each end."""
    x = np.sort(_values(values))
    k = x.size // 4
    return float(x[k:x.size - k].mean())


def _iqm_rows(x: np.ndarray) -> np.ndarray:
    """:func:`iqm` of every row of a 2-d array."""
    x = np.sort(x, axis=1)
    k = x.shape[1] // 4
    return x[:, k:x.shape[1] - k].mean(axis=1)


def is_exact(n: int, resamples: int = DEFAULT_RESAMPLES) -> bool:
    """Whether a bootstrap of ``n`` runs enumerates all ``n ** n`` draws (when they are at most ``resamples``)."""
    return n ** n <= resamples      # Python ints: no overflow


def resample_indices(n: int, resamples: int = DEFAULT_RESAMPLES, seed: int = DEFAULT_SEED) -> np.ndarray:
    """The bootstrap draws of ``n`` runs as a ``(draws, n)`` array of run indices.

    All ``n ** n`` draws when :func:`is_exact`, else ``resamples`` seeded random ones.
    """
    if n < 1:
        raise ValueError("no values")
    if int(resamples) < 1:
        raise ValueError(f"resamples {resamples} must be at least 1")
    if is_exact(n, resamples):
        return np.array(list(itertools.product(range(n), repeat=n)), dtype=np.intp).reshape(-1, n)
    return np.random.default_rng(seed).integers(0, n, size=(int(resamples), n))


def _bounds(confidence: float) -> tuple[float, float]:
    return (1.0 - confidence) / 2.0, (1.0 + confidence) / 2.0


def _row_quantiles(a: np.ndarray, qs: tuple[float, float]) -> list[np.ndarray]:
    """``np.quantile(a, q, axis=1)`` (linear interpolation) for each q, by partial sorting (faster)."""
    m = a.shape[1]
    ranks = []
    for q in qs:
        h = (m - 1) * q
        k = int(math.floor(h))
        ranks.append((k, min(k + 1, m - 1), h - k))
    part = np.partition(a, sorted({r for k, k1, _ in ranks for r in (k, k1)}), axis=1)
    return [part[:, k] + f * (part[:, k1] - part[:, k]) for k, k1, f in ranks]


def bootstrap_ci(values: Iterable[float], statistic: str = "mean", confidence: float = DEFAULT_CONFIDENCE,
                 resamples: int = DEFAULT_RESAMPLES, seed: int = DEFAULT_SEED) -> tuple[float, float]:
    """The percentile-bootstrap interval ``(low, high)`` of ``statistic`` (``mean`` or ``iqm``) of ``values``."""
    x = _values(values)
    _check(confidence, resamples)
    if statistic not in STATISTICS:
        raise ValueError(f"statistic {statistic!r} is not one of {', '.join(STATISTICS)}")
    if x.size == 1:
        return float(x[0]), float(x[0])
    draws = x[resample_indices(x.size, resamples, seed)]
    stats = draws.mean(axis=1) if statistic == "mean" else _iqm_rows(draws)
    lo, hi = np.quantile(stats, _bounds(confidence))
    return float(lo), float(hi)


@dataclass(frozen=True)
class Estimate:
    """A point estimate over ``n`` runs with its bootstrap interval."""

    statistic: str
    value: float
    low: float
    high: float
    n: int


def estimate(values: Iterable[float | None], statistic: str = "mean", confidence: float = DEFAULT_CONFIDENCE,
             resamples: int = DEFAULT_RESAMPLES, seed: int = DEFAULT_SEED) -> Estimate | None:
    """``statistic`` of the values that exist (None and NaN are left out) and its interval; None if none exist."""
    got = [float(v) for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    if not got:
        return None
    if statistic not in STATISTICS:
        raise ValueError(f"statistic {statistic!r} is not one of {', '.join(STATISTICS)}")
    value = float(np.mean(got)) if statistic == "mean" else iqm(got)
    lo, hi = bootstrap_ci(got, statistic, confidence, resamples, seed)
    return Estimate(statistic, value, lo, hi, len(got))


def bootstrap_band(curves: np.ndarray, confidence: float = DEFAULT_CONFIDENCE, resamples: int = DEFAULT_RESAMPLES,
                   seed: int = DEFAULT_SEED) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean across runs and its pointwise bootstrap interval of a ``(runs, points)`` array.

    Returns ``(mean, low, high)``, each of ``points`` values; every point uses the
    same draws of runs (those of :func:`resample_indices`), so the band at each
    point is :func:`bootstrap_ci` of that point's column.  A point where any run
    has NaN is NaN in all three (±inf: the mean is the column's, the interval NaN).
    One run gives ``low == high == mean``.
    """
    y = np.atleast_2d(np.asarray(curves, dtype=np.float64))
    if y.ndim != 2 or y.shape[0] == 0:
        raise ValueError(f"expected a (runs, points) array, got shape {np.shape(curves)}")
    _check(confidence, resamples)
    n, points = y.shape
    mean = y.mean(axis=0)
    if n == 1:
        return mean, mean.copy(), mean.copy()
    idx = resample_indices(n, resamples, seed)
    weights = np.zeros((idx.shape[0], n))
    np.add.at(weights, (np.repeat(np.arange(idx.shape[0]), n), idx.ravel()), 1.0 / n)
    finite = np.isfinite(y)
    bad = ~finite.all(axis=0)
    clean = np.where(finite, y, 0.0)
    lo, hi = np.empty(points), np.empty(points)
    step = max(1, _CHUNK // idx.shape[0])
    wt = np.ascontiguousarray(weights.T)
    for a in range(0, points, step):
        means = clean[:, a:a + step].T @ wt         # (columns, draws): the mean of each draw
        lo[a:a + step], hi[a:a + step] = _row_quantiles(means, _bounds(confidence))
    lo[bad] = hi[bad] = np.nan
    return mean, lo, hi
