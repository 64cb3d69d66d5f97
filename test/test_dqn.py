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

"""Known-answer and behaviour tests of the DQN package (torch, CPU, no ROS)."""

from __future__ import annotations

import math
import os
import re

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from gridnav_ros.core.training.config import TrainConfig  # noqa: E402
from gridnav_ros.core.agents.dqn import (Batch, DQNAgent, ReplayBuffer, SumTree,  # noqa: E402
                                         encoding_table, make_config)
from gridnav_ros.core.agents.dqn.network import QNetwork  # noqa: E402
from gridnav_ros.core.base.errors import ConfigError  # noqa: E402
from gridnav_ros.core.training.factory import build_agent, make_dqn_agent  # noqa: E402
from gridnav_ros.core.worlds.grid import parse_map  # noqa: E402
from gridnav_ros.core.worlds.gridworld import GridWorld  # noqa: E402
from gridnav_ros.core.records.metrics import PolicyScorer  # noqa: E402
from gridnav_ros.core.training.learners import StepLearner  # noqa: E402
from gridnav_ros.core.training.loop import run, train  # noqa: E402
from gridnav_ros.core.worlds.pool import WorldPool  # noqa: E402
from gridnav_ros.core.worlds.registry import make_world  # noqa: E402

#: small, fast settings for the learning tests
FAST = dict(hidden=[32], warmup=32, batch_size=32, buffer_size=5000, target_update=25,
            epsilon=1.0, epsilon_decay=0.85, epsilon_min=0.05, lr=0.003)


# ------------------------------------------------------------------ sum tree

@pytest.mark.parametrize("capacity", [4, 5, 8])
def test_sum_tree_totals_and_prefix_sums(capacity):
    tree = SumTree(capacity)
    tree.update([0, 1, 2, 3], [1.0, 2.0, 3.0, 4.0])
    assert tree.total == pytest.approx(10.0)
    # prefix sums 0 | 1 | 3 | 6 | 10
    values = [0.0, 0.99, 1.0, 2.99, 3.0, 5.99, 6.0, 9.99]
    assert tree.find(values).tolist() == [0, 0, 1, 1, 2, 2, 3, 3]


def test_sum_tree_update_changes_totals_and_last_duplicate_wins():
    tree = SumTree(6)
    tree.update(np.arange(6), np.ones(6))
    assert tree.total == pytest.approx(6.0)
    tree.update([2, 5, 2], [0.0, 4.0, 3.0])          # slot 2 ends at 3.0
    np.testing.assert_allclose(tree.priorities(), [1, 1, 3, 1, 1, 4])
    assert tree.total == pytest.approx(11.0)
    assert tree.find([2.0, 2.5, 4.99, 5.0, 6.99, 7.0, 10.9]).tolist() == [2, 2, 2, 3, 4, 5, 5]


def test_sum_tree_never_returns_an_empty_slot_and_samples_in_proportion():
    tree = SumTree(5)
    tree.update([0, 1, 3], [1.0, 0.0, 3.0])
    assert tree.find([tree.total, 1e9]).tolist() == [3, 3]    # clipped to the last filled slot
    counts = np.bincount(tree.sample(40_000, np.random.default_rng(0)), minlength=5)
    assert counts[1] == counts[2] == counts[4] == 0
    assert counts[3] / counts.sum() == pytest.approx(0.75, abs=0.01)


# ------------------------------------------------------------- n-step buffer

def _all(buf: ReplayBuffer):
    n = len(buf)
    return [(int(buf.states[i]), int(buf.actions[i]), round(float(buf.returns[i]), 6),
             int(buf.next_states[i]), round(float(buf.discounts[i]), 6)) for i in range(n)]


def test_one_step_transitions_are_stored_as_given():
    buf = ReplayBuffer(10, gamma=0.9, n_step=1)
    buf.add(0, 1, -1.0, 1, False, False)
    buf.add(1, 0, 5.0, 2, True, False)
    assert _all(buf) == [(0, 1, -1.0, 1, 0.9), (1, 0, 5.0, 2, 0.0)]


