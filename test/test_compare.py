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

"""``gridnav compare`` and its statistics (gridnav_ros.core.records.stats): the table docs/compare.md defines.

The statistics are checked against values worked out by hand and against a
brute-force enumeration of the bootstrap written here; the comparison of three
seeded ``gridnav train`` runs is recomputed from the runs' own episodes.jsonl.
"""

import csv
import itertools
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from gridnav_ros.cli import main
from gridnav_ros.core.records import stats
from gridnav_ros.core.records.report import fmt

REPO = Path(__file__).resolve().parents[1]
EPISODES = 120          # more than the summary's 100-episode tail


# --- statistics ------------------------------------------------------------------------------------------------

def test_iqm_drops_a_quarter_at_each_end():
    assert stats.iqm([5.0]) == 5.0
    assert stats.iqm([1, 2, 3]) == 2.0                  # n < 4: nothing dropped
    assert stats.iqm([10, 1, 2, 3]) == 2.5              # drops 1 and 10
    assert stats.iqm([1, 2, 3, 4, 100]) == 3.0          # floor(5 / 4) = 1 each end: mean(2, 3, 4)
    assert stats.iqm([8, 7, 6, 5, 4, 3, 2, 1]) == 4.5   # two each end: mean(3, 4, 5, 6)
    with pytest.raises(ValueError):
        stats.iqm([])


def test_bootstrap_ci_of_two_values_by_hand():
    # the 4 draws of (0, 1) have means 0, .5, .5, 1; linear quantiles at 2.5 % and 97.5 %:
    # 0 + 0.075 * 0.5 and 0.5 + 0.925 * 0.5
    lo, hi = stats.bootstrap_ci([0.0, 1.0])
    assert lo == pytest.approx(0.0375) and hi == pytest.approx(0.9625)
    assert stats.bootstrap_ci([0.0, 1.0], "iqm") == pytest.approx((0.0375, 0.9625))   # n < 4: IQM is the mean


def test_bootstrap_ci_of_three_values_by_hand():
    # 27 draws of (1, 2, 6): the two smallest means are 1 and 4/3, the two largest 14/3 and 6;
    # h = 26 * 0.025 = 0.65 and 26 * 0.975 = 25.35
    lo, hi = stats.bootstrap_ci([1.0, 2.0, 6.0])
    assert lo == pytest.approx(1 + 0.65 * (4 / 3 - 1))
    assert hi == pytest.approx(14 / 3 + 0.35 * (6 - 14 / 3))
    assert stats.bootstrap_ci([1.0, 2.0, 6.0], seed=7) == (lo, hi)      # exact: no seed involved


def _brute_ci(values, statistic, confidence=0.95):
    """The exact percentile-bootstrap interval by enumerating every draw (the test's own implementation)."""
    n = len(values)
    out = []
    for draw in itertools.product(values, repeat=n):
        x = sorted(draw)
        k = n // 4 if statistic == "iqm" else 0
        out.append(sum(x[k:n - k]) / (n - 2 * k))
    out.sort()

    def q(p):
        h = (len(out) - 1) * p
        i = int(np.floor(h))
        return out[i] + (h - i) * (out[min(i + 1, len(out) - 1)] - out[i])

    return q((1 - confidence) / 2), q((1 + confidence) / 2)


def test_bootstrap_ci_of_four_values_is_the_exact_distribution():
    x = [3.0, -1.0, 10.0, 4.5]                          # 4^4 = 256 draws <= 2000: enumerated
    assert stats.is_exact(4) and not stats.is_exact(5)
    for statistic in ("mean", "iqm"):
        assert stats.bootstrap_ci(x, statistic) == pytest.approx(_brute_ci(x, statistic))
    assert stats.bootstrap_ci(x, confidence=0.5) == pytest.approx(_brute_ci(x, "mean", 0.5))


def test_monte_carlo_bootstrap_is_seeded_and_close_to_the_exact_one():
    x = np.array([0.3, 2.0, -1.2, 4.4, 0.9])            # 5^5 = 3125 draws: 2000 random ones by default
    ci = stats.bootstrap_ci(x)
    assert ci == stats.bootstrap_ci(x)                  # same seed, same interval
    assert ci != stats.bootstrap_ci(x, seed=1)
    assert ci[0] < x.mean() < ci[1]
    exact = stats.bootstrap_ci(x, resamples=5 ** 5)     # enough resamples: every draw once
    assert exact == pytest.approx(_brute_ci(list(x), "mean"))
    assert ci == pytest.approx(exact, abs=0.05 * np.ptp(x))
    y = np.arange(1.0, 13.0)
    lo, hi = stats.bootstrap_ci(y, "iqm")
    assert lo < stats.iqm(y) < hi and stats.bootstrap_ci(y, "iqm") == (lo, hi)
    with pytest.raises(ValueError):
        stats.bootstrap_ci(x, "median")
    with pytest.raises(ValueError):
        stats.bootstrap_ci(x, confidence=1.0)


