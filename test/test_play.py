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

"""``gridnav play``: a run's greedy episodes (no learning) beside the optimum, its videos, bad input in one line."""

import hashlib
import json
import shutil
import sys

import numpy as np
import pytest

from gridnav_ros.cli import main
from gridnav_ros.core.worlds.render import COLORS


def _train(folder, *args):
    assert main(["train", *args, "--seed", "1", "--out", str(folder), "--no-progress", "--no-plot"]) == 0


def _summary(folder):
    return json.loads((folder / "summary.json").read_text())


def _play(capsys, *args):
    """``gridnav play ARGS --json``: its figures (its one line, after what a training there printed)."""
    assert main(["play", *map(str, args), "--json"]) == 0
    return json.loads(capsys.readouterr().out.splitlines()[-1])


def _files(folder):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.iterdir()}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    _train(root / "g4", "--world", "grid4", "--algo", "dyna_q", "--planning-steps", "10", "--episodes", "40")
    _train(root / "ssmr", "--world", "grid4", "--robot", "ssmr", "--algo", "q_learning", "--episodes", "100")
    return root


def test_a_tabular_run_plays_its_greedy_path_beside_the_optimum_and_learns_nothing(runs, capsys):
    before = _files(runs / "g4")
    result = _play(capsys, runs / "g4", "--episodes", "2")
    assert [e["steps"] for e in result["episodes"]] == [_summary(runs / "g4")["greedy_steps"]] * 2 == [6, 6]
    assert [e["optimal_steps"] for e in result["episodes"]] == [6, 6] and result["mean_optimal_steps"] == 6.0
    assert result["success_rate"] == 1.0 and result["seed"] == 10_001 and result["world"] == "grid4"
    assert _files(runs / "g4") == before
    direct = _play(capsys, runs / "g4" / "q_table.npz", "--world", "grid4", "--algo", "dyna_q", "--episodes", "2")
    assert direct["episodes"] == result["episodes"]
    assert main(["eval", str(runs / "g4"), "--episodes", "1"]) == 0             # the alias, the table
    table = capsys.readouterr().out
    assert "grid4 / dyna_q: 1 greedy episode, seed 10001" in table and "optimal" in table


def test_random_starts_are_scored_from_where_each_episode_began(runs, capsys):
    result = _play(capsys, runs / "g4" / "q_table.npz", "--world", "grid4", "--algo", "dyna_q", "--random-start",
                   "--episodes", "6", "--seed", "3")
    optimal = [e["optimal_steps"] for e in result["episodes"]]
    assert len(set(optimal)) > 1 and all(e["steps"] >= e["optimal_steps"] for e in result["episodes"])
    assert _play(capsys, runs / "g4" / "q_table.npz", "--world", "grid4", "--algo", "dyna_q", "--random-start",
                 "--episodes", "6", "--seed", "3") == result


def test_the_gif_has_a_frame_after_each_reset_and_step_and_the_same_bytes_for_the_same_seed(runs, capsys, tmp_path):
    iio = pytest.importorskip("imageio.v3")
    result = _play(capsys, runs / "g4", "--episodes", "2", "--video", tmp_path / "a.gif")
    frames = iio.imread(tmp_path / "a.gif", index=None)
    assert frames.shape == (sum(e["steps"] + 1 for e in result["episodes"]), 256, 256, 3)     # 4 x 4 cells of 64 px
    assert result["video"] == {"path": str(tmp_path / "a.gif"), "frames": len(frames), "fps": 4.0}
    assert tuple(frames[0][32, 32]) == COLORS["robot"] and tuple(frames[0][224, 224]) == COLORS["goal"]
    assert tuple(frames[6][224, 224]) == COLORS["robot"] and tuple(frames[6][32, 32]) == COLORS["path"]
    assert tuple(frames[7][32, 32]) == COLORS["robot"]                          # episode 2 starts anew
    _play(capsys, runs / "g4", "--episodes", "2", "--video", tmp_path / "b.gif")
    assert (tmp_path / "a.gif").read_bytes() == (tmp_path / "b.gif").read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.gif", "b.gif"]       # no temporary file left


def test_a_skid_steer_run_plays_its_greedy_path_and_an_mp4_has_every_frame(runs, capsys, tmp_path):
    iio2 = pytest.importorskip("imageio.v2")
    pytest.importorskip("imageio_ffmpeg")
    summary = _summary(runs / "ssmr")
    result = _play(capsys, runs / "ssmr", "--episodes", "1", "--video", tmp_path / "s.mp4")
    assert result["episodes"][0]["steps"] == summary["greedy_steps"] and result["success_rate"] == 1.0
    assert result["mean_optimal_steps"] == summary["optimal_steps"]
    reader = iio2.get_reader(tmp_path / "s.mp4")
    assert reader.count_frames() == result["episodes"][0]["steps"] + 1 == result["video"]["frames"]
    assert reader.get_meta_data()["size"] == (256, 256)


