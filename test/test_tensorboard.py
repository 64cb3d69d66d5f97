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

"""TensorBoard scalars (``gridnav train --tensorboard``, the trainer's ``tensorboard`` parameter).

The event files are read back with TensorBoard's own ``EventAccumulator``, and every
documented tag is checked against the figures recomputed here from the run's
``episodes.jsonl`` (docs/tensorboard.md's definitions).
"""

import json
import math
import subprocess
import sys

import pytest

pytest.importorskip("tensorboard")

from tensorboard.backend.event_processing.event_accumulator import EventAccumulator, SCALARS  # noqa: E402

from gridnav_ros.cli import main  # noqa: E402
from gridnav_ros.core.base.errors import ConfigError  # noqa: E402
from gridnav_ros.core.records.runlog import read_records  # noqa: E402
from gridnav_ros.core.records.tensorboard import TAGS, TensorBoardLog  # noqa: E402
from resume_harness import cut_and_resume  # noqa: E402

ROLLOUT = ("rollout/ep_rew_mean", "rollout/ep_len_mean", "rollout/success_rate")
#: What a tabular run on a grid writes: no loss.
TABULAR_TAGS = set(ROLLOUT) | {"train/epsilon", "time/fps", "eval/greedy_steps", "eval/optimality_gap"}


def scalars(folder):
    """``{tag: [(step, value), ...]}`` as TensorBoard reads ``folder``."""
    acc = EventAccumulator(str(folder), size_guidance={SCALARS: 0})
    acc.Reload()
    return {tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()[SCALARS]}


def expected(records, epsilon=True, window=100):
    """The documented scalars of ``records`` (all but time/fps), recomputed from the definitions."""
    out = {}
    step = 0
    for i, r in enumerate(records):
        step += r["steps"]
        last = records[max(0, i + 1 - window):i + 1]
        point = {"rollout/ep_rew_mean": sum(x["return"] for x in last) / len(last),
                 "rollout/ep_len_mean": sum(x["steps"] for x in last) / len(last),
                 "rollout/success_rate": sum(bool(x["success"]) for x in last) / len(last)}
        if epsilon:
            point["train/epsilon"] = r["epsilon"]
        if r.get("loss") is not None:
            point["train/loss"] = r["loss"]
        if r.get("greedy_steps") is not None:
            point["eval/greedy_steps"] = r["greedy_steps"]
            if r.get("optimal_steps") is not None:
                point["eval/optimality_gap"] = r["greedy_steps"] - r["optimal_steps"]
        for tag, value in point.items():
            out.setdefault(tag, []).append((step, value))
    return out


def assert_matches(got, records, epsilon=True):
    want = expected(records, epsilon)
    assert set(got) - {"time/fps"} == set(want)
    for tag, points in want.items():
        assert [s for s, _ in got[tag]] == [s for s, _ in points], tag
        assert [v for _, v in got[tag]] == pytest.approx([v for _, v in points], rel=1e-6, abs=1e-6), tag
    steps = [s for s, _ in got["rollout/ep_rew_mean"]]
    assert steps == sorted(set(steps)) and steps[-1] == sum(r["steps"] for r in records)
    fps = got["time/fps"]
    assert [s for s, _ in fps] == steps and all(math.isfinite(v) and v > 0 for _, v in fps)


def test_gridnav_train_writes_the_documented_tags_with_the_records_values(tmp_path, capsys):
    run, tb = tmp_path / "g4", tmp_path / "tb"
    assert main(["train", "--world", "grid4", "--algo", "q_learning", "--episodes", "130", "--random-start",
                 "--seed", "3", "--out", str(run), "--tensorboard", str(tb), "--no-progress", "--no-plot",
                 "--json"]) == 0
    records = read_records(run / "episodes.jsonl")
    assert [p.name for p in tb.iterdir()] == ["g4"]                # one subfolder, named like the run folder
    got = scalars(tb / "g4")
    assert set(got) == TABULAR_TAGS and set(got) <= set(TAGS)
    assert_matches(got, records)
    # the window is the last 100 episodes, not the whole run (random starts: the returns differ)
    assert got["rollout/ep_rew_mean"][-1][1] == pytest.approx(sum(r["return"] for r in records[-100:]) / 100)
    assert sum(r["return"] for r in records[-100:]) / 100 != pytest.approx(sum(r["return"] for r in records) / 130)


