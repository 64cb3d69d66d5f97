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

"""DQN on the arena's observations: the observation store, the agent, training, evaluation, the CLI."""

import json

import numpy as np
import pytest
import torch

from gridnav_ros.cli import main
from gridnav_ros.core.arena.config import ArenaConfig
from gridnav_ros.core.arena.vec import VecArena
from gridnav_ros.core.arena.heuristic import heuristic_actions
from gridnav_ros.core.training.arena import evaluate_arena, train_arena
from gridnav_ros.core.agents.dqn import make_config
from gridnav_ros.core.agents.dqn.observations import (ObservationDQNAgent, ObservationStore, pack_frames, store_rows,
                                                      unpack_frames)
from gridnav_ros.core.base.errors import ConfigError

#: a reduced arena that a smoke-size run can learn: obstacles reach the start within a second
TINY = dict(size=120.0, start=(60.0, 95.0), max_frames=450, radius=6.0)
FAST = dict(hidden=[64, 64], batch_size=32, buffer_size=20_000, warmup=256, train_freq=2, lr=1e-3,
            epsilon_decay_steps=6000, tau=0.01)


def agent_for(config: ArenaConfig, seed: int = 1, actors: int = 8, **options) -> ObservationDQNAgent:
    preset = "seed004" if config.obs == "pixels" else "arena"
    return ObservationDQNAgent(config.obs_shape, config.obs_dtype, 9, make_config({"preset": preset, **options}),
                               seed=seed, actors=actors, max_steps=config.max_steps)


def test_frames_pack_four_pixels_a_byte_and_unpack_exactly():
    rng = np.random.default_rng(0)
    frames = rng.choice(np.array([0, 128, 255], dtype=np.uint8), size=(5, 3, 16, 16))
    packed = pack_frames(frames)
    assert packed.shape == (5, 3, 16, 4) and packed.dtype == np.uint8
    np.testing.assert_array_equal(unpack_frames(packed), frames)


def test_store_rows_wrap_and_frames_are_scaled_for_the_network():
    store = ObservationStore(4, (3, 8, 8), np.uint8, packed=True)
    frames = np.full((6, 3, 8, 8), 128, dtype=np.uint8)
    frames[:, 0, 0, 0] = 255
    frames[:, 0, 0, 1] = 0
    frames[5, 1] = 0
    rows = store.add(frames)
    assert rows.tolist() == [0, 1, 2, 3, 0, 1]
    x = store.fetch(torch.tensor([1]))
    assert x.dtype == torch.float32 and x.shape == (1, 3, 8, 8)
    assert x[0, 0, 0, 0] == pytest.approx(255 / 128 - 1) and x[0, 0, 0, 1] == -1.0 and x[0, 2, 5, 5] == 0.0
    assert (x[0, 1] == -1.0).all()             # row 1 now holds the sixth observation
    assert store.nbytes == 4 * 3 * 8 * 2


def test_a_seed004_replay_of_200k_fits_in_a_few_gib():
    cfg = make_config({"preset": "seed004"})
    rows = store_rows(cfg, actors=16, max_steps=1200)
    assert rows * 3 * 160 * 160 // 4 < 4.0e9      # 2 bits a pixel: ~3.84 GB for 200k observations


def test_the_conv_network_refuses_observations_it_cannot_take():
    with pytest.raises(ConfigError, match="too small"):
        agent_for(ArenaConfig(obs="pixels", image_size=32), buffer_size=100)
    with pytest.raises(ConfigError, match="network='conv' needs pixel"):
        ObservationDQNAgent((66,), np.float32, 9, make_config({"preset": "seed004"}))
    with pytest.raises(ConfigError, match="need DQN option network='conv'"):
        ObservationDQNAgent((3, 160, 160), np.uint8, 9, make_config({"preset": "arena"}))