def test_estimate_leaves_out_missing_values():
    e = stats.estimate([1.0, None, 3.0, float("nan")])
    assert (e.value, e.n) == (2.0, 2) and (e.low, e.high) == pytest.approx(stats.bootstrap_ci([1.0, 3.0]))
    assert stats.estimate([None, None]) is None
    one = stats.estimate([4.0], "iqm")
    assert (one.value, one.low, one.high, one.n) == (4.0, 4.0, 4.0, 1)


def test_bootstrap_band_is_the_interval_of_each_column():
    rng = np.random.default_rng(3)
    for runs in (3, 7):                                 # exact and Monte Carlo
        y = rng.normal(size=(runs, 6))
        mean, lo, hi = stats.bootstrap_band(y)
        np.testing.assert_allclose(mean, y.mean(axis=0))
        for j in range(y.shape[1]):
            assert (lo[j], hi[j]) == pytest.approx(stats.bootstrap_ci(y[:, j]), abs=1e-12)
        assert np.all(lo <= mean) and np.all(mean <= hi)
    y[1, 2] = np.nan
    mean, lo, hi = stats.bootstrap_band(y)
    assert np.isnan([mean[2], lo[2], hi[2]]).all() and not np.isnan(lo[3])
    mean, lo, hi = stats.bootstrap_band(np.array([1.0, 2.0, 3.0]))       # one run: no spread
    np.testing.assert_array_equal(lo, mean) and np.testing.assert_array_equal(hi, [1.0, 2.0, 3.0])


def test_report_plot_curves_draws_the_bootstrap_band(tmp_path):
    from gridnav_ros.core.records.report import Report, curve_bands, smooth

    rng = np.random.default_rng(0)
    curves = {"a": rng.normal(size=(3, 30)), "b": rng.normal(size=(1, 30))}
    bands = curve_bands(curves, window=5)
    ys = smooth(curves["a"], 5)
    expected = stats.bootstrap_band(ys)
    for got, want in zip(bands["a"], expected):
        np.testing.assert_allclose(got, want)
    rep = Report(tmp_path, "t")
    path = rep.plot_curves("c.png", curves, ylabel="return", title="two", window=5, hlines={"optimum": 0.0})
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and rep.plots == [path]
    assert "![two](c.png)" in (rep.write()).read_text()


# --- gridnav compare on seeded runs ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Three seeded SARSA runs and one Q-learning run of grid4, under one parent folder."""
    root = tmp_path_factory.mktemp("runs")
    for algo, seed in (("sarsa", 1), ("sarsa", 2), ("sarsa", 3), ("q_learning", 1)):
        rc = main(["train", "--world", "grid4", "--algo", algo, "--episodes", str(EPISODES), "--seed", str(seed),
                   "--out", str(root / f"{algo}-s{seed}"), "--no-progress", "--no-plot", "--json"])
        assert rc == 0
    return root


def _records(run):
    return [json.loads(line) for line in (run / "episodes.jsonl").read_text().splitlines()]


def _convergence(records):
    """The first episode from which the greedy policy stayed optimal to the end (None: not optimal at the end)."""
    start = None
    for r in records:
        if r["greedy_optimal"]:
            start = r["episode"] if start is None else start
        else:
            start = None
    return start


def _cell(values, statistic="mean"):
    """The figures of an estimate cell: (point,) for one run, else (point, low, high)."""
    if len(values) == 1:
        return (values[0],)
    x = sorted(values)
    k = len(x) // 4 if statistic == "iqm" else 0
    return (sum(x[k:len(x) - k]) / (len(x) - 2 * k), *_brute_ci(values, statistic))


def _shows(cell, numbers):
    """Whether a table cell (``a`` or ``a [b, c]``) is ``numbers`` as the report's ``fmt`` prints them.

    A figure on a rounding tie may print either way (the two sums differ in the last bit).
    """
    tokens = cell.replace("[", " ").replace("]", " ").replace(",", " ").split()
    return len(tokens) == len(numbers) and all(
        token in {fmt(want), fmt(want * (1 + 1e-12) + 1e-15), fmt(want * (1 - 1e-12) - 1e-15)}
        for token, want in zip(tokens, numbers))