@pytest.mark.parametrize("algo, options, epsilon", [
    ("dqn", ["--dqn", "warmup=16", "--dqn", "hidden=[16]"], True),
    ("ppo", ["--pg-preset", "grid"], False),
])
def test_learners_with_a_loss_log_train_loss(tmp_path, algo, options, epsilon):
    pytest.importorskip("torch")
    run, tb = tmp_path / algo, tmp_path / "tb"
    assert main(["train", "--world", "grid4", "--algo", algo, "--episodes", "8", "--seed", "1", "--out", str(run),
                 "--tensorboard", str(tb), "--no-progress", "--no-plot", "--json"] + options) == 0
    records = read_records(run / "episodes.jsonl")
    assert all("loss" in r for r in records) and any(r["loss"] is not None for r in records)
    got = scalars(tb / algo)
    assert "train/loss" in got and ("train/epsilon" in got) == epsilon
    assert_matches(got, records, epsilon)


def test_one_subfolder_per_run_and_an_overwritten_run_replaces_its_own(tmp_path, capsys):
    tb = tmp_path / "tb"
    base = ["train", "--world", "grid4", "--algo", "sarsa", "--no-progress", "--no-plot", "--json",
            "--tensorboard", str(tb)]
    for name, seed in (("a", 1), ("b", 2)):
        assert main(base + ["--episodes", "5", "--seed", str(seed), "--out", str(tmp_path / name)]) == 0
    assert main(base + ["--episodes", "7", "--seed", "3", "--out", str(tmp_path / "b"), "--overwrite"]) == 0
    assert main(base + ["--episodes", "4", "--seed", "4", "--out", str(tmp_path / "other" / "a")]) == 0
    assert sorted(p.name for p in tb.iterdir()) == ["a", "a-2", "b"]
    for folder, run in (("a", "a"), ("b", "b"), ("a-2", "other/a")):
        assert len(list((tb / folder).glob("events.out.tfevents.*"))) == 1
        assert_matches(scalars(tb / folder), read_records(tmp_path / run / "episodes.jsonl"))
    assert len(scalars(tb / "b")["rollout/ep_rew_mean"]) == 7            # the overwriting run's episodes only


def test_a_resumed_run_rewrites_its_scalars_from_the_kept_records(tmp_path):
    tb = tmp_path / "tb"
    cfg = {"world": "grid4", "algo": "q_learning", "episodes": 20, "seed": 5, "random_start": True, "plot": False,
           "run_dir": str(tmp_path / "cut"), "tensorboard": str(tb)}

    first = {}

    def logged_before_the_kill(folder):
        first.update(scalars(tb / "cut"))
        assert len(first["rollout/ep_rew_mean"]) == 13

    summary, _, _ = cut_and_resume(cfg, tmp_path / "cut", at=13, every=5,      # the checkpoint is at 10
                                   between=logged_before_the_kill)
    assert summary["resumed_from"] == 10
    records = read_records(tmp_path / "cut" / "episodes.jsonl")
    assert [r["episode"] for r in records] == list(range(1, 21))
    assert len(list((tb / "cut").glob("events.out.tfevents.*"))) == 1
    got = scalars(tb / "cut")
    assert_matches(got, records)
    kept_steps = sum(r["steps"] for r in records[:10])
    assert [p for p in got["time/fps"] if p[0] <= kept_steps] == [p for p in first["time/fps"] if p[0] <= kept_steps]