def test_seed004_network_shapes_and_dueling_mean():
    agent = agent_for(ArenaConfig(obs="pixels"), actors=1, buffer_size=100)
    net = agent.online.core
    assert [c.out_channels for c in net.convs] == [32, 64, 64]
    assert [c.kernel_size for c in net.convs] == [(8, 8), (4, 4), (3, 3)]
    assert [c.stride for c in net.convs] == [(4, 4), (2, 2), (1, 1)]
    assert net.value_hidden.in_features == 64 * 16 * 16 and net.value_hidden.out_features == 512
    obs = VecArena(ArenaConfig(obs="pixels"), 2, seed=0).reset()
    rows = agent.store.add(obs)
    with torch.no_grad():
        x = agent.store.fetch(torch.from_numpy(rows))
        h = x
        for conv in net.convs:
            h = torch.relu(conv(h))
        h = h.flatten(1)
        a = net.advantage(torch.relu(net.advantage_hidden(h)))
        v = net.value(torch.relu(net.value_hidden(h)))
        q = agent.online(torch.from_numpy(rows))
    torch.testing.assert_close(q, v + a - a.mean(dim=1, keepdim=True))
    np.testing.assert_allclose(agent.q_obs(obs), q.double().numpy(), rtol=1e-5)


def test_same_seed_same_curve_and_another_seed_differs():
    config = ArenaConfig(obs="state", **TINY)
    curves = []
    for seed in (3, 3, 4):
        agent = agent_for(config, seed=seed, actors=4, **FAST)
        curves.append([r.steps for r in train_arena(config, agent, 40, num_envs=4, seed=seed)])
    assert curves[0] == curves[1]
    assert curves[0] != curves[2]


def test_worker_processes_give_the_same_curve():
    config = ArenaConfig(obs="scan", **TINY)
    curves = []
    for workers in (0, 2):
        agent = agent_for(config, seed=3, actors=4, **FAST)
        records = train_arena(config, agent, 30, num_envs=4, seed=3, workers=workers)
        curves.append([(r.steps, r.return_, r.extra["arena"]) for r in records])
    assert curves[0] == curves[1]


def test_dqn_learns_the_tiny_arena():
    config = ArenaConfig(obs="state", **TINY)
    random = evaluate_arena(config, "random", 64, seed=50)
    agent = agent_for(config, seed=2, actors=8, **FAST)
    train_arena(config, agent, 500, num_envs=8, seed=2)
    learned = evaluate_arena(config, "greedy", 64, agent=agent, seed=50, epsilon=0.05)
    assert learned.mean() > 2.0 * random.mean(), (learned.mean(), random.mean())


def test_the_seed004_preset_learns_a_reduced_pixel_arena():
    config = ArenaConfig(obs="pixels", image_size=40, **TINY)
    random = evaluate_arena(config, "random", 32, seed=50)
    agent = agent_for(config, seed=1, actors=8, buffer_size=20_000, warmup=256, train_freq=8, lr=5e-4,
                      epsilon_decay_steps=4000, tau=0.02, batch_size=64)
    train_arena(config, agent, 200, num_envs=8, seed=1)
    learned = evaluate_arena(config, "greedy", 32, agent=agent, seed=50, epsilon=0.05)
    assert learned.mean() > 1.5 * random.mean(), (learned.mean(), random.mean())


def test_checkpoint_round_trip_gives_the_same_values(tmp_path):
    config = ArenaConfig(obs="scan", **TINY)
    agent = agent_for(config, seed=1, actors=4, **FAST)
    train_arena(config, agent, 30, num_envs=4, seed=1)
    path = tmp_path / "policy.pt"
    agent.save(path)
    fresh = agent_for(config, seed=9, actors=4, **FAST)
    fresh.load(path)
    obs = VecArena(config, 3, seed=5).reset()
    np.testing.assert_array_equal(fresh.q_obs(obs), agent.q_obs(obs))
    assert fresh.env_steps == agent.env_steps and fresh.updates == agent.updates
    other = agent_for(ArenaConfig(obs="state", **TINY), seed=1, actors=4, **FAST)
    with pytest.raises(ConfigError, match="shape"):
        other.load(path)


