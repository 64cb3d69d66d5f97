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

"""The compiled tabular kernel: whole episodes of a tabular agent in a grid world, in C.

The training loop plays an episode here when the agent is a
:class:`~gridnav_ros.core.agents.tabular.TabularAgent` and the world a
:class:`~gridnav_ros.core.worlds.gridworld.GridWorld` (or the kinematic world).
``tabular_kernel.c`` draws from the agent's and the world's own generators through numpy's
``bitgen_t``, in the Python path's order and with its arithmetic, so Q-tables, records, models
and generator states are the same bit for bit (``test/test_kernel.py``).  Dyna-Q's model lives in
a :class:`KernelModel` while the kernel runs; :class:`KernelScorer` scores greedy paths.  Without
a compiler (or with ``GRIDNAV_KERNEL=python``) :func:`available` is false and training takes the
Python path.  The draw order in full: docs/tabular.md.
"""

from __future__ import annotations

import ctypes
import time
from pathlib import Path

import numpy as np

from ..base.cbuild import CACHE_ENV, ENV_SWITCH, Kernel
from ..base.cbuild import address as _ptr

SOURCE = Path(__file__).with_name("tabular_kernel.c")
NAN_ROW = 1     # gridnav_episode's status: a Q-table row holds NaN


def _declare(lib: ctypes.CDLL) -> None:
    p, i64, f64 = ctypes.c_void_p, ctypes.c_int64, ctypes.c_double
    lib.gridnav_episode.restype = ctypes.c_int
    lib.gridnav_episode.argtypes = (
        [p, i64, p, p, i64, f64, f64, f64, i64, i64]      # Q, n_a, rngs, algo, ε, α, γ, planning
        + [p] * 6 + [i64]                                 # the outcome table and its width
        + [i64, p, i64, i64, i64]                         # starts, max_steps
        + [p] * 11 + [i64]                                # the model and its width
        + [p] * 5 + [p, p])                               # scratch, result, return
    lib.gridnav_greedy_path.restype = i64
    lib.gridnav_greedy_path.argtypes = [p, i64, i64, p, p, p, i64, p, i64, p, i64]


_KERNEL = Kernel(SOURCE, "the compiled tabular kernel",
                 "tabular training takes the Python path (the same results, slower)", _declare)
_load = _KERNEL.load


def available() -> bool:
    """Whether the compiled kernel can run here (built or loaded; not switched off)."""
    return _KERNEL.available()


class _Generators:
    """The ``bitgen_t`` addresses of numpy generators (kept alive with them)."""

    def __init__(self) -> None:
        self._seen: dict[int, tuple[object, int]] = {}

    def __call__(self, gen: np.random.Generator) -> int:
        bg = gen.bit_generator
        hit = self._seen.get(id(bg))
        if hit is None or hit[0] is not bg:
            hit = (bg, bg.ctypes.bit_generator.value)
            self._seen[id(bg)] = hit
        return hit[1]


# ------------------------------------------------------------------- Python side


