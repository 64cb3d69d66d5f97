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

"""The tabular model of a world and exact dynamic programming over it.

A :class:`TabularMDP` stores, for each state ``s`` and action ``a``, up to
``K`` outcomes ``(probability, next state, reward, terminal)``.  That sparse
form scales to the kinematic world's thousands of states; :meth:`TabularMDP.T`
gives seed 000's dense ``T[s, s', a]`` and :meth:`TabularMDP.R` the expected
reward ``R[s, a]``.  :meth:`TabularMDP.from_dense` takes seed 000's own
convention, ``T[s, s', a]`` and a state reward ``R(s')`` earned on entering
``s'``, and checks that every ``T[s, :, a]`` sums to 1.

Value iteration (Bellman optimality) gives V*, Q*, π*; policy evaluation
(Bellman expectation) gives V^π.  Terminal outcomes contribute no future value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..base.errors import ConfigError


class NotConverged(RuntimeError):
    """An iterative solver stopped at its iteration limit before reaching its tolerance."""


@dataclass(frozen=True)
class TabularMDP:
    """Outcome arrays of shape ``(S, A, K)``; unused outcome slots have probability 0."""

    prob: np.ndarray
    next_state: np.ndarray
    reward: np.ndarray
    terminal: np.ndarray

    def __post_init__(self) -> None:
        self.check()

    @property
    def n_states(self) -> int:
        return int(self.prob.shape[0])

    @property
    def n_actions(self) -> int:
        return int(self.prob.shape[1])

    @property
    def deterministic(self) -> bool:
        return bool(np.all((self.prob == 0) | (self.prob == 1)))

    def check(self, atol: float = 1e-9) -> None:
        """Raise :class:`ConfigError` naming the first (s, a) whose outcomes don't sum to 1."""
        sums = self.prob.sum(axis=2)
        bad = np.argwhere(np.abs(sums - 1.0) > atol)
        if len(bad):
            s, a = (int(v) for v in bad[0])
            raise ConfigError(f"transition probabilities T[{s}, :, {a}] sum to {sums[s, a]:.6g}, not 1")

    @classmethod
    def from_dense(cls, T: np.ndarray, R: np.ndarray, terminal_states=()) -> "TabularMDP":
        """Seed 000's convention: ``T[s, s', a]`` and reward ``R[s']`` for entering ``s'``.

        Rows of terminal states may be all zero (nothing leaves them); they get a
        self-loop so the arrays stay well formed.
        """
        T = np.asarray(T, dtype=np.float64)
        R = np.asarray(R, dtype=np.float64).reshape(-1)
        S, S2, A = T.shape
        if S != S2 or R.shape[0] != S:
            raise ConfigError(f"T has shape {T.shape} and R {R.shape}: need T[S, S, A] and R[S]")
        terminal = np.zeros(S, dtype=bool)
        terminal[list(terminal_states)] = True
        T = T.copy()
        for s in np.flatnonzero(terminal):
            for a in range(A):
                if T[s, :, a].sum() == 0:
                    T[s, s, a] = 1.0
        K = max(1, int((T > 0).sum(axis=1).max()))
        prob = np.zeros((S, A, K))
        nxt = np.zeros((S, A, K), dtype=np.int64)
        for s in range(S):
            for a in range(A):
                succ = np.flatnonzero(T[s, :, a] > 0)
                prob[s, a, : len(succ)] = T[s, succ, a]
                nxt[s, a, : len(succ)] = succ
        return cls(prob, nxt, R[nxt] * (prob > 0), terminal[nxt] & (prob > 0))

    @classmethod
    def from_outcomes(cls, table) -> "TabularMDP":
        """From ``table[s][a]`` = a list of ``(probability, next state, reward, terminal)``
        (Gymnasium toy-text's ``P`` has this form).
        """
        S, A = len(table), len(table[0])
        K = max(len(table[s][a]) for s in range(S) for a in range(A))
        prob = np.zeros((S, A, K))
        nxt = np.zeros((S, A, K), dtype=np.int64)
        rew = np.zeros((S, A, K))
        term = np.zeros((S, A, K), dtype=bool)
        for s in range(S):
            for a in range(A):
                for k, (p, s2, r, done) in enumerate(table[s][a]):
                    prob[s, a, k], nxt[s, a, k], rew[s, a, k], term[s, a, k] = p, s2, r, done
        return cls(prob, nxt, rew, term)

    def T(self) -> np.ndarray:
        """Dense ``T[s, s', a]`` (seed 000's convention)."""
        S, A, K = self.prob.shape
        T = np.zeros((S, S, A))
        s_idx = np.repeat(np.arange(S), A * K)
        a_idx = np.tile(np.repeat(np.arange(A), K), S)
        np.add.at(T, (s_idx, self.next_state.reshape(-1), a_idx), self.prob.reshape(-1))
        return T

    def R(self) -> np.ndarray:
        """Expected immediate reward ``R[s, a]``."""
        return (self.prob * self.reward).sum(axis=2)

    def backup(self, V: np.ndarray, gamma: float) -> np.ndarray:
        """One Bellman backup: ``Q[s, a] = Σ_k p (r + γ (1 − done) V[s'])``."""
        future = np.where(self.terminal, 0.0, V[self.next_state])
        return (self.prob * (self.reward + gamma * future)).sum(axis=2)