def test_n_step_returns_mid_episode_and_at_a_terminal():
    g = 0.5
    buf = ReplayBuffer(10, gamma=g, n_step=3)
    # states 0..4, rewards 1, 2, 3, 4; the 4th step terminates in state 4
    assert buf.add(0, 0, 1.0, 1, False) == 0
    assert buf.add(1, 1, 2.0, 2, False) == 0
    assert buf.add(2, 0, 3.0, 3, False) == 1        # window full: (s0, 1 + .5*2 + .25*3, s3, γ³)
    assert buf.add(3, 1, 4.0, 4, True) == 3         # terminal flushes the three pending steps
    assert _all(buf) == [
        (0, 0, 1 + g * 2 + g * g * 3, 3, g ** 3),
        (1, 1, 2 + g * 3 + g * g * 4, 4, 0.0),
        (2, 0, 3 + g * 4, 4, 0.0),
        (3, 1, 4.0, 4, 0.0),
    ]


def test_truncation_cuts_the_window_but_still_bootstraps():
    g = 0.9
    buf = ReplayBuffer(10, gamma=g, n_step=3)
    buf.add(0, 0, -1.0, 1, False)
    buf.add(1, 0, -2.0, 2, False, truncated=True)
    assert _all(buf) == [(0, 0, round(-1 - g * 2, 6), 2, round(g ** 2, 6)),
                         (1, 0, -2.0, 2, round(g, 6))]
    buf.add(5, 1, 1.0, 6, False)                    # a new episode starts with an empty window
    assert len(buf) == 2


def test_parallel_actors_have_separate_windows_and_flush():
    buf = ReplayBuffer(10, gamma=0.5, n_step=2)
    buf.add(0, 0, 1.0, 1, False, actor=0)
    buf.add(10, 0, 100.0, 11, False, actor=1)
    buf.add(1, 0, 2.0, 2, False, actor=0)           # actor 0's window: 1 + .5*2
    assert _all(buf) == [(0, 0, 2.0, 2, 0.25)]
    assert buf.flush(1) == 1                         # actor 1 stopped: stored as truncated
    assert _all(buf)[1] == (10, 0, 100.0, 11, 0.5)


def test_ring_overwrites_the_oldest_and_batch_fields():
    buf = ReplayBuffer(3, gamma=1.0, n_step=1, rng=np.random.default_rng(0))
    for s in range(5):
        buf.add(s, 0, float(s), s + 1, False)
    assert len(buf) == 3 and sorted(buf.states.tolist()) == [2, 3, 4]
    batch = buf.sample(16)
    assert isinstance(batch, Batch) and batch.states.dtype == np.int64
    assert set(batch.states.tolist()) <= {2, 3, 4}
    np.testing.assert_array_equal(batch.states, buf.states[batch.indices])
    assert np.all(batch.weights == 1.0)


def test_prioritized_sampling_follows_priorities_and_weights():
    buf = ReplayBuffer(4, gamma=0.9, prioritized=True, alpha=1.0, priority_eps=1e-6,
                       rng=np.random.default_rng(1))
    for s in range(4):
        buf.add(s, 0, 0.0, s, False)
    buf.update_priorities([0, 1, 2, 3], [1.0, 1.0, 1.0, 7.0])     # P = .1, .1, .1, .7
    batch = buf.sample(20_000, beta=1.0)
    share = np.bincount(batch.indices, minlength=4) / 20_000
    np.testing.assert_allclose(share, [0.1, 0.1, 0.1, 0.7], atol=0.01)
    w = {int(i): float(x) for i, x in zip(batch.indices, batch.weights)}
    assert w[0] == pytest.approx(1.0) and w[3] == pytest.approx(1 / 7, rel=1e-4)   # (N·P)^-1 / max
    assert buf.max_priority == pytest.approx(7.0, rel=1e-5)
    buf.add(9, 0, 0.0, 9, False)                     # new transitions get the max priority
    assert buf.tree.priorities([0])[0] == pytest.approx(7.0, rel=1e-5)


# ------------------------------------------------------------------- network

def test_dueling_head_subtracts_the_mean_advantage():
    gen = torch.Generator().manual_seed(3)
    net = QNetwork(np.eye(6, dtype=np.float32), 4, hidden=[8, 8], dueling=True, generator=gen)
    with torch.no_grad():
        for p in net.parameters():
            p.uniform_(-1, 1, generator=gen)
        states = torch.arange(6)
        q = net(states)
        v, a = net.head.streams(net.hidden_features(states))
    torch.testing.assert_close(q, v + a - a.mean(dim=1, keepdim=True))
    torch.testing.assert_close(q.mean(dim=1, keepdim=True), v)       # V is the mean of Q
    assert not torch.allclose(q, v + a)                                 # the mean really is removed


