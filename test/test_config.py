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

"""One truth per setting and per figure: the value coercer, the params-file mapping, the
atomic writer, the optimum and the solvers' convergence.
"""

import dataclasses
import json
import os
import re
import stat

import numpy as np
import pytest

from gridnav_ros.cli import main
from gridnav_ros.core.base.files import atomic_copy, atomic_open, atomic_write_text
from gridnav_ros.core.training.config import load_config, make_config
from gridnav_ros.core.base.errors import ConfigError
from gridnav_ros.core.training.factory import build_world
from gridnav_ros.core.worlds.mdp import NotConverged, TabularMDP, policy_evaluation, value_iteration
from gridnav_ros.core.records.metrics import EpisodeEnd, EpisodeRecord, RunSummary, Streak, streak_start, summarize
from gridnav_ros.core.base.values import coerce
from gridnav_ros.core.worlds.registry import make_world
from gridnav_ros.nodes.params import (agent_specs, load_params_config, read_params_file, sim_specs,
                                      training_settings, validate)


# ------------------------------------------------------------------ values

@pytest.mark.parametrize("value, kind, expected", [
    (True, "bool", True), ("yes", "bool", True), ("Off", "bool", False), ("n", "bool", False),
    (3, "int", 3), (3.0, "int", 3), ("4", "int", 4), ("1e3", "int", 1000), (np.int64(5), "int", 5),
    (1, "float", 1.0), ("5e-4", "float", 5e-4), ("abc", "str", "abc"),
    ([1, 2], "cell", [1, 2]), ([], "cell", None), (None, "cell", None), ("null", "cell", None),
    ("~", "cell", None), ("", "cell", None),
])
def test_one_coercer_accepts(value, kind, expected):
    got = coerce(value, kind, "x")
    assert got == expected and type(got) is type(expected)


@pytest.mark.parametrize("value, kind, message", [
    (5, "bool", "must be true or false"), (1, "bool", "must be true or false"),
    ("maybe", "bool", "must be true or false"), (True, "int", "must be an integer"),
    (1.5, "int", "must be an integer"), ("1.5", "int", "must be an integer"),
    (float("nan"), "int", "must be an integer"), (float("nan"), "float", "must be finite"),
    (float("inf"), "float", "must be finite"), ("abc", "float", "must be a number"),
    (3, "str", "must be a string"), ("abc", "cell", "must be a cell"), ([1, -1], "cell", "non-negative"),
    ([1, 2, 3], "cell", "non-negative"), (["a", "b"], "cell", "non-negative"),
])
def test_one_coercer_refuses_with_the_label(value, kind, message):
    with pytest.raises(ConfigError, match=message) as exc:
        coerce(value, kind, "parameter x")
    assert str(exc.value).startswith("parameter x=")


def test_every_reader_spells_booleans_alike():
    """TrainConfig, node parameters and DQN options agree on what a boolean is."""
    from gridnav_ros.core.agents.dqn.presets import make_config as dqn_config

    for word, value in (("on", True), ("no", False), ("TRUE", True)):
        assert make_config({"random_start": word}).random_start is value
        assert validate(sim_specs(), {"random_start": word})["random_start"] is value
        assert dqn_config({"double": word}).double is value
    for bad in (5, "maybe"):
        with pytest.raises(ConfigError, match="true or false"):
            make_config({"random_start": bad})
        with pytest.raises(ConfigError, match="true or false"):
            validate(sim_specs(), {"random_start": bad})
        with pytest.raises(ConfigError, match="true or false"):
            dqn_config({"double": bad})


# ------------------------------------------------------------ the schema

