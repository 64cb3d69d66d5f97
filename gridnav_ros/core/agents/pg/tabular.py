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

"""The tabular one-step actor-critic (Sutton & Barto, 2nd ed., §13.5), in numpy.

The actor holds preferences ``H[s, a]`` and acts by their softmax
``π(a|s) = exp H[s, a] / Σ_b exp H[s, b]``; the critic holds ``V[s]``.  After
each step, with the TD error ``δ = r + γ (1 − terminated) V[s'] − V[s]``:

    V[s]    += β δ                           (the critic, TD(0))
    H[s, ·] += α δ (1[a] − π(·|s))           (the actor: δ ∇ log π(a|s) for a softmax)

A truncated step bootstraps from ``V[s']`` (the world goes on).  The book's extra
factor ``γ^t`` on the actor's step is left out, as in most implementations (it
only shrinks late steps of long episodes).  All randomness comes from the
generator given, and ``q_values()`` returns ``H`` (its argmax is the greedy
policy the scorer checks).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..tabular import argmax_random, save_npz_atomic
from ..checkpoint import _generator_state, _set_generator_state, check_arrays, state_of_text, state_text
from ...base.errors import ConfigError, check_range


class TabularActorCritic:
    """Softmax preferences + a TD(0) critic over integer states."""

    algorithm = "actor_critic"

    def __init__(self, n_states: int, n_actions: int, *, lr: float = 0.1, critic_lr: float | None = None,
                 gamma: float = 0.9, rng: np.random.Generator | None = None) -> None:
        check_range("lr", lr, 0.0, np.inf, low_open=True)
        check_range("gamma", gamma, 0.0, 1.0)
        self.n_states, self.n_actions = int(n_states), int(n_actions)
        self.alpha = float(lr)
        self.beta = float(lr if critic_lr is None else critic_lr)
        check_range("critic_lr", self.beta, 0.0, np.inf, low_open=True)
        self.gamma = float(gamma)
        self.rng = rng if rng is not None else np.random.default_rng()
        self.H = np.zeros((self.n_states, self.n_actions))
        self.V = np.zeros(self.n_states)
        self.epsilon = 0.0
        self.explore = True             # False: act() takes the greedy action (agent_node's eval mode)

    def policy(self, s: int) -> np.ndarray:
        """π(·|s), the softmax of the preferences."""
        return np.array(self._softmax(s))

    def _softmax(self, s: int) -> list[float]:
        # plain floats: for a handful of actions several times faster than numpy's calls
        h = self.H[s].tolist()
        top = max(h)
        e = [math.exp(x - top) for x in h]
        z = sum(e)
        return [x / z for x in e]

    def begin_episode(self, episode: int) -> None:
        """Nothing to schedule: the softmax explores."""

    def act(self, s: int) -> int:
        if not self.explore:
            return self.greedy(s)
        u = self.rng.random()
        acc = 0.0
        p = self._softmax(s)
        for a, pa in enumerate(p):
            acc += pa
            if u < acc:
                return a
        return self.n_actions - 1

    def greedy(self, s: int) -> int:
        return argmax_random(self.H[s], self.rng)

    def q_values(self) -> np.ndarray:
        """The preferences ``H`` ``(n_states, n_actions)``: the greedy policy follows their argmax."""
        return self.H

    def values(self) -> np.ndarray:
        return self.V

    def observe(self, s: int, a: int, r: float, s2: int, terminated: bool, truncated: bool = False) -> None:
        V = self.V
        delta = float(r) + (0.0 if terminated else self.gamma * float(V[s2])) - float(V[s])
        V[s] += self.beta * delta
        step = self.alpha * delta
        p = self._softmax(s)
        p[a] -= 1.0
        self.H[s] = [h - step * q for h, q in zip(self.H[s].tolist(), p)]    # H += αδ(1[a] − π)

    def _arrays(self) -> dict[str, np.ndarray]:
        return {"H": self.H, "V": self.V, "algorithm": np.array("tabular_actor_critic"), "lr": np.array(self.alpha),
                "critic_lr": np.array(self.beta), "gamma": np.array(self.gamma), "rng": _generator_state(self.rng)}

    def save(self, path: str | Path) -> None:
        """Write ``H`` and ``V`` as ``.npz`` (atomic)."""
        save_npz_atomic(path, **self._arrays())

    def load(self, path: str | Path) -> None:
        """Read a file written by :meth:`save` (never unpickles); the generator state too."""
        self._read(path)

    def _read(self, path: str | Path) -> dict[str, np.ndarray]:
        """Load ``H``, ``V`` and the generator from ``path``; every array of the file."""
        try:
            with np.load(path, allow_pickle=False) as data:
                d = {k: data[k] for k in data.files}
            H, V = np.array(d["H"], dtype=np.float64), np.array(d["V"], dtype=np.float64)
        except FileNotFoundError:
            raise ConfigError(f"policy file {str(path)!r} does not exist") from None
        except Exception as exc:  # noqa: BLE001 - zip, pickle refusal, missing keys: all mean "not one"
            raise ConfigError(f"policy file {str(path)!r} is not a gridnav actor-critic table "
                              f"({type(exc).__name__})") from None
        if H.shape != (self.n_states, self.n_actions) or V.shape != (self.n_states,):
            raise ConfigError(f"policy file {str(path)!r} holds tables of shape {H.shape}/{V.shape}, "
                              f"this world needs {(self.n_states, self.n_actions)}")
        if not (np.all(np.isfinite(H)) and np.all(np.isfinite(V))):
            raise ConfigError(f"policy file {str(path)!r} contains NaN or infinite values")
        self.H, self.V = H, V
        check_arrays(d, {"rng?": ("U", 0), "episodes_done?": ("iu", 0), "world_rng?": ("U", 0)},
                     f"policy file {str(path)!r}")
        try:
            if "rng" in d:
                _set_generator_state(self.rng, d["rng"])
        except ConfigError as exc:
            raise ConfigError(f"policy file {str(path)!r}: {exc}") from None
        return d

    # -- a run's checkpoint: the tables and both generators between two episodes
    CHECKPOINT = "checkpoint.npz"

    def save_run_checkpoint(self, path: str | Path, world_rng: dict | None, episodes_done: int) -> None:
        """Write :meth:`save`'s arrays, the episodes done and the world generator's state (atomic)."""
        extra = {} if world_rng is None else {"world_rng": state_text(world_rng)}
        save_npz_atomic(path, **self._arrays(), **extra, episodes_done=np.array(int(episodes_done)))

    def load_run_checkpoint(self, path: str | Path) -> tuple[int, dict | None]:
        """Restore a :meth:`save_run_checkpoint` file; ``(episodes done, the world generator's state)``."""
        d = self._read(path)
        if "episodes_done" not in d:
            raise ConfigError(f"checkpoint {str(path)!r} is a policy file, not a run checkpoint")
        try:
            return int(d["episodes_done"]), state_of_text(d["world_rng"]) if "world_rng" in d else None
        except ConfigError as exc:
            raise ConfigError(f"checkpoint {str(path)!r}: {exc}") from None