def _table(text):
    lines = [line for line in text.splitlines() if line.startswith("|")]
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    return header, {row[0]: dict(zip(header, row)) for row in
                    ([c.strip() for c in line.strip("|").split("|")] for line in lines[2:])}


def expected_row(paths):
    """The documented row of these runs, recomputed from their episodes.jsonl (docs/compare.md)."""
    recs = [_records(p) for p in paths]
    n = len(recs)
    conv = [c for c in (_convergence(r) for r in recs) if c is not None]
    greedy = [r[-1]["greedy_steps"] for r in recs]
    optimal = {r[-1]["optimal_steps"] for r in recs}
    return {
        "runs": str(n),
        "episodes": str(EPISODES),
        "converged": f"{len(conv)}/{n}",
        "convergence episode (IQM [95 % CI])": _cell(conv, "iqm") if conv else "—",
        "final mean return [95 % CI]": _cell([float(np.mean([e["return"] for e in r[-100:]])) for r in recs]),
        "success rate [95 % CI]": _cell([float(np.mean([e["success"] for e in r])) for r in recs]),
        "greedy path length": (float(np.mean(greedy)),),
        "optimal path length": fmt(optimal.pop()),
        "greedy optimal": f"{sum(g == r[-1]['optimal_steps'] for g, r in zip(greedy, recs))}/{n}",
        "training time [s] [95 % CI]": _cell([sum(e["wall_time_s"] for e in r) for r in recs]),
    }


def _check_row(row, want):
    for column, value in want.items():
        if isinstance(value, tuple):
            assert _shows(row[column], value), (column, row[column], value)
        else:
            assert row[column] == value, (column, row[column], value)


