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

"""World dynamics and the tabular model: known answers."""

import numpy as np
import pytest

from gridnav_ros.core.worlds.gridworld import GridWorld
from gridnav_ros.core.base.errors import ConfigError
from gridnav_ros.core.worlds.grid import parse_map
from gridnav_ros.core.worlds.mdp import TabularMDP, policy_evaluation, value_iteration
from gridnav_ros.core.worlds.rewards import Event, make_reward
from gridnav_ros.core.worlds.registry import WORLD_NAMES, make_world

UP, DOWN, LEFT, RIGHT = range(4)


def test_linear_track_v_star_by_hand():
    w = make_world("linear4")
    V, Q, pi = value_iteration(w.mdp(), gamma=0.9)
    # -1 per move, +2 on entering the last state: V(s2) = 2, V(s1) = -1 + 0.9*2, V(s0) = -1 + 0.9*V(s1)
    assert V[:3] == pytest.approx([-1 + 0.9 * (-1 + 0.9 * 2), -1 + 0.9 * 2, 2.0])
    assert V[3] == 0.0
    assert list(pi[:3]) == [1, 1, 1]          # always right
    assert Q[0, 0] == pytest.approx(-1 + 0.9 * V[0])   # left at the wall stays put


def test_seed000_dense_convention_and_check():
    T = np.zeros((4, 4, 2))
    for s in range(3):
        T[s, max(s - 1, 0), 0] = 1
        T[s, s + 1, 1] = 1
    R = np.array([-1.0, -1.0, -1.0, 2.0])
    mdp = TabularMDP.from_dense(T, R, terminal_states=[3])
    V, _, _ = value_iteration(mdp, 0.9)
    V_world, _, _ = value_iteration(make_world("linear4").mdp(), 0.9)
    assert V[:3] == pytest.approx(V_world[:3])
    bad = T.copy()
    bad[1, 2, 1] = 0.5
    with pytest.raises(ConfigError, match=r"T\[1, :, 1\] sum to 0.5"):
        TabularMDP.from_dense(bad, R, terminal_states=[3])


def test_every_builtin_world_has_a_valid_model():
    for name in WORLD_NAMES:
        w = make_world(name)
        m = w.mdp()                       # checks rows sum to 1
        assert m.n_states == w.n_states and m.n_actions == w.n_actions
        assert w.optimal_steps() is not None, name


def test_dense_T_matches_outcomes():
    w = make_world("frozenlake4")
    T = w.mdp().T()
    assert T.shape == (16, 16, 4)
    np.testing.assert_allclose(T.sum(axis=1), 1.0)


def test_slip_is_one_third_each():
    w = make_world("frozenlake4")
    s = w.state_of((1, 2))                # free cell with free neighbours up/down/left
    outs = {(o.state, o.event): o.prob for o in w.outcomes(s, DOWN)}
    assert outs[(w.state_of((2, 2)), Event.MOVE)] == pytest.approx(1 / 3)
    assert outs[(w.state_of((1, 1)), Event.HOLE)] == pytest.approx(1 / 3)
    assert outs[(w.state_of((1, 3)), Event.HOLE)] == pytest.approx(1 / 3)
    # sampled frequencies agree
    w.reset(seed=0)
    hits = {}
    for _ in range(3000):
        w.reset(options={"state": s})
        s2, *_ = w.step(DOWN)
        hits[s2] = hits.get(s2, 0) + 1
    assert all(abs(n / 3000 - 1 / 3) < 0.04 for n in hits.values())


def test_wrap_transitions_cross_the_edges():
    w = make_world("wrap5")
    corner = w.state_of((0, 0))
    assert w.outcomes(corner, UP)[0].state == w.state_of((4, 0))
    assert w.outcomes(corner, LEFT)[0].state == w.state_of((0, 4))
    assert w.outcomes(w.state_of((2, 4)), RIGHT)[0].state == w.state_of((2, 0))
    assert w.optimal_steps() == 2         # (0,0) -> (4,4): up then left
    bounded = make_world("grid3")
    out = bounded.outcomes(0, UP)[0]
    assert out.state == 0 and out.event == Event.COLLISION


def test_obstacle_blocks_and_counts_as_collision():
    g = parse_map(["S#G", "..."])
    w = GridWorld(g, "thesis")
    o = w.outcomes(w.state_of((0, 0)), RIGHT)
    assert len(o) == 1 and o[0].state == w.state_of((0, 0)) and o[0].event == Event.COLLISION
    assert o[0].reward == -10.0