def test_sparse_first_layer_equals_the_dense_product():
    world = make_world("ssmr_maze25")
    table = encoding_table(world, "onehot")
    net = QNetwork(table, 4, hidden=[16], generator=torch.Generator().manual_seed(0))
    assert net.input.sparse
    states = torch.arange(0, world.n_states, 37)
    with torch.no_grad():
        torch.testing.assert_close(net(states), net.forward_features(torch.from_numpy(table)[states]))


def test_same_generator_seed_same_network():
    t = np.eye(5, dtype=np.float32)
    a = QNetwork(t, 3, generator=torch.Generator().manual_seed(7))
    b = QNetwork(t, 3, generator=torch.Generator().manual_seed(7))
    c = QNetwork(t, 3, generator=torch.Generator().manual_seed(8))
    x = torch.arange(5)
    with torch.no_grad():
        assert torch.equal(a(x), b(x)) and not torch.equal(a(x), c(x))


# ----------------------------------------------------------------- encodings

def test_encodings_shapes_and_values():
    world = GridWorld(parse_map(["S.#", "..G"]))
    onehot = encoding_table(world, "onehot")
    np.testing.assert_array_equal(onehot, np.eye(6, dtype=np.float32))
    coords = encoding_table(world, "coords")
    np.testing.assert_allclose(coords[world.state_of((1, 2))], [1.0, 1.0])
    np.testing.assert_allclose(coords[world.state_of((0, 1))], [0.0, 0.5])
    dist = encoding_table(world, "distance")
    assert dist.shape == (6, 7)
    start = dist[world.state_of((0, 0))]
    assert start[1] == -1.0 and start[3] == -1.0        # up and left are off the map
    assert dist[world.state_of((0, 1))][4] == -1.0       # right of (0,1) is the obstacle
    assert dist[world.state_of((1, 2))][0] == pytest.approx(1.0)   # the goal has g = 1
    patch = encoding_table(world, "patch", patch_radius=1)
    assert patch.shape == (6, 9 + 4)
    p = patch[world.state_of((0, 1))][:9].reshape(3, 3)
    np.testing.assert_array_equal(p, [[1, 1, 1], [0, 0, 1], [0, 0, 0]])
    np.testing.assert_allclose(patch[world.state_of((0, 1))][9:], [0.5, 0.5, 2 ** -0.5, 2 ** -0.5])


def test_kinematic_encodings_include_the_heading():
    world = make_world("ssmr_maze25")
    for name in ("onehot", "coords", "patch"):
        table = encoding_table(world, name)
        assert table.shape[0] == world.n_states and table.dtype == np.float32
        s0, s1 = world.state_of((10, 20), 0), world.state_of((10, 20), 3)
        assert not np.array_equal(table[s0], table[s1]), name
    assert encoding_table(world, "onehot").shape[1] == 625 + 8


# --------------------------------------------------------------- the update

def _table_agent(q_online: np.ndarray, q_target: np.ndarray, **opts) -> DQNAgent:
    """An agent whose networks give exactly these Q tables (hidden layer = one unit per state)."""
    n_states, n_actions = q_online.shape
    options = {"hidden": [n_states], "activation": "relu", "optimism": None, **opts}
    agent = DQNAgent(n_states, n_actions, options, seed=0, count_states=True)
    for net, q in ((agent.online, q_online), (agent.target, q_target)):
        with torch.no_grad():
            net.input.weight.copy_(torch.eye(n_states))
            net.input.bias.zero_()
            net.head.weight.copy_(torch.as_tensor(q.T, dtype=torch.float32))
            net.head.bias.zero_()
    return agent


