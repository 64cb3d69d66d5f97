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

"""Gymnasium, both ways: the gridnav/ environments and the adapter for any Gymnasium env."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402
from gymnasium.utils.passive_env_checker import env_render_passive_checker  # noqa: E402

import gridnav_ros.gym as gg  # noqa: E402
from gridnav_ros.core.agents.tabular import EpsilonSchedule, TabularAgent  # noqa: E402
from gridnav_ros.core.base.errors import ConfigError  # noqa: E402
from gridnav_ros.core.records.metrics import PolicyScorer  # noqa: E402
from gridnav_ros.core.worlds.rewards import Event  # noqa: E402
from gridnav_ros.core.training.loop import train  # noqa: E402
from gridnav_ros.core.worlds.registry import WORLD_NAMES  # noqa: E402
from gridnav_ros.core.worlds.render import COLORS  # noqa: E402
from gridnav_ros.core.worlds.gym_env import (GymWorld, SuccessRule, TabularGymWorld,  # noqa: E402
                                             make_gym_world, parse_success)

ISSUE_WORLDS = ("linear4", "grid3", "grid20", "grid4", "wrap5", "windy5", "cliff", "frozenlake4",
                "maze25", "ssmr_maze25", "dyna_maze")


# ------------------------------------------------------------ registration

def test_every_issue_world_has_an_id_in_the_gridnav_namespace():
    assert set(ISSUE_WORLDS) <= set(gg.WORLD_IDS)
    assert set(gg.WORLD_IDS) <= set(WORLD_NAMES)
    for env_id in gg.ENV_IDS:
        assert env_id.startswith("gridnav/") and env_id in gym.registry
    assert gg.WORLD_IDS["maze25"] == "gridnav/Maze25-v0"
    assert gg.register_envs() == gg.ENV_IDS          # idempotent


@pytest.mark.parametrize("env_id", gg.ENV_IDS)
def test_each_registered_env_passes_check_env_without_warnings(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)    # it would make every mode: human needs a display
        for mode in ("ansi", "rgb_array"):
            other = gym.make(env_id, render_mode=mode)
            other.reset(seed=0)
            env_render_passive_checker(other.unwrapped)
    world = env.unwrapped.world
    assert env.observation_space == gym.spaces.Discrete(world.n_states)
    assert env.action_space == gym.spaces.Discrete(world.n_actions)
    assert env.spec.max_episode_steps == world.max_steps        # as toy_text's specs: the world's own limit
    env.close()


def test_module_prefixed_id_imports_and_makes_the_env():
    env = gym.make("gridnav_ros.gym:gridnav/Cliff-v0")
    assert env.unwrapped.world.name == "cliff"


def test_reset_seed_seeds_the_world_generator_and_replays_exactly():
    def trajectory(seed):
        env = gym.make("gridnav/FrozenLake4-v0")
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for a in [1, 2, 1, 2, 1, 2, 3, 0] * 3:
            obs, r, term, trunc, _ = env.step(a)
            out.append(obs)
            if term or trunc:
                obs, _ = env.reset()
                out.append(("reset", obs))
        return out

    assert trajectory(3) == trajectory(3)
    assert len({str(trajectory(s)) for s in range(6)}) > 1     # the slips really are random
    env = gym.make("gridnav/Windy5-v0").unwrapped
    env.reset(seed=5)
    assert env.world.np_random is env.np_random


def test_step_returns_the_5_tuple_and_info_event():
    env = gym.make("gridnav/Cliff-v0")
    obs, info = env.reset(seed=0)
    assert obs == 36 and info["cell"] == (3, 0)
    obs, r, term, trunc, info = env.step(3)          # right: onto the cliff, back to the start
    assert (obs, r, term, trunc, info["event"]) == (36, -100.0, False, False, Event.CLIFF)
    obs, r, term, trunc, info = env.step(0)          # up
    assert (obs, r, info["event"]) == (24, -1.0, Event.MOVE)


def test_truncation_comes_from_the_world_limit():
    env = gym.make("gridnav/Grid3-v0", max_steps=3)
    env.reset(seed=0)
    results = [env.step(0)[3] for _ in range(3)]      # bump the top wall
    assert results == [False, False, True]


def test_a_gridnav_env_as_a_world_keeps_its_own_step_limit():
    world = make_gym_world("gridnav/Grid4-v0", max_steps=150)     # above the spec's max_episode_steps (100)
    world.reset()
    truncated = [world.step(0)[3] for _ in range(150)]             # up: bump the top wall
    assert truncated.index(True) == 149 and world.max_steps == 150


def test_render_ansi_draws_the_robot():
    env = gym.make("gridnav/Maze25-v0", render_mode="ansi")
    env.reset(seed=0)
    text = env.render()
    assert isinstance(text, str) and text.count("@") == 1 and "G" in text and "#" in text
    assert gym.make("gridnav/Maze25-v0").unwrapped.render() is None
    with pytest.raises(ConfigError, match="render_mode='pixels' is not supported"):
        gg.GridNavEnv("grid3", render_mode="pixels")


def _at(frame, cell, px):
    """The pixel at the centre of ``cell``."""
    return tuple(int(v) for v in frame[int((cell[0] + 0.5) * px), int((cell[1] + 0.5) * px)])


def test_rgb_array_draws_the_map_the_path_and_the_robot():
    env = gym.make("gridnav/Grid4-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (256, 256, 3) and frame.dtype == np.uint8     # 4 x 4 cells of 64 px
    assert _at(frame, (3, 3), 64) == COLORS["goal"] and _at(frame, (0, 0), 64) == COLORS["robot"]
    for a in (1, 3, 1):                                       # down, right, down: (0, 0) -> (2, 1)
        env.step(a)
    frame = env.render()
    assert _at(frame, (2, 1), 64) == COLORS["robot"]
    assert _at(frame, (0, 0), 64) == _at(frame, (1, 0), 64) == _at(frame, (1, 1), 64) == COLORS["path"]
    assert _at(frame, (0, 1), 64) == COLORS["free"]           # not driven
    env.reset()
    assert _at(env.render(), (1, 0), 64) == COLORS["free"]    # a new episode: a new path
    maze = gym.make("gridnav/Maze25-v0", render_mode="rgb_array").unwrapped
    maze.reset(seed=0)
    frame, grid = maze.render(), maze.world.grid
    wall = tuple(int(v) for v in np.argwhere(grid.cells == 1)[0])
    assert frame.shape == (400, 400, 3) and _at(frame, wall, 16) == COLORS["wall"]


def test_rgb_array_shows_the_skid_steer_robots_heading():
    env = gg.GridNavEnv("ssmr_maze25", render_mode="rgb_array", seed=0)
    env.reset()
    (r, c), px = env.world.cell_of(env.world.state), 16
    for turns in range(3):              # east, north-east, north: the heading line points that way
        frame = env.render()
        dx, dy = [(1, 0), (1, -1), (0, -1)][turns]
        tip = frame[int((r + 0.5) * px + dy * 0.3 * px), int((c + 0.5) * px + dx * 0.3 * px)]
        assert tuple(int(v) for v in tip) == COLORS["heading"]
        env.step(2)                     # spin left: one bin (45 degrees)


def test_human_render_without_a_display_is_one_line(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    for make in (lambda: gym.make("gridnav/Grid4-v0", render_mode="human"),
                 lambda: gym.make("gridnav/ArenaScan-v0", render_mode="human")):
        with pytest.raises(ConfigError, match="no display") as err:
            make()
        assert "\n" not in str(err.value)
    monkeypatch.setenv("DISPLAY", ":99")        # a display, but a backend that opens no window (MPLBACKEND=Agg)
    monkeypatch.setattr("matplotlib.pyplot.get_backend", lambda: "agg")
    with pytest.raises(ConfigError, match="backend here is 'agg'"):
        gg.GridNavEnv("grid4", render_mode="human")


@pytest.mark.parametrize("world", ["frozenlake4", "windy5", "cliff", "ssmr_maze25"])
def test_P_is_the_exact_model(world):
    env = gg.GridNavEnv(world, seed=0)
    mdp = env.mdp()
    P = env.P
    assert len(P) == mdp.n_states and all(len(P[s]) == mdp.n_actions for s in P)
    for s in range(0, mdp.n_states, max(1, mdp.n_states // 50)):
        for a in range(mdp.n_actions):
            assert sum(p for p, *_ in P[s][a]) == pytest.approx(1.0)
            k = mdp.prob[s, a] > 0
            assert sorted((round(p, 12), s2, r, d) for p, s2, r, d in P[s][a]) == sorted(
                zip(np.round(mdp.prob[s, a][k], 12), mdp.next_state[s, a][k].tolist(),
                    mdp.reward[s, a][k].tolist(), mdp.terminal[s, a][k].tolist()))


def test_sampled_steps_are_outcomes_of_P():
    env = gg.GridNavEnv("frozenlake4")
    s, _ = env.reset(seed=11)
    rng = np.random.default_rng(0)
    for _ in range(300):
        a = int(rng.integers(4))
        s2, r, term, trunc, _ = env.step(a)
        assert (s2, r, term) in {(o[1], o[2], o[3]) for o in env.P[s][a]}
        s = env.reset()[0] if term or trunc else s2


def test_frozenlake4_is_gymnasiums_frozenlake_with_actions_renamed():
    ours = gg.GridNavEnv("frozenlake4").mdp()
    theirs = make_gym_world("FrozenLake-v1").mdp()
    perm = [3, 1, 0, 2]            # up, down, left, right -> FrozenLake's action numbers
    np.testing.assert_allclose(ours.T(), theirs.T()[:, :, perm], atol=1e-12)
    np.testing.assert_allclose(ours.R(), theirs.R()[:, perm], atol=1e-12)


# ------------------------------------------------------------ the adapter

def _solve(world, episodes, alpha=0.5, gamma=0.99, seed=1):
    agent = TabularAgent(world.n_states, world.n_actions, algorithm="q_learning", alpha=alpha, gamma=gamma,
                         epsilon=EpsilonSchedule("exponential", 1.0, 0.05, 0.98),
                         rng=np.random.default_rng(seed))
    scorer = PolicyScorer(world, gamma)
    records = train(world, agent, episodes, scorer=scorer)
    return agent, scorer, records


def test_tabular_agent_solves_frozenlake_not_slippery():
    world = make_gym_world("FrozenLake-v1", seed=1, is_slippery=False)
    assert isinstance(world, TabularGymWorld) and (world.n_states, world.n_actions) == (16, 4)
    assert world.start_state == 0 and world.is_goal(15) and not world.is_goal(5)
    agent, scorer, records = _solve(world, 300)
    assert scorer.optimal_steps == 6
    assert scorer.greedy_steps(agent.Q) == 6 and records[-1].greedy_optimal
    assert sum(r.success for r in records[-50:]) >= 40


def test_tabular_agent_solves_cliffwalking():
    world = make_gym_world("CliffWalking-v1", seed=2)
    assert world.max_steps == 1000               # CliffWalking-v1 has no limit of its own
    agent, scorer, records = _solve(world, 300)
    assert scorer.optimal_steps == 13
    assert scorer.greedy_steps(agent.Q) == 13 and records[-1].greedy_optimal
    assert records[-1].success


def test_success_rules_map_to_events():
    lake = make_gym_world("FrozenLake-v1", seed=0, is_slippery=False)
    lake.reset()
    assert lake.step(0)[4]["event"] == Event.COLLISION       # left at the corner: a bump
    assert lake.step(1)[4]["event"] == Event.MOVE            # down to state 4
    *_, info = lake.step(2)                                   # right into the hole 5
    assert info["event"] == Event.HOLE
    lake.reset()
    for a in (2, 2, 1, 1, 1):
        lake.step(a)
    s, r, term, _, info = lake.step(2)
    assert (s, r, term, info["event"]) == (15, 1.0, True, Event.GOAL)

    cliff = make_gym_world("CliffWalking-v1", seed=0)
    cliff.reset()
    assert cliff.step(1)[4]["event"] == Event.CLIFF          # right from the start: the cliff
    taxi = make_gym_world("Taxi-v4", seed=0)
    assert taxi.success_rule == SuccessRule("threshold", threshold=20.0)
    assert len(taxi.start_states()) > 1 and taxi.optimal_steps() is not None


def test_success_rule_parsing():
    assert parse_success(None, "FrozenLake-v1").kind == "positive"
    assert parse_success(None, "CliffWalking-v1").kind == "terminated"
    assert parse_success(None, "gridnav/Maze25-v0").kind == "events"
    assert parse_success("reward>=20", "Taxi-v4").threshold == 20.0
    assert SuccessRule("survive").success(1.0, False, True)
    assert not SuccessRule("survive").success(1.0, True, False)
    with pytest.raises(ConfigError, match="'bogus'"):
        parse_success("bogus", "FrozenLake-v1")


def test_first_reset_uses_the_seed():
    def starts(seed):
        world = make_gym_world("Taxi-v4", seed=seed)         # Taxi starts at random
        return [world.reset()[0] for _ in range(8)]

    assert starts(7) == starts(7)
    assert starts(7) != starts(8)


def test_gridnav_ids_through_the_adapter_keep_their_events():
    world = make_gym_world("gridnav/Cliff-v0", seed=0, max_steps=50)
    assert world.max_steps == 50 and world.start_state == 36 and world.is_goal(47)
    world.reset()
    assert world.step(3)[4]["event"] == Event.CLIFF
    assert world.optimal_steps() == 13


def test_box_observations_become_a_vector_world():
    world = make_gym_world("CartPole-v1", seed=0, max_steps=30)
    assert isinstance(world, GymWorld) and world.vector and world.obs_dim == 4 and world.n_actions == 2
    assert not hasattr(world, "n_states")
    obs, _ = world.reset()
    assert obs.shape == (4,) and obs.dtype == np.float32
    assert not hasattr(world, "mdp")
    steps = 0
    while True:
        _, _, term, trunc, info = world.step(steps % 2)
        steps += 1
        if term or trunc:
            break
    assert steps <= 30 and info["event"] == (Event.GOAL if trunc and not term else Event.HOLE)


def test_bad_environments_are_config_errors():
    with pytest.raises(ConfigError, match="'NoSuchEnv-v0'"):
        make_gym_world("NoSuchEnv-v0")
    pendulum = make_gym_world("Pendulum-v1")                   # Box actions: continuous
    assert pendulum.continuous and pendulum.action_low == (-2.0,) and pendulum.action_high == (2.0,)
    with pytest.raises(ConfigError, match="max_steps=0"):
        make_gym_world("FrozenLake-v1", max_steps=0)
    with pytest.raises(ConfigError, match="Discrete or Box observations"):
        GymWorld(gym.make("Blackjack-v1"), name="Blackjack-v1")            # a Tuple observation
    assert isinstance(GymWorld(gym.make("FrozenLake-v1"), name="x"), GymWorld)


def test_the_trainer_runs_on_a_gymnasium_id():
    from gridnav_ros.core.training.config import load_config
    from gridnav_ros.core.training.session import run_training

    cfg = load_config(overrides={"env": "CliffWalking-v1", "algo": "q_learning", "episodes": 200,
                                 "alpha": 0.5, "gamma": 0.99, "epsilon": 1.0, "epsilon_decay": 0.97})
    summary, agent, records = run_training(cfg, write=False)
    assert summary["optimal_steps"] == 13 and summary["greedy_steps"] == 13


# ------------------------------------------------------------ DQN on Box observations

def test_the_observation_dqn_learns_from_box_observations():
    """The float vectors of CartPole go through the arena's observation DQN: each observation stored once, its
    row the state the replay keeps; ε follows the episode schedule (no schedule over transitions).
    """
    pytest.importorskip("torch")
    from gridnav_ros.core.agents.dqn import make_config
    from gridnav_ros.core.training.factory import vector_dqn_agent
    from gridnav_ros.core.training.loop import train

    options = {"hidden": [16], "buffer_size": 64, "batch_size": 8, "warmup": 8, "n_step": 1,
               "epsilon": 1.0, "epsilon_decay": 0.5, "epsilon_min": 0.0}
    world = make_gym_world("CartPole-v1", seed=3, max_steps=40)
    agent = vector_dqn_agent(make_config(options), world, seed=3)
    obs, _ = world.reset(seed=3)
    row = agent.store.add(obs[None])
    np.testing.assert_allclose(agent.store.get(row)[0], obs)
    np.testing.assert_array_equal(agent.q_obs(obs[None]), agent.q_obs(agent.store.get(row)))
    recs = train(make_gym_world("CartPole-v1", seed=3, max_steps=40), agent, 4)
    assert agent.updates > 0 and len(agent.buffer) == min(64, sum(r.steps for r in recs))
    assert all(1 <= r.steps <= 40 for r in recs)
    assert [r.epsilon for r in recs] == [1.0, 0.5, 0.25, 0.125]          # the episode schedule
    assert agent.greedy_obs(obs[None]).shape == (1,)