def _trace(config: ArenaConfig, steps: int) -> list[tuple]:
    """``steps`` steps of two arenas under random actions: ``(obs, next_obs, rewards, terminated, truncated)``."""
    arenas, rng = VecArena(config, 2, seed=4), np.random.default_rng(0)
    obs, out = arenas.reset(), []
    for _ in range(steps):
        nxt, rewards, terminated, truncated = arenas.step(rng.integers(9, size=2))
        out.append((obs, nxt, rewards, terminated, truncated))
        arenas.reset_arenas(terminated | truncated)
        obs = arenas.observe()
    return out


def _feed(agent: ObservationDQNAgent, trace: list[tuple]) -> np.ndarray:
    """Store and learn from ``trace``'s steps; the actions the agent chose (ε 0.5) on the way."""
    chosen = []
    for obs, nxt, rewards, terminated, truncated in trace:
        rows = agent.store.add(obs)
        chosen.append(agent.act_batch(rows, 0.5))
        next_rows = agent.store.add(nxt)
        for k in range(len(rows)):
            agent.observe(int(rows[k]), int(chosen[-1][k]), float(rewards[k]), int(next_rows[k]),
                          bool(terminated[k]), bool(truncated[k]), actor=k)
    return np.array(chosen)


@pytest.mark.parametrize("obs", ["state", "pixels"])
def test_a_run_checkpoint_holds_the_replay_and_the_store_so_the_agent_goes_on_alike(tmp_path, obs):
    """Replay ring, priorities, n-step windows, stored (packed) observations, counters and generators: an
    agent restored from a run checkpoint learns from the same steps exactly as the one that wrote it.
    """
    config = ArenaConfig(obs=obs, **dict(TINY, image_size=40))
    options = dict(FAST, buffer_size=60, warmup=16, batch_size=8, n_step=3, prioritized=True)
    trace = _trace(config, 50)
    agent = agent_for(config, seed=1, actors=2, **options)
    _feed(agent, trace[:35])                # mid-episode: both actors' n-step windows hold steps
    assert all(len(w) for w in agent.buffer._windows.values()) and agent.updates > 0
    agent.save_run_checkpoint(tmp_path / "checkpoint.pt", None, 3)
    fresh = agent_for(config, seed=9, actors=2, **options)
    assert fresh.load_run_checkpoint(tmp_path / "checkpoint.pt") == (3, None)
    assert fresh.buffer._windows == agent.buffer._windows
    np.testing.assert_array_equal(fresh.buffer.tree.nodes, agent.buffer.tree.nodes)
    np.testing.assert_array_equal(fresh.store.data, agent.store.data)
    np.testing.assert_array_equal(_feed(fresh, trace[35:]), _feed(agent, trace[35:]))
    for name in ("states", "actions", "returns", "next_states", "discounts"):
        np.testing.assert_array_equal(getattr(fresh.buffer, name), getattr(agent.buffer, name))
    for key, value in agent.online.state_dict().items():
        assert torch.equal(fresh.online.state_dict()[key], value), key
    assert (fresh.updates, fresh.env_steps, fresh.last_loss) == (agent.updates, agent.env_steps, agent.last_loss)
    agent.save(tmp_path / "policy.pt")       # a policy file holds no replay
    assert "store" not in torch.load(tmp_path / "policy.pt", weights_only=True)


def test_evaluation_baselines_random_and_heuristic():
    config = ArenaConfig(obs="state")
    random = evaluate_arena(config, "random", 40, seed=7, num_envs=20)
    again = evaluate_arena(config, "random", 40, seed=7, num_envs=20)
    np.testing.assert_array_equal(random, again)
    assert len(random) == 40 and 10 < random.mean() < 40        # the seed's random row: 21.64 on average
    heuristic = evaluate_arena(config, "heuristic", 4, seed=7, num_envs=4)
    assert heuristic.mean() > 2 * random.mean()
    arenas = VecArena(config, 3, seed=0)
    arenas.reset()
    assert heuristic_actions(arenas).shape == (3,)
    with pytest.raises(ConfigError, match="policy"):
        evaluate_arena(config, "clever", 4)
    with pytest.raises(ConfigError, match="agent"):
        evaluate_arena(config, "greedy", 4)