def test_double_dqn_target_uses_online_argmax_and_target_value():
    q_online = np.array([[0.0, 0.0], [1.0, 5.0], [9.0, 0.0]])
    q_target = np.array([[0.0, 0.0], [3.0, 2.0], [4.0, 8.0]])
    batch = dict(next_states=torch.tensor([1, 2, 1]), returns=torch.tensor([1.0, 1.0, 1.0]),
                 discounts=torch.tensor([0.5, 0.5, 0.0]))
    vanilla = _table_agent(q_online, q_target, double=False).targets(**batch)
    double = _table_agent(q_online, q_target, double=True).targets(**batch)
    torch.testing.assert_close(vanilla, torch.tensor([1 + 0.5 * 3, 1 + 0.5 * 8, 1.0]))
    torch.testing.assert_close(double, torch.tensor([1 + 0.5 * 2, 1 + 0.5 * 4, 1.0]))


def test_update_moves_q_towards_the_target_and_returns_td_errors():
    q = np.zeros((3, 2))
    agent = _table_agent(q, q, double=False, loss="mse", lr=0.01)
    batch = Batch(np.array([0]), np.array([1]), np.array([2.0], np.float32), np.array([2]),
                  np.array([0.0], np.float32), np.ones(1, np.float32), np.array([0]))
    td = agent.update(batch)
    np.testing.assert_allclose(td, [2.0])
    after = agent.q_values()
    assert after[0, 1] > 0.0                          # moved towards y = 2
    assert agent.updates == 1


def test_default_epsilon_falls_per_transition_and_an_episode_schedule_given_is_used():
    world = make_world("grid4")
    agent = DQNAgent(16, 4, {"warmup": 10_000, "epsilon_decay_steps": 100}, world=world, seed=0)
    agent.begin_episode(0)
    for _ in range(50):
        agent.observe(0, agent.act(0), -1.0, 1, False)
    agent.act(0)
    assert agent.epsilon == pytest.approx(0.5 - 0.48 * 0.5)            # halfway from 0.5 to 0.02
    assert make_config({}).epsilon_decay_steps == 15_000 and make_config({}).epsilon == 0.5
    # from 1, maze25 took 8876 env steps to the first optimum (seeds 1-10): 1.23x SB3's; from 0.5, 7235
    assert make_config({}).double           # SB3's plain targets never reach maze25's goal on seeds 3 and 7
    assert make_config({"epsilon_decay": 0.8}).epsilon_decay_steps == 0          # the episode schedule asked for
    assert make_config({"preset": "arena", "epsilon_decay": 0.8}).epsilon_decay_steps == 300_000
    old = make_config({"preset": "optimistic"})
    assert (old.optimism, old.double, old.init, old.epsilon, old.epsilon_decay_steps) == (0.0, True, "glorot", 1.0, 0)
    # without count-based optimism seeds 4 and 5 of maze25 never found the goal before ε reached its floor
    assert (make_config({}).optimism, make_config({}).optimism_decay) == (0.0, 0.5)


def test_torch_init_draws_weights_and_biases_within_one_over_root_fan_in():
    gen = torch.Generator().manual_seed(0)
    net = QNetwork(np.eye(25, dtype=np.float32), 4, hidden=[16], generator=gen, init="torch")
    glorot = QNetwork(np.eye(25, dtype=np.float32), 4, hidden=[16], generator=gen, init="glorot")
    with torch.no_grad():
        assert float(net.input.weight.abs().max()) <= 0.2 and float(net.input.bias.abs().min()) > 0
        assert float(net.head.weight.abs().max()) <= 0.25 and float(net.head.bias.abs().min()) > 0
        assert float(glorot.input.bias.abs().max()) == 0.0 and float(glorot.input.weight.abs().max()) > 0.2


