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

"""The compiled tabular kernel: whole episodes of a tabular agent in a grid world, in numba.

:func:`~gridnav_ros.core.train.train` plays an episode here when the agent is
a :class:`~gridnav_ros.core.agents.TabularAgent` (random, Q-learning, SARSA,
Dyna-Q with either planning order) and the world a
:class:`~gridnav_ros.core.env.GridWorld` (or the kinematic world, which steps
through the same outcome table): the world's step is read from that table,
and the agent's act/observe/plan, Dyna-Q's model (feed and sample) and the
world's reset run in one compiled loop.

Same results as the Python path, bit for bit, for the same seed: the loop
draws from the agent's and the world's own generators (``numpy.random.Generator``; numba
shares their bit generators' state and reproduces ``random()`` and
``integers()`` exactly), in the order the Python code draws -- ε test, random
action, tie break, Dyna-Q's ``integers(n, size=planning_steps)`` and then one
``random()`` per sampled pair with several observed outcomes (``choice(p=...)``'s
inverse-CDF draw, same arithmetic), SARSA's next action before its update, the
world's ``random()`` for a stochastic outcome and ``integers`` for a random
start -- and applies the same floating-point operations in the same order
(the vectorised planning batch: every target from the table as it stood before
the batch, the last draw of a pair wins).  ``test/test_kernel.py`` checks
Q-tables, records, models and generator states against the Python path.

Dyna-Q's model lives in a :class:`KernelModel` (arrays) while the kernel runs;
the agent turns it back into its :class:`~gridnav_ros.core.agents.DynaModel`
when ``agent.model`` is read (checkpoints).  The greedy-path score after each
episode (:class:`KernelScorer`) is compiled too, for deterministic worlds.

numba is optional: without it (or with ``GRIDNAV_KERNEL=python`` in the
environment) :func:`available` is false and training takes the Python path,
with the same results.  Compiled code is cached on disk (``cache=True``) where
numba finds a writable cache folder, and compiled afresh otherwise.
"""

from __future__ import annotations

import os
import time

import numpy as np

try:    # optional: the Python path gives the same results without it
    import numba
except ImportError:     # pragma: no cover - exercised by test_kernel in a subprocess
    numba = None

#: Environment variable that turns the kernel off (``python``, ``off``, ``0``, ``no``).
ENV_SWITCH = "GRIDNAV_KERNEL"


def _jit(fn):
    """Compile ``fn`` with numba (disk-cached where a cache folder is writable); ``fn`` itself without numba."""
    if numba is None:
        return fn
    try:
        return numba.njit(cache=True)(fn)
    except RuntimeError:    # no writable cache location: compile in memory
        return numba.njit(fn)


def available() -> bool:
    """Whether the compiled kernel can run here (numba importable, not switched off)."""
    if os.environ.get(ENV_SWITCH, "").strip().lower() in ("python", "off", "0", "no", "false"):
        return False
    return numba is not None


# ------------------------------------------------------------------ compiled parts


@_jit
def _row_max(Q, s):
    """``Q[s].max()``: NaN if the row holds one (as numpy's)."""
    m = Q[s, 0]
    for a in range(1, Q.shape[1]):
        v = Q[s, a]
        if v > m or v != v:
            m = v
        if m != m:
            break
    return m


@_jit
def _argmax_random(Q, s, rng):
    """:func:`~gridnav_ros.core.agents.argmax_random` of row ``s``: one draw only on a tie.

    A row holding NaN has no greedy action: ValueError, as the Python path raises (and before any draw).
    """
    n_a = Q.shape[1]
    m = _row_max(Q, s)
    if m != m:
        raise ValueError("high <= 0: a Q-table row holds NaN (the table diverged)")
    count = 0
    first = 0
    for a in range(n_a):
        if Q[s, a] == m:
            if count == 0:
                first = a
            count += 1
    if count == 1:
        return first
    k = rng.integers(0, count)
    for a in range(n_a):
        if Q[s, a] == m:
            if k == 0:
                return a
            k -= 1
    return first


@_jit
def _act(Q, s, rng, epsilon, random_agent):
    """The ε-greedy action of :meth:`TabularAgent.act` (``rng.random()`` first, then a move or a tie break)."""
    if random_agent:
        return rng.integers(0, Q.shape[1])
    if rng.random() < epsilon:
        return rng.integers(0, Q.shape[1])
    return _argmax_random(Q, s, rng)


@_jit
def _feed(n_a, s, a, r, s2, done, index, msa, ms2, mr, mdone, nkeys, ks2, kr, kdone, kc, count):
    """:meth:`DynaModel.feed`: a new pair gets the next slot; a seen outcome's count grows, a new one is appended."""
    sa = s * n_a + a
    slot = index[sa]
    if slot < 0:
        slot = count[0]
        count[0] += 1
        index[sa] = slot
        msa[slot] = sa
        ms2[slot] = s2
        mr[slot] = r
        mdone[slot] = done
        nkeys[slot] = 1
        ks2[slot, 0] = s2
        kr[slot, 0] = r
        kdone[slot, 0] = done
        kc[slot, 0] = 1
        return
    nk = nkeys[slot]
    for k in range(nk):
        if ks2[slot, k] == s2 and kr[slot, k] == r and kdone[slot, k] == done:
            kc[slot, k] += 1
            return
    ks2[slot, nk] = s2
    kr[slot, nk] = r
    kdone[slot, nk] = done
    kc[slot, nk] = 1
    nkeys[slot] = nk + 1