def test_a_dqn_run_plays_its_greedy_policy(tmp_path, capsys):
    pytest.importorskip("torch")
    _train(tmp_path / "dqn", "--world", "grid4", "--algo", "dqn", "--episodes", "20")
    result = _play(capsys, tmp_path / "dqn", "--episodes", "1")
    assert result["algo"] == "dqn" and result["episodes"][0]["optimal_steps"] == 6
    assert result["episodes"][0]["steps"] == (_summary(tmp_path / "dqn")["greedy_steps"] or 100)   # 100: the limit


def test_an_arena_run_replays_its_evaluation_and_draws_the_arena(tmp_path, capsys):
    pytest.importorskip("torch")
    iio = pytest.importorskip("imageio.v3")
    _train(tmp_path / "arena", "--world", "arena", "--obs", "scan", "--algo", "dqn", "--episodes", "2", "--envs", "2",
           "--eval-episodes", "2")
    ev = _summary(tmp_path / "arena")["eval"]
    result = _play(capsys, tmp_path / "arena", "--episodes", "2", "--video", tmp_path / "arena.gif")
    steps = [e["steps"] for e in result["episodes"]]
    assert (min(steps), max(steps), np.mean(steps)) == (ev["min_steps"], ev["max_steps"], ev["mean_steps"])
    assert result["step_cap"] == 1200 and result["mean_optimal_steps"] is None
    frames = iio.imread(tmp_path / "arena.gif", index=None)
    assert frames.shape == (sum(steps) + 2, 400, 400, 3)
    assert (frames[steps[0]] == COLORS["path"]).all(axis=2).any()          # the agent's trail


def test_an_env_run_replays_its_evaluation(tmp_path, capsys):
    pytest.importorskip("torch")
    pytest.importorskip("gymnasium")
    _train(tmp_path / "cp", "--env", "CartPole-v1", "--algo", "ppo", "--pg-preset", "cartpole", "--episodes", "10",
           "--eval-episodes", "3")
    ev = _summary(tmp_path / "cp")["eval"]
    result = _play(capsys, tmp_path / "cp", "--episodes", "3")
    returns = [e["return"] for e in result["episodes"]]
    assert (min(returns), max(returns), result["mean_return"]) == (ev["min_return"], ev["max_return"],
                                                                   pytest.approx(ev["mean_return"]))
    status = main(["play", str(tmp_path / "cp"), "--episodes", "1", "--video", str(tmp_path / "cp.gif")])
    err = capsys.readouterr().err
    if status == 2:         # CartPole draws with pygame, which requirements.txt does not install
        assert err.startswith("gridnav: error: CartPole-v1 draws no frames here: pygame is not installed")
        assert err.count("\n") == 1 and not list(tmp_path.glob("*cp.gif*"))      # nor a temporary file
    else:
        assert status == 0 and (tmp_path / "cp.gif").is_file()


def _no_imageio(monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio", None)


def _headless(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)


@pytest.mark.parametrize("args, setup, message", [
    (["{tmp}/nothing"], None, "{tmp}/nothing: no such run folder or policy file"),
    (["{tmp}"], None, "{tmp}: no config.json there (not a gridnav run folder)"),
    (["{run}"], "damage", "policy file '{run}/q_table.npz' is not a gridnav Q-table"),
    (["{run}"], "remove", "{run}: no q_table.npz there (a run writes its policy when it ends)"),
    (["{run}", "--video", "{tmp}/a.avi"], None, "--video {tmp}/a.avi: choose a .gif or an .mp4 file"),
    (["{run}", "--video", "{tmp}/a.gif"], _no_imageio, "--video needs imageio, which is not installed: pip install "
                                                       "imageio==2.38.1 imageio-ffmpeg==0.8.1 (requirements.txt)"),
    (["{run}", "--render"], _headless, "render_mode 'human' (gridnav play --render) opens a window and this machine "
                                       "has no display"),
    (["{run}", "--policy", "{run}/q_table.npz"], None, "gridnav play takes the policy as its argument"),
    (["{run}", "--episodes", "0"], None, "--episodes 0 must be at least 1"),
])
def test_bad_input_is_one_line_and_exit_2(runs, tmp_path, capsys, monkeypatch, args, setup, message):
    run = tmp_path / "run"
    shutil.copytree(runs / "g4", run)
    (tmp_path / "empty").mkdir()
    if setup == "damage":
        (run / "q_table.npz").write_bytes((run / "q_table.npz").read_bytes()[:40])
    elif setup == "remove":
        (run / "q_table.npz").unlink()
    elif setup is not None:
        setup(monkeypatch)
    fill = {"tmp": tmp_path / "empty", "run": run}
    assert main(["play", *(a.format(**fill) for a in args)]) == 2
    out, err = capsys.readouterr()
    assert err.startswith("gridnav: error: " + message.format(**fill)) and err.count("\n") == 1 and out == ""
    assert sorted(p.name for p in (tmp_path / "empty").iterdir()) == []        # no video, no temporary file