class KernelModel:
    """Dyna-Q's model in arrays: the slots of :class:`~gridnav_ros.core.agents.tabular.DynaModel` and each slot's
    outcomes (``s2, r, done``, count) in the order they were first seen, at most ``width`` per pair.
    """

    def __init__(self, n_states: int, n_actions: int, width: int, capacity: int = 64) -> None:
        self.n_states, self.n_actions = int(n_states), int(n_actions)
        self.width = max(1, int(width))
        self.index = np.full(self.n_states * self.n_actions, -1, dtype=np.int64)
        self.count = np.zeros(1, dtype=np.int64)
        self._alloc(max(1, int(capacity)))

    def _alloc(self, cap: int) -> None:
        old = None if not hasattr(self, "sa") else (
            self.sa, self.s2, self.r, self.done, self.nkeys, self.ks2, self.kr, self.kdone, self.kc)
        w = self.width
        self.sa, self.s2 = np.zeros(cap, dtype=np.int64), np.zeros(cap, dtype=np.int64)
        self.r, self.done = np.zeros(cap), np.zeros(cap, dtype=np.bool_)
        self.nkeys = np.zeros(cap, dtype=np.int64)
        self.ks2, self.kr = np.zeros((cap, w), dtype=np.int64), np.zeros((cap, w))
        self.kdone, self.kc = np.zeros((cap, w), dtype=np.bool_), np.zeros((cap, w), dtype=np.int64)
        if old is not None:
            n = int(self.count[0])
            for new, prev in zip((self.sa, self.s2, self.r, self.done, self.nkeys, self.ks2, self.kr, self.kdone,
                                  self.kc), old):
                new[:n] = prev[:n]
        self.pointers = [_ptr(a) for a in self.arrays()]     # what the kernel is given, until the next _alloc

    @property
    def n(self) -> int:
        return int(self.count[0])

    def reserve(self, extra: int | None) -> None:
        """Room for ``extra`` more pairs (None: every pair of the world) before the kernel runs."""
        total = self.n_states * self.n_actions
        need = total if extra is None else min(total, self.n + int(extra))
        if need > len(self.sa):
            self._alloc(max(need, min(total, 2 * len(self.sa))))

    def arrays(self) -> tuple:
        return (self.index, self.sa, self.s2, self.r, self.done, self.nkeys, self.ks2, self.kr, self.kdone,
                self.kc, self.count)

    @classmethod
    def from_dyna(cls, model, width: int) -> "KernelModel":
        """The arrays of a :class:`~gridnav_ros.core.agents.tabular.DynaModel` (its outcome counts in their order)."""
        n = model.n
        width = max([int(width)] + [len(model._counts[slot]) for slot in range(n)])
        km = cls(len(model.index) // model.n_actions, model.n_actions, width, capacity=max(64, n))
        km.index[:] = model.index
        km.count[0] = n
        km.sa[:n], km.s2[:n], km.r[:n], km.done[:n] = model._sa[:n], model._s2[:n], model._r[:n], model._done[:n]
        for slot in range(n):
            counts = model._counts[slot]
            km.nkeys[slot] = len(counts)
            for k, ((s2, r, done), c) in enumerate(counts.items()):
                km.ks2[slot, k], km.kr[slot, k], km.kdone[slot, k], km.kc[slot, k] = s2, r, done, c
        return km

    def to_dyna(self):
        """The same model as a :class:`~gridnav_ros.core.agents.tabular.DynaModel` (a copy)."""
        from .tabular import DynaModel

        m = DynaModel(self.n_states, self.n_actions)
        n = self.n
        size = max(64, 1 << max(0, (n - 1).bit_length()))
        m._sa, m._s2 = np.zeros(size, dtype=np.int64), np.zeros(size, dtype=np.int64)
        m._r, m._done = np.zeros(size), np.zeros(size, dtype=bool)
        m._sa[:n], m._s2[:n], m._r[:n], m._done[:n] = self.sa[:n], self.s2[:n], self.r[:n], self.done[:n]
        m.index = self.index.copy()
        m.n = n
        firsts = zip(self.s2[:n].tolist(), self.r[:n].tolist(), self.done[:n].tolist())
        counts = {slot: {key: c} for slot, key, c in zip(range(n), firsts, self.kc[:n, 0].tolist())}
        for slot in np.flatnonzero(self.nkeys[:n] > 1).tolist():     # several outcomes seen, in their order
            nk = int(self.nkeys[slot])
            counts[slot] = dict(zip(zip(self.ks2[slot, :nk].tolist(), self.kr[slot, :nk].tolist(),
                                        self.kdone[slot, :nk].tolist()), self.kc[slot, :nk].tolist()))
        m._counts = counts
        m._multi = {slot: c for slot, c in counts.items() if len(c) > 1}
        return m


class WorldTables:
    """A grid world's outcome table as arrays: per (s, a) the outcomes, their cumulative probabilities and events."""

    def __init__(self, world) -> None:
        fast = world._fast
        S, A = world.n_states, world.n_actions
        K = max(len(outs) for row in fast for _, outs in row)
        self.width = K
        self.nout = np.zeros((S, A), dtype=np.int64)
        self.s2 = np.zeros((S, A, K), dtype=np.int64)
        self.r = np.zeros((S, A, K))
        self.term = np.zeros((S, A, K), dtype=np.bool_)
        self.event = np.zeros((S, A, K), dtype=np.int64)
        self.cum = np.ones((S, A, K))
        for s, row in enumerate(fast):
            for a, (cum, outs) in enumerate(row):
                self.nout[s, a] = len(outs)
                for k, (s2, r, term, event) in enumerate(outs):
                    self.s2[s, a, k], self.r[s, a, k], self.term[s, a, k], self.event[s, a, k] = s2, r, term, event
                if cum is not None:
                    self.cum[s, a, :len(cum)] = cum
        self.starts = np.asarray(world.start_states(), dtype=np.int64)
        if len(self.starts) == 0:
            self.starts = np.zeros(1, dtype=np.int64)


def supports(world, agent) -> bool:
    """Whether the kernel plays episodes of ``agent`` in ``world`` exactly as the Python path does."""
    from .tabular import DynaModel, TabularAgent
    from ..worlds.gridworld import GridWorld

    if not available() or type(agent) is not TabularAgent or not isinstance(world, GridWorld):
        return False
    cls = type(world)
    if cls.step is not GridWorld.step or cls.reset is not GridWorld.reset or not hasattr(world, "_fast"):
        return False
    if agent.algorithm not in ("random", "q_learning", "sarsa", "dyna_q"):
        return False
    gens = (agent.rng, world.np_random)
    if not all(isinstance(g, np.random.Generator) for g in gens):
        return False
    model = agent._model
    return agent.has_compiled_model() or model is None or type(model) is DynaModel


_ALGO = {"random": 0, "q_learning": 1, "dyna_q": 1, "sarsa": 2}


class CompiledEpisodes:
    """Plays whole episodes of a tabular agent in a grid world in the kernel (the training loop's fast path)."""

    def __init__(self, world, agent) -> None:
        self.world, self.agent = world, agent
        self.lib = _load()
        if self.lib is None:
            raise RuntimeError("the compiled tabular kernel is not available")
        t = self.tables = WorldTables(world)
        self._table = [_ptr(a) for a in (t.nout, t.s2, t.r, t.term, t.event, t.cum)]
        self.result = np.zeros(6, dtype=np.int64)
        self.ret = np.zeros(1)
        self._out = (_ptr(self.result), _ptr(self.ret))
        self._starts = (_ptr(t.starts), len(t.starts))
        self._dummy = KernelModel(1, 1, 1, capacity=1)
        self._generators = _Generators()
        self._scratch_size = (0, 0)
        self._q: tuple = (None, 0)      # the Q-table and its address

    def _scratch_for(self, width: int, n_planning: int) -> list[int]:
        """The addresses of the planning batch's scratch arrays, grown to ``width`` outcomes and ``n_planning``."""
        width, n = max(1, width, self._scratch_size[0]), max(1, n_planning, self._scratch_size[1])
        if (width, n) != self._scratch_size:
            self._scratch = (np.empty(width), np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64),
                             np.empty(n, dtype=np.int64), np.empty(n))
            self._scratch_size = (width, n)
            self._scratch_ptrs = [_ptr(a) for a in self._scratch]
        return self._scratch_ptrs

    def __call__(self, world, agent, episode: int, learn: bool = True):
        """The :class:`~gridnav_ros.core.records.metrics.EpisodeRecord` of episode ``episode`` (0-based)."""
        from ..records.metrics import EpisodeEnd, EpisodeRecord
        from ..worlds.pool import describe_state

        if world is not self.world or agent is not self.agent or not learn:
            raise ValueError("CompiledEpisodes plays its own world and agent, learning")
        t0 = time.perf_counter()
        agent.begin_episode(episode)
        t = self.tables
        km = agent.compiled_model(lambda m: KernelModel.from_dyna(m, t.width)) if agent.n_planning else self._dummy
        if agent.n_planning:
            km.reserve(world.max_steps)
        if not (agent.Q.flags.c_contiguous and agent.Q.dtype == np.float64):
            agent.Q = np.ascontiguousarray(agent.Q, dtype=np.float64)
        Q = agent.Q
        if Q is not self._q[0]:
            self._q = (Q, _ptr(Q))
        max_steps = -1 if world.max_steps is None else int(world.max_steps)
        status = self.lib.gridnav_episode(
            self._q[1], Q.shape[1], self._generators(agent.rng), self._generators(world.np_random),
            _ALGO[agent.algorithm], float(agent.epsilon), float(agent.alpha), float(agent.gamma),
            int(agent.n_planning), agent.planning == "sequential", *self._table, t.width,
            bool(world.random_start), *self._starts, int(world.start_state), max_steps,
            *km.pointers, km.width, *self._scratch_for(km.width, int(agent.n_planning)),
            *self._out)
        if status == NAN_ROW:
            raise ValueError("high <= 0: a Q-table row holds NaN (the table diverged)")
        ret = self.ret[0]
        steps, collisions, event, term, start, last = (int(v) for v in self.result)
        world.state, world.steps = last, steps
        success = term and event == 2       # Event.GOAL
        end = EpisodeEnd.GOAL if success else EpisodeEnd.HOLE if term else EpisodeEnd.TRUNCATED
        return EpisodeRecord(episode + 1, steps, float(ret), bool(success), collisions, float(agent.epsilon),
                             time.perf_counter() - t0, end=end, start=describe_state(world, start))