def test_optimism_replaces_untried_values_and_fades_with_tries():
    q = np.array([[-4.0, -8.0], [-2.0, 6.0]])
    agent = _table_agent(q, q, double=False, optimism=0.0, optimism_decay=0.5)
    states = torch.tensor([0, 1])
    with torch.no_grad():
        q_plus = agent.optimistic(agent.online(states), states)
    torch.testing.assert_close(q_plus, torch.zeros(2, 2))             # nothing tried yet: q_opt
    agent.add_counts([0, 1], [0, 1], [1.0, 3.0])
    with torch.no_grad():
        q_plus = agent.optimistic(agent.online(states), states)
    torch.testing.assert_close(q_plus, torch.tensor([[-2.0, 0.0], [0.0, 6.0 * 0.875]]))
    # the bootstrap uses Q+ too: untried (0, 1) counts as 0 > -2
    y = agent.targets(torch.tensor([0]), torch.tensor([1.0]), torch.tensor([0.5]))
    torch.testing.assert_close(y, torch.tensor([1.0]))
    np.testing.assert_array_equal(agent.network_q_values(), q)
    np.testing.assert_allclose(agent.q_values(), [[-2.0, 0.0], [0.0, 5.25]])   # what it acts on
    assert agent.greedy(0) == 1 and agent.greedy(1) == 1                      # untried (0, 1) looks best
    rows = DQNAgent(2, 2, {"optimism": 0.0}, seed=0)        # no world: row numbers, optimism ignored
    np.testing.assert_array_equal(rows.q_values(), rows.network_q_values())


def test_soft_and_hard_target_updates():
    agent = DQNAgent(4, 2, dict(hidden=[4], tau=0.25), seed=0)
    with torch.no_grad():
        for p in agent.online.parameters():
            p.add_(1.0)
    before = [t.clone() for t in agent.target.parameters()]
    agent.soft_update(0.25)
    for b, t, p in zip(before, agent.target.parameters(), agent.online.parameters()):
        torch.testing.assert_close(t, 0.75 * b + 0.25 * p)
    agent.sync_target()
    for t, p in zip(agent.target.parameters(), agent.online.parameters()):
        assert torch.equal(t, p)


# ---------------------------------------------------------------- options

@pytest.mark.parametrize("options, text", [
    ({"preset": "fancy"}, "'fancy'"),
    ({"encoding": "pixels"}, "'pixels'"),
    ({"loss": "l1"}, "'l1'"),
    ({"lr": 0.0}, "lr=0.0"),
    ({"lr": -1}, "lr=-1"),
    ({"batch_size": 0}, "batch_size=0"),
    ({"gamma": 1.5}, "gamma=1.5"),
    ({"hidden": []}, "hidden"),
    ({"warp_drive": 1}, "'warp_drive'"),
    ({"double": "maybe"}, "'maybe'"),
    ({"optimism": "lots"}, "'lots'"),
    ({"optimism_decay": 2}, "optimism_decay=2"),
])
def test_bad_options_raise_config_error_naming_the_value(options, text):
    with pytest.raises(ConfigError, match=text.replace("(", r"\(").replace(".", r"\.")):
        make_config(options)


@pytest.mark.parametrize("options, text", [
    ({"buffer_size": 10 ** 15}, "DQN buffer_size=1000000000000000, n_step=1 needs"),
    ({"n_step": 10 ** 15}, "DQN buffer_size=5000, n_step=1000000000000000 needs"),
    ({"hidden": [10 ** 6, 10 ** 6]}, r"DQN hidden=\[1000000, 1000000\] over 16 inputs, batch_size=32 needs"),
    ({"batch_size": 10 ** 15}, r"DQN hidden=\[32\] over 16 inputs, batch_size=1000000000000000 needs"),
    ({"encoding": "patch", "patch_radius": 10 ** 6}, r"DQN encoding=patch over 4x4 cells \(patch_radius=1000000\)"),
])
def test_sizes_beyond_the_machine_are_refused_before_allocating(options, text):
    world = make_world("grid4")
    with pytest.raises(ConfigError, match=text + ".* GiB, more than the .* GiB of memory this machine has"):
        DQNAgent(world.n_states, world.n_actions, {**FAST, **options}, world=world)


def test_presets_and_string_overrides():
    thesis = make_config({"preset": "thesis"})
    assert (thesis.hidden, thesis.activation, thesis.lr, thesis.batch_size, thesis.target_update) == (
        (625, 32), "tanh", 0.001, 128, 10)
    assert (thesis.epsilon_decay, thesis.epsilon_min, thesis.max_steps, thesis.train_freq) == (0.9, 0.001, 2000, 1)
    literal = make_config({"preset": "thesis_literal"})
    assert (literal.train_freq, literal.sequential_fit, literal.buffer_size, literal.optimism) == (0, True, 2000, None)
    assert literal.hidden == thesis.hidden and literal.target_update == 10
    c = make_config({"preset": "thesis", "double": "true", "hidden": "64,32", "lr": "0.01"})
    assert c.double is True and c.hidden == (64, 32) and c.lr == 0.01 and c.activation == "tanh"
    assert make_config({"max_steps": "none"}).max_steps is None