@_jit
def _choose_outcome(slot, nkeys, kc, cdf, rng):
    """``rng.choice(len(keys), p=w / w.sum())`` over a pair's outcome counts, numpy's arithmetic and one draw."""
    nk = nkeys[slot]
    total = 0.0
    for k in range(nk):
        total += float(kc[slot, k])
    c = 0.0
    for k in range(nk):
        p = float(kc[slot, k]) / total
        c = p if k == 0 else c + p
        cdf[k] = c
    last = cdf[nk - 1]
    u = rng.random()
    idx = 0
    for k in range(nk):
        if cdf[k] / last <= u:
            idx += 1
    return idx


@_jit
def _plan(Q, rng, alpha, gamma, n_planning, sequential, msa, ms2, mr, mdone, nkeys, ks2, kr, kdone, kc, count,
          cdf, b_s, b_a, b_new):
    """:meth:`TabularAgent.plan`: sample ``n_planning`` pairs (all slots first), then the updates in either order."""
    n_a = Q.shape[1]
    slots = rng.integers(0, count[0], size=n_planning)
    for i in range(n_planning):
        slot = slots[i]
        sa = msa[slot]
        ps = sa // n_a
        pa = sa % n_a
        if nkeys[slot] > 1:
            k = _choose_outcome(slot, nkeys, kc, cdf, rng)
            ps2, pr, pd = ks2[slot, k], kr[slot, k], kdone[slot, k]
        else:
            ps2, pr, pd = ms2[slot], mr[slot], mdone[slot]
        nxt = 0.0 if pd else _row_max(Q, ps2)
        if sequential:
            delta = pr + gamma * nxt - Q[ps, pa]
            Q[ps, pa] += alpha * delta
        else:       # every target from the table before the batch; written in draw order (the last draw wins)
            old = Q[ps, pa]
            b_s[i] = ps
            b_a[i] = pa
            b_new[i] = old + alpha * (pr + gamma * nxt - old)
    if not sequential:
        for i in range(n_planning):
            Q[b_s[i], b_a[i]] = b_new[i]


@_jit
def _episode(Q, rng, wrng, algo, epsilon, alpha, gamma, n_planning, sequential,
             nout, out_s2, out_r, out_term, out_event, cum, random_start, starts, start_state, max_steps,
             index, msa, ms2, mr, mdone, nkeys, ks2, kr, kdone, kc, count, result):
    """One episode of :func:`~gridnav_ros.core.train.run_episode`; ``algo``: 0 random, 1 Q/Dyna-Q, 2 SARSA.

    ``result`` receives steps, collisions, the last event, terminated, the start and the last state;
    returns the episode's return.
    """
    n_a = Q.shape[1]
    random_agent = algo == 0
    if random_start:
        s = starts[wrng.integers(0, starts.shape[0])]
    else:
        s = start_state
    start = s
    cdf = np.empty(max(1, ks2.shape[1]))
    nb = max(1, n_planning)
    b_s = np.empty(nb, dtype=np.int64)
    b_a = np.empty(nb, dtype=np.int64)
    b_new = np.empty(nb)
    ret = 0.0
    steps = 0
    collisions = 0
    next_a = -1
    event = 0
    term = False
    while True:
        if next_a >= 0:
            a = next_a
            next_a = -1
        else:
            a = _act(Q, s, rng, epsilon, random_agent)
        n = nout[s, a]
        k = 0
        if n > 1:       # np.searchsorted(cum, u, side="right")
            u = wrng.random()
            while k < n and cum[s, a, k] <= u:
                k += 1
        s2 = out_s2[s, a, k]
        r = out_r[s, a, k]
        term = out_term[s, a, k]
        event = out_event[s, a, k]
        steps += 1
        trunc = (not term) and max_steps >= 0 and steps >= max_steps
        if algo == 2:
            nxt = 0.0
            if not term:    # on-policy: the next action is chosen before the update
                a2 = _act(Q, s2, rng, epsilon, random_agent)     # False here: one compiled _act
                next_a = -1 if trunc else a2
                nxt = Q[s2, a2]
            delta = r + gamma * nxt - Q[s, a]
            Q[s, a] += alpha * delta
        elif algo == 1:
            nxt = 0.0 if term else _row_max(Q, s2)
            delta = r + gamma * nxt - Q[s, a]
            Q[s, a] += alpha * delta
            if n_planning > 0:
                _feed(n_a, s, a, r, s2, term, index, msa, ms2, mr, mdone, nkeys, ks2, kr, kdone, kc, count)
                _plan(Q, rng, alpha, gamma, n_planning, sequential, msa, ms2, mr, mdone, nkeys, ks2, kr, kdone,
                      kc, count, cdf, b_s, b_a, b_new)
        ret += r
        if event == 1:      # Event.COLLISION
            collisions += 1
        s = s2
        if term or trunc:
            break
    result[0] = steps
    result[1] = collisions
    result[2] = event
    result[3] = 1 if term else 0
    result[4] = start
    result[5] = s
    return ret