def test_a_setting_given_applies_also_at_a_default_value():
    """Unset, γ and ε are each family's own (one place); set -- even to the tabular default -- they apply."""
    from gridnav_ros.core.agents.exploration import EPSILON_DEFAULTS

    tabular = make_config({})
    assert (tabular.gamma, tabular.discount, tabular.epsilon_config) == (None, 0.9, EPSILON_DEFAULTS["tabular"])
    assert make_config({"algo": "dqn"}).dqn_config.gamma == 0.95
    assert make_config({"algo": "dqn", "gamma": 0.9}).dqn_config.gamma == 0.9           # ignored before
    assert make_config({"algo": "ppo"}).pg_config.gamma == 0.99
    assert make_config({"algo": "ppo", "gamma": 0.9}).pg_config.gamma == 0.9
    dqn = make_config({"algo": "dqn", "epsilon": 0.7}).dqn_config
    assert (dqn.epsilon, dqn.epsilon_min) == (0.7, EPSILON_DEFAULTS["dqn"].epsilon_min)
    assert make_config({"algo": "dqn", "dqn": {"preset": "thesis"}}).dqn_config.epsilon_min == 0.001
    assert make_config({"algo": "dqn", "epsilon_min": 0.01, "dqn": {"preset": "thesis"}}).dqn_config.epsilon_min == 0.01


def test_option_mappings_merge_key_by_key_and_the_config_round_trips():
    cfg = make_config({"world": "arena_random", "algo": "ppo", "pg": {"preset": "grid"}, "arena": {"radius": 6}},
                      {"pg": {"lr": "1e-3"}, "max_steps": 40, "algorithm": "a2c"})
    assert cfg.pg == {"preset": "grid", "lr": 0.001} and cfg.algo == "a2c"
    assert (cfg.pg_config.lr, cfg.pg_config.n_steps) == (0.001, 8)           # the grid preset's a2c, lr set
    assert (cfg.arena_config.radius, cfg.arena_config.max_frames, cfg.arena_config.random_start) == (6.0, 120, True)
    assert make_config(json.loads(json.dumps(cfg.to_dict()))) == cfg          # what config.json holds
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.alpha = 0.5