def test_option_precedence_preset_then_explicit_trainconfig_then_dqn_dict():
    world = make_world("grid4")
    agent = make_dqn_agent(TrainConfig(algo="dqn", dqn={"preset": "thesis"}), world.n_states, 4, world)
    assert agent.gamma == 0.98 and world.max_steps == 2000          # preset; world limit applied
    world = make_world("grid4", max_steps=50)
    cfg = TrainConfig(algo="dqn", gamma=0.7, max_steps=50, dqn={"preset": "thesis", "epsilon_min": 0.2})
    agent = make_dqn_agent(cfg, world.n_states, 4, world)
    assert agent.gamma == 0.7 and agent.config.epsilon_min == 0.2 and world.max_steps == 50
    assert TrainConfig(algo="dqn", gamma=0.7, dqn={"gamma": 0.8}).dqn_config.gamma == 0.8
    assert TrainConfig(algo="dqn").dqn_config.gamma == 0.95 and TrainConfig().gamma is None   # unset: the preset's
    explicit = TrainConfig(algo="dqn", gamma=0.9, epsilon=0.7).dqn_config       # set: applied, also at the
    assert (explicit.gamma, explicit.epsilon) == (0.9, 0.7)                     # tabular defaults' values


# ------------------------------------------------------------ checkpoints

def _trained(world_name="grid4", episodes=6, seed=0, **opts):
    world = make_world(world_name)
    agent = DQNAgent(world.n_states, world.n_actions, {**FAST, **opts}, world=world, seed=seed)
    records = train(world, agent, episodes)
    return world, agent, records


def test_checkpoint_round_trip_gives_identical_q_values(tmp_path):
    world, agent, _ = _trained(dueling=True, prioritized=True)
    path = tmp_path / "sub" / "dqn.pt"
    agent.save(path)
    assert os.listdir(path.parent) == ["dqn.pt"]                    # no temp file left behind
    raw = torch.load(path, weights_only=True)
    assert raw["config"]["dueling"] is True and "optimizer" in raw and "target" in raw
    other = DQNAgent(world.n_states, world.n_actions, {**FAST, "hidden": [8]}, world=world, seed=99)
    other.load(path)
    np.testing.assert_array_equal(other.q_values(), agent.q_values())
    for a, b in zip(other.target.parameters(), agent.target.parameters()):
        assert torch.equal(a, b)
    assert other.updates == agent.updates and len(other.buffer) == len(agent.buffer)


def test_load_rejects_foreign_files(tmp_path):
    agent = DQNAgent(16, 4, FAST, world=make_world("grid4"))
    bad = tmp_path / "x.pt"
    torch.save({"hello": 1}, bad)
    with pytest.raises(ConfigError, match="not a gridnav DQN checkpoint"):
        agent.load(bad)
    with pytest.raises(ConfigError, match="does not exist"):
        agent.load(tmp_path / "missing.pt")
    small = DQNAgent(9, 4, FAST, world=make_world("grid3"))
    small.save(tmp_path / "g3.pt")
    with pytest.raises(ConfigError, match="9 states"):
        agent.load(tmp_path / "g3.pt")


def _shrink_first_weight(state):
    state["online"][next(iter(state["online"]))] = torch.zeros(3, 3)


