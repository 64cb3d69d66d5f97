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

"""Tabular agents: random, Q-learning, SARSA and Dyna-Q, with ε schedules.

Every agent speaks one protocol (``begin_episode``, ``act``, ``observe``, ``greedy``,
``q_values``, ``save``/``load``, never pickling); learning goes through one
:func:`td_update`, for real steps and Dyna-Q's planning batch alike, and every random
draw comes from the agent's ``numpy.random.Generator``.  These methods are the reference
(and what the ROS ``agent_node`` drives); headless training runs the same steps compiled
(:mod:`~gridnav_ros.core.agents.tabular_kernel`), bit for bit.  The protocol and the
vectorised planning: docs/tabular.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..base.algorithms import TABULAR_ALGORITHMS
from ..base.files import atomic_open
from ..base.errors import ConfigError, check_memory, check_range

# --------------------------------------------------------------- ε schedules


@dataclass(frozen=True)
class EpsilonSchedule:
    """ε as a function of the (0-based) episode index.

    ``kind``: ``constant`` (ε = start), ``exponential`` (ε = max(end, start·decay^k),
    the thesis's 0.7 → 0.01 by ×0.9), ``linear`` (from start to end over
    ``decay_episodes`` episodes, then end).
    """

    kind: str = "exponential"
    start: float = 0.7
    end: float = 0.01
    decay: float = 0.9
    decay_episodes: int = 100

    def __post_init__(self) -> None:
        if self.kind not in ("constant", "exponential", "linear"):
            raise ConfigError(f"unknown epsilon schedule {self.kind!r} (choose from constant, exponential, linear)")
        check_range("epsilon", self.start, 0.0, 1.0)
        check_range("epsilon_min", self.end, 0.0, 1.0)
        check_range("epsilon_decay", self.decay, 0.0, 1.0)
        if self.kind == "linear" and int(self.decay_episodes) < 1:
            raise ConfigError(f"epsilon_decay_episodes={self.decay_episodes!r} must be at least 1")

    def __call__(self, episode: int) -> float:
        if self.kind == "constant":
            return self.start
        if self.kind == "exponential":
            return max(self.end, self.start * self.decay ** episode)
        frac = min(1.0, episode / self.decay_episodes)
        return self.start + (self.end - self.start) * frac


# ----------------------------------------------------------------- learning


def td_update(Q: np.ndarray, s, a, r, s2, done, alpha: float, gamma: float, a2=None):
    """One temporal-difference update of ``Q`` in place; works on scalars or arrays.

    Target: ``r + γ (1 − done) max_a' Q[s2, a']`` (Q-learning), or
    ``r + γ (1 − done) Q[s2, a2]`` when ``a2`` is given (SARSA).  Returns the TD error.
    """
    if np.ndim(s) == 0:     # one real step: plain floats are ~5x faster than 0-d arrays
        nxt = 0.0 if done else float(Q[s2].max() if a2 is None else Q[s2, a2])
        delta = r + gamma * nxt - Q[s, a]
        Q[s, a] += alpha * delta
        return delta
    nxt = Q[s2].max(axis=-1) if a2 is None else Q[s2, a2]
    target = r + gamma * np.where(done, 0.0, nxt)
    delta = target - Q[s, a]
    Q[s, a] += alpha * delta
    return delta


def argmax_random(row: np.ndarray, rng: np.random.Generator) -> int:
    """Index of the largest entry, ties broken uniformly at random."""
    best = np.flatnonzero(row == row.max())
    return int(best[0]) if len(best) == 1 else int(best[rng.integers(len(best))])


class DynaModel:
    """Dyna-Q's learned model: every (s, a) seen, with the outcomes observed.

    ``feed`` records one real transition; ``sample`` draws n (s, a) pairs
    uniformly among those seen and, for each, one outcome with probability
    proportional to how often it was observed -- exact for deterministic
    worlds and the empirical distribution for stochastic ones.
    """

    def __init__(self, n_states: int, n_actions: int) -> None:
        self.n_actions = n_actions
        self.index = np.full(n_states * n_actions, -1, dtype=np.int64)   # sa -> slot
        self.n = 0
        # the pairs and their first-seen outcome per slot, in arrays for vectorised sampling
        size = 64
        self._sa = np.zeros(size, dtype=np.int64)
        self._s2 = np.zeros(size, dtype=np.int64)
        self._r = np.zeros(size)
        self._done = np.zeros(size, dtype=bool)
        self._multi: dict[int, dict[tuple[int, float, bool], int]] = {}
        self._counts: dict[int, dict[tuple[int, float, bool], int]] = {}

    def __len__(self) -> int:
        return self.n

    def feed(self, s: int, a: int, r: float, s2: int, done: bool) -> None:
        sa = s * self.n_actions + a
        slot = int(self.index[sa])
        key = (int(s2), float(r), bool(done))
        if slot < 0:
            slot = self.n
            self.n += 1
            self.index[sa] = slot
            if slot >= len(self._s2):
                self._sa, self._s2, self._r, self._done = (
                    np.concatenate([x, np.zeros_like(x)]) for x in (self._sa, self._s2, self._r, self._done))
            self._sa[slot] = sa
            self._s2[slot], self._r[slot], self._done[slot] = key
            self._counts[slot] = {key: 1}
            return
        counts = self._counts[slot]
        counts[key] = counts.get(key, 0) + 1
        if len(counts) > 1:
            self._multi[slot] = counts

    def sample(self, n: int, rng: np.random.Generator):
        """Arrays ``(s, a, r, s2, done)`` of ``n`` simulated transitions."""
        slots = rng.integers(self.n, size=n)
        sa = self._sa[slots]
        s2, r, done = self._s2[slots].copy(), self._r[slots].copy(), self._done[slots].copy()
        if self._multi:
            for i, slot in enumerate(slots):
                counts = self._multi.get(int(slot))
                if counts is None:
                    continue
                keys = list(counts)
                w = np.fromiter(counts.values(), dtype=np.float64)
                s2[i], r[i], done[i] = keys[int(rng.choice(len(keys), p=w / w.sum()))]
        return sa // self.n_actions, sa % self.n_actions, r, s2, done


#: Dyna-Q's planning orders: ``vectorized`` one batch from the Q-table as it stood, ``sequential``
#: Sutton & Barto's loop (each planning update sees the ones before it); docs/tabular.md compares them.
PLANNING_MODES = ("vectorized", "sequential")
#: The default: with gridnav train's defaults both orders reach the optimum on every seed measured, the batch
#: a few episodes sooner on the mazes, in the same time (docs/tabular.md).
DEFAULT_PLANNING = "vectorized"


class TabularAgent:
    """Q-learning (``n_planning=0``), Dyna-Q (``n_planning>0``) or SARSA over a Q-table."""

    def __init__(self, n_states: int, n_actions: int, *, algorithm: str = "dyna_q",
                 alpha: float = 0.8, gamma: float = 0.9, n_planning: int = 100,
                 epsilon: EpsilonSchedule | None = None, q_init: float = 0.0,
                 planning: str = DEFAULT_PLANNING, rng: np.random.Generator | None = None,
                 check: bool = True) -> None:
        if algorithm not in TABULAR_ALGORITHMS:
            raise ConfigError(f"unknown algorithm {algorithm!r} (choose from {', '.join(TABULAR_ALGORITHMS)})")
        if check:
            check_range("alpha", alpha, 0.0, 1.0, low_open=True)
            check_range("gamma", gamma, 0.0, 1.0)
        if int(n_planning) < 0:
            raise ConfigError(f"planning_steps={n_planning!r} must not be negative")
        if planning not in PLANNING_MODES:
            raise ConfigError(f"unknown planning mode {planning!r} (choose from {', '.join(PLANNING_MODES)})")
        check_memory(f"a Q-table of {int(n_states):,} states x {int(n_actions)} actions",
                     (16 if algorithm == "dyna_q" and n_planning else 8) * int(n_states) * int(n_actions))
        self.algorithm = algorithm
        self.n_states, self.n_actions = int(n_states), int(n_actions)
        self.alpha, self.gamma = float(alpha), float(gamma)
        self.n_planning = int(n_planning) if algorithm == "dyna_q" else 0
        self.schedule = epsilon or EpsilonSchedule()
        self.planning = planning
        self.rng = rng if rng is not None else np.random.default_rng()
        self.Q = np.full((self.n_states, self.n_actions), float(q_init))
        self._kmodel = None     # the compiled path's copy of the model (compiled_model)
        self._model_stale = False
        self.model = DynaModel(self.n_states, self.n_actions) if self.n_planning else None
        self.epsilon = self.schedule(0)
        self._next_action: tuple[int, int] | None = None

    # -- Dyna-Q's model, shared with the compiled kernel
    @property
    def model(self) -> DynaModel | None:
        """Dyna-Q's learned model, up to date with the compiled kernel's; None for the other algorithms.

        While :mod:`~gridnav_ros.core.agents.tabular_kernel` trains, the model lives in its arrays; reading
        ``model`` gives a :class:`DynaModel` of that state (a new object when the kernel has moved on).
        Change it through the agent (:meth:`observe`) or by assigning a new model.
        """
        if self._model_stale:
            self._model = self._kmodel.to_dyna()
            self._model_stale = False
        return self._model

    @model.setter
    def model(self, model: DynaModel | None) -> None:
        self._model = model
        self._kmodel = None
        self._model_stale = False

    def compiled_model(self, make):
        """The compiled path's copy of the model, made by ``make(model)`` from :attr:`model` when there is
        none (:class:`~gridnav_ros.core.agents.tabular_kernel.KernelModel`); from then on :attr:`model` is
        rebuilt from that copy (its ``to_dyna()``) when next read.
        """
        if self._kmodel is None:
            self._kmodel = make(self._model)
        self._model_stale = True
        return self._kmodel

    def has_compiled_model(self) -> bool:
        """Whether the compiled path holds the model now (:meth:`compiled_model`)."""
        return self._kmodel is not None

    # -- policy
    def begin_episode(self, episode: int) -> None:
        """Start episode ``episode`` (0-based): set ε from the schedule."""
        self.epsilon = self.schedule(episode)
        self._next_action = None

    def greedy(self, s: int) -> int:
        return argmax_random(self.Q[s], self.rng)

    def q_values(self) -> np.ndarray:
        """The ``(n_states, n_actions)`` table the greedy policy follows."""
        return self.Q

    def act(self, s: int) -> int:
        if self._next_action is not None and self._next_action[0] == s:
            a = self._next_action[1]
            self._next_action = None
            return a
        if self.algorithm == "random" or self.rng.random() < self.epsilon:
            return int(self.rng.integers(self.n_actions))
        return self.greedy(s)

    # -- learning
    def observe(self, s: int, a: int, r: float, s2: int, terminated: bool, truncated: bool = False) -> None:
        if self.algorithm == "random":
            return
        if self.algorithm == "sarsa":
            a2 = None
            if not terminated:      # on-policy: bootstrap from the action taken next
                self._next_action = None
                a2 = self.act(s2)
                self._next_action = None if truncated else (s2, a2)
            td_update(self.Q, s, a, r, s2, terminated, self.alpha, self.gamma, a2=a2)
            return
        td_update(self.Q, s, a, r, s2, terminated, self.alpha, self.gamma)
        model = self.model
        if model is not None:
            self._kmodel = None     # the Python model moves on: the kernel rebuilds its copy from it
            model.feed(s, a, r, s2, terminated)
            self.plan(self.n_planning)

    def plan(self, n: int) -> None:
        """Dyna-Q: ``n`` simulated updates from the model."""
        ps, pa, pr, ps2, pd = self.model.sample(n, self.rng)
        if self.planning == "vectorized":
            td_update(self.Q, ps, pa, pr, ps2, pd, self.alpha, self.gamma)
        else:
            for i in range(n):
                td_update(self.Q, ps[i], pa[i], pr[i], ps2[i], pd[i], self.alpha, self.gamma)

    # -- persistence
    def save(self, path: str | Path) -> None:
        """Write the Q-table and settings as ``.npz`` (atomic: temp file + rename)."""
        save_npz_atomic(path, Q=self.Q, algorithm=np.array(self.algorithm), alpha=self.alpha,
                        gamma=self.gamma, n_planning=self.n_planning, epsilon=self.epsilon)

    def load(self, path: str | Path) -> None:
        """Load a Q-table saved by :meth:`save` (never unpickles)."""
        self.Q = load_q_table(path, (self.n_states, self.n_actions))


def save_npz_atomic(path: str | Path, **arrays) -> None:
    """``np.savez`` of ``arrays`` to ``path``, atomically (:func:`~gridnav_ros.core.base.files.atomic_open`)."""
    with atomic_open(path, "wb") as fh:
        np.savez(fh, **arrays)


def load_q_table(path: str | Path, shape: tuple[int, int] | None = None) -> np.ndarray:
    """Read ``Q`` from an ``.npz`` policy file without pickle; check its shape."""
    try:
        with np.load(path, allow_pickle=False) as data:
            Q = np.array(data["Q"], dtype=np.float64)
    except FileNotFoundError:
        raise ConfigError(f"policy file {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise ConfigError(f"policy file {str(path)!r} is a folder") from None
    except Exception as exc:  # noqa: BLE001 - zip, pickle-refusal, truncation: all mean "not one"
        why = " ".join(str(exc).split()) or type(exc).__name__
        raise ConfigError(f"policy file {str(path)!r} is not a gridnav Q-table ({type(exc).__name__}: "
                          f"{why[:200]})") from None
    if Q.ndim != 2:
        raise ConfigError(f"policy file {str(path)!r} holds an array of shape {Q.shape}, not a Q-table")
    if shape is not None and Q.shape != tuple(shape):
        raise ConfigError(f"policy file {str(path)!r} holds a Q-table of shape {Q.shape}, "
                          f"this world needs {tuple(shape)}")
    if not np.all(np.isfinite(Q)):
        raise ConfigError(f"policy file {str(path)!r} contains NaN or infinite values")
    return Q


def thesis_epsilon() -> EpsilonSchedule:
    """Seed 003's schedule: 0.7, ×0.9 after every episode, floor 0.01."""
    return EpsilonSchedule("exponential", 0.7, 0.01, 0.9)


__all__ = ["DynaModel", "EpsilonSchedule", "TabularAgent", "argmax_random",
           "load_q_table", "save_npz_atomic", "td_update", "thesis_epsilon"]