def test_gridnav_train_in_the_arena_writes_a_run_folder(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["train", "--world", "arena", "--obs", "state", "--algo", "dqn", "--episodes", "12", "--envs", "4",
               "--eval-episodes", "4", "--seed", "2", "--dqn", "warmup=64", "--dqn", "hidden=[32]",
               "--arena", "max_frames=300", "--out", str(out), "--json", "--no-progress"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["world"] == "arena" and summary["obs"] == "state" and summary["episodes"] == 12
    assert summary["step_cap"] == 100 and summary["eval"]["episodes"] == 4
    records = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert len(records) == 12 and all(r["end"] in ("collision", "truncated") for r in records)
    assert summary["mean_steps"] == pytest.approx(np.mean([r["steps"] for r in records]))
    for name in ("config.json", "summary.json", "episodes.csv", "curves.png", "policy.pt"):
        assert (out / name).is_file()
    assert summary["arena"]["max_frames"] == 300
    assert json.loads((out / "config.json").read_text())["arena"] == {"max_frames": 300}


def test_an_arena_run_resumes_from_its_checkpoint(tmp_path, capsys):
    out = tmp_path / "run"
    base = ["train", "--world", "arena", "--obs", "state", "--algo", "dqn", "--envs", "4", "--eval-episodes", "0",
            "--seed", "2", "--dqn", "warmup=64", "--dqn", "hidden=[32]", "--arena", "max_frames=150",
            "--no-progress", "--json"]
    assert main(base + ["--episodes", "10", "--checkpoint-every", "4", "--out", str(out)]) == 0
    first = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert (out / "checkpoint.pt").is_file() and first["episodes"] == 10
    saved = torch.load(out / "checkpoint.pt", weights_only=True)
    assert main(["train", "--resume", str(out), "--episodes", "14", "--checkpoint-every", "4", "--no-progress",
                 "--json"]) == 0
    resumed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert resumed["resumed_from"] == 8 and resumed["episodes"] == 14
    # a continuation (the arenas seeded anew) with the replay as it was, not refilled
    assert resumed["buffer"] > resumed["env_steps"] - saved["counters"]["env_steps"] and saved["replay"]["count"]
    records = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in records] == list(range(1, 15))
    assert main(["train", "--resume", str(out), "--episodes", "12", "--no-progress"]) == 2   # checkpoint at 12
    assert "nothing to resume" in capsys.readouterr().err


@pytest.mark.parametrize("argv, word", [
    (["--world", "arena", "--obs", "lidar"], "lidar"),
    (["--world", "maze25", "--obs", "scan"], "arena worlds"),
    (["--world", "arena", "--algo", "sarsa"], "sarsa"),
    (["--world", "arena", "--arena", "radius=0"], "radius"),
    (["--world", "arena", "--arena", "speed"], "KEY=VALUE"),
    (["--world", "arena", "--envs", "0"], "num_envs"),
    (["--world", "arena", "--envs", "2", "--workers", "3"], "workers"),
    (["--world", "arena", "--obs", "pixels", "--arena", "image_size=20"], "image size"),
    (["--world", "arena", "--obs", "scan", "--dqn", "network=conv"], "network='conv'"),
])
def test_bad_arena_input_is_one_line_and_exit_2(argv, word, capsys, tmp_path):
    algo = [] if "--algo" in argv else ["--algo", "dqn"]
    rc = main(["train", *argv, *algo, "--episodes", "1", "--out", str(tmp_path / "r"), "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and word in err, err


def test_the_device_is_picked_by_itself():
    agent = agent_for(ArenaConfig(obs="state", **TINY), actors=1, buffer_size=100)
    expected = "cuda" if torch.cuda.is_available() else "cpu"
    assert agent.device.type == expected
    assert next(agent.online.parameters()).device.type == expected
    if not torch.cuda.is_available():
        with pytest.raises(ConfigError, match="device='cuda'"):
            agent_for(ArenaConfig(obs="state", **TINY), actors=1, buffer_size=100, device="cuda")
    with pytest.raises(ConfigError, match="device"):
        agent_for(ArenaConfig(obs="state", **TINY), actors=1, buffer_size=100, device="tpu")