@pytest.mark.parametrize("damage, message", [
    (lambda s: s.pop("counters"), "lacks 'counters'"),
    (lambda s: s.__setitem__("config", [1, 2]), "config is list, not a mapping"),
    (lambda s: s["config"].__setitem__("lr", "fast"), "DQN option lr='fast' must be a number"),
    (lambda s: s["counters"].__setitem__("updates", "x"), "counters.updates is str, not an integer"),
    (_shrink_first_weight, "does not fit this agent: size mismatch for"),
    (lambda s: s["target"].update({k: v * float("nan") for k, v in s["target"].items()}),
     "target holds NaN or infinite weights"),
    (lambda s: s.__setitem__("optimizer", {"state": 1}), "does not fit this agent: no 'param_groups'"),
    (lambda s: s["rng"].__setitem__("agent", {"bit_generator": "PCG64", "state": 5}), "not a PCG64 state"),
    (lambda s: s.__setitem__("world_rng", "not json"), "not a generator state"),
    (lambda s: s.__setitem__("episodes_done", -5), "says -5 episodes were done"),
    (lambda s: s.__setitem__("version", "2"), "version is str, not an integer"),
])
def test_a_structurally_wrong_checkpoint_is_one_line_naming_the_file(tmp_path, damage, message):
    from gridnav_ros.core.agents.checkpoint import load_checkpoint

    world, agent, _ = _trained(episodes=2)
    agent.save_run_checkpoint(tmp_path / "good.pt", world.np_random.bit_generator.state, 2)
    state = torch.load(tmp_path / "good.pt", weights_only=True)
    damage(state)
    torch.save(state, tmp_path / "bad.pt")
    fresh = DQNAgent(world.n_states, world.n_actions, FAST, world=world)
    with pytest.raises(ConfigError, match=re.escape(message)) as err:
        load_checkpoint(tmp_path / "bad.pt", fresh)
    assert str(tmp_path / "bad.pt") in str(err.value) and "\n" not in str(err.value)