def test_thesis_reward_is_distance_shaping():
    g = parse_map(["S...", "...G"])
    w = GridWorld(g, "thesis")
    o = w.outcomes(w.state_of((0, 0)), RIGHT)[0]
    assert o.reward == pytest.approx(-0.1 * np.hypot(1, 2))
    o = w.outcomes(w.state_of((0, 3)), DOWN)[0]
    assert o.reward == 10.0 and o.terminated and o.event == Event.GOAL


def test_closer_reward():
    w = make_world("grid4")
    assert w.outcomes(0, RIGHT)[0].reward == 1.0
    assert w.outcomes(0, UP)[0].reward == -1.0        # bump: same distance


def test_cliff_penalty_and_back_to_start():
    w = make_world("cliff")
    s = w.state_of((2, 1))
    o = w.outcomes(s, DOWN)
    assert len(o) == 1 and o[0].event == Event.CLIFF
    assert o[0].state == w.start_state and o[0].reward == -100.0 and not o[0].terminated


def test_wind_pushes_right():
    w = make_world("windy5")
    s = w.state_of((0, 0))
    outs = {o.state: o.prob for o in w.outcomes(s, RIGHT)}
    assert outs == {w.state_of((0, 1)): pytest.approx(0.5), w.state_of((0, 2)): pytest.approx(0.5)}


def test_holes_end_the_episode_as_failure():
    w = make_world("frozenlake4", slip=0.0)
    w.reset()
    w.step(DOWN)
    s, r, term, trunc, info = w.step(RIGHT)      # (1,0) -> (1,1) is a hole
    assert term and info["event"] == Event.HOLE and r == 0.0


def test_truncation_and_random_start():
    w = make_world("grid20", max_steps=3, random_start=True, seed=5)
    starts = {w.reset()[0] for _ in range(20)}
    assert len(starts) > 5
    w.reset()
    flags = [w.step(UP)[3] for _ in range(3)]
    assert flags[-1] and not any(flags[:-1])


def test_policy_evaluation_matches_value_iteration_on_the_optimal_policy():
    w = make_world("frozenlake4")
    m = w.mdp()
    V, Q, pi = value_iteration(m, 0.99)
    np.testing.assert_allclose(policy_evaluation(m, pi, 0.99), V, atol=1e-7)
    # the known FrozenLake 4x4 optimum: success probability about 0.74 with gamma=1-like discounting
    assert 0.5 < V[0] < 0.8


def test_the_goal_step_reward_gives_a_path_of_k_actions_one_minus_a_hundredth_of_k_minus_one():
    """gym-pathfinding's reward (seed 003's returns): +1 at the goal, −0.01 for every other step and bump."""
    w = make_world("maze25", reward="goal_step")
    r = make_reward("goal_step")
    assert (r(Event.MOVE, 3.0, 2.0), r(Event.COLLISION, 2.0, 2.0), r(Event.GOAL, 1.0, 0.0)) == (-0.01, -0.01, 1.0)
    m = w.mdp()
    _, _, pi = value_iteration(m, 0.99)
    (s, _), ret, steps, done = w.reset(), 0.0, 0, False
    while not done:
        s, reward, done, truncated, _ = w.step(int(pi[s]))
        ret, steps, done = ret + reward, steps + 1, done or truncated
    assert steps == w.optimal_steps() == 28 and ret == pytest.approx(1 - 0.01 * (steps - 1))


def test_bad_world_options():
    g = parse_map(["S.G"])
    with pytest.raises(ConfigError, match="unknown edge mode 'torus'"):
        GridWorld(g, edges="torus")
    with pytest.raises(ConfigError, match="slip=1.5"):
        GridWorld(g, slip=1.5)
    with pytest.raises(ConfigError, match="unknown reward 'nice'"):
        make_reward("nice")
    with pytest.raises(ConfigError, match="unknown world 'mars'"):
        make_world("mars")


def test_same_seed_same_noise():
    a, b = make_world("frozenlake4", seed=3), make_world("frozenlake4", seed=3)
    ta = [a.step(DOWN)[0] for _ in range(50)]
    tb = [b.step(DOWN)[0] for _ in range(50)]
    assert ta == tb
