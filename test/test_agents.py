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

"""Tabular agents: TD known answers, seeding, and that they actually learn."""

import numpy as np
import pytest

from gridnav_ros.core.agents.tabular import (DynaModel, EpsilonSchedule, TabularAgent, argmax_random, load_q_table,
                                             td_update)
from gridnav_ros.core.training.config import TrainConfig
from gridnav_ros.core.base.errors import ConfigError
from gridnav_ros.core.training.factory import build_agent, build_world
from gridnav_ros.core.records.metrics import PolicyScorer, summarize
from gridnav_ros.core.training.loop import train
from gridnav_ros.core.worlds.registry import make_world


def test_td_update_known_answer_scalar_and_batch():
    Q = np.zeros((3, 2))
    Q[1] = [1.0, 3.0]
    delta = td_update(Q, 0, 1, -1.0, 1, False, alpha=0.5, gamma=0.9)
    assert delta == pytest.approx(-1 + 0.9 * 3.0)
    assert Q[0, 1] == pytest.approx(0.5 * (-1 + 2.7))
    td_update(Q, 2, 0, 5.0, 1, True, alpha=1.0, gamma=0.9)      # terminal: no bootstrap
    assert Q[2, 0] == 5.0
    td_update(Q, 2, 1, 0.0, 1, False, alpha=1.0, gamma=0.5, a2=0)   # SARSA target uses Q[s2, a2]
    assert Q[2, 1] == 0.5
    Qb = np.zeros((3, 2))
    Qb[1] = [1.0, 3.0]
    td_update(Qb, np.array([0, 2]), np.array([1, 0]), np.array([-1.0, 5.0]), np.array([1, 1]),
              np.array([False, True]), 0.5, 0.9)
    assert Qb[0, 1] == pytest.approx(0.85) and Qb[2, 0] == pytest.approx(2.5)


def test_ties_break_at_random():
    rng = np.random.default_rng(0)
    picks = {argmax_random(np.array([1.0, 1.0, 0.0, 1.0]), rng) for _ in range(200)}
    assert picks == {0, 1, 3}


def test_epsilon_schedules():
    thesis = EpsilonSchedule("exponential", 0.7, 0.01, 0.9)
    assert thesis(0) == 0.7 and thesis(1) == pytest.approx(0.63)
    assert thesis(100) == 0.01
    lin = EpsilonSchedule("linear", 0.9, 0.0, decay_episodes=50)
    assert lin(25) == pytest.approx(0.45) and lin(60) == 0.0
    assert EpsilonSchedule("constant", 0.1)(999) == 0.1
    with pytest.raises(ConfigError, match="epsilon=1.2"):
        EpsilonSchedule("constant", 1.2)


def test_dyna_model_stochastic_sampling_matches_counts():
    m = DynaModel(4, 2)
    for _ in range(30):
        m.feed(0, 1, 0.0, 1, False)
    for _ in range(10):
        m.feed(0, 1, 1.0, 2, True)
    s, a, r, s2, done = m.sample(4000, np.random.default_rng(1))
    assert set(s) == {0} and set(a) == {1}
    assert np.mean(s2 == 2) == pytest.approx(0.25, abs=0.03)
    assert np.all(done == (s2 == 2)) and np.all(r == (s2 == 2))


def _run(world, algo, episodes, seed, **kw):
    agent = TabularAgent(world.n_states, world.n_actions, algorithm=algo,
                         rng=np.random.default_rng(seed), **kw)
    scorer = PolicyScorer(world, agent.gamma)
    recs = train(world, agent, episodes, scorer=scorer)
    return agent, scorer, recs


def test_same_seed_same_curve():
    curves = []
    for _ in range(2):
        w = make_world("frozenlake4", seed=11)
        _, _, recs = _run(w, "dyna_q", 60, 11, n_planning=10)
        curves.append([(r.steps, r.return_) for r in recs])
    assert curves[0] == curves[1]
    w = make_world("frozenlake4", seed=12)
    _, _, recs = _run(w, "dyna_q", 60, 12, n_planning=10)
    assert [(r.steps, r.return_) for r in recs] != curves[0]


def test_dyna_q_reaches_the_bfs_optimum_on_maze25():
    w = make_world("maze25", seed=1)
    agent, scorer, recs = _run(w, "dyna_q", 150, 1, n_planning=100)
    s = summarize(recs, optimal_steps=scorer.optimal_steps,
                  final_greedy_steps=scorer.greedy_steps(agent.Q))
    assert s["optimal_steps"] == w.optimal_steps() == 28
    assert s["greedy_steps"] == 28 and s["greedy_gap"] == 0
    assert s["convergence_episode"] is not None and s["convergence_episode"] <= 40


@pytest.mark.parametrize("algo", ["q_learning", "sarsa"])
@pytest.mark.parametrize("world", ["grid3", "grid4", "wrap5", "linear4"])
def test_q_learning_and_sarsa_solve_small_grids(algo, world):
    w = make_world(world, seed=2)
    agent, scorer, recs = _run(w, algo, 200, 2, alpha=0.5, gamma=0.9)
    assert scorer.score(agent.Q) == (w.optimal_steps(), True)
    assert sum(r.success for r in recs[-50:]) >= 45


