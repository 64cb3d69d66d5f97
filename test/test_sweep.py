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


"""``gridnav sweep``: the trials of a search space, the local engine = one after another, bad input, Ctrl-C."""

import json
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from gridnav_ros.cli import main
from gridnav_ros.core.base.errors import ConfigError
from gridnav_ros.core.records.metrics import RESULT_FIELDS
from gridnav_ros.runmany.sweep import checked_trials, draw_trials, load_sweep
from sweep_trials import sweep_trials

REPO = Path(__file__).resolve().parents[1]

SMALL = """\
base: {world: grid4, algo: q_learning, episodes: 30, epsilon: 0.4, epsilon_schedule: constant}
space:
  alpha: {grid: [0.2, 0.9]}
  gamma: {uniform: [0.5, 0.99]}
samples: 2
metric: mean_return
"""


def _write(tmp_path: Path, text: str, name: str = "space.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_the_trials_are_the_grid_times_the_seeded_draws(tmp_path):
    text = SMALL.replace("samples: 2", "samples: 3") + "seed: 5\n"
    sweep = load_sweep(_write(tmp_path, text.replace("uniform: [0.5, 0.99]", "loguniform: [0.01, 0.99]")))
    assert len(sweep.trials) == 2 * 3
    assert [t["alpha"] for t in sweep.trials] == [0.2] * 3 + [0.9] * 3
    gammas = [t["gamma"] for t in sweep.trials]
    assert all(0.01 <= g <= 0.99 for g in gammas) and len(set(gammas)) == 6
    assert draw_trials(sweep) == sweep.trials                      # the same seed draws the same values
    other = load_sweep(_write(tmp_path, text.replace("seed: 5", "seed: 6"), "other.yaml"))
    assert [t["gamma"] for t in other.trials] != [t["gamma"] for t in sweep.trials]
    assert sweep.metric == "final_mean_return" and sweep.mode == "max"


def test_choice_draws_only_its_values_and_flags_take_dashes(tmp_path):
    sweep = load_sweep(_write(tmp_path, "base: {world: grid4, algo: dyna_q, episodes: 5}\n"
                                        "space:\n  planning-steps: {choice: [0, 5, 50]}\n  "
                                        "random_start: {grid: [true, false]}\nsamples: 4\n"))
    assert len(sweep.trials) == 8
    assert {t["planning-steps"] for t in sweep.trials} <= {0, 5, 50}
    assert len({t["planning-steps"] for t in sweep.trials}) > 1


def test_a_trial_is_made_by_the_config_schema(tmp_path):
    from gridnav_ros.runmany.sweep import make_trial_config, tasks_of, trial_settings

    sweep = load_sweep(_write(tmp_path, "base: {world: grid4, algorithm: dqn, dqn: {preset: thesis}, gamma: 0.9}\n"
                                        "space:\n  dqn.lr: {grid: [0.01, 0.02]}\n  envs: {grid: [2]}\n"))
    cfgs = [make_trial_config(*trial_settings("t", {**sweep.base, **values})[:2]) for values in sweep.trials]
    assert [(c.dqn_config.preset, c.dqn_config.lr, c.num_envs) for c in cfgs] == [
        ("thesis", 0.01, 2), ("thesis", 0.02, 2)]
    assert cfgs[0].dqn_config.gamma == 0.9          # set, so applied (the thesis preset's own is 0.98)
    tasks = tasks_of(sweep, tmp_path / "out")
    assert [t.params for t in tasks] == [{"dqn.lr": 0.01, "envs": 2}, {"dqn.lr": 0.02, "envs": 2}]
    assert tasks[1].kwargs["settings"]["dqn"] == {"preset": "thesis", "lr": 0.02}


def test_the_sweep_does_not_import_the_command_line():
    import ast

    for path in (REPO / "gridnav_ros" / "runmany").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                names = [f"{'.' * node.level}{node.module or ''}"] + [f"{'.' * node.level}{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            assert not any(n in ("..cli", "gridnav_ros.cli") for n in names), (path.name, names)


def test_the_local_engine_gives_the_serial_results(tmp_path, capsys):
    space = _write(tmp_path, SMALL)
    assert main(["sweep", str(space), "--workers", "2", "--out", str(tmp_path / "pool")]) == 0
    lines = capsys.readouterr().err.splitlines()
    assert sum(" done " in line for line in lines) == 4             # one line per finished trial
    assert any(line.startswith("[") and "4/4 trials" in line for line in lines)     # and the bar
    assert main(["sweep", str(space), "--workers", "1", "--out", str(tmp_path / "serial"), "--no-progress"]) == 0
    pool, serial = sweep_trials(tmp_path / "pool"), sweep_trials(tmp_path / "serial")
    assert list(pool) == [f"trial_{i:03d}" for i in range(4)]
    assert pool == serial
    ranks = [(tmp_path / d / "results.csv").read_text().splitlines() for d in ("pool", "serial")]
    assert [r.split(",")[:3] for r in ranks[0]] == [r.split(",")[:3] for r in ranks[1]]
    for name in ("results.md", "best.yaml", "best.json", "plot.png", "sweep.yaml"):
        assert (tmp_path / "pool" / name).is_file(), name
    files = {p.name for p in (tmp_path / "pool" / "trials" / "trial_000").iterdir()}
    assert {"config.json", "summary.json", "episodes.jsonl", "episodes.csv", "q_table.npz"} <= files


def test_best_yaml_trains_the_best_trial_again(tmp_path, capsys):
    space = _write(tmp_path, SMALL)
    assert main(["sweep", str(space), "--workers", "1", "--out", str(tmp_path / "s"), "--no-progress"]) == 0
    best = json.loads((tmp_path / "s" / "best.json").read_text())
    values = [json.loads((t / "summary.json").read_text())["final_mean_return"]
              for t in sorted((tmp_path / "s" / "trials").iterdir())]
    assert best["value"] == max(values)
    capsys.readouterr()
    assert main(["train", "--config", str(tmp_path / "s" / "best.yaml"), "--out", str(tmp_path / "again"),
                 "--json", "--no-progress"]) == 0
    again = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert {k: again[k] for k in RESULT_FIELDS} == {k: best["summary"][k] for k in RESULT_FIELDS}


def test_the_sweep_folder_replaces_links_and_never_writes_through_them(tmp_path, capsys):
    """--overwrite of a sweep folder whose report files and ``trials`` are links to files and folders
    outside it: each link is replaced by the sweep's own file, and nothing outside is touched.
    """
    space = _write(tmp_path, SMALL.replace("samples: 2", "samples: 1"))
    outside, out = tmp_path / "outside", tmp_path / "s"
    (outside / "trials").mkdir(parents=True)
    out.mkdir()
    names = ("results.csv", "results.md", "best.yaml", "best.json", "plot.png", "sweep.yaml")
    for name in names:
        (outside / name).write_text("keep me")
        (out / name).symlink_to(outside / name)
    (outside / "trials" / "mine.txt").write_text("keep me")
    (out / "trials").symlink_to(outside / "trials")
    assert main(["sweep", str(space), "--workers", "1", "--out", str(out), "--overwrite", "--no-progress"]) == 0
    for name in names:
        assert (out / name).is_file() and not (out / name).is_symlink(), name
        assert (outside / name).read_text() == "keep me", name
    assert (out / "trials").is_dir() and not (out / "trials").is_symlink()
    assert sorted(p.name for p in (outside / "trials").iterdir()) == ["mine.txt"]


def test_a_metric_no_trial_reached_ranks_by_the_fallback_and_says_so(tmp_path, capsys):
    """No trial converges in 3 episodes: the trials are ranked by the final mean return, the report,
    best.json, the plot's title and the last line say so, and best.yaml trains the best again.
    """
    text = SMALL.replace("episodes: 30", "episodes: 3").replace("grid4", "grid20")
    space = _write(tmp_path, text.replace("metric: mean_return", "metric: convergence_episode\nmode: min"))
    assert main(["sweep", str(space), "--workers", "1", "--out", str(tmp_path / "s"), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "final_mean_return" in out and "(no trial has a value of convergence_episode)" in out
    best = json.loads((tmp_path / "s" / "best.json").read_text())
    assert best["metric"] == "final_mean_return" and best["no_value_of"] == "convergence_episode"
    rows = [line.split(",") for line in (tmp_path / "s" / "results.csv").read_text().splitlines()[1:]]
    returns = [float(r[6]) for r in rows]               # rank, trial, status, alpha, gamma, metric, return
    assert returns == sorted(returns, reverse=True) and best["value"] == returns[0]
    assert "ranked by final_mean_return (max) instead" in (tmp_path / "s" / "results.md").read_text()
    assert (tmp_path / "s" / "best.yaml").is_file() and (tmp_path / "s" / "plot.png").is_file()


@pytest.mark.parametrize("name", sorted(p.name for p in (REPO / "config" / "sweeps").glob("*.yaml")))
def test_every_example_sweep_gives_an_answer_in_its_own_metric(tmp_path, name):
    assert main(["sweep", str(REPO / "config" / "sweeps" / name), "--workers", "2", "--out", str(tmp_path / "s"),
                 "--no-progress"]) == 0
    best = json.loads((tmp_path / "s" / "best.json").read_text())
    assert best["metric"] == load_sweep(REPO / "config" / "sweeps" / name).metric and "no_value_of" not in best


BAD = [
    ("space:\n  alpah: {grid: [0.1]}\n", "unknown option 'alpah' (did you mean 'alpha'?)"),
    ("base: {wrld: grid4}\nspace:\n  alpha: {grid: [0.1]}\n", "unknown option 'wrld'"),
    ("space:\n  alpha: {uniform: [0.9, 0.1]}\n", "space.alpha: uniform needs low < high"),
    ("space:\n  alpha: {normal: [0.1, 0.2]}\n", "space.alpha: unknown kind 'normal'"),
    ("space:\n  alpha: {loguniform: [0, 0.5]}\n", "loguniform needs 0 < low"),
    ("space:\n  alpha: [0.1, 0.2]\n", "space.alpha: give one of grid, choice, uniform, loguniform"),
    ("space:\n  alpha: {grid: [0.5, 1.5]}\n", "trial 1 (alpha=1.5): alpha=1.5 is outside"),
    ("space:\n  out: {grid: [a, b]}\n", "option 'out' is set by the sweep itself"),
    ("space:\n  alpha: {grid: [0.1]}\nmetric: speed\n", "metric 'speed' is not a figure"),
    ("space:\n  alpha: {grid: [0.1]}\nsamples: 3\n", "samples=3 would repeat identical trials"),
    ("spaces:\n  alpha: {grid: [0.1]}\n", "unknown key 'spaces'"),
    ("base: {planning-steps: 5}\nspace:\n  planning_steps: {grid: [1]}\n", "is both in base and in space"),
    ("space: [\n", "is not valid YAML"),
    ("space:\n  dqn.lrr: {grid: [0.1]}\n", "trial 0 (dqn.lrr=0.1): unknown DQN option 'lrr' (did you mean 'lr'?)"),
    ("space:\n  world.size: {grid: [1]}\n", "'world.size': only the options of dqn, pg, arena"),
    ("space:\n  arena.radius: {grid: [3]}\n", "arena is a setting of the arena worlds"),
    ("space:\n  alpha: {grid: [%s]}\n  seed: {grid: [%s]}\n" % (", ".join(["0.5"] * 1600), ", ".join(["1"] * 1600)),
     "1600 x 1600 x 1 = 2,560,000 trials, more than 100,000 (the most a sweep runs)"),
]


@pytest.mark.parametrize("text,message", BAD)
def test_a_bad_sweep_file_is_one_line_and_exit_2(tmp_path, capsys, text, message):
    space = _write(tmp_path, text)
    assert main(["sweep", str(space), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("gridnav: error: "), err
    assert message in err, err
    assert not (tmp_path / "out").exists()          # nothing ran


def test_a_sweep_file_of_random_bytes_is_one_line(tmp_path, capsys):
    space = tmp_path / "space.yaml"
    space.write_bytes(bytes(range(128, 256)) * 8)
    assert main(["sweep", str(space), "--dry-run"]) == 2
    assert capsys.readouterr().err == f"gridnav: error: sweep file {str(space)!r} is not text (UTF-8)\n"


def test_a_dry_run_prints_each_trial_as_it_is_checked(tmp_path, capsys):
    assert main(["sweep", str(_write(tmp_path, SMALL)), "--dry-run"]) == 0
    out, err = capsys.readouterr()
    assert err == "gridnav sweep: 4 trials\n" and [line.split()[0] for line in out.splitlines()] == \
        ["trial_000", "trial_001", "trial_002", "trial_003"]
    space = _write(tmp_path, "space:\n  alpha: {grid: [0.5, 1.5]}\n")
    trials = checked_trials(load_sweep(space, check=False))
    assert next(trials) == (0, {"alpha": 0.5})                 # the first is out before the second is checked
    with pytest.raises(ConfigError, match=r"trial 1 \(alpha=1.5\): alpha=1.5 is outside"):
        next(trials)
    assert main(["sweep", str(space), "--dry-run"]) == 2
    out, err = capsys.readouterr()
    assert out.startswith("trial_000  alpha=0.5") and err.splitlines()[-1].startswith("gridnav: error: ")


def test_a_bad_sweep_file_from_the_command_line(tmp_path):
    space = _write(tmp_path, "space:\n  planning_stepz: {grid: [1, 2]}\n")
    p = subprocess.run([sys.executable, "-m", "gridnav_ros", "sweep", str(space)], capture_output=True, text=True,
                       cwd=tmp_path, timeout=60)
    assert p.returncode == 2
    assert p.stderr.splitlines() == [f"gridnav: error: {space}: space: unknown option 'planning_stepz' "
                                     "(did you mean 'planning_steps'?)"]


def test_asha_and_address_need_ray(tmp_path):
    space = _write(tmp_path, SMALL)
    with pytest.raises(ConfigError, match="--asha needs --engine ray"):
        from gridnav_ros.cli import build_parser

        from gridnav_ros.runmany.cli import run_cli

        run_cli(build_parser().parse_args(["sweep", str(space), "--asha", "--out", str(tmp_path / "o")]))
    assert main(["sweep", str(space), "--address", "auto", "--out", str(tmp_path / "o")]) == 2
    assert main(["sweep", str(space), "--workers", "0", "--out", str(tmp_path / "o")]) == 2


SLOW = """\
base: {world: maze25, algo: sarsa, epsilon: 1.0, epsilon_min: 1.0, episodes: 400}
space:
  seed: {grid: [1, 2, 3, 4, 5, 6, 7, 8]}
"""     # a random walk: every episode runs to its 500-step limit, about 5 s a trial on the Python path


@pytest.mark.slow
def test_ctrl_c_stops_the_sweep_and_keeps_the_finished_trials(tmp_path):
    space = _write(tmp_path, SLOW)
    out = tmp_path / "sweep"
    # the Python path and trials of fixed length: the signal comes while trials run (the compiled
    # kernel, or learning trials, can finish all 8 before the first 'done' line reaches us)
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(REPO), GRIDNAV_KERNEL="python")
    # SIGINT as a terminal's Ctrl-C finds it: a test run started in the background by a shell without job
    # control inherits SIGINT ignored, and Python then never raises KeyboardInterrupt
    p = subprocess.Popen([sys.executable, "-m", "gridnav_ros", "sweep", str(space), "--workers", "2",
                          "--out", str(out)], stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                         cwd=tmp_path, env=env, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    lines: list[str] = []
    first = threading.Event()

    def read() -> None:
        for line in p.stderr:
            lines.append(line.rstrip("\n"))
            if " done " in line:
                first.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        assert first.wait(120), lines
        p.send_signal(signal.SIGINT)
        rc = p.wait(60)
    finally:
        if p.poll() is None:
            p.kill()
    reader.join(10)
    assert rc == 130, lines
    finished = sorted(t.name for t in (out / "trials").iterdir())
    assert 1 <= len(finished) < 8, (finished, lines)
    for name in finished:                                  # every folder kept is a whole run folder
        assert (out / "trials" / name / "summary.json").is_file() and (out / "trials" / name / "curves.png").is_file()
    rows = (out / "results.csv").read_text().splitlines()[1:]
    assert sorted(r.split(",")[1] for r in rows) == finished
    assert lines[-1] == f"gridnav: interrupted: {len(finished)} of 8 trials finished, kept in {out}"
    assert "(interrupted)" in (out / "results.md").read_text()
    assert not list((out / "trials").glob("*/.*.tmp"))      # the sweep has ended: its workers with it


def test_ctrl_c_keeps_the_finished_trials_whose_outcome_it_cut_off(tmp_path, monkeypatch, capsys):
    """A trial that wrote its summary.json (its last file) but whose outcome Ctrl-C stopped on its way to
    the sweep (a pool's result queue) is kept and reported; a trial cut short is removed.
    """
    from gridnav_ros.runmany import engine
    from gridnav_ros.runmany.task import Interrupted

    out = tmp_path / "sweep"

    def ctrl_c_at_the_end(tasks, **kwargs):
        done = engine._run_here(tasks[:3], None)      # three trials ran to their end
        (out / "trials" / "trial_003").mkdir(parents=True)
        (out / "trials" / "trial_003" / "episodes.jsonl").write_text("")      # one was cut short
        raise Interrupted(done[:1])                   # one outcome reached the sweep before Ctrl-C

    monkeypatch.setattr(engine, "run_tasks", ctrl_c_at_the_end)
    assert main(["sweep", str(_write(tmp_path, SMALL)), "--out", str(out), "--no-progress"]) == 130
    assert sorted(t.name for t in (out / "trials").iterdir()) == ["trial_000", "trial_001", "trial_002"]
    rows = [r.split(",") for r in (out / "results.csv").read_text().splitlines()[1:]]
    assert sorted((r[1], r[2]) for r in rows) == [("trial_000", "done"), ("trial_001", "done"), ("trial_002", "done")]
    assert all(r[5] for r in rows)                    # each with its metric (mean_return)
    err = capsys.readouterr().err.splitlines()
    assert err[-1] == f"gridnav: interrupted: 3 of 4 trials finished, kept in {out}"