def test_a_resume_reads_the_earlier_events_without_holding_them(tmp_path):
    """Resuming a logger replays the kept records beside the earlier event files, one event at a time:
    the memory it takes does not grow with the run (it held every earlier point before).
    """
    import tracemalloc

    def records(n):
        return ({"episode": i + 1, "steps": 10 + i % 7, "return": float(i % 5), "success": i % 2 == 0,
                 "epsilon": 0.1} for i in range(n))

    def resume_peak(n):
        folder = tmp_path / str(n)
        log = TensorBoardLog(folder, "run", algo="q_learning")
        for r in records(n):
            log.write(r)
        log.close()
        tracemalloc.start()
        log = TensorBoardLog(folder, "run", algo="q_learning", resume=True)
        for r in records(n):
            log.replay(r)
        log.close()
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        got = scalars(folder / "run")
        assert len(got["time/fps"]) == n and len(list((folder / "run").glob("events.out.tfevents.*"))) == 1
        return peak

    small, large = resume_peak(300), resume_peak(3000)
    assert large - small < 2 ** 20, (small, large)


def test_a_bad_tensorboard_folder_is_one_line_and_exit_2(tmp_path, capsys):
    a_file = tmp_path / "file"
    a_file.write_text("x")
    cases = {str(a_file): "is a file", str(a_file / "below"): "lies below the file",
             str(tmp_path / ("x" * 300)): "cannot create the tensorboard folder"}
    for path, what in cases.items():
        run = tmp_path / "run"
        assert main(["train", "--world", "grid4", "--episodes", "2", "--out", str(run), "--tensorboard", path,
                     "--no-progress", "--no-plot"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("gridnav: error: ") and what in err and path in err
        assert not run.exists()                     # refused before anything was written
    long_run = str(tmp_path / ("r" * 300))           # the run folder's own check: one line too, not a traceback
    assert main(["train", "--world", "grid4", "--episodes", "2", "--out", long_run, "--no-progress", "--no-plot"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("gridnav: error: run folder ") and long_run in err


def test_the_writer_is_imported_only_when_asked_for(tmp_path):
    code = ("import sys; from gridnav_ros.cli import main; "
            f"assert main(['train', '--world', 'grid4', '--episodes', '2', '--out', {str(tmp_path / 'r')!r}, "
            "'--no-progress', '--no-plot', '--json']) == 0; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('tensorboard', 'torch')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "[]"


def test_resume_may_add_a_tensorboard_folder_and_nothing_else(tmp_path, capsys):
    run = tmp_path / "r"
    assert main(["train", "--world", "grid4", "--algo", "q_learning", "--episodes", "6", "--out", str(run),
                 "--checkpoint-every", "3", "--no-progress", "--no-plot", "--json"]) == 0
    tb = tmp_path / "tb"
    assert main(["train", "--resume", str(run), "--episodes", "9", "--tensorboard", str(tb), "--no-progress",
                 "--json"]) == 0
    records = read_records(run / "episodes.jsonl")
    got = scalars(tb / "r")
    assert len(records) == 9
    expect = expected(records)
    assert got["rollout/ep_rew_mean"] == [(s, pytest.approx(v, rel=1e-6)) for s, v in expect["rollout/ep_rew_mean"]]
    assert [s for s, _ in got["time/fps"]] == [s for s, _ in expect["rollout/ep_rew_mean"]][6:]   # this session's
    capsys.readouterr()
    assert main(["train", "--resume", str(run), "--episodes", "12", "--tensorboard", str(tb), "--alpha", "0.5",
                 "--no-progress"]) == 2
    assert "not alpha" in capsys.readouterr().err


# ------------------------------------------------------------------ the trainer (no DDS)

class _Port:
    """The trainer's port: publishes and logs into lists, the agent always ready to finish."""

    def __init__(self):
        self.stats, self.logs = [], []

    def publish_stats(self, line):
        self.stats.append(json.loads(line))

    def print_line(self, line):
        pass

    def request_finish(self):
        return True

    def log(self, level, text, throttle=0.0):
        self.logs.append((level, text))

    def quiet_node(self):
        return "agent_node is gone"


def test_the_trainer_logs_its_records_and_the_agents_loss(tmp_path):
    from gridnav_ros.core.records.metrics import EpisodeEnd, EpisodeRecord
    from gridnav_ros.nodes.params import trainer_specs, validate
    from gridnav_ros.nodes.trainer_control import TrainerController, trainer_setup

    tb = tmp_path / "tb"
    p = validate(trainer_specs(), {"world": "grid4", "episodes": 4, "run_dir": str(tmp_path / "run"), "plot": False,
                                   "tensorboard": str(tb)})
    port = _Port()
    t = TrainerController(p, trainer_setup(p), port, 0.0)
    for ep, (steps, ret, loss, greedy) in enumerate([(9, -3.0, None, None), (7, 1.0, 0.5, 8), (6, 2.0, 0.25, 6),
                                                     (6, 2.0, 0.125, 6)], start=1):
        rec = EpisodeRecord(ep, steps, ret, True, 0, 0.5 / ep, 0.01, greedy_steps=greedy,
                            greedy_optimal=greedy == 6, end=EpisodeEnd.GOAL, sim_time_s=float(steps),
                            start={"cell": [0, 0]}, time=1.0,
                            extra={"algorithm": "dqn", "world": "grid4", "seed": 1, "loss": loss})
        t.on_result(json.dumps(rec.to_dict()), float(ep))
    t.on_finish_answer(True, "")
    assert t.done and [s["loss"] for s in port.stats] == [None, 0.5, 0.25, 0.125]
    records = read_records(tmp_path / "run" / "episodes.jsonl")
    assert [r["loss"] for r in records] == [None, 0.5, 0.25, 0.125]
    assert [p.name for p in tb.iterdir()] == ["run"]
    got = scalars(tb / "run")
    assert_matches(got, records)
    assert got["eval/optimality_gap"] == [(16, 2.0), (22, 0.0), (28, 0.0)]


@pytest.mark.parametrize("broken", ["__init__", "write"])
def test_a_writer_that_fails_is_switched_off_and_the_run_goes_on(tmp_path, capsys, monkeypatch, broken):
    """A TensorBoard package that does not import, or a write that fails: one warning, every record kept."""
    from gridnav_ros.core.records import tensorboard

    def fails(*args, **kwargs):
        raise (ImportError if broken == "__init__" else OSError)("the writer broke")

    monkeypatch.setattr(tensorboard.TensorBoardLog, broken, fails)
    run = tmp_path / "g4"
    assert main(["train", "--world", "grid4", "--algo", "q_learning", "--episodes", "20", "--seed", "3",
                 "--out", str(run), "--tensorboard", str(tmp_path / "tb"), "--no-progress", "--no-plot",
                 "--json"]) == 0
    assert [r["episode"] for r in read_records(run / "episodes.jsonl")] == list(range(1, 21))
    warnings = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    kind = "ImportError" if broken == "__init__" else "OSError"
    assert warnings == [f"gridnav: warning: TensorBoard logging is off ({kind}: the writer broke); training goes on "
                        "without it"]


def test_the_trainer_refuses_a_bad_tensorboard_folder_before_making_its_run_folder(tmp_path):
    from gridnav_ros.nodes.params import trainer_specs, validate
    from gridnav_ros.nodes.trainer_control import trainer_setup

    (tmp_path / "f").write_text("")
    p = validate(trainer_specs(), {"world": "grid4", "run_dir": str(tmp_path / "run"),
                                   "tensorboard": str(tmp_path / "f")})
    with pytest.raises(ConfigError, match="tensorboard folder .* is a file"):
        trainer_setup(p)
    assert not (tmp_path / "run").exists()


def test_a_ros_params_file_gives_gridnav_train_the_trainers_tensorboard_folder(tmp_path):
    from gridnav_ros.nodes.params import load_params_config

    path = tmp_path / "p.yaml"
    path.write_text(json.dumps({"trainer_node": {"ros__parameters": {"world": "grid4",
                                                                     "tensorboard": str(tmp_path / "tb")}}}))
    assert load_params_config(path).tensorboard == str(tmp_path / "tb")
