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


"""The run-many layer: tasks in, outcomes out; the studies on the local engine = the serial run."""

import json
import sys

import pytest

from gridnav_ros.core.base.errors import ConfigError
from gridnav_ros.experiments import get_study, run_all, run_study
from gridnav_ros.experiments.study import StudyContext, available
from gridnav_ros.runmany import Task, run_tasks
from gridnav_ros.runmany.engine import check_engine

#: Quick studies at smoke size (a few seconds in all); each one task.
QUICK = ["s000_goal_centre", "s001_grid4", "s000_cliff", "sb_dyna_maze"]


def _results(folder, names):
    """Each study's results.json, less its wall time."""
    out = {}
    for name in names:
        data = json.loads((folder / name / "results.json").read_text())
        data.pop("elapsed_s")
        out[name] = data
    return out


def test_studies_on_two_local_workers_write_the_serial_results(tmp_path):
    serial = run_all(tmp_path / "serial", smoke=True, names=QUICK)
    pooled = run_all(tmp_path / "pool", smoke=True, names=QUICK, engine="local", workers=2)
    assert [r.name for r in pooled] == [r.name for r in serial] == QUICK
    assert [r.headline for r in pooled] == [r.headline for r in serial]
    assert _results(tmp_path / "pool", QUICK) == _results(tmp_path / "serial", QUICK)
    index = json.loads((tmp_path / "pool" / "index.json").read_text())
    assert index["studies"] == json.loads((tmp_path / "serial" / "index.json").read_text())["studies"]
    assert set(index["elapsed_s"]) == set(QUICK)


def _untimed(headline: dict) -> dict:
    return {k: v for k, v in headline.items() if not k.endswith("time_s")}


@pytest.mark.skipif(not available("torch"), reason="s004_avoidance needs torch")
def test_a_study_split_into_parts_on_two_workers_writes_the_serial_results(tmp_path):
    names = ["s004_avoidance", "s001_grid4"]
    serial = run_all(tmp_path / "serial", smoke=True, names=names)
    pooled = run_all(tmp_path / "pool", smoke=True, names=names, engine="local", workers=2)
    assert [r.name for r in pooled] == names
    assert [_untimed(r.headline) for r in pooled] == [_untimed(r.headline) for r in serial]
    got, want = _results(tmp_path / "pool", names), _results(tmp_path / "serial", names)
    for data in (got, want):
        data["s004_avoidance"]["headline"] = _untimed(data["s004_avoidance"]["headline"])
    assert got == want and got["s004_avoidance"]["runs"] == 4          # each part's run counted once
    parts = [p.key for p in get_study("s004_avoidance").parts(StudyContext(True, (1,)))]
    index = json.loads((tmp_path / "pool" / "index.json").read_text())
    assert sorted(index["parts_s"]) == sorted(f"s004_avoidance/{k}" for k in parts)
    study_time = json.loads((tmp_path / "pool" / "s004_avoidance" / "results.json").read_text())["elapsed_s"]
    assert study_time > sum(index["parts_s"].values())          # its own time and its parts'
    lines = []
    alone = run_study("s004_avoidance", tmp_path / "alone", smoke=True, workers=2, on_run=lines.append)
    assert _untimed(alone.headline) == _untimed(serial[0].headline)
    assert len(lines) == 4 and all("seed 1" in line for line in lines)


def test_run_all_starts_the_longest_studies_of_the_last_run_first(tmp_path, monkeypatch):
    out = tmp_path / "s"
    out.mkdir()
    (out / "index.json").write_text(json.dumps({"elapsed_s": {"s001_grid4": 9.0, "s000_cliff": 20.0}}))
    seen = []
    import gridnav_ros.runmany as runmany

    def spy(tasks, **kw):
        seen.extend(t.key for t in tasks)
        return run_tasks(tasks, **kw)

    monkeypatch.setattr(runmany, "run_tasks", spy)
    results = run_all(out, smoke=True, names=["s000_goal_centre", "s001_grid4", "s000_cliff"], engine="local",
                      workers=1)
    assert seen == ["s000_cliff", "s001_grid4", "s000_goal_centre"]
    assert [r.name for r in results] == ["s000_goal_centre", "s001_grid4", "s000_cliff"]


