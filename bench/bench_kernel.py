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

"""Benchmark: the compiled tabular kernel against the Python path and a textbook numba Dyna-Q loop.

    python bench/bench_kernel.py [--episodes 1000] [--planning-steps 100] [--seed 1] [--python-episodes N]
                                 [--repeat 3] [--rounds 2] [--processes 5]

On maze25 with the thesis's settings (α 0.8, γ 0.9, ε 0.7 → 0.01 ×0.9 per
episode, 500 steps per episode), side by side in one process:

- ``python``: today's Python path (``train(kernel=False)``), both planning orders;
- ``kernel``: the compiled path (``train(kernel=True)``, :mod:`gridnav_ros.core.agents.tabular_kernel`:
  C through ctypes), both planning orders, after a warm-up run that pays its start-up (the
  library's load, or its build on a first run; printed apart);
- ``textbook``: a plain Dyna-Q loop written here in numba (Sutton & Barto's tabular Dyna-Q:
  ε-greedy with random ties, one update per real step, then n updates from pairs drawn
  uniformly among those seen; numba's own generator), on the same world table.

Every row learns for the same episodes without per-episode scoring; one more row times the
kernel with the greedy-path score after each episode, as ``gridnav train`` runs it.  Updates =
real steps × (1 + planning steps).  The kernel's and the Python path's records and Q-tables are
compared (they must be identical).  ``--python-episodes`` runs the slow Python rows on fewer
episodes (their rate is then over those).  Each compiled row counts its fastest of ``--repeat``
runs over ``--rounds`` interleaved rounds (a shared machine's load spreads over all rows).

Last, whole processes: ``gridnav train --world maze25 --algo dyna_q --planning-steps N
--episodes E --no-plot``, the same drawing ``curves.png`` (the default) and 1 episode,
``--processes`` times each (the one with the least overhead counts): the process's wall time,
the training time it prints, and the difference (the overhead: interpreter, imports, world,
run folder, per-episode records, the plot), beside a bare
``python -c pass`` and ``python -c "import numpy"``.  The textbook row needs numba
(``bench/requirements-bench.txt``).  Prints figures; asserts nothing.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gridnav_ros.core.training.config import TrainConfig  # noqa: E402
from gridnav_ros.core.training.factory import build_agent, build_world  # noqa: E402
from gridnav_ros.core.records.metrics import PolicyScorer  # noqa: E402
from gridnav_ros.core.training.loop import train  # noqa: E402

try:
    import numba
except ImportError:
    numba = None


def _jit(fn):
    return numba.njit(cache=True)(fn) if numba is not None else fn


@_jit
def row_max(Q, s):
    m = Q[s, 0]
    for b in range(1, Q.shape[1]):
        if Q[s, b] > m:
            m = Q[s, b]
    return m


@_jit
def textbook_dyna_q(s2_table, r_table, term_table, start, max_steps, episodes, alpha, gamma, eps0, eps_min, decay,
                    n_planning, seed):
    """Sutton & Barto's tabular Dyna-Q, plainly: the reference loop (numba's own generator)."""
    np.random.seed(seed)
    S, A = s2_table.shape
    Q = np.zeros((S, A))
    m_s2 = np.zeros((S, A), dtype=np.int64)
    m_r = np.zeros((S, A))
    m_term = np.zeros((S, A), dtype=np.bool_)
    seen = np.zeros(S * A, dtype=np.bool_)
    pairs = np.zeros(S * A, dtype=np.int64)
    n_seen = 0
    steps = 0
    for ep in range(episodes):
        eps = max(eps_min, eps0 * decay ** ep)
        s = start
        for _ in range(max_steps):
            if np.random.random() < eps:
                a = np.random.randint(A)
            else:
                best = row_max(Q, s)
                ties = 0
                for b in range(A):
                    if Q[s, b] == best:
                        ties += 1
                pick = np.random.randint(ties)
                a = 0
                for b in range(A):
                    if Q[s, b] == best:
                        if pick == 0:
                            a = b
                            break
                        pick -= 1
            s2, r, done = s2_table[s, a], r_table[s, a], term_table[s, a]
            target = r if done else r + gamma * row_max(Q, s2)
            Q[s, a] += alpha * (target - Q[s, a])
            sa = s * A + a
            if not seen[sa]:
                seen[sa] = True
                pairs[n_seen] = sa
                n_seen += 1
            m_s2[s, a], m_r[s, a], m_term[s, a] = s2, r, done
            for _ in range(n_planning):
                p = pairs[np.random.randint(n_seen)]
                ps, pa = p // A, p % A
                ps2 = m_s2[ps, pa]
                t = m_r[ps, pa] if m_term[ps, pa] else m_r[ps, pa] + gamma * row_max(Q, ps2)
                Q[ps, pa] += alpha * (t - Q[ps, pa])
            steps += 1
            s = s2
            if done:
                break
    return Q, steps


def _setup(episodes: int, planning: str, n: int, seed: int):
    cfg = TrainConfig(world="maze25", algo="dyna_q", episodes=episodes, seed=seed, planning=planning,
                      planning_steps=n)
    world = build_world(cfg)
    return cfg, world, build_agent(cfg, world.n_states, world.n_actions, world)


def run_ours(episodes: int, planning: str, n: int, seed: int, kernel: bool, score: bool = False) -> dict:
    cfg, world, agent = _setup(episodes, planning, n, seed)
    scorer = PolicyScorer(world, cfg.discount) if score else None
    t0 = time.perf_counter()
    recs = train(world, agent, episodes, scorer=scorer, kernel=kernel)
    wall = time.perf_counter() - t0
    steps = sum(r.steps for r in recs)
    return {"wall": wall, "steps": steps, "updates": steps * (1 + n), "Q": agent.Q,
            "records": [(r.steps, r.to_dict()["return"], r.success, r.epsilon) for r in recs]}


def run_textbook(fn, episodes: int, n: int, seed: int) -> dict:
    cfg, world, _ = _setup(episodes, "sequential", n, seed)
    fast = world._fast
    S, A = world.n_states, world.n_actions
    s2 = np.array([[outs[0][0] for _, outs in row] for row in fast], dtype=np.int64)
    r = np.array([[outs[0][1] for _, outs in row] for row in fast], dtype=np.float64)
    term = np.array([[outs[0][2] for _, outs in row] for row in fast], dtype=np.bool_)
    assert s2.shape == (S, A) and not world.stochastic
    eps = cfg.epsilon_config
    args = (s2, r, term, world.start_state, world.max_steps, episodes, cfg.step_size, cfg.discount, eps.epsilon,
            eps.epsilon_min, eps.epsilon_decay, n, seed)
    t0 = time.perf_counter()
    _, steps = fn(*args)
    wall = time.perf_counter() - t0
    return {"wall": wall, "steps": int(steps), "updates": int(steps) * (1 + n)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--episodes", type=int, default=1000)
    p.add_argument("--planning-steps", type=int, default=100)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--python-episodes", type=int, default=None,
                   help="episodes of the (slow) Python rows (default: --episodes)")
    p.add_argument("--repeat", type=int, default=3, help="runs of each compiled row; the fastest counts (default 3)")
    p.add_argument("--rounds", type=int, default=2, help="rounds of the compiled rows, interleaved (default 2)")
    p.add_argument("--processes", type=int, default=5, help="runs of each whole process; the fastest counts")
    p.add_argument("--processes-only", action="store_true", help="only the whole-process rows")
    args = p.parse_args(argv)
    E, n, seed = args.episodes, args.planning_steps, args.seed
    if args.processes_only:
        processes(E, n, seed, args.processes)
        return 0
    pe = args.python_episodes or E
    from gridnav_ros.core.agents import tabular_kernel as tk

    t0 = time.perf_counter()
    if not tk.available():
        print("the compiled kernel is not available (no C compiler, or GRIDNAV_KERNEL=python): nothing to compare",
              file=sys.stderr)
        return 1
    for planning in ("vectorized", "sequential"):
        run_ours(2, planning, n, seed, kernel=True, score=True)
    startup = time.perf_counter() - t0
    if numba is None:
        print("numba is not installed (pip install -r bench/requirements-bench.txt): no textbook row",
              file=sys.stderr)
        return 1
    t0 = time.perf_counter()
    textbook = textbook_dyna_q
    run_textbook(textbook, 2, n, seed)
    numba_startup = time.perf_counter() - t0

    def best(fn, *a, **kw):     # the fastest of --repeat runs (the same work each time)
        return min((fn(*a, **kw) for _ in range(args.repeat)), key=lambda r: r["wall"])

    rows = []
    for planning in ("vectorized", "sequential"):
        rows.append((f"python   {planning}", run_ours(pe, planning, n, seed, kernel=False)))
    for _ in range(args.rounds):     # the compiled rows interleaved, so that a busy machine slows them alike
        fast = [(f"kernel   {planning}", best(run_ours, E, planning, n, seed, kernel=True))
                for planning in ("vectorized", "sequential")]
        fast.append(("kernel   vectorized, scored", best(run_ours, E, "vectorized", n, seed, kernel=True, score=True)))
        fast.append(("textbook numba Dyna-Q", best(run_textbook, textbook, E, n, seed)))
        if len(rows) == 2:
            rows += fast
        else:
            rows[2:] = [old if old[1]["wall"] <= new[1]["wall"] else new for old, new in zip(rows[2:], fast)]
    rate = {name: r["updates"] / r["wall"] for name, r in rows}

    print(f"maze25, Dyna-Q({n}), seed {seed}, {E} episodes ({pe} for the Python rows); start-up once per process: "
          f"kernel (load, or build) {startup:.3f} s; numba {numba.__version__} (load or compile) "
          f"{numba_startup:.2f} s\n")
    head = f"{'path':<30}{'episodes':>9}{'steps':>9}{'updates':>12}{'time s':>9}{'M updates/s':>13}"
    print(head)
    print("-" * len(head))
    for name, r in rows:
        eps = pe if name.startswith("python") else E
        print(f"{name:<30}{eps:>9}{r['steps']:>9}{r['updates']:>12}{r['wall']:>9.3f}{rate[name] / 1e6:>13.2f}")
    py_v, py_s = rows[0][1], rows[1][1]
    k_v, k_s = rows[2][1], rows[3][1]
    if pe == E:
        same = all(np.array_equal(a["Q"], b["Q"]) and a["records"] == b["records"]
                   for a, b in ((py_v, k_v), (py_s, k_s)))
        print(f"\nkernel = Python path (Q-tables and per-episode steps/return/success/ε, both orders): "
              f"{'identical' if same else 'DIFFERENT'}")
    tb = rate["textbook numba Dyna-Q"]
    kv, ks = rate["kernel   vectorized"], rate["kernel   sequential"]
    print(f"kernel vs Python (updates/s):   vectorized {kv / rate['python   vectorized']:.1f}x, "
          f"sequential {ks / rate['python   sequential']:.1f}x")
    if pe == E:
        print(f"kernel vs Python (time, {E} episodes): vectorized {py_v['wall'] / k_v['wall']:.1f}x, "
              f"sequential {py_s['wall'] / k_s['wall']:.1f}x")
    print(f"textbook numba vs kernel:       vectorized {tb / rate['kernel   vectorized']:.2f}x, "
          f"sequential {tb / rate['kernel   sequential']:.2f}x")
    print(f"kernel sequential vs vectorized: {rate['kernel   sequential'] / rate['kernel   vectorized']:.2f}x "
          f"(Python: {rate['python   sequential'] / rate['python   vectorized']:.2f}x)")
    processes(E, n, seed, args.processes)
    return 0


def _wall(cmd: list[str], env: dict) -> tuple[float, str]:
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
    return time.perf_counter() - t0, out.stdout


def processes(episodes: int, n: int, seed: int, repeat: int) -> None:
    """Whole ``gridnav train`` processes: wall time, printed training time, and the overhead between."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}     # as users run it
    env.setdefault("MPLBACKEND", "Agg")
    py = sys.executable
    print(f"\nwhole processes (the fastest of {repeat}):")
    print(f"{'command':<46}{'wall s':>9}{'training s':>12}{'overhead s':>12}")
    for label, code in (("python -c pass", "pass"), ("python -c 'import numpy'", "import numpy")):
        wall = min(_wall([py, "-c", code], env)[0] for _ in range(repeat))
        print(f"{label:<46}{wall:>9.3f}")
    with tempfile.TemporaryDirectory() as tmp:
        for eps, plot in ((episodes, False), (episodes, True), (1, False)):
            runs = []
            for i in range(repeat):
                cmd = [py, "-m", "gridnav_ros", "train", "--world", "maze25", "--algo", "dyna_q", "--planning-steps",
                       str(n), "--episodes", str(eps), "--seed", str(seed), "--no-progress",
                       "--out", os.path.join(tmp, f"run-{eps}-{plot}-{i}")] + ([] if plot else ["--no-plot"])
                wall, out = _wall(cmd, env)
                train_s = float(re.search(r"training time \[s\]\s+([0-9.]+)", out).group(1))
                runs.append((wall - train_s, wall, train_s))
            over, wall, train_s = min(runs)
            label = f"gridnav train maze25 dyna_q({n}) {eps} ep." + (" + curves.png" if plot else "")
            print(f"{label:<46}{wall:>9.3f}{train_s:>12.3f}{over:>12.3f}")


if __name__ == "__main__":
    sys.exit(main())
