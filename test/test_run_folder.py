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

"""The run folder never loses work: a full disk, links in the folder, and the plot of a long run."""

import errno
import io
import json
import os
import resource
import subprocess
import sys
import tracemalloc
import zlib
from pathlib import Path

import numpy as np
import pytest

from gridnav_ros.cli import main
from gridnav_ros.core.agents.checkpoint import CHECKPOINT
from gridnav_ros.core.records.runlog import CSV_FIELDS, CURVES, Curves, RunLogger, plot_curves, read_records

REPO = Path(__file__).resolve().parents[1]
FIGURES = ("episode", "steps", "return", "success", "collisions", "epsilon", "greedy_steps", "greedy_optimal",
           "success_rate", "convergence_episode")
TRAIN = ["train", "--world", "maze25", "--algo", "dyna_q", "--planning-steps", "5", "--episodes", "40",
         "--seed", "3", "--no-progress", "--no-plot", "--checkpoint-every", "5"]


def _figures(run: Path) -> list[list]:
    return [[r[k] for k in FIGURES] for r in read_records(run / "episodes.jsonl")]


def _assert_whole(run: Path) -> int:
    """Every line of both episode files is whole; the number of records."""
    jsonl = (run / "episodes.jsonl").read_bytes()
    assert jsonl.endswith(b"\n")
    records = [json.loads(line) for line in jsonl.splitlines()]
    assert [r["episode"] for r in records] == list(range(1, len(records) + 1))
    rows = (run / "episodes.csv").read_bytes()
    assert rows.endswith(b"\r\n")
    rows = rows.decode().splitlines()
    assert rows[0].split(",") == list(CSV_FIELDS)
    assert all(len(row.split(",")) == len(CSV_FIELDS) for row in rows[1:])
    assert len(records) - 1 <= len(rows) - 1 <= len(records)        # the CSV row of the last may be missing
    return len(records)


class FullDisk:
    """The disk of ``folder`` fills up: ``os.write`` there writes what fits in ``free`` bytes and then
    raises ``error``; ``os.fsync`` of the checkpoint's file raises it from checkpoint ``checkpoints + 1`` on.
    """

    def __init__(self, monkeypatch, folder: Path, free: float = float("inf"), checkpoints: float = float("inf"),
                 error: int = errno.ENOSPC) -> None:
        write, fsync = os.write, os.fsync
        self.free, self.checkpoints = free, checkpoints

        def where(fd):
            return os.readlink(f"/proc/self/fd/{fd}")

        def full_write(fd, data):
            if not where(fd).startswith(str(folder)):
                return write(fd, data)
            if self.free <= 0:
                raise OSError(error, os.strerror(error))
            n = write(fd, bytes(data[:int(min(self.free, len(data)))]))
            self.free -= n
            return n

        def full_fsync(fd):
            if Path(where(fd)).name.startswith(f".{CHECKPOINT}."):
                self.checkpoints -= 1
                if self.checkpoints < 0:
                    raise OSError(error, os.strerror(error))
            fsync(fd)

        monkeypatch.setattr(os, "write", full_write)
        monkeypatch.setattr(os, "fsync", full_fsync)