def square(x: int, report=None) -> dict:
    """A task: ``x * x`` (a ConfigError for a negative x)."""
    if x < 0:
        raise ConfigError(f"x={x} is negative")
    return {"x": x, "square": x * x}


def test_outcomes_come_back_in_task_order_with_errors_as_outcomes():
    tasks = [Task(f"t{i}", "test_runmany:square", {"x": x}) for i, x in enumerate([3, -1, 5, 2])]
    finished = []
    outs = run_tasks(tasks, workers=2, on_outcome=finished.append)
    assert [o.key for o in outs] == ["t0", "t1", "t2", "t3"]
    assert [o.status for o in outs] == ["done", "error", "done", "done"]
    assert [o.result["square"] for o in outs if o.result] == [9, 25, 4]
    assert outs[1].error == "x=-1 is negative"
    assert sorted(o.key for o in finished) == ["t0", "t1", "t2", "t3"]
    assert [o.result for o in run_tasks(tasks, workers=1)] == [o.result for o in outs]


@pytest.mark.parametrize("workers", [1, 2])
def test_then_releases_tasks_that_run_before_those_waiting(workers):
    tasks = [Task(f"t{x}", "test_runmany:square", {"x": x}) for x in (1, 2, 3, 4)]
    order = []

    def then(o):
        if o.key == "t1":
            return [Task("after-t1", "test_runmany:square", {"x": 10}),
                    Task("after-t1b", "test_runmany:square", {"x": 11})]
        return []

    outs = run_tasks(tasks, workers=workers, on_outcome=lambda o: order.append(o.key), then=then)
    assert [o.key for o in outs] == ["t1", "t2", "t3", "t4", "after-t1", "after-t1b"]
    assert [o.index for o in outs] == [0, 1, 2, 3, 4, 5]
    assert [o.result["square"] for o in outs] == [1, 4, 9, 16, 100, 121]
    assert sorted(order) == sorted(o.key for o in outs)
    if workers == 1:        # one at a time: the released tasks run straight after the task that released them
        assert order == ["t1", "after-t1", "after-t1b", "t2", "t3", "t4"]


def test_then_is_refused_on_ray():
    with pytest.raises(ValueError, match="local engine only"):
        run_tasks([Task("a", "test_runmany:square", {"x": 1})], engine="ray", then=lambda o: [])


@pytest.mark.parametrize("kwargs,message", [
    ({"engine": "spark"}, "--engine 'spark'"),
    ({"workers": 0}, "--workers 0"),
    ({"address": "auto"}, "needs --engine ray"),
    ({"engine": "ray", "address": "nowhere"}, "ray://HOST:PORT"),
])
def test_bad_engine_options_name_themselves(kwargs, message):
    kw = {"engine": "local", "workers": None, "address": None, **kwargs}
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        check_engine(kw["engine"], kw["workers"], kw["address"])


def test_duplicate_keys_and_tune_settings_off_ray_are_refused():
    with pytest.raises(ConfigError, match="unique"):
        run_tasks([Task("a", "test_runmany:square", {"x": 1})] * 2)
    with pytest.raises(ConfigError, match="need --engine ray"):
        run_tasks([Task("a", "test_runmany:square", {"x": 1})], tune={"scheduler": "asha"})


def test_the_layer_imports_neither_ray_nor_rclpy():
    import subprocess

    code = ("import sys, gridnav_ros.runmany, gridnav_ros.runmany.sweep, gridnav_ros.runmany.cli; "
            "print(sorted(m for m in ('ray', 'rclpy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60)
    assert out.stdout.strip() == "[]"


def test_the_ray_extra_pins_what_requirements_ray_pins():
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    pins = [line.strip() for line in (repo / "requirements-ray.txt").read_text().splitlines()
            if line.strip() and not line.startswith("#")]
    assert pins == ["ray[tune]==2.60.*"]
    assert f'"ray": ["{pins[0]}"]' in (repo / "setup.py").read_text()
