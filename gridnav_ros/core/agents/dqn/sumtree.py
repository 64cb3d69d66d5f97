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

"""A sum tree (segment tree of sums) over a fixed number of non-negative priorities.

Prioritized replay needs three operations on ``capacity`` priorities
``p_0 .. p_{n-1}``, all in O(log n):

* :meth:`SumTree.update` -- set the priorities of some slots;
* :attr:`SumTree.total` -- their sum;
* :meth:`SumTree.find` -- for a value ``u`` in ``[0, total)``, the slot ``i``
  with ``p_0 + .. + p_{i-1} <= u < p_0 + .. + p_i`` (prefix-sum sampling: a
  uniform ``u`` picks slot ``i`` with probability ``p_i / total``).

Both :meth:`update` and :meth:`find` take whole arrays of slots/values and
walk the tree one level at a time for all of them at once with numpy, so a
batch of 128 costs ``log2(capacity)`` vectorised steps, not 128 Python loops.

Layout: a flat array of ``2 * size`` float64 (``size`` = capacity rounded up
to a power of two); node ``k`` has children ``2k`` and ``2k + 1``, the root is
node 1 and slot ``i`` is the leaf ``size + i``.
"""

from __future__ import annotations

import numpy as np

from ...base.errors import ConfigError


class SumTree:
    """Sums of ``capacity`` non-negative priorities, all initially 0."""

    def __init__(self, capacity: int) -> None:
        if int(capacity) < 1:
            raise ConfigError(f"sum tree capacity={capacity!r} must be at least 1")
        self.capacity = int(capacity)
        self.size = 1 << max(0, (self.capacity - 1).bit_length())
        self.depth = self.size.bit_length() - 1
        self.nodes = np.zeros(2 * self.size, dtype=np.float64)

    @property
    def total(self) -> float:
        """The sum of all priorities."""
        return float(self.nodes[1])

    def priorities(self, slots: np.ndarray | None = None) -> np.ndarray:
        """The priorities of ``slots`` (default: all ``capacity`` of them)."""
        leaves = self.nodes[self.size: self.size + self.capacity]
        return leaves.copy() if slots is None else leaves[np.asarray(slots, dtype=np.int64)]

    def update(self, slots, priorities) -> None:
        """Set ``priority[slots[j]] = priorities[j]``; for a repeated slot the last one wins."""
        slots = np.atleast_1d(np.asarray(slots, dtype=np.int64))
        values = np.broadcast_to(np.asarray(priorities, dtype=np.float64), slots.shape)
        if slots.size == 0:
            return
        if slots.min() < 0 or slots.max() >= self.capacity:
            raise IndexError(f"sum tree slot out of range [0, {self.capacity})")
        if np.any(values < 0) or not np.all(np.isfinite(values)):
            raise ValueError("sum tree priorities must be finite and non-negative")
        if slots.size > 1:   # keep the last occurrence of each slot
            rev_unique, rev_first = np.unique(slots[::-1], return_index=True)
            slots, values = rev_unique, values[::-1][rev_first]
        nodes = self.nodes
        idx = slots + self.size
        nodes[idx] = values
        for _ in range(self.depth):
            idx = np.unique(idx >> 1)
            nodes[idx] = nodes[2 * idx] + nodes[2 * idx + 1]

    def find(self, values) -> np.ndarray:
        """Slots whose prefix-sum interval contains each value (clipped to ``[0, total)``)."""
        u = np.array(values, dtype=np.float64, ndmin=1)
        total = self.nodes[1]
        if total <= 0:
            raise ValueError("cannot sample from a sum tree whose total is 0")
        u = np.clip(u, 0.0, np.nextafter(total, 0.0))
        nodes = self.nodes
        idx = np.ones(u.shape, dtype=np.int64)
        for _ in range(self.depth):
            left = nodes[2 * idx]
            right = u >= left
            u = np.where(right, u - left, u)
            idx = 2 * idx + right
        slots = idx - self.size
        # rounding can step onto an empty leaf at the very end; move back onto a filled one
        bad = nodes[idx] <= 0
        if np.any(bad):
            filled = np.flatnonzero(self.priorities() > 0)
            pos = np.searchsorted(filled, slots[bad], side="right") - 1
            slots[bad] = filled[np.clip(pos, 0, len(filled) - 1)]
        return slots

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` slots drawn with probability ``p_i / total``, stratified: one per equal slice."""
        edges = np.arange(n, dtype=np.float64) * (self.total / n)
        return self.find(edges + rng.random(n) * (self.total / n))

    # ------------------------------------------------------------ checkpoint
    def state_dict(self) -> dict:
        return {"capacity": self.capacity, "nodes": self.nodes.copy()}

    def load_state_dict(self, state: dict) -> None:
        nodes = np.asarray(state["nodes"], dtype=np.float64)
        if int(state["capacity"]) != self.capacity or nodes.shape != self.nodes.shape:
            raise ConfigError(f"sum tree of capacity {state['capacity']} does not fit capacity {self.capacity}")
        self.nodes = nodes.copy()