@pytest.mark.parametrize("settings, message", [
    ({"dqn": {"lrr": 1}}, "unknown DQN option 'lrr' (did you mean 'lr'?)"),
    ({"dqn": {"preset": "nope"}}, "unknown DQN preset 'nope'"),
    ({"algo": "dqn", "dqn": {"loss": "l1"}}, "unknown DQN loss 'l1'"),
    ({"pg": {"bogus": 1}}, "unknown pg option 'bogus'"),
    ({"algo": "ppo", "pg": {"clip_range": 0}}, "clip_range=0"),
    ({"world": "arena", "arena": {"colour": 3}}, "unknown arena parameter 'colour'"),
    ({"world": "arena", "arena": {"radius": "big"}}, "arena radius='big' must be a number"),
    ({"world": "arena", "obs": "lidar"}, "unknown arena observation 'lidar'"),
    ({"epsilon_schedule": "cosine"}, "unknown epsilon schedule 'cosine'"),
    ({"algo": "ppo", "epsilon": 1.5}, "epsilon=1.5 is outside"),     # checked, though PPO has no ε
    ({"robot": "tank"}, "unknown robot 'tank'"),
    ({"algorithm": "trpo"}, "unknown algorithm 'trpo'"),
])
def test_a_bad_option_anywhere_is_one_line_when_the_config_is_made(settings, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        make_config(settings)


# ------------------------------------------------------------ params files

def _ros(tmp_path, text):
    path = tmp_path / "params.yaml"
    path.write_text(text)
    return path


def test_ros_params_file_trains_the_robot_it_names(tmp_path):
    path = _ros(tmp_path, "/**:\n  ros__parameters:\n    world: grid4\n    robot: ssmr\n"
                          "    heading_bins: 4\n    seed: 3\n"
                          "agent_node:\n  ros__parameters:\n    algorithm: q_learning\n    alpha: 0.5\n"
                          "    odom_timeout: 2.0\n"
                          "sim_node:\n  ros__parameters:\n    random_start: true\n"
                          "trainer_node:\n  ros__parameters:\n    window: 7\n")
    cfg = load_params_config(path)
    assert (cfg.world, cfg.robot, cfg.heading_bins, cfg.seed) == ("grid4", "ssmr", 4, 3)
    assert (cfg.algo, cfg.alpha, cfg.random_start, cfg.window) == ("q_learning", 0.5, True, 7)
    world = build_world(cfg)
    assert world.n_states == 16 * 4 and world.n_actions == 4       # the skid-steer world


def test_cli_trains_the_skid_steer_world_from_a_ros_file(tmp_path, capsys):
    path = _ros(tmp_path, "/**:\n  ros__parameters:\n    world: grid4\n    robot: ssmr\n"
                          "    episodes: 3\n")
    assert main(["train", "--config", str(path), "--json", "--no-progress",
                 "--out", str(tmp_path / "run")]) == 0
    capsys.readouterr()
    with np.load(tmp_path / "run" / "q_table.npz") as data:
        assert data["Q"].shape == (16 * 8, 4)


@pytest.mark.parametrize("text, message", [
    ("agent_node:\n  ros__parameters:\n    alphaa: 0.5\n", "unknown parameter 'alphaa' (did you mean 'alpha'?)"),
    ("/**:\n  ros__parameters:\n    nosuch: 1\n", "unknown parameter 'nosuch' under /**"),
    ("sim_node:\n  ros__parameters:\n    random_start: 5\n", "random_start=5 must be true or false"),
    ("agent_node:\n  ros__parameters:\n    seed: 2\nsim_node:\n  ros__parameters:\n    seed: 3\n",
     "disagree on seed"),
    ("agent_node:\n  ros__parameters:\n    cell_size: 0.2\n",         # the trainer would score other cells
     "agent_node has cell_size=0.2, trainer_node 0.0: the trainer scores the cells the agent learns on; set it "
     "under /**"),
    ("agent_node:\n  ros__parameters: 5\n", "must hold only a ros__parameters mapping"),
    ("other_node:\n  ros__parameters:\n    a: 1\n", "unknown node 'other_node'"),
])
def test_ros_params_file_rejects_what_it_would_drop(tmp_path, text, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        load_params_config(_ros(tmp_path, text))


def test_the_launch_files_params_are_checked_together_before_any_node_starts(tmp_path):
    """robot.launch.py and train.launch.py merge their arguments with ``merged_params_file``: a file in which
    the agent and the trainer would use different cells is refused there, as ``gridnav_launch`` refuses it.
    """
    from gridnav_ros.launcher import merged_params_file

    config = _ros(tmp_path, "agent_node:\n  ros__parameters:\n    cell_size: 0.2\n")
    with pytest.raises(ConfigError, match=re.escape("agent_node has cell_size=0.2, trainer_node 0.0")):
        merged_params_file(config, {"use_sim_time": False}, {"agent_node": {"policy": "q.npz"}}, tmp_path)
    good = merged_params_file(config, {"cell_size": 0.2}, {"agent_node": {"policy": "q.npz"}}, tmp_path)
    assert "cell_size: 0.2" in good.read_text()
    with pytest.raises(ConfigError, match=re.escape("parameter policy of agent_node must name a policy file in mode "
                                                    "eval")):       # nav.launch.py stepping:=realtime, no policy
        merged_params_file(_ros(tmp_path, "agent_node:\n  ros__parameters:\n    mode: eval\n"), {}, {}, tmp_path)


def test_the_nav_launch_merge_seeds_the_sim_for_the_agents_mode(tmp_path):
    """nav.launch.py's merge (``merged_params_file``, as gridnav_launch's): sim_node's episode_seeds follows
    agent_node's mode (train: gridnav train's sequence; eval: gridnav play's seed + i) unless the file sets it.
    """
    from pathlib import Path

    from gridnav_ros.launcher import merged_params_file
    from gridnav_ros.nodes.nav import nav_world

    nav = Path(__file__).resolve().parents[1] / "config" / "nav.yaml"

    def sim(config, per_node):
        return read_params_file(merged_params_file(config, {"world": nav_world(4)}, per_node, tmp_path / "m"))

    (tmp_path / "m").mkdir()
    params = sim(nav, {})
    assert (params["/**"]["world"], params["sim_node"]["episode_seeds"]) == ("nav_stage4", "train")
    assert sim(nav, {"agent_node": {"mode": "eval", "policy": "runs/nav4"}})["sim_node"]["episode_seeds"] == "play"
    own = _ros(tmp_path, nav.read_text() + "sim_node:\n  ros__parameters:\n    episode_seeds: play\n")
    assert sim(own, {})["sim_node"]["episode_seeds"] == "play"
    with pytest.raises(ConfigError, match=re.escape("stage 5 is not a nav stage (1 .. 4)")):
        nav_world(5)


def test_realtime_stepping_in_a_nav_world_drives_as_a_robot_in_both_launchers():
    """nav.launch.py's ``stepping:=realtime`` and gridnav_launch's ``--stepping realtime`` set the agent alike:
    no reset service, mode eval unless the mode is given; a policy alone means eval; a grid world is left as it is.
    """
    from pathlib import Path

    from gridnav_ros.launcher import _match_nav_stepping, apply_overrides, build_parser, nav_agent_settings

    assert nav_agent_settings("", None, None) == {}
    assert nav_agent_settings("runs/nav1", None, None) == {"policy": "runs/nav1", "mode": "eval"}
    assert nav_agent_settings("runs/nav1", "train", "realtime") == {"policy": "runs/nav1", "mode": "train",
                                                                    "reset_service": ""}
    assert nav_agent_settings(None, None, "realtime") == {"reset_service": "", "mode": "eval"}
    config = Path(__file__).resolve().parents[1] / "config"

    def agent(file, *argv):
        args = build_parser().parse_args(["--config", str(config / file), *argv])
        params = read_params_file(config / file)
        given = apply_overrides(params, args)
        _match_nav_stepping(params, args, given)
        return params.get("agent_node", {})

    got = agent("nav.yaml", "--stepping", "realtime", "--set", "agent_node.policy=runs/nav1")
    assert (got["mode"], got["reset_service"], got["policy"]) == ("eval", "", "runs/nav1")
    got = agent("nav.yaml", "--stepping", "realtime", "--set", "agent_node.mode=train")
    assert (got["mode"], got["reset_service"]) == ("train", "")
    assert agent("nav.yaml", "--stepping", "lockstep")["mode"] == "train"
    own = read_params_file(config / "train.yaml")["agent_node"]
    got = agent("train.yaml", "--stepping", "realtime")
    assert (got["mode"], got.get("reset_service")) == (own["mode"], own.get("reset_service"))


@pytest.mark.parametrize("text, message", [
    ("- agent_node\n- ros__parameters\n", "must hold a mapping"), ("just words\n", "must hold a mapping"),
    ("", "is empty: not a ROS parameters file"), ("{}\n", "is empty"), (None, "is a folder"),
])
def test_a_params_file_that_is_no_mapping_is_refused_by_the_nodes_and_the_cli_alike(tmp_path, text, message):
    from gridnav_ros.nodes.params import params_file_mapping

    path = tmp_path / "p.yaml"
    path.mkdir() if text is None else path.write_text(text)
    for read in (params_file_mapping, read_params_file):       # the nodes' pre-flight, gridnav train --config
        with pytest.raises(ConfigError, match=re.escape(f"config file {str(path)!r} {message}")):
            read(path)


def test_flat_file_rejects_a_ros_file_and_unknown_keys(tmp_path):
    with pytest.raises(ConfigError, match="is a ROS parameters file"):
        load_config(_ros(tmp_path, "agent_node:\n  ros__parameters:\n    alpha: 0.5\n"))
    flat = tmp_path / "flat.yaml"
    flat.write_text("robot: ssmr\nworld: grid4\n")
    assert load_config(flat).robot == "ssmr"
    flat.write_text("wrld: grid4\n")
    with pytest.raises(ConfigError, match="unknown setting 'wrld' \\(did you mean 'world'\\?\\)"):
        load_config(flat)


def test_the_shipped_configs_map_to_what_the_nodes_run():
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    cfg = load_params_config(repo / "config" / "train.yaml")
    params = read_params_file(repo / "config" / "train.yaml")
    settings = training_settings(params)
    assert cfg.world == settings["world"] == "maze25" and cfg.algo == "dyna_q"
    agent = validate(agent_specs(), {**params["/**"], **params["agent_node"]})
    assert (cfg.alpha, cfg.gamma, cfg.planning_steps) == (agent["alpha"], agent["gamma"],
                                                          agent["planning_steps"])


# ------------------------------------------------------------------ figures

def test_one_optimum_for_windy5(capsys):
    """The model's optimum, everywhere: the world, gridnav worlds and gridnav train agree."""
    world = make_world("windy5")
    assert world.optimal_steps() == 5       # four moves right come free with the wind: 4 down + 1
    assert main(["worlds"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("windy5"))
    assert line.split()[4] == "5"


def test_headless_summary_has_the_model_optimum(tmp_path, capsys):
    assert main(["train", "--world", "windy5", "--episodes", "3", "--json", "--no-progress",
                 "--algo", "q_learning", "--out", str(tmp_path / "r")]) == 0
    assert json.loads(capsys.readouterr().out)["optimal_steps"] == 5


def test_value_iteration_and_policy_evaluation_report_non_convergence():
    # one state, one action that loops with reward 1: V = 1 / (1 - gamma)
    mdp = TabularMDP(np.ones((1, 1, 1)), np.zeros((1, 1, 1), dtype=np.int64), np.ones((1, 1, 1)),
                     np.zeros((1, 1, 1), dtype=bool))
    V, _, _ = value_iteration(mdp, 0.5, tol=1e-12)
    assert V[0] == pytest.approx(2.0)
    with pytest.raises(NotConverged, match="value iteration did not converge in 5 iterations"):
        value_iteration(mdp, 0.99, max_iter=5)
    with pytest.raises(NotConverged, match="policy evaluation did not converge"):
        policy_evaluation(mdp, np.array([0]), 1.0, max_iter=50)


def test_streak_and_the_run_summary():
    assert streak_start([False, True, True]) == 2
    assert streak_start([True, False]) is None
    assert streak_start([True, None, True], skip_none=True) == 1
    assert streak_start([True, None, True]) == 3
    assert streak_start([True, True], indices=[10, 11]) == 10
    s = Streak()
    assert [s.update(f, i) for i, f in enumerate([True, True, False, True], 1)] == [1, 1, None, 4]
    recs = [EpisodeRecord(i, steps, -steps, ok, 0, 0.1, 0.5, greedy_optimal=opt, end=EpisodeEnd.GOAL)
            for i, (steps, ok, opt) in enumerate([(9, True, False), (5, True, True), (7, False, False),
                                                  (5, True, True), (5, True, True)], 1)]
    out = summarize(recs, optimal_steps=5, final_greedy_steps=5, world="w")
    assert out["convergence_episode"] == 4 and out["thesis_convergence_episode"] == 2
    assert out["time_to_converge_s"] == pytest.approx(2.0)       # episodes 1..4, 0.5 s each
    assert out["success_rate"] == 0.8 and out["max_return"] == -5 and out["total_steps"] == 31
    acc = RunSummary(window=2)
    stats = [acc.add(r) for r in recs]
    assert stats[-1]["success_rate"] == 1.0 and stats[2]["success_rate"] == 0.5


def test_episode_record_round_trip_and_bad_records():
    rec = EpisodeRecord(3, 10, -1.5, True, 2, 0.1, 0.01, greedy_steps=8, greedy_optimal=True,
                        end=EpisodeEnd.GOAL, sim_time_s=10.0, start={"cell": [0, 0]}, time=1.0,
                        extra={"algorithm": "q"})
    d = rec.to_dict()
    assert d["return"] == -1.5 and d["end"] == "goal" and d["algorithm"] == "q"
    assert EpisodeRecord.from_dict(json.loads(json.dumps(d))) == rec
    with pytest.raises(ConfigError, match="not an episode record"):
        EpisodeRecord.from_dict({"episode": 1})
    with pytest.raises(ConfigError, match="not an episode record"):
        EpisodeRecord.from_dict({**d, "end": "sideways"})


# ------------------------------------------------------------- atomic files

def test_atomic_files_follow_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        atomic_write_text(tmp_path / "a.json", "{}")
        with atomic_open(tmp_path / "b.bin", "wb") as fh:
            fh.write(b"x")
        atomic_copy(tmp_path / "b.bin", tmp_path / "c.bin")
        from gridnav_ros.core.agents.tabular import TabularAgent

        TabularAgent(4, 2).save(tmp_path / "q.npz")
    finally:
        os.umask(old)
    for name in ("a.json", "b.bin", "c.bin", "q.npz"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o640, name
    assert (tmp_path / "c.bin").read_bytes() == b"x"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.bin", "c.bin", "q.npz"]


def test_atomic_write_keeps_the_old_file_on_failure(tmp_path):
    target = tmp_path / "summary.json"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_open(target) as fh:
            fh.write("half")
            raise RuntimeError("crash while writing")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_an_existing_run_folder_is_refused_unless_overwrite(tmp_path, capsys):
    args = ["train", "--world", "grid4", "--episodes", "2", "--no-progress", "--json", "--out", str(tmp_path / "r")]
    assert main(args) == 0
    first = (tmp_path / "r" / "episodes.jsonl").read_text()
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "already holds a run" in err[0] and "--overwrite" in err[0]
    assert (tmp_path / "r" / "episodes.jsonl").read_text() == first      # nothing lost
    assert main(args + ["--overwrite"]) == 0


@pytest.mark.parametrize("where, message", [("file", "is a file"), ("file/sub", "below the file"),
                                            ("/proc/gridnav_x", "cannot write the run folder")])
def test_a_run_folder_that_cannot_be_is_one_line(tmp_path, capsys, where, message):
    (tmp_path / "file").write_text("x")
    out = where if where.startswith("/") else str(tmp_path / where)
    assert main(["train", "--world", "grid4", "--episodes", "2", "--no-progress", "--out", out]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_per_episode_figures_are_from_the_episode_start(tmp_path, capsys):
    """Random starts: optimal_steps and greedy_steps of each episode are measured from its own start."""
    assert main(["train", "--world", "grid4", "--random-start", "--episodes", "30", "--algo", "q_learning",
                 "--seed", "2", "--no-progress", "--json", "--out", str(tmp_path / "r")]) == 0
    capsys.readouterr()
    world = make_world("grid4")
    records = [json.loads(x) for x in (tmp_path / "r" / "episodes.jsonl").read_text().splitlines()]
    starts = {tuple(r["start"]["cell"]) for r in records}
    assert len(starts) > 1                                          # the starts do differ
    for r in records:
        r0, c0 = r["start"]["cell"]
        assert r["optimal_steps"] == (3 - r0) + (3 - c0)              # Manhattan distance to the goal (3, 3)
        assert r["greedy_steps"] is None or r["greedy_steps"] >= r["optimal_steps"]
        assert r["greedy_optimal"] == (r["greedy_steps"] == r["optimal_steps"])
    assert world.grid.goal == (3, 3)
