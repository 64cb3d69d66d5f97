"""The seeds' studies: every one runs at smoke size and writes its report; known answers of the helpers."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from gridnav_ros.core.errors import ConfigError
from gridnav_ros.core.mdp import value_iteration
from gridnav_ros.core.metrics import EpisodeRecord
from gridnav_ros.core.worlds import make_world
from gridnav_ros.experiments import get_study, list_studies, run_all, run_study
from gridnav_ros.experiments.cli import add_arguments, run_cli
from gridnav_ros.experiments.common import (ThesisCap, goal_distances, greedy_optimal_fraction, optimum,
                                            rollout, tabular_agent, train_run)
from gridnav_ros.experiments.report import fmt, mean_std, smooth
from gridnav_ros.experiments.runner import available
from gridnav_ros.experiments.seed002 import success_probability

NAMES = tuple(s.name for s in list_studies())


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    """Every study, once, at smoke size (what `gridnav experiment run all --smoke` does)."""
    out = tmp_path_factory.mktemp("studies")
    return out, {r.name: r for r in run_all(out, smoke=True)}


# ------------------------------------------------------------ the registry

def test_the_registry_covers_every_seed():
    assert len(set(NAMES)) == len(NAMES)
    assert {s.seed_doc for s in list_studies()} == {"000", "001", "002", "003", "S&B"}
    for needed in ("s000_cliff", "s000_learning_rate", "s002_frozenlake", "s002_cartpole",
                   "s003_table43", "s003_planning", "s003_ssmr", "sb_dyna_maze"):
        assert needed in NAMES
    for s in list_studies():
        assert s.compute.__doc__ and s.render.__doc__ and s.seeds and s.smoke_seeds


def test_unknown_study_and_bad_seeds_are_config_errors(tmp_path):
    with pytest.raises(ConfigError, match="'nope'"):
        get_study("nope")
    with pytest.raises(ConfigError, match="seeds=\\[\\]"):
        run_study("s000_cliff", tmp_path, smoke=True, seeds=[])
    with pytest.raises(ConfigError, match="-1"):
        run_study("s000_cliff", tmp_path, smoke=True, seeds=[-1])


# ------------------------------------------------------------ every study, smoke size

@pytest.mark.parametrize("name", NAMES)
def test_each_study_writes_its_report(smoke, name):
    out, results = smoke
    res = results[name]
    folder = out / name
    report = (folder / "report.md").read_text()
    if res.skipped:
        pytest.skip(res.skipped)
    assert res.report == folder / "report.md"
    assert "## Headline: the seed's figures beside ours" in report
    assert "| measure | seed |" in report
    pngs = sorted(folder.glob("*.png"))
    assert pngs and all(p.stat().st_size > 1000 for p in pngs)
    for p in pngs:
        assert f"]({p.name})" in report
    data = json.loads((folder / "results.json").read_text())
    assert data["study"] == name and data["size"] == "smoke" and data["headline"] == json.loads(
        json.dumps(data["headline"]))
    assert res.headline and res.elapsed_s > 0


def test_run_all_writes_an_index(smoke):
    out, results = smoke
    index = (out / "index.md").read_text()
    for name in NAMES:
        assert f"[report]({name}/report.md)" in index
    assert set(json.loads((out / "index.json").read_text())["studies"]) == set(NAMES)


def test_cliff_sarsa_is_safer_than_q_learning(smoke):
    """Seed 000 / S&B 6.6: SARSA earns more online; Q-learning's greedy path hugs the cliff."""
    h = smoke[1]["s000_cliff"].computed.headline
    assert h.sarsa.online_return > h.q_learning.online_return + 5
    assert h.q_learning.path_steps == h.optimal_steps == 13
    assert h.q_learning.cliff_margin == 0
    assert h.sarsa.cliff_margin is not None and h.sarsa.cliff_margin >= 1


def test_frozenlake_study_checks_the_models_agree(smoke):
    h = smoke[1]["s002_frozenlake"].computed.headline
    if available("gymnasium"):
        assert h.model_max_dT < 1e-12 and h.model_max_dR < 1e-12
        assert 0 <= h.gym.p100 <= h.optimal_p100 + 1e-9
    assert h.optimal_p100 == pytest.approx(0.7442, abs=2e-3)
    assert h.optimal_p == pytest.approx(0.8235, abs=2e-3)


def test_table43_reports_the_optimum(smoke):
    h = smoke[1]["s003_table43"].computed.headline
    assert h.optimal_steps == make_world("maze25").optimal_steps()


# ------------------------------------------------------------ the CLI glue

