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

"""The compiled tabular kernel = the Python path, bit for bit: Q-tables, records, models, generators."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gridnav_ros.core.agents.tabular import TabularAgent
from gridnav_ros.core.agents.checkpoint import load_checkpoint, save_checkpoint
from gridnav_ros.core.training.config import TrainConfig
from gridnav_ros.core.worlds.gridworld import GridWorld
from gridnav_ros.core.training.factory import build_agent, build_world
from gridnav_ros.core.worlds.grid import parse_map
from gridnav_ros.core.records.metrics import PolicyScorer
from gridnav_ros.core.training.loop import train

tk = pytest.importorskip("gridnav_ros.core.agents.tabular_kernel")
if not tk.available():
    pytest.skip("no C compiler (or GRIDNAV_KERNEL=python): the Python path alone runs",
                allow_module_level=True)

ROOT = Path(__file__).resolve().parents[1]
ALGOS = [("q_learning", "vectorized", 0), ("sarsa", "vectorized", 0), ("dyna_q", "vectorized", 15),
         ("dyna_q", "sequential", 15), ("random", "vectorized", 0)]
WORLDS = [  # (world, robot, random_start, episodes): deterministic, wind, slip, cliffs, skid-steer
    ("grid4", None, False, 40), ("windy5", None, True, 40), ("frozenlake4", None, False, 60),
    ("cliff", None, False, 25), ("grid4", "ssmr", True, 25)]


def setup(world="grid4", algo="dyna_q", planning="vectorized", n=15, robot=None, random_start=False, seed=3):
    cfg = TrainConfig(world=world, algo=algo, seed=seed, planning=planning, planning_steps=n, robot=robot,
                      random_start=random_start)
    w = build_world(cfg)
    return cfg, w, build_agent(cfg, w.n_states, w.n_actions, w)


def state(world, agent, records):
    """Everything a run leaves behind, less the timings."""
    m = agent.model
    model = None if m is None else (
        m.n, m._sa[:m.n].tolist(), m._s2[:m.n].tolist(), m._r[:m.n].tolist(), m._done[:m.n].tolist(),
        m.index.tolist(), [(slot, list(c.items())) for slot, c in sorted(m._counts.items())], sorted(m._multi))
    rows = [{k: v for k, v in r.to_dict().items() if k != "wall_time_s"} for r in records]
    return {"Q": agent.Q.tolist(), "records": rows, "model": model, "agent_rng": agent.rng.bit_generator.state,
            "world_rng": world.np_random.bit_generator.state, "world": (world.state, world.steps),
            "epsilon": agent.epsilon}


def run(kernel, episodes, score=True, **kw):
    """A run's state; scored after each episode in a deterministic world (a stochastic world's score is
    Python's policy evaluation on both paths, and slow).
    """
    cfg, w, agent = setup(**kw)
    scorer = PolicyScorer(w, cfg.discount) if score and not w.stochastic else None
    recs = train(w, agent, episodes, scorer=scorer, kernel=kernel)
    return state(w, agent, recs)


@pytest.mark.parametrize("algo,planning,n", ALGOS, ids=[f"{a}-{p}" for a, p, _ in ALGOS])
@pytest.mark.parametrize("world,robot,random_start,episodes", WORLDS, ids=[f"{w}-{r or 'grid'}" for w, r, *_ in WORLDS])
def test_kernel_gives_the_python_paths_results(world, robot, random_start, episodes, algo, planning, n):
    kw = dict(world=world, robot=robot, random_start=random_start, algo=algo, planning=planning, n=n)
    python = run(False, episodes, **kw)
    kernel = run(True, episodes, **kw)
    assert kernel["records"] == python["records"]
    assert kernel == python
    assert any(r["steps"] > 1 for r in kernel["records"])


def test_the_kernel_really_runs_and_learns():
    cfg, w, agent = setup("maze25", "dyna_q", n=20)
    assert tk.supports(w, agent)
    runner = tk.CompiledEpisodes(w, agent)
    recs = [runner(w, agent, ep) for ep in range(40)]
    assert recs[-1].success and recs[-1].steps < recs[0].steps
    assert agent.model.n > 100 and np.abs(agent.Q).sum() > 0


def test_python_and_kernel_may_take_turns_within_a_run():
    python = run(False, 45, world="windy5", random_start=True)
    cfg, w, agent = setup("windy5", random_start=True)
    recs = []
    for start, n, kernel in ((0, 10, True), (10, 10, False), (20, 15, True), (35, 10, False)):
        recs += train(w, agent, n, kernel=kernel, start_episode=start)
        if kernel is False:
            assert len(agent.model) == agent.model.n      # the Python steps see the kernel's model
    assert state(w, agent, recs) == python


def test_by_default_every_episode_runs_in_the_kernel(monkeypatch):
    python = run(False, 30, world="frozenlake4", algo="sarsa")
    used = []
    real = tk.CompiledEpisodes

    class Spy(real):
        def __call__(self, *a, **kw):
            used.append(a[2])
            return super().__call__(*a, **kw)

    monkeypatch.setattr(tk, "CompiledEpisodes", Spy)
    assert run(True, 30, world="frozenlake4", algo="sarsa") == python
    assert used == list(range(30))
    used.clear()
    monkeypatch.setenv(tk.ENV_SWITCH, "python")
    assert run(True, 30, world="frozenlake4", algo="sarsa") == python
    assert used == []                           # switched off: the Python path


def test_a_checkpoint_of_a_kernel_run_resumes_exactly(tmp_path):
    full = run(True, 50, score=False, world="windy5", random_start=True)
    cfg, w, agent = setup("windy5", random_start=True)
    first = train(w, agent, 20, kernel=True)
    save_checkpoint(tmp_path / "checkpoint.npz", agent, w.np_random.bit_generator.state, 20)
    cfg, w2, agent2 = setup("windy5", random_start=True)
    done, world_rng = load_checkpoint(tmp_path / "checkpoint.npz", agent2)
    assert done == 20
    w2.np_random.bit_generator.state = world_rng
    rest = train(w2, agent2, 30, kernel=True, start_episode=20)
    assert state(w2, agent2, first + rest) == full


def test_a_world_without_a_step_limit_and_a_start_in_the_corner():
    grid = parse_map(["S..#", ".#..", "...G"])
    out = []
    for kernel in (False, True):
        w = GridWorld(grid, "thesis", max_steps=None, seed=4)
        agent = TabularAgent(w.n_states, w.n_actions, algorithm="dyna_q", n_planning=5,
                             rng=np.random.default_rng(9))
        recs = train(w, agent, 15, kernel=kernel)
        out.append(state(w, agent, recs))
    assert out[0] == out[1]


@pytest.mark.parametrize("algo", ["q_learning", "sarsa", "dyna_q"])
def test_a_diverging_table_fails_alike(algo):
    """α > 1 (unchecked): inf, then NaN; both paths stop (or not) at the same step with the same table."""
    out = []
    for kernel in (False, True):
        w = GridWorld(parse_map(["S..", "...", "..G"]), "thesis", seed=0)
        agent = TabularAgent(w.n_states, w.n_actions, algorithm=algo, alpha=1.9, gamma=0.95, n_planning=3,
                             check=False, rng=np.random.default_rng(0))
        agent.Q[:] = 1e308
        raised = None
        with np.errstate(over="ignore", invalid="ignore"):
            try:
                train(w, agent, 5, kernel=kernel)
            except ValueError:      # argmax over a NaN row
                raised = "ValueError"
        out.append((raised, agent.Q.tolist(), agent.rng.bit_generator.state, w.np_random.bit_generator.state))
    assert not np.isfinite(out[0][1]).all()
    assert str(out[0]) == str(out[1])       # NaN != NaN: compare the text


def test_compiled_scorer_equals_the_python_scorer():
    rng = np.random.default_rng(0)
    for world, robot in (("maze25", None), ("grid4", "ssmr"), ("cliff", None)):
        cfg, w, _ = setup(world, robot=robot)
        scorer = PolicyScorer(w, cfg.discount)
        fast = tk.KernelScorer(scorer)
        starts = w.start_states()
        for i in range(30):   # random tables, coarse values (ties), and one that solves the world
            Q = rng.integers(0, 3, size=(w.n_states, w.n_actions)).astype(float) if i % 2 else \
                rng.normal(size=(w.n_states, w.n_actions))
            if i == 0:
                from gridnav_ros.core.worlds.mdp import value_iteration
                Q = value_iteration(w.mdp(), 0.99)[1]
            if i == 3:
                Q[rng.integers(w.n_states, size=w.n_states // 3), 1] = np.nan     # np.argmax: the first NaN
            for s in (w.start_state, starts[i % len(starts)]):
                assert fast.score(Q, s) == scorer.score(Q, s)


def test_what_the_kernel_does_not_take():
    from gridnav_ros.core.worlds.kinematic import KinematicGridWorld

    _, w, agent = setup("grid4")
    assert tk.supports(w, agent)

    class Stepper(GridWorld):
        def step(self, action):
            return super().step(action)

    class Agent(TabularAgent):
        pass

    own = Stepper(w.grid, "thesis", seed=1)
    assert not tk.supports(own, agent)                                  # a world with its own step
    assert not tk.supports(w, Agent(w.n_states, w.n_actions))          # an agent with its own methods
    assert tk.supports(KinematicGridWorld(w.grid, "thesis", seed=1),
                       TabularAgent(w.grid.rows * w.grid.cols * 8, 4))
    with pytest.raises(ValueError):
        tk.CompiledEpisodes(w, agent)(own, agent, 0)


def test_switched_off_by_the_environment(monkeypatch):
    monkeypatch.setenv(tk.ENV_SWITCH, "python")
    assert not tk.available()
    _, w, agent = setup("grid4")
    assert not tk.supports(w, agent)


DIGEST = """
import numpy as np
from gridnav_ros.core.agents import tabular_kernel
from gridnav_ros.core.training.config import TrainConfig
from gridnav_ros.core.training.factory import build_agent, build_world
from gridnav_ros.core.records.metrics import PolicyScorer
from gridnav_ros.core.training.loop import train