def test_compare_gives_the_documented_table(runs, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", str(runs), "--out", str(out), "--window", "10"]) == 0
    printed, err = capsys.readouterr()
    header, rows = _table(printed)
    assert header[0] == "algo" and list(rows) == ["q_learning", "sarsa"]
    sarsa = sorted(runs.glob("sarsa-s*"))
    for label, paths in (("sarsa", sarsa), ("q_learning", [runs / "q_learning-s1"])):
        _check_row(rows[label], expected_row(paths))
    # the three SARSA runs are what the table is about: they must not all agree (else the test proves little)
    assert len({_convergence(_records(p)) for p in sarsa}) > 1
    for p in sarsa:                                     # the figures are the summaries' own
        s = json.loads((p / "summary.json").read_text())
        assert s["convergence_episode"] == _convergence(_records(p))
    assert printed.strip() in (out / "compare.md").read_text()
    assert (out / "compare.png").read_bytes()[:4] == b"\x89PNG"
    assert "4 runs in 2 groups" in err

    with open(out / "compare.csv") as fh:
        table = {r["group"]: r for r in csv.DictReader(fh)}
    recs = [_records(p) for p in sarsa]
    finals = [float(np.mean([e["return"] for e in r[-100:]])) for r in recs]
    assert float(table["sarsa"]["final_mean_return"]) == pytest.approx(np.mean(finals))
    assert (float(table["sarsa"]["final_mean_return_low"]),
            float(table["sarsa"]["final_mean_return_high"])) == pytest.approx(_brute_ci(finals, "mean"))
    assert table["sarsa"]["runs"] == "3" and table["sarsa"]["algo"] == "sarsa"

    # the curve: each run's returns as a trailing 10-episode mean, then the mean over runs and its band
    with open(out / "compare_curves.csv") as fh:
        points = [r for r in csv.DictReader(fh) if r["group"] == "sarsa"]
    assert [int(r["episode"]) for r in points] == list(range(1, EPISODES + 1))
    smoothed = [[float(np.mean([e["return"] for e in r[max(0, i - 9):i + 1]])) for i in range(EPISODES)]
                for r in recs]
    for i in (0, 4, 57, EPISODES - 1):
        column = [s[i] for s in smoothed]
        assert float(points[i]["mean"]) == pytest.approx(np.mean(column))
        assert (float(points[i]["low"]), float(points[i]["high"])) == pytest.approx(_brute_ci(column, "mean"))


def test_compare_by_seed_gives_three_groups(runs, tmp_path, capsys):
    sarsa = sorted(runs.glob("sarsa-s*"))
    assert main(["compare", *map(str, sarsa), "--by", "seed", "--metric", "steps", "--out", str(tmp_path),
                 "--no-plot"]) == 0
    header, rows = _table(capsys.readouterr().out)
    assert header[0] == "seed" and list(rows) == ["1", "2", "3"]
    for seed, path in zip(("1", "2", "3"), sarsa):
        _check_row(rows[seed], expected_row([path]))
    assert not (tmp_path / "compare.png").exists() and (tmp_path / "compare.md").exists()


def test_compare_takes_the_iqm_of_four_runs(runs, tmp_path, capsys):
    """All four runs in one group (``--by world``): the convergence episode is their IQM, not their mean."""
    assert main(["compare", str(runs), "--by", "world", "--out", str(tmp_path), "--no-plot"]) == 0
    header, rows = _table(capsys.readouterr().out)
    assert header[0] == "world" and list(rows) == ["grid4"]
    paths = sorted(runs.iterdir())
    _check_row(rows["grid4"], expected_row(paths))
    conv = [_convergence(_records(p)) for p in paths]
    assert None not in conv and stats.iqm(conv) != np.mean(conv)      # else this test could not tell


def test_compare_by_two_keys_counts_a_run_once(runs, tmp_path, capsys):
    assert main(["compare", str(runs), str(runs / "sarsa-s2"), "--by", "algo,seed", "--out", str(tmp_path),
                 "--no-plot"]) == 0
    header, rows = _table(capsys.readouterr().out)
    assert header[0] == "algo, seed"
    assert list(rows) == ["q_learning, 1", "sarsa, 1", "sarsa, 2", "sarsa, 3"]
    assert all(r["runs"] == "1" for r in rows.values())


def _bad(capsys, *argv):
    assert main(["compare", *argv]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("gridnav: error: ") and err.count("\n") == 1
    return err


def test_bad_input_is_one_line_and_exit_2(runs, tmp_path, capsys):
    run = str(runs / "sarsa-s1")
    out = ["--out", str(tmp_path / "o"), "--no-plot"]
    assert "no runs to compare" in _bad(capsys, *out)
    (tmp_path / "empty" / "sub").mkdir(parents=True)
    (tmp_path / "empty" / "notes.txt").write_text("not a run\n")
    assert "empty" in _bad(capsys, str(tmp_path / "empty"), *out)
    assert "holds none" in _bad(capsys, str(tmp_path / "empty"), *out)
    assert "nowhere" in _bad(capsys, str(tmp_path / "nowhere"), *out)
    assert "notes.txt" in _bad(capsys, str(tmp_path / "empty" / "notes.txt"), *out)
    assert "'nosuchkey'" in _bad(capsys, run, "--by", "nosuchkey", *out)
    assert "nosuchmetric" in _bad(capsys, run, "--metric", "nosuchmetric", *out)
    assert "--metric end" in _bad(capsys, run, "--metric", "end", *out)         # a text field
    assert "--window 0" in _bad(capsys, run, "--window", "0", *out)
    assert "--confidence 1.5" in _bad(capsys, run, "--confidence", "1.5", *out)
    unfinished = tmp_path / "unfinished"
    unfinished.mkdir()
    (unfinished / "episodes.jsonl").write_text((runs / "sarsa-s1" / "episodes.jsonl").read_text())
    assert "summary.json" in _bad(capsys, str(unfinished), *out)
    (tmp_path / "afile").write_text("")
    assert "afile" in _bad(capsys, run, "--out", str(tmp_path / "afile"))
    copy = tmp_path / "copy"
    records = (runs / "sarsa-s1" / "episodes.jsonl").read_bytes()
    for name, data, message in [
            ("episodes.jsonl", np.random.default_rng(0).bytes(4096) + b"\n" + records, "line 1 is not a JSON record"),
            ("episodes.jsonl", records.replace(b"\n", b"\n{\"episo\n", 1), "line 2 is not a JSON record"),
            ("episodes.jsonl", b"5\n" + records, "line 1 is not a JSON record"),
            ("summary.json", np.random.default_rng(1).bytes(512), "summary.json' cannot be read as JSON"),
            ("summary.json", b"[1, 2]", "summary.json' is not a JSON object"),
            ("config.json", b"", "config.json' cannot be read as JSON"),
            ("episodes.jsonl", records + b'{"epis', None)]:          # a torn last line (a crash): left out
        shutil.rmtree(copy, ignore_errors=True)
        shutil.copytree(runs / "sarsa-s1", copy)
        (copy / name).write_bytes(data)
        if message is None:
            assert main(["compare", str(copy), "--out", str(tmp_path / "torn"), "--no-plot"]) == 0
            continue
        err = _bad(capsys, str(copy), *out)
        assert str(copy / name) in err and message in err, err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_docs_define_every_column():
    from gridnav_ros.compare import COLUMNS

    text = (REPO / "docs" / "compare.md").read_text()
    for name, header in COLUMNS:
        assert f"`{name}`" in text and header in text, name