def _parse(argv):
    p = argparse.ArgumentParser()
    add_arguments(p)
    return p.parse_args(argv)


def test_cli_lists_and_runs(tmp_path, capsys):
    assert run_cli(_parse(["list"])) == 0
    listed = capsys.readouterr().out
    assert all(name in listed for name in NAMES)
    assert run_cli(_parse(["run", "s000_goal_centre", "--smoke", "--seeds", "3", "--out", str(tmp_path)])) == 0
    assert (tmp_path / "s000_goal_centre" / "report.md").exists()
    assert json.loads((tmp_path / "s000_goal_centre" / "results.json").read_text())["seeds"] == [3]
    with pytest.raises(ConfigError, match="study name"):
        run_cli(_parse(["run"]))


# ------------------------------------------------------------ helpers, known answers

def test_success_probability_known_answers():
    mdp = make_world("frozenlake4").mdp()
    best = success_probability(mdp, None)
    assert best[0] == pytest.approx(0.8235, abs=1e-3)
    always_left = np.full(mdp.n_states, 2)
    assert success_probability(mdp, always_left)[0] < best[0]
    assert success_probability(mdp, None, horizon=6)[0] < success_probability(mdp, None, horizon=100)[0]
    assert success_probability(mdp, None)[15] == 0.0          # the goal is terminal: nothing more to earn


def test_rollout_and_optimum_on_the_cliff():
    world = make_world("cliff")
    opt = optimum(world, 1.0)
    assert (opt.steps, opt.return_) == (13, -12.0)
    path = rollout(world.mdp(), opt.Q, world.start_state, world.is_goal)
    assert path.success and path.steps == 13 and path.states[-1] == world.state_of((3, 11))
    loop = np.zeros((world.n_states, world.n_actions))
    loop[:, 0] = 1.0                                          # always up: bumps the top edge forever
    assert not rollout(world.mdp(), loop, world.start_state, world.is_goal).success


def test_goal_distances_equal_bfs_and_greedy_fraction():
    world = make_world("maze25", reward="step")       # −1 per step: Q* follows shortest paths
    mdp = world.mdp()
    dist = goal_distances(mdp, world.is_goal)
    assert dist[world.start_state] == world.optimal_steps()
    bfs = world.optimal_steps(world.state_of((0, 0))) if world.grid.cells[0, 0] == 0 else None
    assert bfs is None or dist[world.state_of((0, 0))] == bfs
    _, q_star, _ = value_iteration(mdp, 0.9)
    starts = [s for s in world.start_states() if dist[s] >= 0]
    assert greedy_optimal_fraction(mdp, q_star, starts, world.is_goal, dist) == 1.0
    assert greedy_optimal_fraction(mdp, np.zeros_like(q_star), starts, world.is_goal, dist) < 0.5
    shaped = make_world("maze25")                      # the thesis's shaping is not potential-based
    _, q_shaped, _ = value_iteration(shaped.mdp(), 0.9)
    assert 0.9 < greedy_optimal_fraction(shaped.mdp(), q_shaped, starts, shaped.is_goal, dist) < 1.0


def test_thesis_cap_shrinks_the_limit():
    world = make_world("grid3")
    cap = ThesisCap("shortest")
    rec = lambda steps, ok: EpisodeRecord(1, steps, 0.0, ok, 0, 0.0, 0.0)
    cap.update(world, rec(40, False))
    assert world.max_steps == 1000
    cap.update(world, rec(40, True))
    cap.update(world, rec(60, True))
    assert world.max_steps == 40
    avg = ThesisCap("average")
    avg.update(world, rec(10, True))
    avg.update(world, rec(15, True))
    assert world.max_steps == 13                               # ceil((10 + 15) / 2)


def test_train_run_stops_a_diverging_table():
    world = make_world("grid3", seed=0)
    agent = tabular_agent(world, "q_learning", seed=0, alpha=1.9, gamma=0.95, check=False)
    agent.Q[:] = 1e308
    run = train_run(world, agent, 5)
    assert run.diverged_at == 1 and len(run.records) <= 1


def test_report_formatting():
    assert fmt(None) == "—" and fmt(True) == "yes" and fmt(3) == "3" and fmt(float("nan")) == "diverged"
    assert fmt(0.5) == "0.5" and fmt(12.3456) == "12.346"
    assert mean_std([1.0, 3.0]) == "2 ± 1"
    assert mean_std([1.0, None]) == "1 (1/2 none)"
    np.testing.assert_allclose(smooth(np.array([1.0, 3.0, 5.0]), 2), [1.0, 2.0, 4.0])