def digest():
    out = {"kernel_available": tabular_kernel.available()}
    for world, algo, planning in (("windy5", "dyna_q", "sequential"), ("frozenlake4", "sarsa", "vectorized"),
                                  ("grid4", "dyna_q", "vectorized")):
        cfg = TrainConfig(world=world, algo=algo, seed=5, planning=planning, planning_steps=10)
        w = build_world(cfg)
        agent = build_agent(cfg, w.n_states, w.n_actions, w)
        recs = train(w, agent, 30, scorer=PolicyScorer(w, cfg.discount), kernel=True)
        out[world] = {"Q": agent.Q.tolist(), "rng": agent.rng.bit_generator.state["state"],
                      "records": [(r.steps, r.return_, r.success, r.collisions, r.epsilon, r.greedy_steps,
                                   r.greedy_optimal) for r in recs]}
    return out
"""


@pytest.mark.parametrize("cc", ["/nonexistent/cc", "false"], ids=["no-compiler", "compiler-fails"])
def test_without_a_compiler_the_python_path_gives_the_same_results(tmp_path, cc):
    """A process with no working C compiler and an empty cache: it says so once, trains in Python, same results."""
    script = tmp_path / "run.py"
    script.write_text("import json\n" + DIGEST + "print(json.dumps(digest()))\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT), CC=cc, **{tk.CACHE_ENV: str(tmp_path / "cache")})
    env.pop(tk.ENV_SWITCH, None)
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    notes = [line for line in out.stderr.splitlines() if "compiled tabular kernel is not available" in line]
    assert len(notes) == 1 and ("not found" if cc.startswith("/") else "exited with 1") in notes[0], out.stderr
    assert not list((tmp_path / "cache").glob("*"))     # no half-written library left behind
    fallback = json.loads(out.stdout.strip().splitlines()[-1])
    namespace: dict = {}
    exec(DIGEST, namespace)
    here = json.loads(json.dumps(namespace["digest"]()))
    assert fallback.pop("kernel_available") is False and here.pop("kernel_available") is True
    assert fallback == here


def test_the_library_is_built_once_into_the_cache_and_loaded_from_it(tmp_path):
    """A fresh cache: the first process compiles; the next one loads the library, with no compiler on its PATH."""
    code = "from gridnav_ros.core.agents import tabular_kernel as tk; print(tk.available())"
    env = dict(os.environ, PYTHONPATH=str(ROOT), **{tk.CACHE_ENV: str(tmp_path)})
    env.pop(tk.ENV_SWITCH, None)
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert first.stdout.strip() == "True", first.stderr
    built = sorted(tmp_path.iterdir())
    assert len(built) == 1 and built[0].name.startswith("tabular_kernel-") and built[0].suffix == ".so"
    stamp = built[0].stat().st_mtime_ns
    env["PATH"] = str(tmp_path / "no-compiler-here")        # `cc` cannot be found now: only the cache can serve
    second = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert second.stdout.strip() == "True" and not second.stderr.strip(), second.stderr
    assert sorted(tmp_path.iterdir()) == built and built[0].stat().st_mtime_ns == stamp


def test_no_plot_skips_curves_and_the_plot_writer_still_draws(tmp_path):
    """``gridnav train --no-plot`` writes the run folder less curves.png; ``plot_curves`` draws a PNG."""
    from gridnav_ros.cli import main
    from gridnav_ros.core.records.runlog import plot_curves, read_records

    run_dir = tmp_path / "run"
    assert main(["train", "--world", "grid4", "--algo", "q_learning", "--episodes", "15", "--seed", "2",
                 "--out", str(run_dir), "--no-progress", "--no-plot"]) == 0
    assert (run_dir / "summary.json").is_file() and not (run_dir / "curves.png").exists()
    assert json.loads((run_dir / "config.json").read_text())["plot"] is False
    records = read_records(run_dir / "episodes.jsonl")
    assert len(records) == 15
    plot_curves(records, tmp_path / "curves.png", title="grid4 q_learning")
    assert (tmp_path / "curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
