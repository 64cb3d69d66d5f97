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

"""Resume after a kill: checkpoints, ``gridnav train --resume``, the same curve as an uninterrupted run."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from gridnav_ros.core.agents.checkpoint import CHECKPOINT, load_checkpoint, save_checkpoint
from gridnav_ros.core.training.config import make_config
from gridnav_ros.core.base.errors import ConfigError
from gridnav_ros.core.training.factory import build_agent, build_world
from gridnav_ros.core.training.session import run_training
from gridnav_ros.core.records.runlog import read_records
from resume_harness import cut_and_resume, differences, records, tensors

FIGURES = ("episode", "steps", "return", "success", "collisions", "epsilon", "greedy_steps", "greedy_optimal",
           "success_rate", "convergence_episode")


@pytest.mark.parametrize("settings", [
    {"world": "maze25", "algo": "dyna_q", "planning_steps": 20},
    {"world": "windy5", "algo": "sarsa"},                     # a stochastic world: the world's generator too
    {"world": "frozenlake4", "algo": "dyna_q", "planning_steps": 10, "random_start": True},
    {"env": "FrozenLake-v1", "algo": "q_learning"},            # a Gymnasium environment's np_random
])
def test_a_resumed_run_is_the_uninterrupted_run(tmp_path, settings):
    cfg = dict(settings, episodes=30, seed=3, plot=False)
    run_training(make_config(cfg, {"run_dir": str(tmp_path / "straight")}), checkpoint_every=7)

    def seventeen_kept(folder):
        assert len(read_records(folder / "episodes.jsonl")) == 17

    summary, _, _ = cut_and_resume(cfg, tmp_path / "cut", at=17, every=7,      # the checkpoint is at 14
                                   between=seventeen_kept)
    a = read_records(tmp_path / "straight" / "episodes.jsonl")
    b = read_records(tmp_path / "cut" / "episodes.jsonl")
    assert [[r[k] for k in FIGURES] for r in b] == [[r[k] for k in FIGURES] for r in a]
    assert summary["resumed_from"] == 14 and summary["episodes"] == 30
    straight = json.loads((tmp_path / "straight" / "summary.json").read_text())
    for key in ("convergence_episode", "success_rate", "max_return", "greedy_steps", "total_steps"):
        assert summary[key] == straight[key], key
    q_a = np.load(tmp_path / "straight" / "q_table.npz", allow_pickle=False)["Q"]
    q_b = np.load(tmp_path / "cut" / "q_table.npz", allow_pickle=False)["Q"]
    assert np.array_equal(q_a, q_b)


def test_a_checkpoint_of_another_run_or_a_damaged_one_is_refused(tmp_path):
    cfg = make_config({"world": "grid4", "algo": "q_learning", "seed": 1})
    world = build_world(cfg)
    agent = build_agent(cfg, world.n_states, world.n_actions, world)
    save_checkpoint(tmp_path / CHECKPOINT, agent, world.np_random.bit_generator.state, 5)
    other = make_config({"world": "maze25", "algo": "q_learning"})
    w2 = build_world(other)
    with pytest.raises(ConfigError, match="over 16 x 4, the run q_learning over 625 x 4"):
        load_checkpoint(tmp_path / CHECKPOINT, build_agent(other, w2.n_states, w2.n_actions, w2))
    data = (tmp_path / CHECKPOINT).read_bytes()
    (tmp_path / "cut.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(ConfigError, match="cannot be read"):
        load_checkpoint(tmp_path / "cut.npz", agent)
    assert load_checkpoint(tmp_path / CHECKPOINT, agent) == (5, world.np_random.bit_generator.state)
    (tmp_path / "random.npz").write_bytes(np.random.default_rng(0).bytes(3000))
    with pytest.raises(ConfigError, match="cannot be read: not an .npz archive"):
        load_checkpoint(tmp_path / "random.npz", agent)


@pytest.mark.parametrize("key, value, message", [
    ("episodes_done", np.zeros((2, 2)), "episodes_done is a 2-d float64 array, not a scalar"),
    ("Q", np.array("x"), "Q is a 0-d <U1 array, not 2-d"),
    ("Q", np.full((16, 4), np.nan), "Q holds NaN or infinite values"),
    ("dyna_s2", np.array([99], dtype=np.int64), "differ in length"),
    ("dyna_done", np.array(["x", "y"]), "dyna_done is a 1-d <U1 array"),
    ("dyna_count_s2", np.full(2, 10**6, dtype=np.int64), "dyna_count_s2 names a state, pair or slot outside"),
    ("agent_rng", np.array("x"), "not a generator state"),
])
def test_a_structurally_wrong_tabular_checkpoint_is_one_line(tmp_path, key, value, message):
    cfg = make_config({"world": "grid4", "algo": "dyna_q", "planning_steps": 2})
    world = build_world(cfg)
    agent = build_agent(cfg, world.n_states, world.n_actions, world)
    for s, a, s2 in ((0, 1, 1), (1, 1, 2)):
        agent.model.feed(s, a, 0.0, s2, False)
    save_checkpoint(tmp_path / CHECKPOINT, agent, world.np_random.bit_generator.state, 3)
    arrays = dict(np.load(tmp_path / CHECKPOINT, allow_pickle=False))
    arrays[key] = value
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(ConfigError, match=re.escape(message)) as err:
        load_checkpoint(tmp_path / "bad.npz", build_agent(cfg, world.n_states, world.n_actions, world))
    assert str(tmp_path / "bad.npz") in str(err.value)


def test_gridnav_train_resume_after_sigkill(tmp_path):
    out = tmp_path / "run"
    argv = [sys.executable, "-m", "gridnav_ros", "train", "--world", "maze25", "--algo", "q_learning",
            "--episodes", "20000", "--out", str(out), "--no-progress", "--checkpoint-every", "50"]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    end = time.monotonic() + 120

    def records_past_the_checkpoint() -> bool:
        lines = (out / "episodes.jsonl").read_text().count("\n") if (out / "episodes.jsonl").is_file() else 0
        return (out / CHECKPOINT).exists() and lines > 50

    while not records_past_the_checkpoint() and time.monotonic() < end and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    assert proc.returncode == -signal.SIGKILL, "the run ended before it could be killed"
    before = len(read_records(out / "episodes.jsonl"))
    resumed = subprocess.run([sys.executable, "-m", "gridnav_ros", "train", "--resume", str(out), "--episodes",
                              str(before + 100), "--no-progress", "--json"], capture_output=True, text=True,
                             timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads(resumed.stdout.strip().splitlines()[-1])
    records = read_records(out / "episodes.jsonl")
    assert [r["episode"] for r in records] == list(range(1, before + 101))     # contiguous, none lost twice
    # killed between the 50th record and its checkpoint, the last checkpoint is 50 episodes back
    assert summary["resumed_from"] % 50 == 0 and before - 50 <= summary["resumed_from"] <= before
    bad = subprocess.run([sys.executable, "-m", "gridnav_ros", "train", "--resume", str(out), "--alpha", "0.5"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "only --episodes and --total-timesteps may change (not alpha)" in bad.stderr


DQN_SMOKE = {"hidden": [16], "warmup": 16, "batch_size": 16, "buffer_size": 300}


@pytest.mark.parametrize("settings", [
    {"world": "windy5", "random_start": True, "max_steps": 40, "dqn": dict(DQN_SMOKE, n_step=3)},
    {"world": "grid4", "robot": "ssmr", "max_steps": 40, "dqn": dict(DQN_SMOKE, prioritized=True, n_step=3)},
    {"env": "CartPole-v1", "max_steps": 40, "dqn": dict(DQN_SMOKE, prioritized=True, n_step=2)},   # observations
])
def test_a_resumed_dqn_run_is_the_uninterrupted_run(tmp_path, settings):
    """The DQN's run checkpoint holds its weights, optimizer, counters, replay (the prioritized replay's
    priorities, the n-step windows; the observation DQN's stored observations) and every generator, the
    world's included: cut at a checkpoint and resumed, the run repeats the uninterrupted one bit for bit.
    """
    cfg = dict(settings, algo="dqn", episodes=10, seed=3, plot=False)
    run_training(make_config(cfg, {"run_dir": str(tmp_path / "straight")}), checkpoint_every=3)

    def replay_saved(folder):
        saved = tensors(folder / "checkpoint.pt")
        assert any(k.startswith("/replay/") for k in saved) and ("/store/data" in saved) == ("env" in settings)

    summary, _, _ = cut_and_resume(cfg, tmp_path / "cut", at=8, every=3, between=replay_saved)  # checkpoint at 6
    assert records(tmp_path / "cut") == records(tmp_path / "straight")
    assert summary["resumed_from"] == 6 and summary["episodes"] == 10 and summary["updates"] > 0
    for name in ("policy.pt", "checkpoint.pt"):         # weights, optimizer, replay, generators
        assert differences(tmp_path / "straight" / name, tmp_path / "cut" / name) == [], name
    with pytest.raises(ConfigError, match="no checkpoint.pt there"):
        run_training(make_config(cfg, {"run_dir": str(tmp_path / "none"), "episodes": 2}), resume=True)


def test_a_dqn_checkpoint_without_its_replay_resumes_and_says_it_refills(tmp_path, capsys):
    from gridnav_ros.cli import main

    out = tmp_path / "run"
    args = ["--no-progress", "--no-plot", "--json", "--checkpoint-every", "4"]
    assert main(["train", "--world", "grid4", "--algo", "dqn", "--episodes", "8", "--out", str(out),
                 "--no-save-replay", "--dqn", "warmup=16", *args]) == 0
    capsys.readouterr()
    saved = tensors(out / "checkpoint.pt")
    assert not any(k.startswith("/replay") for k in saved) and saved["/episodes_done"] == 8
    assert main(["train", "--resume", str(out), "--episodes", "12", *args]) == 0
    captured = capsys.readouterr()
    notes = [line for line in captured.err.splitlines() if "replay" in line]
    assert notes == [f"gridnav: note: checkpoint {str(out / 'checkpoint.pt')!r} holds no replay buffer "
                     "(save_replay false): the resumed run refills it"]
    summary = json.loads(captured.out.strip().splitlines()[-1])
    assert summary["resumed_from"] == 8 and summary["buffer"] == summary["env_steps"] - saved["/counters/env_steps"]
    assert not any(k.startswith("/replay") for k in tensors(out / "checkpoint.pt"))


def test_gridnav_train_dqn_resumed_after_sigkill_is_the_uninterrupted_run(tmp_path):
    out = tmp_path / "run"
    settings = ["--world", "grid4", "--max-steps", "30", "--algo", "dqn", "--seed", "5", "--dqn", "warmup=16",
                "--no-plot"]
    argv = [sys.executable, "-m", "gridnav_ros", "train", *settings, "--episodes", "100000", "--out", str(out),
            "--no-progress", "--checkpoint-every", "5"]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    jsonl = out / "episodes.jsonl"
    end = time.monotonic() + 120
    # killed once a checkpoint is written and the run has gone on past it
    while proc.poll() is None and time.monotonic() < end and not (
            (out / "checkpoint.pt").exists() and jsonl.exists() and len(jsonl.read_text().splitlines()) > 7):
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    assert proc.returncode == -signal.SIGKILL, "the run ended before it could be killed"
    total = len(read_records(jsonl)) + 3
    resumed = subprocess.run([sys.executable, "-m", "gridnav_ros", "train", "--resume", str(out), "--episodes",
                              str(total), "--no-progress", "--json"], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert json.loads(resumed.stdout.strip().splitlines()[-1])["resumed_from"] % 5 == 0
    cfg = make_config(json.loads((out / "config.json").read_text()),
                      {"run_dir": str(tmp_path / "straight"), "episodes": total})
    run_training(cfg, checkpoint_every=5)
    clock = ("wall_time_s", "time")
    a, b = (read_records(p / "episodes.jsonl") for p in (tmp_path / "straight", out))
    assert [{k: v for k, v in r.items() if k not in clock} for r in b] == \
        [{k: v for k, v in r.items() if k not in clock} for r in a]
    assert differences(tmp_path / "straight" / "policy.pt", out / "policy.pt") == []


def test_checkpoint_min_s_skips_checkpoints_but_never_the_last_episodes(tmp_path, monkeypatch):
    import gridnav_ros.core.agents.checkpoint as checkpoint

    written = []
    real = checkpoint.save_checkpoint

    def counted(path, agent, world, episode):
        written.append(episode)
        return real(path, agent, world, episode)

    monkeypatch.setattr(checkpoint, "save_checkpoint", counted)
    cfg = make_config({"world": "grid4", "algo": "q_learning", "episodes": 12, "seed": 1,
                       "run_dir": str(tmp_path / "a"), "plot": False})
    run_training(cfg, checkpoint_every=5, checkpoint_min_s=3600.0)
    assert written == []                        # 5 and 10 within the hour; 12 is not a multiple of 5
    cfg = make_config({**cfg.to_dict(), "run_dir": str(tmp_path / "b")})
    run_training(cfg, checkpoint_every=4, checkpoint_min_s=3600.0)
    assert written == [12]                      # the hour never passes: only the run's last episode
    written.clear()
    cfg = make_config({**cfg.to_dict(), "run_dir": str(tmp_path / "c")})
    run_training(cfg, checkpoint_every=4)       # no minimum: every 4 episodes
    assert written == [4, 8, 12]
    world = build_world(cfg)
    agent = build_agent(cfg, world.n_states, world.n_actions, world)
    assert load_checkpoint(tmp_path / "c" / CHECKPOINT, agent)[0] == 12
