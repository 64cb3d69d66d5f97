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

"""Experience replay: a preallocated numpy ring of n-step transitions, uniform or prioritized (a sum tree).

A slot is ``state, action, return, next_state, discount``; the buffer makes the n-step transitions
itself, one window per actor (termination: discount 0; truncation: the shorter window bootstraps);
a sampled :class:`Batch` always carries discounts, importance weights and slot indices.  The
formulas (n-step returns, Schaul et al.'s priorities and weights) are in ``docs/dqn.md``.
"""

from __future__ import annotations

from collections import deque
from typing import NamedTuple

import numpy as np

from ...base.errors import ConfigError, check_memory, check_range
from .sumtree import SumTree


class Batch(NamedTuple):
    """A sampled minibatch; every field is a numpy array of length ``batch_size``."""

    states: np.ndarray        # int64, the world states the actions were taken in
    actions: np.ndarray       # int64
    returns: np.ndarray       # float32, n-step discounted reward sums
    next_states: np.ndarray   # int64, the state to bootstrap from
    discounts: np.ndarray     # float32, γ^k, or 0 where the window hit a terminal state
    weights: np.ndarray       # float32, importance-sampling weights (1 for uniform replay)
    indices: np.ndarray       # int64, buffer slots, for update_priorities


class ReplayBuffer:
    """A ring of ``capacity`` n-step transitions.

    ``add`` takes one raw step of one actor (``actor`` numbers the parallel
    copies of the world; each has its own n-step window).  ``sample`` draws a
    :class:`Batch`; with ``prioritized=True`` call ``update_priorities`` with
    the batch's TD errors afterwards.
    """

    def __init__(self, capacity: int, *, gamma: float, n_step: int = 1, prioritized: bool = False,
                 alpha: float = 0.6, priority_eps: float = 1e-3,
                 rng: np.random.Generator | None = None) -> None:
        if int(capacity) < 1:
            raise ConfigError(f"buffer_size={capacity!r} must be at least 1")
        if int(n_step) < 1:
            raise ConfigError(f"n_step={n_step!r} must be at least 1")
        check_range("gamma", gamma, 0.0, 1.0)
        check_range("per_alpha", alpha, 0.0, 1.0)
        if not float(priority_eps) > 0:
            raise ConfigError(f"per_eps={priority_eps!r} must be positive")
        check_memory(f"DQN buffer_size={capacity!r}, n_step={n_step!r}",
                     int(capacity) * (48 if prioritized else 32) + 16 * int(n_step))
        self.capacity = int(capacity)
        self.gamma = float(gamma)
        self.n_step = int(n_step)
        self.prioritized = bool(prioritized)
        self.alpha = float(alpha)
        self.priority_eps = float(priority_eps)
        self.rng = rng if rng is not None else np.random.default_rng()
        self.states = np.zeros(self.capacity, dtype=np.int64)
        self.actions = np.zeros(self.capacity, dtype=np.int64)
        self.returns = np.zeros(self.capacity, dtype=np.float32)
        self.next_states = np.zeros(self.capacity, dtype=np.int64)
        self.discounts = np.zeros(self.capacity, dtype=np.float32)
        self.pos = 0
        self.count = 0
        self.tree = SumTree(self.capacity) if self.prioritized else None
        self.max_priority = 1.0
        self._powers = self.gamma ** np.arange(self.n_step + 1)
        self._windows: dict[int, deque] = {}

    def __len__(self) -> int:
        return self.count

    # ---------------------------------------------------------------- writing
    def add(self, s: int, a: int, r: float, s2: int, terminated: bool, truncated: bool = False,
            actor: int = 0) -> int:
        """Feed one raw step; returns how many n-step transitions it completed."""
        win = self._windows.setdefault(actor, deque())
        win.append((int(s), int(a), float(r), int(s2)))
        if terminated or truncated:
            return self._flush(win, terminal=bool(terminated))
        if len(win) == self.n_step:
            self._write_oldest(win, terminal=False)
            return 1
        return 0

    def flush(self, actor: int = 0) -> int:
        """Write an actor's pending steps as if its episode had been truncated now."""
        win = self._windows.get(actor)
        return self._flush(win, terminal=False) if win else 0

    def _flush(self, win: deque, terminal: bool) -> int:
        n = len(win)
        while win:
            self._write_oldest(win, terminal)
        return n

    def _write_oldest(self, win: deque, terminal: bool) -> None:
        k = len(win)
        ret = 0.0
        for j, (_, _, r, _) in enumerate(win):
            ret += self._powers[j] * r
        s2 = win[-1][3]
        s, a, _, _ = win.popleft()
        self._write(s, a, ret, s2, 0.0 if terminal else self._powers[k])

    def _write(self, s: int, a: int, ret: float, s2: int, discount: float) -> None:
        i = self.pos
        self.states[i], self.actions[i], self.returns[i] = s, a, ret
        self.next_states[i], self.discounts[i] = s2, discount
        if self.tree is not None:
            self.tree.update(i, self.max_priority ** self.alpha)
        self.pos = (i + 1) % self.capacity
        self.count = min(self.count + 1, self.capacity)

    # --------------------------------------------------------------- sampling
    def sample(self, batch_size: int, beta: float = 1.0) -> Batch:
        """Draw ``batch_size`` transitions (with replacement)."""
        if self.count == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        if self.tree is None:
            idx = self.rng.integers(self.count, size=batch_size)
            weights = np.ones(batch_size, dtype=np.float32)
        else:
            idx = self.tree.sample(batch_size, self.rng)
            probs = self.tree.priorities(idx) / self.tree.total
            w = (self.count * probs) ** (-float(beta))
            weights = (w / w.max()).astype(np.float32)
        return Batch(self.states[idx], self.actions[idx], self.returns[idx], self.next_states[idx],
                     self.discounts[idx], weights, idx)

    def update_priorities(self, indices, td_errors) -> None:
        """Prioritized replay: set the sampled slots' priorities to ``|δ| + ε``."""
        if self.tree is None:
            return
        p = np.abs(np.asarray(td_errors, dtype=np.float64)) + self.priority_eps
        self.max_priority = max(self.max_priority, float(p.max()))
        self.tree.update(indices, p ** self.alpha)

    # ------------------------------------------------------------- checkpoint
    def state_dict(self) -> dict:
        """Plain data (numpy arrays, numbers, lists) that :meth:`load_state_dict` restores."""
        n = self.count
        state = {"capacity": self.capacity, "n_step": self.n_step, "prioritized": self.prioritized,
                 "pos": self.pos, "count": n, "max_priority": self.max_priority,
                 "states": self.states[:n].copy(), "actions": self.actions[:n].copy(),
                 "returns": self.returns[:n].copy(), "next_states": self.next_states[:n].copy(),
                 "discounts": self.discounts[:n].copy(),
                 "windows": {int(k): [list(step) for step in w] for k, w in self._windows.items()}}
        if self.tree is not None:
            state["priorities"] = self.tree.priorities()[:n]
        return state

    def load_state_dict(self, state: dict) -> None:
        if int(state["capacity"]) != self.capacity or int(state["n_step"]) != self.n_step:
            raise ConfigError(f"saved replay buffer (capacity {state['capacity']}, n_step {state['n_step']}) "
                              f"does not match this one (capacity {self.capacity}, n_step {self.n_step})")
        n = int(state["count"])
        for name in ("states", "actions", "returns", "next_states", "discounts"):
            arr = getattr(self, name)
            arr[:] = 0
            arr[:n] = np.asarray(state[name], dtype=arr.dtype)
        self.pos, self.count = int(state["pos"]), n
        self.max_priority = float(state["max_priority"])
        self._windows = {int(k): deque((int(s), int(a), float(r), int(s2)) for s, a, r, s2 in w)
                         for k, w in state["windows"].items()}
        if self.tree is not None:
            self.tree = SumTree(self.capacity)
            if "priorities" in state:
                self.tree.update(np.arange(n), np.asarray(state["priorities"], dtype=np.float64))
            elif n:
                self.tree.update(np.arange(n), self.max_priority ** self.alpha)