def value_iteration(mdp: TabularMDP, gamma: float, tol: float = 1e-10,
                    max_iter: int = 100_000) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return ``(V*, Q*, π*)`` by iterating the Bellman optimality equation.

    π* breaks ties towards the lowest action index.
    """
    V = np.zeros(mdp.n_states)
    residual = math.inf
    for _ in range(max_iter):
        Q = mdp.backup(V, gamma)
        V_new = Q.max(axis=1)
        residual = float(np.max(np.abs(V_new - V))) if V.size else 0.0
        V = V_new
        if residual < tol:
            Q = mdp.backup(V, gamma)
            return V, Q, Q.argmax(axis=1)
    raise NotConverged(f"value iteration did not converge in {max_iter} iterations "
                       f"(largest change {residual:.3g} >= tol {tol:g}, gamma {gamma:g})")


def policy_evaluation(mdp: TabularMDP, policy: np.ndarray, gamma: float, tol: float = 1e-10,
                      max_iter: int = 100_000) -> np.ndarray:
    """V^π for a deterministic policy (``policy[s]`` = action) or a stochastic one
    (``policy[s, a]`` = probability), by iterating the Bellman expectation equation.
    """
    policy = np.asarray(policy)
    if policy.ndim == 1:
        pi = np.zeros((mdp.n_states, mdp.n_actions))
        pi[np.arange(mdp.n_states), policy] = 1.0
    else:
        pi = policy
    V = np.zeros(mdp.n_states)
    residual = math.inf
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(max_iter):
            V_new = (pi * mdp.backup(V, gamma)).sum(axis=1)
            residual = float(np.max(np.abs(V_new - V))) if V.size else 0.0
            if residual < tol:
                return V_new
            V = V_new
    raise NotConverged(f"policy evaluation did not converge in {max_iter} iterations "
                       f"(largest change {residual:.3g} >= tol {tol:g}, gamma {gamma:g}): "
                       "with gamma 1 a policy that never ends has no finite value")


def return_bound(mdp: TabularMDP, gamma: float) -> float:
    """The largest discounted return an episode can collect from any state: an optimistic Q value.

    A return mixes ``r``, the best reward of a step that goes on, repeated (at most ``r / (1 − γ)``), and
    ``g``, the best reward of a step that ends the episode, so it is at most ``max(g, r / (1 − γ))``
    (maze25: the goal's 10).  Infinite when γ is 1 and a step that goes on can pay.
    """
    live = mdp.prob > 0
    g = float(mdp.reward[live & mdp.terminal].max(initial=-math.inf))
    r = float(mdp.reward[live & ~mdp.terminal].max(initial=-math.inf))
    if gamma < 1:
        return max(g, r / (1.0 - gamma))
    return math.inf if r > 0 else max(g, r)


def greedy_path(mdp: TabularMDP, Q: np.ndarray, start: int, success,
                max_steps: int = 10_000) -> tuple[list[int], bool]:
    """The states the greedy policy of ``Q`` visits from ``start``, and whether it ends in a success.

    Only meaningful in a deterministic world: follows the most likely outcome.
    ``success(s)`` says whether ending in ``s`` is a success (the goal).  The
    path stops at the end of an episode, at the first revisited state (a
    deterministic policy that revisits a state loops forever) or after
    ``max_steps``; the flag is True only for an end in a success.  Ties go to
    the lowest action index.
    """
    s = int(start)
    path = [s]
    visited = {s}
    greedy = np.argmax(Q, axis=1)
    for _ in range(max_steps):
        a = int(greedy[s])
        k = int(np.argmax(mdp.prob[s, a]))
        s, done = int(mdp.next_state[s, a, k]), bool(mdp.terminal[s, a, k])
        path.append(s)
        if done:
            return path, bool(success(s))
        if s in visited:
            return path, False
        visited.add(s)
    return path, False


def greedy_path_length(mdp: TabularMDP, Q: np.ndarray, start: int, success,
                       max_steps: int = 10_000) -> int | None:
    """Steps the greedy policy of ``Q`` takes from ``start`` to a successful end
    (:func:`greedy_path`), or None if it loops, ends in a failure, or exceeds ``max_steps``.
    """
    path, reached = greedy_path(mdp, Q, start, success, max_steps)
    return len(path) - 1 if reached else None


def mdp_shortest_path(mdp: TabularMDP, start: int, success) -> list[int] | None:
    """The states of a shortest path (fewest transitions, breadth first over outcomes with p > 0) from
    ``start`` to a terminal success, both included; None if there is none.
    """
    S, A, K = mdp.prob.shape
    parent = {int(start): -1}
    frontier = [int(start)]
    while frontier:
        nxt_frontier = []
        for s in frontier:
            for a in range(A):
                for k in range(K):
                    if mdp.prob[s, a, k] <= 0:
                        continue
                    s2 = int(mdp.next_state[s, a, k])
                    if mdp.terminal[s, a, k]:
                        if success(s2):
                            path = [s2]
                            while s >= 0:
                                path.append(s)
                                s = parent[s]
                            return path[::-1]
                        continue
                    if s2 not in parent:
                        parent[s2] = s
                        nxt_frontier.append(s2)
        frontier = nxt_frontier
    return None


def shortest_route(start: int, targets, n_actions: int, successor) -> list[int] | None:
    """The actions of a shortest path from ``start`` to any state in ``targets`` (breadth first).

    ``successor(s, a)`` is where action ``a`` leads from ``s`` without noise, or
    None where it is not to be taken (a wall, the goal, a hole): a route for
    driving a robot somewhere, not an episode.  ``[]`` when ``start`` is a
    target; None when no target is reachable.
    """
    targets = {int(t) for t in targets}
    start = int(start)
    if start in targets:
        return []
    parent: dict[int, tuple[int, int]] = {start: (-1, -1)}
    frontier = [start]
    while frontier:
        nxt = []
        for s in frontier:
            for a in range(n_actions):
                s2 = successor(s, a)
                if s2 is None or s2 in parent:
                    continue
                parent[s2] = (s, a)
                if s2 in targets:
                    path = []
                    while s2 != start:
                        s2, a2 = parent[s2]
                        path.append(a2)
                    return path[::-1]
                nxt.append(s2)
        frontier = nxt
    return None


def optimal_steps(world, start: int | None = None) -> int | None:
    """The one definition of a world's ``optimal_steps``: the fewest steps from ``start``
    (default ``world.start_state``) to the goal over ``world.mdp()``'s transitions of
    positive probability (:func:`mdp_shortest_path`), or None if the goal is unreachable.

    ``world`` is anything with ``mdp()``, ``start_state`` and ``is_goal(s)``: a core
    world, or a Gymnasium world that exposes its model.
    """
    path = mdp_shortest_path(world.mdp(), world.start_state if start is None else int(start), world.is_goal)
    return None if path is None else len(path) - 1