@_jit
def _greedy_path(Q, start, prob, next_state, terminal, is_goal, max_steps, visited):
    """:func:`~gridnav_ros.core.mdp.greedy_path_length` (first-max ties, most likely outcome); -1 for None."""
    visited[:] = False
    s = start
    visited[s] = True
    for step in range(1, max_steps + 1):
        a = 0       # np.argmax: the first largest entry, or the first NaN
        if Q[s, 0] == Q[s, 0]:
            for b in range(1, Q.shape[1]):
                if Q[s, b] != Q[s, b]:
                    a = b
                    break
                if Q[s, b] > Q[s, a]:
                    a = b
        k = 0
        for j in range(1, prob.shape[2]):
            if prob[s, a, j] > prob[s, a, k]:
                k = j
        done = terminal[s, a, k]
        s = next_state[s, a, k]
        if done:
            return step if is_goal[s] else -1
        if visited[s]:
            return -1
        visited[s] = True
    return -1


# ------------------------------------------------------------------- Python side


class KernelModel:
    """Dyna-Q's model in arrays: the slots of :class:`~gridnav_ros.core.agents.DynaModel` and each slot's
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
        """The arrays of a :class:`~gridnav_ros.core.agents.DynaModel` (its outcome counts in their order)."""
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
        """The same model as a :class:`~gridnav_ros.core.agents.DynaModel` (a copy)."""
        from .agents import DynaModel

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
    from .agents import DynaModel, TabularAgent
    from .env import GridWorld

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
    return agent._kmodel is not None or model is None or type(model) is DynaModel


_ALGO = {"random": 0, "q_learning": 1, "dyna_q": 1, "sarsa": 2}


class EpisodeRunner:
    """Plays episodes of a tabular agent in a grid world in the kernel: a drop-in for ``run_episode``."""

    def __init__(self, world, agent) -> None:
        self.world, self.agent = world, agent
        self.tables = WorldTables(world)
        self.result = np.zeros(6, dtype=np.int64)
        self._dummy = KernelModel(1, 1, 1, capacity=1)

    def __call__(self, world, agent, episode: int, learn: bool = True):
        """The :class:`~gridnav_ros.core.metrics.EpisodeRecord` of episode ``episode`` (0-based)."""
        from .metrics import EpisodeEnd, EpisodeRecord
        from .train import describe_start

        if world is not self.world or agent is not self.agent or not learn:
            raise ValueError("EpisodeRunner plays its own world and agent, learning")
        t0 = time.perf_counter()
        agent.begin_episode(episode)
        t = self.tables
        if agent.n_planning:
            km = agent._kernel_model(t.width)
            km.reserve(world.max_steps)
            marrays = km.arrays()
        else:
            marrays = self._dummy.arrays()
        if not (agent.Q.flags.c_contiguous and agent.Q.dtype == np.float64):
            agent.Q = np.ascontiguousarray(agent.Q, dtype=np.float64)
        max_steps = -1 if world.max_steps is None else int(world.max_steps)
        ret = _episode(agent.Q, agent.rng, world.np_random, _ALGO[agent.algorithm], float(agent.epsilon),
                       float(agent.alpha), float(agent.gamma), int(agent.n_planning), agent.planning == "sequential",
                       t.nout, t.s2, t.r, t.term, t.event, t.cum, bool(world.random_start), t.starts,
                       int(world.start_state), max_steps, *marrays, self.result)
        steps, collisions, event, term, start, last = (int(v) for v in self.result)
        world.state, world.steps = last, steps
        success = term and event == 2       # Event.GOAL
        end = EpisodeEnd.GOAL if success else EpisodeEnd.HOLE if term else EpisodeEnd.TRUNCATED
        return EpisodeRecord(episode + 1, steps, float(ret), bool(success), collisions, float(agent.epsilon),
                             time.perf_counter() - t0, end=end, start=describe_start(world, start))


class KernelScorer:
    """:meth:`PolicyScorer.score <gridnav_ros.core.metrics.PolicyScorer.score>` with the greedy path compiled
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

    @staticmethod
    def usable(scorer) -> bool:
        return available() and scorer.deterministic

    def score(self, Q: np.ndarray, start: int) -> tuple[int | None, bool]:
        """``(greedy_steps, greedy_optimal)`` from ``start``."""
        Q = np.ascontiguousarray(Q, dtype=np.float64)
        steps = int(_greedy_path(Q, int(start), self.prob, self.next_state, self.terminal, self.is_goal,
                                 int(self.scorer.max_steps), self.visited))
        steps = None if steps < 0 else steps
        return steps, steps is not None and steps == self.scorer.optimal_from(start)


__all__ = ["ENV_SWITCH", "EpisodeRunner", "KernelModel", "KernelScorer", "WorldTables", "available", "supports"]
