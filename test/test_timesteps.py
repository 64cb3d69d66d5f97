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

"""A budget in env steps (``--total-timesteps``, ``total_timesteps``) beside ``--episodes``: whichever comes first."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gridnav_ros.cli import main
from gridnav_ros.core.base.errors import ConfigError
from gridnav_ros.core.records.runlog import read_records
from gridnav_ros.core.training.config import make_config
from gridnav_ros.core.training.factory import build_agent, build_world
from gridnav_ros.core.training.learners import make_learner
from gridnav_ros.core.training.loop import run
from gridnav_ros.core.training.session import run_training
from gridnav_ros.core.worlds.pool import WorldPool
from resume_harness import cut_and_resume

FIGURES = ("episode", "steps", "return", "success", "collisions", "epsilon", "greedy_steps", "success_rate")


def _figures(run_dir):
    return [[r[k] for k in FIGURES] for r in read_records(run_dir / "episodes.jsonl")]


def test_the_budget_is_a_setting_checked_once():
    assert make_config({}).total_timesteps is None
    assert make_config({"total_timesteps": "500"}).total_timesteps == 500
    with pytest.raises(ConfigError, match="total_timesteps=0 must be at least 1"):
        make_config({"total_timesteps": 0})


def test_k_environments_count_together():
    """A pool of K: the run stops after the step at which the K together reach the budget (as SB3 counts)."""
    worlds = [build_world(make_config({"world": "grid4", "seed": k})) for k in range(3)]
    pool = WorldPool(worlds)
    calls = []
    step = pool.step
    pool.step = lambda *a, **kw: calls.append(1) or step(*a, **kw)
    run(pool, make_learner(None, 3, rng=np.random.default_rng(0), n_actions=pool.n_actions),
        episodes=10 ** 6, steps=10)
    assert len(calls) == 4              # 4 x 3 = 12 steps: the first count at or past 10


def _tabular(kernel: bool, steps: int | None, episodes: int = 1000):
    cfg = make_config({"world": "windy5", "algo": "dyna_q", "planning_steps": 5, "random_start": True, "seed": 4})
    world = build_world(cfg)
    agent = build_agent(cfg, world.n_states, world.n_actions, world)
    records = []
    run(WorldPool([world]), make_learner(agent), episodes=episodes, steps=steps, callback=records.append,
        kernel=kernel)
    rows = [{k: v for k, v in r.to_dict().items() if k != "wall_time_s"} for r in records]
    return rows, agent.Q.tolist(), world.np_random.bit_generator.state, agent.rng.bit_generator.state


def test_a_tabular_run_in_one_world_ends_the_episode_that_crosses_the_budget():
    """The compiled kernel plays whole episodes; the Python path ends where it does (same records, Q-table and
    generators), and the records are the first ones of the run without a budget.
    """
    free = _tabular(True, None, episodes=30)
    budget = sum(r["steps"] for r in free[0][:20]) - 1          # crossed by the 20th episode
    compiled, python = _tabular(True, budget), _tabular(False, budget)
    assert compiled == python
    assert compiled[0] == free[0][:20]
    assert compiled[1] == _tabular(False, None, episodes=20)[1]


def test_the_summary_says_which_bound_ended_the_run(tmp_path, capsys):
    args = ["train", "--world", "grid4", "--algo", "q_learning", "--seed", "2", "--no-plot", "--no-progress"]
    assert main(args + ["--episodes", "500", "--total-timesteps", "60", "--out", str(tmp_path / "a"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["stopped_by"] == "total_timesteps" and summary["episodes"] < 500
    steps = [r["steps"] for r in read_records(tmp_path / "a" / "episodes.jsonl")]
    assert sum(steps[:-1]) < 60 <= sum(steps) == summary["total_steps"]
    assert main(args + ["--episodes", "3", "--total-timesteps", "100000", "--out", str(tmp_path / "b")]) == 0
    table = capsys.readouterr().out
    assert "ended by" in table and "episodes (" in table
    assert main(args + ["--episodes", "3", "--out", str(tmp_path / "c"), "--json"]) == 0
    assert "stopped_by" not in json.loads(capsys.readouterr().out)      # no budget: the summary as it was


def test_files_and_sweeps_read_it(tmp_path):
    from gridnav_ros.runmany.sweep import load_sweep, make_trial_config, trial_settings

    (tmp_path / "train.yaml").write_text("world: grid4\ntotal_timesteps: 70\n")
    (tmp_path / "s.yaml").write_text("base: {world: grid4, episodes: 5}\nspace: {total_timesteps: {grid: [40, 80]}}\n")
    assert main(["train", "--config", str(tmp_path / "train.yaml"), "--out", str(tmp_path / "r"), "--no-plot",
                 "--no-progress"]) == 0
    assert json.loads((tmp_path / "r" / "config.json").read_text())["total_timesteps"] == 70
    sweep = load_sweep(tmp_path / "s.yaml")
    budgets = [make_trial_config(trial_settings(sweep.path, {**sweep.base, **t})[0]).total_timesteps
               for t in sweep.trials]
    assert budgets == [40, 80]


def test_a_resumed_budgeted_run_is_the_uninterrupted_one(tmp_path):
    """The steps of the episodes kept count: a run killed and resumed ends where the uninterrupted run ended;
    a run ended by its budget goes on when the budget grows, and one at its budget has nothing to resume.
    """
    cfg = {"world": "windy5", "algo": "sarsa", "episodes": 1000, "seed": 3, "plot": False}
    free, _, _ = run_training(make_config(cfg, {"episodes": 40, "run_dir": str(tmp_path / "free")}))
    steps = [r["steps"] for r in read_records(tmp_path / "free" / "episodes.jsonl")]
    small, large = sum(steps[:25]), sum(steps[:35])
    straight, _, _ = run_training(make_config(cfg, {"total_timesteps": large, "run_dir": str(tmp_path / "a")}))
    assert straight["episodes"] == 35 and straight["stopped_by"] == "total_timesteps"

    resumed, _, _ = cut_and_resume(dict(cfg, total_timesteps=large), tmp_path / "b", at=30, every=7)
    assert resumed["resumed_from"] == 28 and resumed["stopped_by"] == "total_timesteps"
    assert _figures(tmp_path / "b") == _figures(tmp_path / "a")
    assert np.array_equal(np.load(tmp_path / "a" / "q_table.npz")["Q"], np.load(tmp_path / "b" / "q_table.npz")["Q"])
    # ended by a smaller budget (checkpointed at its last episode), then resumed with the larger one
    run_training(make_config(cfg, {"total_timesteps": small, "run_dir": str(tmp_path / "c")}), checkpoint_every=1)
    with pytest.raises(ConfigError, match=f"has taken {small} of {small} steps already: nothing to resume"):
        run_training(make_config(cfg, {"total_timesteps": small, "run_dir": str(tmp_path / "c")}), resume=True)
    assert main(["train", "--resume", str(tmp_path / "c"), "--total-timesteps", str(large), "--no-progress"]) == 0
    assert _figures(tmp_path / "c") == _figures(tmp_path / "a")
