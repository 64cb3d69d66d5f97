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

"""Resumable training: a learner's whole state between two episodes, in one atomic file.

``checkpoint.npz`` of a tabular agent (written with :func:`~gridnav_ros.core.agents.tabular.save_npz_atomic`,
read with ``allow_pickle=False``) holds the Q-table, Dyna-Q's model (every pair
seen and every outcome count, in the order they were seen), the number of
episodes done, and the states of the agent's and the world's generators (as
JSON; the world's is the state the next episode's reset draws from).  A run resumed
from it continues exactly as the uninterrupted run would have: same seed, same
episode curve.  The other agents write their own (``save_run_checkpoint``): the same
contents in their formats (a DQN's replay buffer included, unless its ``save_replay`` is off).
``world_rng`` may be None (K > 1 environments, whose episodes a checkpoint cuts): the run then
resumes as a continuation.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from .tabular import DynaModel, TabularAgent, save_npz_atomic
from ..base.errors import ConfigError

CHECKPOINT = "checkpoint.npz"
FORMAT = 1
#: The arrays of ``checkpoint.npz``: name → (dtype kinds, dimensions); ``?``: only in some (Dyna-Q's model,
#: a world generator's state).  :func:`check_arrays` checks them before any is read.
ARRAYS = {"format": ("iu", 0), "episodes_done": ("iu", 0), "n_states": ("iu", 0), "n_actions": ("iu", 0),
          "algorithm": ("U", 0), "Q": ("f", 2), "agent_rng": ("U", 0), "world_rng?": ("U", 0),
          "dyna_sa?": ("iu", 1), "dyna_s2?": ("iu", 1), "dyna_r?": ("f", 1), "dyna_done?": ("b", 1),
          "dyna_count_slot?": ("iu", 1), "dyna_count_s2?": ("iu", 1), "dyna_count_r?": ("f", 1),
          "dyna_count_done?": ("b", 1), "dyna_count_n?": ("iu", 1)}


def _generator_state(rng: np.random.Generator) -> np.ndarray:
    return np.array(json.dumps(rng.bit_generator.state))


def _set_generator_state(rng: np.random.Generator, text) -> None:
    set_generator_state(rng, state_of_text(text))


def state_text(state: dict) -> np.ndarray:
    """A generator's ``bit_generator.state`` as the JSON text a checkpoint holds."""
    return np.array(json.dumps(state))


def state_of_text(text) -> dict:
    """The ``bit_generator.state`` a checkpoint's JSON text holds (ConfigError if it is not one)."""
    try:
        state = json.loads(str(text))
    except ValueError:
        state = None
    if not isinstance(state, dict) or "bit_generator" not in state:
        raise ConfigError(f"checkpoint generator {str(text)[:40]!r} is not a generator state")
    return state


def set_generator_state(rng: np.random.Generator, state: dict) -> None:
    """Give ``rng`` a saved ``bit_generator.state`` (ConfigError if it is another kind of generator)."""
    kind = rng.bit_generator.__class__.__name__
    if not isinstance(state, dict) or state.get("bit_generator") != kind:
        raise ConfigError(f"checkpoint generator {str(state)[:40]!r} is not a {kind} state")
    try:
        rng.bit_generator.state = state
    except (TypeError, ValueError, KeyError):
        raise ConfigError(f"checkpoint generator {str(state)[:40]!r} is not a {kind} state") from None


def resumable(agent) -> bool:
    """Whether ``agent`` writes a run checkpoint that resumes exactly (tabular, DQN and policy agents)."""
    return isinstance(agent, TabularAgent) or hasattr(agent, "save_run_checkpoint")


def checkpoint_name(agent) -> str:
    """The run checkpoint's file name for ``agent``: ``checkpoint.npz``, or the agent's own."""
    return CHECKPOINT if isinstance(agent, TabularAgent) else getattr(agent, "CHECKPOINT", CHECKPOINT)


def save_checkpoint(path: str | Path, agent: TabularAgent, world_rng: dict | None, episodes_done: int) -> None:
    """Write ``agent``'s state after ``episodes_done`` episodes, and the world generator's state
    ``world_rng`` (a ``bit_generator.state``, or None), to ``path`` (atomic).

    Agents other than :class:`TabularAgent` that offer ``save_run_checkpoint`` (DQN, the
    policy-gradient ones) write their own format.
    """
    if not isinstance(agent, TabularAgent) and hasattr(agent, "save_run_checkpoint"):
        agent.save_run_checkpoint(path, world_rng, episodes_done)
        return
    if not isinstance(agent, TabularAgent):
        raise ConfigError(f"{type(agent).__name__} has no resumable checkpoint")
    arrays = {"format": np.array(FORMAT), "episodes_done": np.array(int(episodes_done)), "Q": agent.Q,
              "n_states": np.array(agent.n_states), "n_actions": np.array(agent.n_actions),
              "algorithm": np.array(agent.algorithm), "agent_rng": _generator_state(agent.rng)}
    if world_rng is not None:
        arrays["world_rng"] = state_text(world_rng)
    m = agent.model
    if m is not None:
        n = m.n
        rows = [(slot, s2, r, done, count) for slot in range(n) for (s2, r, done), count in m._counts[slot].items()]
        arrays.update(dyna_sa=m._sa[:n], dyna_s2=m._s2[:n], dyna_r=m._r[:n], dyna_done=m._done[:n],
                      dyna_count_slot=np.array([x[0] for x in rows], dtype=np.int64),
                      dyna_count_s2=np.array([x[1] for x in rows], dtype=np.int64),
                      dyna_count_r=np.array([x[2] for x in rows], dtype=np.float64),
                      dyna_count_done=np.array([x[3] for x in rows], dtype=bool),
                      dyna_count_n=np.array([x[4] for x in rows], dtype=np.int64))
    save_npz_atomic(path, **arrays)


