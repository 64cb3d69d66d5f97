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

"""Every algorithm in every kind of world, through ``gridnav train``: it runs (a run folder, a checkpoint, a
DQN's with its replay, a resume that goes on from it) or is refused in one line before anything starts;
``gridnav compare`` reads every run folder the matrix wrote.
"""

import csv
import json
from pathlib import Path

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("gymnasium")

from gridnav_ros.cli import main  # noqa: E402
from gridnav_ros.core.base.algorithms import (ALGORITHMS, OFF_POLICY_ALGORITHMS, PG_ALGORITHMS,  # noqa: E402
                                              TABULAR_ALGORITHMS)

WORLDS = {
    "grid": ["--world", "grid4"],
    "ssmr": ["--world", "grid4", "--robot", "ssmr", "--max-steps", "60"],
    "discrete_env": ["--env", "FrozenLake-v1"],
    "box_env": ["--env", "CartPole-v1", "--max-steps", "60"],
    "nav_env": ["--env", "gridnav/NavStage1-v0", "--max-steps", "25"],
    "continuous_env": ["--env", "gridnav/NavStage1Continuous-v0", "--max-steps", "25"],
    "arena": ["--world", "arena", "--envs", "2", "--max-steps", "25", "--eval-episodes", "2"],
}
#: small rollouts, so that the policy agents update within a smoke run
PG_SMOKE = ["--pg", "n_steps=16", "--pg", "batch_size=16", "--pg", "envs=2", "--pg", "learning_starts=20",
            "--pg", "buffer_size=1000", "--pg", "hidden=[16]"]
#: what each refusal names (the algorithm and why)
REFUSED = {(algo, world): "learns a table over integer states" for algo in TABULAR_ALGORITHMS if algo != "random"
           for world in ("box_env", "nav_env")}
REFUSED.update({(algo, "arena"): "does not run in the arena" for algo in TABULAR_ALGORITHMS if algo != "random"})
REFUSED.update({(algo, "continuous_env"): "learns a table over integer states" for algo in TABULAR_ALGORITHMS
                if algo != "random"})
REFUSED.update({(algo, "continuous_env"): "chooses among discrete actions" for algo in ("dqn", "random")})
REFUSED.update({(algo, world): "learns continuous actions" for algo in OFF_POLICY_ALGORITHMS
                for world in WORLDS if world != "continuous_env"})
#: the runs with nothing to resume: uniform random actions over vector observations keep no state
STATELESS = {("random", "box_env"), ("random", "nav_env"), ("random", "arena")}


def _train(args, capsys) -> tuple[int, str, str]:
    rc = main(["train", *args, "--no-progress", "--no-plot", "--json"])
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.mark.parametrize("world", list(WORLDS))
@pytest.mark.parametrize("algo", ALGORITHMS)
def test_every_algorithm_in_every_world_runs_checkpoints_and_resumes_or_is_refused(tmp_path, capsys, algo, world):
    run = tmp_path / "run"
    args = [*WORLDS[world], "--algo", algo, "--seed", "2", "--out", str(run)]
    if algo in PG_ALGORITHMS:
        args += PG_SMOKE
    rc, out, err = _train([*args, "--episodes", "4", "--checkpoint-every", "2"], capsys)
    if (algo, world) in REFUSED:
        lines = err.strip().splitlines()
        assert rc == 2 and len(lines) == 1 and lines[0].startswith("gridnav: error: "), err
        assert algo in lines[0] and REFUSED[(algo, world)] in lines[0], lines[0]
        assert not run.exists(), "a refused run must not leave a run folder"
        return
    assert rc == 0, err[-2000:]
    summary = json.loads(out)
    assert summary["episodes"] == 4 and summary["algo"] == algo
    records = [json.loads(line) for line in (run / "episodes.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in records] == [1, 2, 3, 4]
    assert (run / "summary.json").is_file() and (run / "config.json").is_file()
    if (algo, world) in STATELESS:
        rc, _, err = _train(["--resume", str(run), "--episodes", "6"], capsys)
        assert rc == 2 and "nothing to resume" in err and len(err.strip().splitlines()) == 1, err
        return
    checkpoints = sorted(p.name for p in run.glob("checkpoint.*"))
    assert len(checkpoints) == 1, checkpoints
    if algo == "dqn":           # every DQN's checkpoint holds its replay buffer (the stored observations too)
        saved = torch.load(run / checkpoints[0], weights_only=True)
        assert saved["replay"]["count"] > 0 and ("store" in saved) == (world in ("box_env", "nav_env", "arena")), world
    rc, out, err = _train(["--resume", str(run), "--episodes", "6"], capsys)
    assert rc == 0, err[-2000:]
    resumed = json.loads(out)
    assert resumed["resumed_from"] == 4 and resumed["episodes"] == 6
    records = [json.loads(line) for line in (run / "episodes.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in records] == list(range(1, 7))


def test_gridnav_compare_reads_the_run_folders_of_every_kind_of_world(tmp_path, capsys):
    runs = tmp_path / "runs"
    for world in WORLDS:
        for algo in ("dqn", "ppo"):
            if (algo, world) in REFUSED:
                continue
            out = str(runs / f"{world}-{algo}")
            args = [*WORLDS[world], "--algo", algo, "--seed", "1", "--episodes", "3", "--out", out]
            assert _train(args + (PG_SMOKE if algo == "ppo" else []), capsys)[0] == 0
    rc = main(["compare", str(runs), "--by", "algo", "--out", str(tmp_path / "cmp")])
    out = capsys.readouterr()
    assert rc == 0, out.err[-2000:]
    assert "dqn" in out.out and "ppo" in out.out
    assert (tmp_path / "cmp" / "compare.md").is_file() and (tmp_path / "cmp" / "compare.png").is_file()
    assert Path(tmp_path / "cmp" / "compare.csv").read_text().count("\n") >= 3
    assert main(["compare", str(runs), "--by", "world", "--out", str(tmp_path / "by_world")]) == 0
    with open(tmp_path / "by_world" / "compare.csv") as fh:
        rows = {r["group"]: r for r in csv.DictReader(fh)}
    evaluated = {g for g, r in rows.items() if r["eval_steps"]}        # runs that end with a greedy evaluation
    assert evaluated == {"arena", "CartPole-v1", "FrozenLake-v1", "gridnav/NavStage1-v0",
                         "gridnav/NavStage1Continuous-v0"}, rows.keys()      # not grid4
    assert rows["CartPole-v1"]["eval_return"] and "greedy evaluation return" in capsys.readouterr().out