@pytest.mark.parametrize("disk, message", [
    ({"free": 9000}, "No space left on device (at the record of episode "),               # a record fails
    ({"checkpoints": 3, "error": errno.EDQUOT}, "Disk quota exceeded (one written before is kept whole)"),
    ({"free": 6000, "error": errno.EIO}, "Input/output error (at the record of episode "),
])
def test_a_full_disk_ends_the_run_in_one_line_and_the_run_resumes(tmp_path, monkeypatch, capsys, disk, message):
    assert main(TRAIN + ["--out", str(tmp_path / "straight")]) == 0
    cut = tmp_path / "cut"
    with monkeypatch.context() as m:
        FullDisk(m, cut, **disk)
        capsys.readouterr()
        assert main(TRAIN + ["--out", str(cut)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("gridnav: error: cannot write the ") and message in err[0], err
    written = _assert_whole(cut)
    assert 0 < written < 40
    assert not [p.name for p in cut.iterdir() if p.name.endswith(".tmp")]
    assert main(["train", "--resume", str(cut), "--no-progress", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert summary["resumed_from"] % 5 == 0 and written - 5 <= summary["resumed_from"] <= written
    assert _figures(cut) == _figures(tmp_path / "straight") and _assert_whole(cut) == 40


def test_a_file_size_limit_ends_gridnav_train_in_one_line(tmp_path):
    """A real write error from the kernel, in a process of its own: RLIMIT_FSIZE (no root needed) makes
    a write past 8 kB fail with EFBIG (Python ignores SIGXFSZ), as a full disk fails one with ENOSPC.
    """
    cut = tmp_path / "cut"
    grid4 = [*TRAIN, "--world", "grid4", "--algo", "q_learning"]      # its checkpoint takes 4 kB
    argv = [sys.executable, "-m", "gridnav_ros", *grid4, "--out", str(cut)]

    def small_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (8_000, 8_000))

    env = dict(os.environ, PYTHONPATH=str(REPO))
    limited = subprocess.run(argv, capture_output=True, text=True, timeout=120, env=env, preexec_fn=small_files)
    assert limited.returncode == 2, limited.stderr
    assert limited.stderr.startswith("gridnav: error: cannot write the run folder ")
    assert limited.stderr.count("\n") == 1 and "File too large" in limited.stderr, limited.stderr
    written = _assert_whole(cut)
    resumed = subprocess.run([sys.executable, "-m", "gridnav_ros", "train", "--resume", str(cut), "--no-progress"],
                             capture_output=True, text=True, timeout=120, env=env)
    assert resumed.returncode == 0, resumed.stderr
    assert main(grid4 + ["--out", str(tmp_path / "straight")]) == 0
    assert _assert_whole(cut) == 40 > written and _figures(cut) == _figures(tmp_path / "straight")


def test_the_run_folder_replaces_links_and_never_writes_through_them(tmp_path, capsys):
    run, outside = tmp_path / "run", tmp_path / "outside"
    run.mkdir()
    outside.mkdir()
    names = ("episodes.jsonl", "episodes.csv", "config.json", "summary.json", "curves.png", "q_table.npz",
             CHECKPOINT)
    for name in names:
        (outside / name).write_text("precious")
        (run / name).symlink_to(outside / name)
        (run / f".{name}.{os.getpid()}.tmp").symlink_to(outside / f"tmp-{name}")    # the temporary names too
    args = ["train", "--world", "grid4", "--algo", "q_learning", "--episodes", "10", "--no-progress",
            "--checkpoint-every", "5"]
    assert main(args + ["--out", str(run)]) == 2                 # a linked episodes.jsonl is an earlier run
    assert "already holds a run" in capsys.readouterr().err
    assert main(args + ["--out", str(run), "--overwrite"]) == 0
    for name in names:
        assert (outside / name).read_text() == "precious", name
        assert (run / name).is_file() and not (run / name).is_symlink(), name
    assert sorted(p.name for p in outside.iterdir()) == sorted(names)
    (run / "episodes.jsonl").rename(run / "own.jsonl")          # resuming from a link to the run's own records
    (run / "episodes.jsonl").symlink_to(run / "own.jsonl")
    assert main(["train", "--resume", str(run), "--episodes", "12", "--no-progress"]) == 0
    assert not (run / "episodes.jsonl").is_symlink() and len(read_records(run / "episodes.jsonl")) == 12
    assert len(read_records(run / "own.jsonl")) == 10
    dangling = tmp_path / "dangling"
    dangling.mkdir()
    (dangling / "episodes.jsonl").symlink_to(outside / "nowhere.jsonl")
    assert main(args + ["--out", str(dangling)]) == 2
    via = tmp_path / "via"                                       # the run folder itself a link: the user's choice
    via.symlink_to(dangling)
    assert main(args + ["--out", str(via), "--overwrite"]) == 0
    assert not (outside / "nowhere.jsonl").exists() and len(read_records(dangling / "episodes.jsonl")) == 10


def _record(i: int) -> dict:
    return {"episode": i, "steps": 6 + i % 7, "return": 6.0 - i % 5, "success": True, "collisions": i % 3,
            "epsilon": 0.99 ** i if i % 11 else None, "wall_time_s": 1e-4, "greedy_steps": 6,
            "greedy_optimal": True, "end": "goal", "sim_time_s": None, "start": {"state": 0, "cell": [0, 0]},
            "time": None, "optimal_steps": 6, "success_rate": 1.0, "mean_return": 5.5, "convergence_episode": 1,
            "loss": 1.0 / i if i % 3 else None}


def test_the_plot_of_a_run_takes_the_same_memory_at_any_length(tmp_path):
    """What ``curves.png`` costs does not grow with the run (it once read every record: 3 kB an episode)."""
    def peak(n: int) -> int:
        logger = RunLogger(tmp_path / str(n))
        for i in range(1, n + 1):
            logger.write(_record(i))
        tracemalloc.start()
        try:
            logger.finish({"world": "grid4", "algo": "q_learning"})
            return tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()

    peak(10)                                          # matplotlib imported
    small, large = peak(2_000), peak(20_000)
    assert large < small + 256 * 1024, (small, large)     # 18 000 records more: not even 15 bytes each
    assert (tmp_path / "20000" / "curves.png").read_bytes()[:4] == b"\x89PNG"


def test_the_curves_are_the_records_and_bin_statistics_past_the_bins(tmp_path):
    records = [_record(i) for i in range(1, 301)]
    chart = plot_curves(iter(records), tmp_path / "c.png", title="t")
    for panel, key in zip(chart.panels, CURVES):
        assert np.array_equal(chart.x, [r["episode"] for r in records])
        values = np.array([np.nan if r[key] is None else r[key] for r in records])
        assert np.array_equal(panel.y, values, equal_nan=True), key
        assert panel.low is None and panel.high is None     # one episode a bin: no band
    assert chart.panels[0].hline == 6 and chart.panels[0].hline_label == "optimal (6)"
    curves = Curves(bins=8)                             # 40 records: merged to 5 bins of 8
    for r in records[:40]:
        curves.add(r)
    x, mean, low, high = curves.series()
    assert curves.width == 8 and np.array_equal(x, np.arange(1, 41).reshape(5, 8).mean(axis=1))
    for k, key in enumerate(CURVES):
        values = np.array([np.nan if r[key] is None else r[key] for r in records[:40]]).reshape(5, 8)
        assert np.allclose(mean[k], np.nanmean(values, axis=1), rtol=1e-12)
        assert np.array_equal(low[k], np.nanmin(values, axis=1)) and np.array_equal(high[k], np.nanmax(values, axis=1))
    chart = plot_curves(curves, tmp_path / "binned.png")
    assert all(p.low is not None and p.high is not None for p in chart.panels)     # the min-max band of each bin
    assert chart.panels[2].label == "ε"
    policy = [dict(r, epsilon=0.0) for r in records]            # a policy agent: no ε, a loss
    chart = plot_curves(iter(policy), tmp_path / "policy.png")
    assert chart.panels[2].label == "loss (last update)"
    assert np.array_equal(chart.panels[2].y, [np.nan if r["loss"] is None else r["loss"] for r in policy],
                          equal_nan=True)
    assert chart.xticks and all(t == round(t) and 0 <= t <= 300 for t in chart.xticks)   # whole episodes
    for panel in chart.panels:            # round ticks inside the data's range
        finite = panel.y[np.isfinite(panel.y)]
        assert len(panel.yticks) >= 2 and panel.yticks[0] <= finite.max() and panel.yticks[-1] >= finite.min()


def test_the_curves_png_shows_the_lines_the_band_and_the_optimum(tmp_path):
    from PIL import Image

    from gridnav_ros.core.records.chart import BLUE, GREEN

    curves = Curves(bins=8)
    for i in range(1, 41):
        curves.add(_record(i))
    plot_curves(curves, tmp_path / "c.png", title="t")
    img = np.asarray(Image.open(tmp_path / "c.png").convert("RGB")).astype(int)
    assert img.shape == (700, 800, 3)

    def share(color, tol=40):
        return np.mean(np.abs(img - color).sum(axis=2) < tol)

    assert share(BLUE) > 1e-3 and share(GREEN) > 1e-4          # the lines, the optimum's dashes
    tinted = (np.abs(img - (200, 221, 236)).sum(axis=2) < 40)     # the band: blue over white at 1/4
    assert tinted.mean() > 1e-3


def test_png_bytes_decode_to_the_pixels_given():
    """The PNG written without Pillow's ``save`` decodes (by Pillow, and by zlib's own check) to the same pixels."""
    from PIL import Image

    from gridnav_ros.core.records.chart import png_bytes

    rng = np.random.default_rng(7)
    for rgb in (rng.integers(0, 256, (37, 53, 3), dtype=np.uint8), np.zeros((1, 1, 3), np.uint8),
                np.broadcast_to(np.arange(256, dtype=np.uint8)[:, None, None], (256, 4, 3)).copy()):
        data = png_bytes(rgb)
        img = Image.open(io.BytesIO(data))
        assert img.mode == "RGB" and np.array_equal(np.asarray(img), rgb)
        assert zlib.crc32(data[12:29]) == int.from_bytes(data[29:33], "big")        # the header's CRC


def test_the_logged_curves_are_the_ones_read_back_from_the_file(tmp_path):
    """``RunLogger`` plots the records as it wrote them: the same chart as from ``episodes.jsonl``, resumed too."""
    from gridnav_ros.core.records.runlog import iter_records

    records = [dict(_record(i), steps=np.int64(i % 7), epsilon=np.float64(0.5) if i % 5 else float("nan"))
               for i in range(1, 2500)]
    logger = RunLogger(tmp_path / "run")
    for r in records[:1200]:
        logger.write(r)
    logger.close()
    resumed = RunLogger(tmp_path / "run", keep=iter_records(tmp_path / "run" / "episodes.jsonl"))
    for r in records[1200:]:
        resumed.write(r)
    resumed.close()
    from_file = Curves()
    for r in iter_records(tmp_path / "run" / "episodes.jsonl"):
        from_file.add(r)
    for mine, theirs in zip(resumed.curves.series(), from_file.series()):
        assert np.array_equal(mine, theirs, equal_nan=True)
    assert resumed.curves.width == 4 and resumed.curves.optimal == from_file.optimal == 6
    assert RunLogger(tmp_path / "bare", curves=False).curves is None       # --no-plot: nothing kept


@pytest.mark.parametrize(("lo", "hi", "integer", "ticks"), [
    (0.0, 1.0, False, [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]), (-1.9, 0.1, False, [-1.5, -1.0, -0.5, 0.0]),
    (1.0, 300.0, True, [50.0, 100.0, 150.0, 200.0, 250.0, 300.0]), (0.9, 3.1, True, [1.0, 2.0, 3.0]),
    (5.0, 5.0, False, [5.0])])
def test_nice_ticks_are_round_and_inside(lo, hi, integer, ticks):
    from gridnav_ros.core.records.chart import nice_ticks, tick_label

    assert nice_ticks(lo, hi, 5, integer) == pytest.approx(ticks)
    assert [tick_label(t, 0.5) for t in (-1.5, 0.0, 2.0)] == ["\u22121.5", "0.0", "2.0"]
    assert tick_label(-0.0, 1.0) == "0" and tick_label(250000.0, 50000.0) == "2.5e+05"


def test_a_paced_cadence_spends_at_most_a_tenth_of_the_run_writing_checkpoints(tmp_path, monkeypatch):
    """With ``checkpoint_min_s`` the checkpoints are also spaced by ten times the last write's time (a
    DQN's replay can take seconds to write); a fixed ``checkpoint_every`` (min_s 0) stays exact.
    """
    from types import SimpleNamespace

    from gridnav_ros.core.training import session
    from gridnav_ros.core.training.config import make_config

    clock = [0.0]
    monkeypatch.setattr(session, "time", SimpleNamespace(perf_counter=lambda: clock[0]))
    saved: list[int] = []
    save = session._Checkpoints.save

    def slow_save(self, done):             # each write takes one (fake) second
        save(self, done)
        saved.append(done)
        clock[0] += 1.0

    def episode_takes_an_eighth(_record):  # of a (fake) second, after the checkpoint check
        clock[0] += 0.125

    monkeypatch.setattr(session._Checkpoints, "save", slow_save)
    cfg = {"world": "grid4", "algo": "q_learning", "episodes": 300, "seed": 1, "plot": False}
    session.run_training(make_config(cfg, {"run_dir": str(tmp_path / "paced")}), checkpoint_every=1,
                         checkpoint_min_s=0.5, on_episode=episode_takes_an_eighth)
    assert saved[0] == 5 and saved[-1] == 300                       # 0.5 s in; the last episode's
    assert all(b - a == 80 for a, b in zip(saved, saved[1:-1]))     # then 10 s (80 episodes) apart
    saved.clear()
    session.run_training(make_config(cfg, {"run_dir": str(tmp_path / "exact")}), checkpoint_every=50,
                         on_episode=episode_takes_an_eighth)
    assert saved == list(range(50, 301, 50))


def test_a_diverged_value_is_drawn_at_the_edge_of_the_axis(tmp_path):
    """A loss of 1e308 once overflowed the tick arithmetic; it is drawn at ±1e150, a NaN stays a gap."""
    records = [dict(_record(i), loss=[1.0, 1e308, -1e308, None][i % 4], epsilon=0.0) for i in range(1, 41)]
    chart = plot_curves(iter(records), tmp_path / "c.png")
    assert chart.panels[2].label == "loss (last update)" and (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"
    assert -1e150 <= chart.panels[2].yticks[0] and chart.panels[2].yticks[-1] <= 1e150