def load_checkpoint(path: str | Path, agent: TabularAgent) -> tuple[int, dict | None]:
    """Restore ``agent`` from ``path``; ``(episodes done, the world generator's state or None)``
    (ConfigError, one line).
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"no checkpoint {str(path)!r} to resume from")
    if not isinstance(agent, TabularAgent) and hasattr(agent, "load_run_checkpoint"):
        done, world_rng = agent.load_run_checkpoint(path)
        if done < 0:
            raise ConfigError(f"checkpoint {str(path)!r} says {done} episodes were done")
        return done, world_rng
    try:
        with np.load(path, allow_pickle=False) as z:
            d = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        why = "not an .npz archive" if "pickle" in str(exc) else exc       # np.load's advice to unpickle: never
        raise ConfigError(f"checkpoint {str(path)!r} cannot be read: {why}") from None
    check_arrays(d, ARRAYS, f"checkpoint {str(path)!r}")
    try:
        if int(d["format"]) != FORMAT:
            raise ConfigError(f"checkpoint {str(path)!r} has format {int(d['format'])}, not {FORMAT}")
        shape = (int(d["n_states"]), int(d["n_actions"]))
        if shape != (agent.n_states, agent.n_actions) or str(d["algorithm"]) != agent.algorithm:
            raise ConfigError(f"checkpoint {str(path)!r} is {d['algorithm']} over {shape[0]} x {shape[1]}, the run "
                              f"{agent.algorithm} over {agent.n_states} x {agent.n_actions}")
        agent.Q = np.array(d["Q"], dtype=np.float64).reshape(shape)
        try:
            _set_generator_state(agent.rng, d["agent_rng"])
            world_rng = state_of_text(d["world_rng"]) if "world_rng" in d else None
            if agent.model is not None:
                agent.model = _dyna_model(d, agent.n_states, agent.n_actions)
        except ConfigError as exc:
            raise ConfigError(f"checkpoint {str(path)!r}: {exc}") from None
        done = int(d["episodes_done"])
    except KeyError as exc:
        raise ConfigError(f"checkpoint {str(path)!r} lacks {exc}") from None
    if done < 0:
        raise ConfigError(f"checkpoint {str(path)!r} says {done} episodes were done")
    return done, world_rng


def check_arrays(d: dict[str, np.ndarray], arrays: dict[str, tuple[str, int]], where: str) -> None:
    """Refuse ``d`` unless it holds each of ``arrays`` (name → dtype kinds and dimensions; a name ending in
    ``?`` may be absent) and its numbers are finite: one line naming ``where`` and the array.
    """
    for key, (kinds, ndim) in arrays.items():
        name = key.rstrip("?")
        if name not in d:
            if key.endswith("?"):
                continue
            raise ConfigError(f"{where} lacks {name!r}")
        a = d[name]
        if a.dtype.kind not in kinds or a.ndim != ndim:
            raise ConfigError(f"{where}: {name} is a {a.ndim}-d {a.dtype} array, not "
                              f"{'a scalar' if ndim == 0 else f'{ndim}-d'} of kind {kinds!r}")
        if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
            raise ConfigError(f"{where}: {name} holds NaN or infinite values")


def _dyna_model(d, n_states: int, n_actions: int) -> DynaModel:
    m = DynaModel(n_states, n_actions)
    sa = np.asarray(d["dyna_sa"], dtype=np.int64)
    n = len(sa)
    slots = ("dyna_sa", "dyna_s2", "dyna_r", "dyna_done")
    counts = ("dyna_count_slot", "dyna_count_s2", "dyna_count_r", "dyna_count_done", "dyna_count_n")
    if len({len(d[k]) for k in slots}) > 1 or len({len(d[k]) for k in counts}) > 1:
        raise ConfigError("its Dyna-Q model's arrays differ in length")
    for name, high in (("dyna_sa", n_states * n_actions), ("dyna_s2", n_states), ("dyna_count_s2", n_states),
                       ("dyna_count_slot", n)):
        if len(d[name]) and (d[name].min() < 0 or d[name].max() >= high):
            raise ConfigError(f"its Dyna-Q model's {name} names a state, pair or slot outside the world")
    size = max(64, 1 << max(0, (n - 1).bit_length()))
    m._sa, m._s2 = np.zeros(size, dtype=np.int64), np.zeros(size, dtype=np.int64)
    m._r, m._done = np.zeros(size), np.zeros(size, dtype=bool)
    m._sa[:n], m._s2[:n] = sa, d["dyna_s2"]
    m._r[:n], m._done[:n] = d["dyna_r"], d["dyna_done"]
    m.n = n
    m.index[sa] = np.arange(n)
    for slot, s2, r, done, count in zip(d["dyna_count_slot"], d["dyna_count_s2"], d["dyna_count_r"],
                                        d["dyna_count_done"], d["dyna_count_n"]):
        m._counts.setdefault(int(slot), {})[(int(s2), float(r), bool(done))] = int(count)
    for slot, counts in m._counts.items():
        if len(counts) > 1:
            m._multi[slot] = counts
    return m