def test_a_cut_or_random_checkpoint_is_one_line(tmp_path):
    world, agent, _ = _trained(episodes=2)
    agent.save(tmp_path / "good.pt")
    data = (tmp_path / "good.pt").read_bytes()
    (tmp_path / "cut.pt").write_bytes(data[: len(data) // 2])
    (tmp_path / "random.pt").write_bytes(np.random.default_rng(0).bytes(4096))
    (tmp_path / "empty.pt").write_bytes(b"")
    (tmp_path / "folder.pt").mkdir()
    for name in ("cut", "random", "empty", "folder"):
        with pytest.raises(ConfigError, match="is not a gridnav DQN checkpoint") as err:
            agent.load(tmp_path / f"{name}.pt")
        assert "\n" not in str(err.value) and "weights_only" not in str(err.value), err.value


def test_resume_from_a_checkpoint_continues_the_same_run(tmp_path):
    _, straight, full = _trained(episodes=8, seed=3, n_step=2)
    world, first, head = _trained(episodes=4, seed=3, n_step=2)
    first.save(tmp_path / "half.pt")
    fresh_world = make_world("grid4")
    resumed = DQNAgent(fresh_world.n_states, 4, {**FAST, "n_step": 2}, world=fresh_world, seed=3)
    resumed.load(tmp_path / "half.pt")
    assert resumed.next_episode == 4
    tail = train(fresh_world, resumed, 4, start_episode=resumed.next_episode)
    curve = [(r.steps, r.return_) for r in head + tail]
    assert curve == [(r.steps, r.return_) for r in full]
    np.testing.assert_array_equal(resumed.q_values(), straight.q_values())
    assert resumed.updates == straight.updates > 0


# ----------------------------------------------------------------- learning

def _solves(world_name: str, episodes: int, seed: int = 1, **opts) -> tuple[bool, list]:
    world = make_world(world_name)
    agent = DQNAgent(world.n_states, world.n_actions, {**FAST, **opts}, world=world, seed=seed)
    scorer = PolicyScorer(world, agent.gamma)
    records = train(world, agent, episodes, scorer=scorer)
    return bool(records[-1].greedy_optimal), records


def test_dqn_solves_the_linear_track():
    ok, records = _solves("linear4", 40)
    assert ok and records[-1].greedy_steps == 3


def test_dqn_solves_a_small_grid_with_every_option():
    ok, records = _solves("grid4", 60, double=True, dueling=True, prioritized=True, n_step=3,
                          tau=0.05, loss="huber", grad_clip=5.0)
    assert ok and records[-1].greedy_steps == 6


def test_thesis_style_episode_replay_solves_grid3():
    world = make_world("grid3")
    options = dict(preset="thesis_literal", hidden=[32, 16], batch_size=32, warmup=32, epsilon_decay=0.85)
    agent = DQNAgent(world.n_states, world.n_actions, options, world=world, seed=1)
    records = train(world, agent, 40, scorer=PolicyScorer(world, agent.gamma))
    assert 30 <= agent.replays <= 40 and agent.updates == agent.replays * 32   # per episode, per sample
    assert records[-1].greedy_optimal


def test_same_seed_same_curve_and_another_seed_differs():
    curves = [[(r.steps, r.return_, r.greedy_steps) for r in _solves("grid4", 15, seed=s)[1]]
              for s in (5, 5, 6)]
    assert curves[0] == curves[1]
    assert curves[0] != curves[2]


# ----------------------------------------------------------------- parallel

def _k_actors(seed: int, episodes: int = 50):
    worlds = [make_world("grid4") for _ in range(4)]
    agent = DQNAgent(16, 4, {**FAST, "train_freq": 1}, world=worlds[0], seed=seed)
    records = []
    run(WorldPool(worlds), StepLearner(agent, 4), episodes=episodes, callback=records.append,
        scorer=PolicyScorer(worlds[0], agent.gamma))
    return agent, records


def test_k_actors_share_one_learner_and_number_episodes_as_they_end():
    agent, records = _k_actors(1)
    assert [r.episode for r in records] == list(range(1, 51))
    assert agent.env_steps >= sum(r.steps for r in records)     # the episodes still running at the end count too
    assert records[-1].greedy_optimal
    schedule = {agent.schedule(i) for i in range(50 + 4)}        # each actor's ε: its episode's, as it began
    assert {r.epsilon for r in records} <= schedule and len({r.epsilon for r in records}) > 1
    again = _k_actors(1)[1]
    assert [(r.steps, r.return_, r.epsilon) for r in again] == [(r.steps, r.return_, r.epsilon) for r in records]


def test_act_batch_is_greedy_per_state_without_exploration():
    world = make_world("grid4")
    states = np.array([0, 5, 9, 14])
    plain = DQNAgent(16, 4, {**FAST, "optimism": None}, world=world, seed=4)
    greedy = plain.q_values().argmax(axis=1)[states]
    np.testing.assert_array_equal(plain.act_batch(states, 0.0), greedy)
    assert [plain.greedy(int(s)) for s in states] == greedy.tolist()
    optimistic = DQNAgent(16, 4, {**FAST, "optimism": 5.0}, world=world, seed=4)
    optimistic.add_counts(states, 2, 30.0)          # action 2 well tried everywhere: the others look better
    acts = optimistic.act_batch(states, 0.0)
    assert np.all(acts != 2)
    with torch.no_grad():
        q_plus = optimistic.optimistic(optimistic.online(torch.from_numpy(states)), torch.from_numpy(states))
    np.testing.assert_array_equal(acts, q_plus.argmax(dim=1).numpy())


def test_factory_builds_a_dqn_agent_that_trains():
    world = make_world("linear4")
    cfg = TrainConfig(world="linear4", algo="dqn", seed=4, dqn={**FAST})
    agent = build_agent(cfg, world.n_states, world.n_actions, world)
    records = train(world, agent, 5, scorer=PolicyScorer(world, agent.gamma))
    assert len(records) == 5 and agent.env_steps == sum(r.steps for r in records)
    assert agent.q_values().shape == (4, 2) and math.isfinite(agent.epsilon)


def test_patch_network_moves_between_maps():
    small, big = make_world("grid4"), make_world("maze25")
    t_small, t_big = encoding_table(small, "patch"), encoding_table(big, "patch")
    assert t_small.shape[1] == t_big.shape[1] == 25 + 4
    trained = QNetwork(t_small, 4, generator=torch.Generator().manual_seed(1))
    other = QNetwork(t_big, 4, generator=torch.Generator().manual_seed(2))
    other.load_state_dict(trained.state_dict())        # the table is not part of the weights
    with torch.no_grad():
        x = torch.from_numpy(t_big[:5])
        torch.testing.assert_close(other.forward_features(x), trained.forward_features(x))


def test_kinematic_world_runs_with_heading_encodings():
    world = make_world("ssmr_maze25", max_steps=40)
    for encoding in ("onehot", "coords"):
        agent = DQNAgent(world.n_states, world.n_actions, {**FAST, "encoding": encoding}, world=world)
        records = train(world, agent, 2)
        assert agent.q_values().shape == (5000, 4) and agent.updates > 0
        assert sum(r.steps for r in records) == agent.env_steps