class KernelScorer:
    """:meth:`PolicyScorer.score <gridnav_ros.core.records.metrics.PolicyScorer.score>` with the greedy path compiled
    (deterministic worlds; the same figures).
    """

    def __init__(self, scorer) -> None:
        self.scorer = scorer
        mdp = scorer.mdp
        self.prob = np.ascontiguousarray(mdp.prob, dtype=np.float64)
        self.next_state = np.ascontiguousarray(mdp.next_state, dtype=np.int64)
        self.terminal = np.ascontiguousarray(mdp.terminal, dtype=np.bool_)
        self.is_goal = np.array([bool(scorer.is_goal(s)) for s in range(mdp.n_states)], dtype=np.bool_)
        self.visited = np.zeros(mdp.n_states, dtype=np.bool_)
        self.lib = _load()
        self._ptrs = [_ptr(a) for a in (self.prob, self.next_state, self.terminal)]

    @staticmethod
    def usable(scorer) -> bool:
        return available() and scorer.deterministic

    def score(self, Q: np.ndarray, start: int) -> tuple[int | None, bool]:
        """``(greedy_steps, greedy_optimal)`` from ``start``."""
        Q = np.ascontiguousarray(Q, dtype=np.float64)
        steps = int(self.lib.gridnav_greedy_path(_ptr(Q), Q.shape[1], int(start), *self._ptrs, self.prob.shape[2],
                                                 _ptr(self.is_goal), int(self.scorer.max_steps),
                                                 _ptr(self.visited), len(self.visited)))
        steps = None if steps < 0 else steps
        return steps, steps is not None and steps == self.scorer.optimal_from(start)


__all__ = ["CACHE_ENV", "ENV_SWITCH", "CompiledEpisodes", "KernelModel", "KernelScorer", "WorldTables", "available",
           "supports"]