def test_frozenlake_learned_policy_is_optimal_in_value():
    w = make_world("frozenlake4", seed=0)
    agent, scorer, recs = _run(w, "dyna_q", 400, 0, alpha=0.1, gamma=0.99, n_planning=20,
                               epsilon=EpsilonSchedule("exponential", 1.0, 0.05, 0.99))
    assert scorer.score(agent.Q)[1]


def test_random_agent_does_not_learn():
    w = make_world("grid20", seed=0)
    agent, scorer, recs = _run(w, "random", 5, 0)
    assert not agent.Q.any()
    assert scorer.score(agent.Q) == (None, False)


def test_q_table_roundtrip_and_bad_files(tmp_path):
    w = make_world("grid3")
    agent, _, _ = _run(w, "q_learning", 20, 0)
    agent.save(tmp_path / "q.npz")
    other = TabularAgent(w.n_states, w.n_actions, algorithm="q_learning")
    other.load(tmp_path / "q.npz")
    np.testing.assert_array_equal(other.Q, agent.Q)
    with pytest.raises(ConfigError, match="shape"):
        TabularAgent(5, 4).load(tmp_path / "q.npz")
    np.save(tmp_path / "obj.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(ConfigError, match="not a gridnav Q-table"):
        load_q_table(tmp_path / "bad.npz")
    import zipfile
    with zipfile.ZipFile(tmp_path / "pickled.npz", "w") as z:
        z.write(tmp_path / "obj.npy", "Q.npy")
    with pytest.raises(ConfigError, match="not a gridnav Q-table"):
        load_q_table(tmp_path / "pickled.npz")          # object arrays need pickle: refused


@pytest.mark.parametrize("kwargs, message", [
    (dict(alpha=0.0), "alpha=0.0"), (dict(alpha=1.01), "alpha=1.01"), (dict(gamma=-0.1), "gamma=-0.1"),
    (dict(n_planning=-1), "planning_steps=-1"), (dict(algorithm="ppo"), "unknown algorithm 'ppo'"),
])
def test_bad_agent_settings(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        TabularAgent(4, 2, **kwargs)


def test_factory_builds_what_the_config_says():
    cfg = TrainConfig(world="grid3", algo="sarsa", alpha=0.3, seed=4)
    w = build_world(cfg)
    a = build_agent(cfg, w.n_states, w.n_actions, w)
    assert a.algorithm == "sarsa" and a.alpha == 0.3 and a.n_planning == 0


def test_return_bound_is_above_every_value_and_tight_at_the_goal():
    from gridnav_ros.core.worlds.mdp import return_bound, value_iteration

    for name, bound in (("maze25", 10.0), ("grid20", 100.0), ("dyna_maze", 1.0)):
        mdp = make_world(name).mdp()
        assert return_bound(mdp, 0.9) == bound          # the goal's reward: every other step costs
        assert value_iteration(mdp, 0.9)[1].max() <= bound
    closer = make_world("grid4").mdp()                  # +1 for a step closer: 1 / (1 - γ) if it could go on
    assert return_bound(closer, 0.5) == 2.0 and return_bound(closer, 1.0) == float("inf")


def test_default_q_init_and_step_size_are_each_algorithms_own():
    """Unset, Dyna-Q (with planning) and SARSA start at the world's return bound, SARSA with its own α and ε
    down to 0; Q-learning at 0; a value set applies to every algorithm.
    """
    def agent(**settings):
        cfg = TrainConfig(world="maze25", **settings)
        w = build_world(cfg)
        return build_agent(cfg, w.n_states, w.n_actions, w)

    dyna, sarsa, q = agent(algo="dyna_q"), agent(algo="sarsa"), agent(algo="q_learning")
    assert (dyna.Q.min(), dyna.Q.max(), dyna.alpha, dyna.schedule.end) == (10.0, 10.0, 0.8, 0.01)
    assert (sarsa.Q.min(), sarsa.Q.max(), sarsa.alpha, sarsa.schedule.end) == (10.0, 10.0, 0.3, 0.0)
    assert (q.Q.max(), q.alpha, q.schedule.end) == (0.0, 0.8, 0.01)
    assert not agent(algo="dyna_q", planning_steps=0).Q.any()
    assert agent(algo="sarsa", q_init=-1.0, alpha=0.8).Q.max() == -1.0
    with pytest.raises(ConfigError, match="gamma=1: no finite optimistic q_init"):
        cfg = TrainConfig(world="grid4", algo="dyna_q", gamma=1.0)
        w = build_world(cfg)
        build_agent(cfg, w.n_states, w.n_actions, w)


def test_default_dyna_q_does_not_stick_on_the_seed_that_did():
    """maze25 seed 3: with Q at 0 the move beside the goal that the 28-step path needs was never tried (values
    there are positive, so an untried 0 looked worse) and the greedy path kept 32 steps for 1000 episodes.
    """
    from gridnav_ros.core.training.session import run_training

    summary, _, _ = run_training(TrainConfig(world="maze25", algo="dyna_q", episodes=40, seed=3), write=False)
    assert summary["greedy_steps"] == summary["optimal_steps"] == 28
