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

"""The DQN algorithm: act, store, learn, update the target network; checkpoints.

:class:`DQNAgent` speaks the tabular agents' one-environment protocol (``begin_episode``, ``act``,
``observe``, ``greedy``, ``q_values``, ``save``/``load``) and ``act_batch`` for K actors.  Double or
vanilla targets, MSE or Huber, count-based optimism (``Q⁺``), hard or soft target updates; seeded from
``seed`` alone; checkpoints hold everything, the replay included.  The update rule, the optimism and
the checkpoint contents are written out in ``docs/dqn.md``.
"""

from __future__ import annotations

import contextlib
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from ...base.cbuild import limit_blas_threads
from ...base.files import atomic_open
from ...base.errors import ConfigError, check_memory
from ..checkpoint import set_generator_state, state_of_text
from .encodings import encoding_table
from .network import QNetwork
from .presets import DQNConfig, make_config
from .replay import Batch, ReplayBuffer

CHECKPOINT_FORMAT = "gridnav_ros.dqn"
CHECKPOINT_VERSION = 1
#: What a DQN checkpoint holds, checked before any of it is loaded (:func:`read_torch_checkpoint`;
#: ``?``: only in some, ``"weights"``: a network's finite tensors).
CHECKPOINT_FIELDS = {
    "config": dict, "seed?": int, "n_states": int, "n_actions": int, "table_shape": list, "table_sum": float,
    "online": "weights", "target": "weights", "optimizer": dict, "rng": {"agent": dict, "replay": dict},
    "counters": {"next_episode": int, "env_steps": int, "updates": int, "replays": int, "epsilon": float},
    "counts": torch.Tensor, "replay?": dict, "episodes_done?": int, "last_loss?": float, "world_rng?": str,
    "observation?": dict, "store?": {"data": torch.Tensor, "next": int, "written": int}}


def configure_torch(threads: int, deterministic: bool) -> None:
    """Apply the process-wide torch settings (``threads`` 0 and ``deterministic`` False leave them); ``threads``
    holds numpy's BLAS too.
    """
    if threads > 0:
        limit_blas_threads(threads)
        if torch.get_num_threads() != threads:
            torch.set_num_threads(threads)
    if deterministic and not (torch.are_deterministic_algorithms_enabled()
                              and torch.is_deterministic_algorithms_warn_only_enabled()):
        # torch.use_deterministic_algorithms also sets torch._inductor's flag, and importing torch._inductor
        # takes 2-3 s of every DQN process; nothing here compiles, so the switch alone is set where torch has it
        setter = getattr(torch._C, "_set_deterministic_algorithms", None)
        if setter is not None and "torch._inductor.config" not in sys.modules:
            setter(True, warn_only=True)
        else:
            torch.use_deterministic_algorithms(True, warn_only=True)


class DQNAgent:
    """Deep Q-learning on a world's integer states (see the module docstring)."""

    def __init__(self, n_states: int, n_actions: int, config: DQNConfig | dict | None = None, *,
                 world=None, seed: int = 0, count_states: bool | None = None) -> None:
        """``count_states``: whether state numbers name world states, so that counting tries
        per (state, action) -- the ``optimism`` option -- makes sense.  Default: only when a
        ``world`` is given (an agent over other row numbers, e.g. an observation ring, has
        no world and ignores ``optimism``).
        """
        self.config = config if isinstance(config, DQNConfig) else make_config(config)
        self.n_states, self.n_actions = int(n_states), int(n_actions)
        self.world = world
        self.seed = int(seed)
        self.count_states = (world is not None) if count_states is None else bool(count_states)
        if world is not None and int(world.n_states) != self.n_states:
            raise ConfigError(f"the world has {world.n_states} states, the agent was asked for {n_states}")
        configure_torch(self.config.threads, self.config.deterministic)
        self.save_replay = True     # run checkpoints hold the replay buffer (a run's save_replay setting)
        self._build()

    # ------------------------------------------------------------- building
    def _encoding_table(self) -> np.ndarray:
        """The ``(n_states, features)`` input table; a subclass may supply its own rows."""
        c = self.config
        return encoding_table(self.world, c.encoding, n_states=self.n_states, patch_radius=c.patch_radius)

    def _build(self) -> None:
        c = self.config
        self.table = self._encoding_table()
        sizes = [self.table.shape[1], *c.hidden, self.n_actions]
        weights = sum(a * b for a, b in zip(sizes, sizes[1:]))      # online, target, gradients, Adam's two: 5 copies
        check_memory(f"DQN hidden={list(c.hidden)} over {sizes[0]:,} inputs, batch_size={c.batch_size}",
                     20 * weights + 8 * self.n_states * self.n_actions + 16 * c.batch_size * sum(sizes))
        gen = torch.Generator().manual_seed(self.seed)
        self.online = QNetwork(self.table, self.n_actions, c.hidden, c.activation, c.dueling, gen, c.bias, c.init)
        self.target = QNetwork(self.table, self.n_actions, c.hidden, c.activation, c.dueling, gen, c.bias, c.init)
        self.target.load_state_dict(self.online.state_dict())
        self.target.requires_grad_(False)
        self.optimizer = _adam(self.online.parameters(), c.lr)
        self.rng = np.random.default_rng([self.seed, 1])
        self.buffer = ReplayBuffer(c.buffer_size, gamma=c.gamma, n_step=c.n_step,
                                   prioritized=c.prioritized, alpha=c.per_alpha, priority_eps=c.per_eps,
                                   rng=np.random.default_rng([self.seed, 2]))
        self.schedule = c.epsilon_schedule_obj()
        self.epsilon = self.schedule(0)
        self.next_episode = 0       # index the next episode should have (resume: train(start_episode=...))
        self.env_steps = 0          # transitions observed
        self.updates = 0            # gradient updates
        self.replays = 0            # learning phases
        self.last_loss = float("nan")
        self._one = torch.zeros(1, dtype=torch.long)
        self._all_states = torch.arange(self.n_states)
        self.counts = np.zeros((self.n_states, self.n_actions), dtype=np.float32)   # N(s, a)
        self._weights = np.ones_like(self.counts)                                   # κ^N(s, a)
        self._weights_t = torch.from_numpy(self._weights)                           # shares memory
        self._q_opt = c.optimism if self.count_states else None

    @property
    def gamma(self) -> float:
        return self.config.gamma

    # --------------------------------------------------------------- policy
    def begin_episode(self, episode: int, actor: int = 0) -> None:
        """Start episode ``episode`` (0-based) of ``actor``: set ε from the schedule.

        ``next_episode`` (saved in checkpoints) becomes at least ``episode + 1``, so a
        resumed run continues with ``train(..., start_episode=agent.next_episode)``.
        Steps an unfinished previous episode of that actor left in the n-step
        window are stored as truncated there.
        """
        self.epsilon = self.schedule(episode) if self.config.epsilon_decay_steps <= 0 else self.step_epsilon()
        self.next_episode = max(self.next_episode, int(episode) + 1)
        self.buffer.flush(actor)

    def greedy(self, s: int) -> int:
        """The learned policy: the action with the largest value ``Q⁺(s, ·)`` (ties: lowest index)."""
        self._one[0] = int(s)
        with torch.inference_mode():
            return int(self.optimistic(self.online(self._one), self._one).argmax())

    def act(self, s: int) -> int:
        """ε-greedy: a uniformly random action with probability ε (:meth:`step_epsilon` where ε falls per
        transition), else :meth:`greedy`.
        """
        if self.config.epsilon_decay_steps > 0:
            self.epsilon = self.step_epsilon()
        if self.rng.random() < self.epsilon:
            return int(self.rng.integers(self.n_actions))
        return self.greedy(s)

    def step_epsilon(self) -> float:
        """ε after ``env_steps`` transitions: linear from ``epsilon`` to ``epsilon_min`` over
        ``epsilon_decay_steps``; the episode schedule's when that is 0.
        """
        c = self.config
        if c.epsilon_decay_steps <= 0:
            return self.epsilon
        frac = min(1.0, self.env_steps / c.epsilon_decay_steps)
        return c.epsilon + frac * (c.epsilon_min - c.epsilon)

    def optimistic(self, q: torch.Tensor, states: torch.Tensor) -> torch.Tensor:
        """``Q⁺ = Q + κ^N(s,a) · (q_opt − Q)``: the value ``optimism`` (q_opt) for pairs never
        tried, moving to the network's ``Q`` as they are tried (κ = ``optimism_decay``).
        """
        if self._q_opt is None:
            return q
        return torch.lerp(q, torch.full_like(q, self._q_opt), self._weights_t[states])

    def act_batch(self, states, epsilons) -> np.ndarray:
        """ε-greedy actions for several actors with one forward pass for all greedy ones.

        Draws random numbers actor by actor exactly as :meth:`act` does, so
        one actor gives the same actions as :meth:`act`.
        """
        states = np.asarray(states, dtype=np.int64)
        actions = np.empty(len(states), dtype=np.int64)
        greedy_rows = []
        for k, eps in enumerate(np.broadcast_to(epsilons, states.shape)):
            if self.rng.random() < eps:
                actions[k] = self.rng.integers(self.n_actions)
            else:
                greedy_rows.append(k)
        if greedy_rows:
            rows = torch.from_numpy(states[greedy_rows])
            with torch.inference_mode():
                q = self.optimistic(self.online(rows), rows)
            actions[greedy_rows] = q.argmax(dim=1).numpy()
        return actions

    def add_counts(self, states, actions, n: float = 1.0) -> None:
        """Record ``n`` more tries of the pairs ``(states[i], actions[i])`` (``observe`` does one)."""
        self.counts[states, actions] += n
        self._weights[states, actions] = np.power(np.float32(self.config.optimism_decay),
                                                  self.counts[states, actions])

    def q_values(self) -> np.ndarray:
        """``(n_states, n_actions)`` float64 values ``Q⁺`` the agent acts on, one forward pass.

        Without ``optimism`` that is the online network's Q; with it, pairs tried
        rarely are pulled towards ``q_opt`` -- as a Q-table's untried entries keep
        their ``q_init`` -- so :meth:`greedy` = argmax of these.
        """
        with torch.inference_mode():
            return self.optimistic(self.online(self._all_states), self._all_states).double().numpy()

    def network_q_values(self) -> np.ndarray:
        """``(n_states, n_actions)`` float64 Q-values of the online network alone (no optimism)."""
        with torch.inference_mode():
            return self.online(self._all_states).double().numpy()

    # ------------------------------------------------------------- learning
    def observe(self, s: int, a: int, r: float, s2: int, terminated: bool, truncated: bool = False,
                actor: int = 0) -> None:
        """Store one step (of parallel actor ``actor``) and learn when a learning phase is due."""
        self.buffer.add(s, a, r, s2, terminated, truncated, actor)
        self._count(s, a)
        self.env_steps += 1
        freq = self.config.train_freq
        due = (self.env_steps % freq == 0) if freq > 0 else (terminated or truncated)
        if due and len(self.buffer) >= max(self.config.warmup, 1):
            self.learn()

    def _count(self, s: int, a: int) -> None:
        """One more try of ``(s, a)`` (the ``optimism`` counts; :meth:`add_counts` for many)."""
        self.counts[s, a] += 1.0
        self._weights[s, a] *= self.config.optimism_decay

    def learn(self) -> None:
        """One learning phase: ``gradient_steps`` updates, then the hard target copy if due."""
        c = self.config
        for _ in range(c.gradient_steps):
            batch = self.buffer.sample(c.batch_size, self.beta())
            td = self.update(batch)
            self.buffer.update_priorities(batch.indices, td)
        self.replays += 1
        if c.tau == 0.0 and self.replays % c.target_update == 0:
            self.sync_target()

    def beta(self) -> float:
        """The prioritized-replay importance exponent now: ``per_beta`` → 1 over ``per_beta_updates``."""
        c = self.config
        return min(1.0, c.per_beta + (1.0 - c.per_beta) * self.updates / c.per_beta_updates)

    def targets(self, next_states: torch.Tensor, returns: torch.Tensor,
                discounts: torch.Tensor) -> torch.Tensor:
        """``y = return + discount · Q_target(s', a*)`` (Double DQN: ``a*`` from the online net).

        With ``optimism`` both networks' values are the optimistic ``Q⁺(s', ·)``.
        """
        with torch.no_grad():
            q_next = self.optimistic(self.target(next_states), next_states)
            if self.config.double:
                chooser = self.optimistic(self.online(next_states), next_states)
            else:
                chooser = q_next
            best = chooser.argmax(dim=1, keepdim=True)
            return returns + discounts * q_next.gather(1, best).squeeze(1)

    def update(self, batch: Batch) -> np.ndarray:
        """Learn from one batch; returns the TD errors ``δ`` (before the update) as numpy."""
        s = torch.from_numpy(batch.states)
        a = torch.from_numpy(batch.actions)
        w = torch.from_numpy(batch.weights)
        y = self.targets(torch.from_numpy(batch.next_states), torch.from_numpy(batch.returns),
                         torch.from_numpy(batch.discounts))
        if not self.config.sequential_fit:
            return self._gradient_step(s, a, y, w).numpy()
        td = [self._gradient_step(s[i:i + 1], a[i:i + 1], y[i:i + 1], w[i:i + 1]) for i in range(len(s))]
        return torch.cat(td).numpy()

    def _gradient_step(self, s: torch.Tensor, a: torch.Tensor, y: torch.Tensor,
                       w: torch.Tensor) -> torch.Tensor:
        c = self.config
        q = self.online(s).gather(1, a.unsqueeze(1)).squeeze(1)
        if c.loss == "mse":
            per_sample = (y - q).square()
        else:
            per_sample = F.huber_loss(q, y, reduction="none", delta=c.huber_delta)
        loss = (w * per_sample).mean()
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if c.grad_clip > 0:
            torch.nn.utils.clip_grad_norm_(self.online.parameters(), c.grad_clip)
        self.optimizer.step()
        self.updates += 1
        if c.tau > 0.0:
            self.soft_update(c.tau)
        self.last_loss = float(loss.detach())
        return (y - q).detach()

    def sync_target(self) -> None:
        """Hard update: copy the online network into the target network."""
        with torch.no_grad():
            for t, p in zip(self.target.parameters(), self.online.parameters()):
                t.copy_(p)

    def soft_update(self, tau: float) -> None:
        """``θ' ← (1 − τ) θ' + τ θ`` (seed 004, formula 3-9)."""
        with torch.no_grad():
            for t, p in zip(self.target.parameters(), self.online.parameters()):
                t.lerp_(p, tau)

    def stats(self) -> dict[str, Any]:
        return {"env_steps": self.env_steps, "updates": self.updates, "replays": self.replays,
                "buffer": len(self.buffer), "epsilon": self.epsilon, "loss": self.last_loss}

    # ---------------------------------------------------------- persistence
    def checkpoint(self, include_replay: bool = True) -> dict[str, Any]:
        """Everything :meth:`load` needs, as tensors and plain Python values."""
        state = {
            "format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION,
            "config": self.config.to_dict(), "seed": self.seed,
            "n_states": self.n_states, "n_actions": self.n_actions,
            "table_shape": list(self.table.shape), "table_sum": float(self.table.sum(dtype=np.float64)),
            "online": self.online.state_dict(), "target": self.target.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "counters": {"next_episode": self.next_episode, "env_steps": self.env_steps, "updates": self.updates,
                         "replays": self.replays, "epsilon": float(self.epsilon)},
            "rng": {"agent": self.rng.bit_generator.state, "replay": self.buffer.rng.bit_generator.state},
            "counts": torch.from_numpy(self.counts.copy()),
        }
        if include_replay:
            state["replay"] = _to_torch(self.buffer.state_dict())
        return state

    # -- a run's checkpoint: the whole learner and the world's generator between two episodes
    CHECKPOINT = "checkpoint.pt"

    def save_run_checkpoint(self, path: str | Path, world_rng: dict | None, episodes_done: int) -> None:
        """Write :meth:`checkpoint` with the replay (its n-step windows included; not where
        :attr:`save_replay` is off), the last loss, the episodes done and the world generator's state
        (atomic): a run resumed from it goes on exactly as the uninterrupted one.
        """
        state = self.checkpoint(include_replay=self.save_replay)
        state.update(episodes_done=int(episodes_done), last_loss=float(self.last_loss))
        if world_rng is not None:
            state["world_rng"] = json.dumps(world_rng)
        with atomic_open(path, "wb") as fh:
            torch.save(state, fh)

    def load_run_checkpoint(self, path: str | Path) -> tuple[int, dict | None]:
        """Restore a :meth:`save_run_checkpoint` file; ``(episodes done, the world generator's state)``.

        One without a replay buffer leaves it empty (one line on stderr says so): the resumed run refills it.
        """
        state = read_checkpoint(path)
        if "episodes_done" not in state:
            raise ConfigError(f"checkpoint {str(path)!r} is a policy, not a run checkpoint")
        self.load_state(state, source=str(path))
        if "replay" not in state:
            print(f"gridnav: note: checkpoint {str(path)!r} holds no replay buffer (save_replay false): the resumed "
                  "run refills it", file=sys.stderr)
        self.last_loss = float(state.get("last_loss", float("nan")))
        return int(state["episodes_done"]), world_state(state, str(path))

    def save(self, path: str | Path, include_replay: bool = True) -> None:
        """Write a checkpoint to ``path`` atomically (:func:`~gridnav_ros.core.base.files.atomic_open`)."""
        with atomic_open(path, "wb") as fh:
            torch.save(self.checkpoint(include_replay), fh)

    def load(self, path: str | Path) -> None:
        """Restore a checkpoint written by :meth:`save`, read with ``weights_only=True``.

        The checkpoint's options replace this agent's (the networks are
        rebuilt if its architecture differs); the world must have the same
        number of states and actions and give the same encoding table.
        """
        self.load_state(read_checkpoint(path), source=str(path))

    def load_state(self, state: dict[str, Any], source: str = "checkpoint") -> None:
        if int(state["n_states"]) != self.n_states or int(state["n_actions"]) != self.n_actions:
            raise ConfigError(f"{source!r} is for {state['n_states']} states and {state['n_actions']} actions, "
                              f"this world has {self.n_states} and {self.n_actions}")
        with fitting(source):
            saved = make_config(state["config"])
        rebuild = (saved.to_dict() != self.config.to_dict() or int(state.get("seed", self.seed)) != self.seed)
        if rebuild:
            self.config, self.seed = saved, int(state.get("seed", self.seed))
            self._build()
        if list(self.table.shape) != list(state["table_shape"]) or not np.isclose(
                float(self.table.sum(dtype=np.float64)), float(state["table_sum"]), rtol=1e-6, atol=1e-3):
            raise ConfigError(f"{source!r} was trained with a different {saved.encoding!r} encoding table "
                              f"(another map?)")
        with fitting(source):
            self.online.load_state_dict(state["online"])
            self.target.load_state_dict(state["target"])
            self.optimizer.load_state_dict(state["optimizer"])
            self.counts[:] = state["counts"].numpy()
            if "replay" in state:
                self.buffer.load_state_dict(_to_numpy(state["replay"]))
            set_generator_state(self.rng, state["rng"]["agent"])
            set_generator_state(self.buffer.rng, state["rng"]["replay"])
        counters = state["counters"]
        self.next_episode, self.env_steps = int(counters["next_episode"]), int(counters["env_steps"])
        self.updates, self.replays = int(counters["updates"]), int(counters["replays"])
        self.epsilon = float(counters["epsilon"])
        self._weights[:] = np.power(np.float32(self.config.optimism_decay), self.counts)


def _adam(params, lr: float) -> torch.optim.Adam:
    """Adam with the fused (one kernel per step) implementation where torch has it: ~2x faster
    on these small CPU networks, same update rule.
    """
    params = list(params)
    try:
        return torch.optim.Adam(params, lr=lr, fused=True)
    except (RuntimeError, TypeError, ValueError):
        return torch.optim.Adam(params, lr=lr)


def read_checkpoint(path: str | Path) -> dict[str, Any]:
    """Read a DQN checkpoint safely (no arbitrary unpickling); ConfigError if it is not one."""
    return read_torch_checkpoint(path, {CHECKPOINT_FORMAT: (CHECKPOINT_VERSION, CHECKPOINT_FIELDS)}, "DQN")


def read_torch_checkpoint(path: str | Path, formats: dict[str, tuple[int, dict]], what: str) -> dict[str, Any]:
    """A gridnav torch checkpoint of one of ``formats`` (format → the newest version read and the fields it
    holds, as :data:`CHECKPOINT_FIELDS`), read with ``weights_only`` (tensors and plain containers, never
    arbitrary objects); ConfigError naming the file if it is missing, foreign, corrupt, too new or lacks
    a field or holds one of the wrong kind.  ``what`` names the kind in the message.
    """
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise ConfigError(f"checkpoint {str(path)!r} does not exist") from None
    except Exception as exc:  # noqa: BLE001 - torch raises several types for foreign or corrupt files
        text = str(exc).split("WeightsUnpickler error:")[-1].strip()        # what weights_only refused
        raise ConfigError(f"checkpoint {str(path)!r} is not a gridnav {what} checkpoint: "
                          f"{text.splitlines()[0].split('. ')[0] if text else type(exc).__name__}") from None
    if not isinstance(state, dict) or state.get("format") not in formats:
        raise ConfigError(f"checkpoint {str(path)!r} is not a gridnav {what} checkpoint")
    version, fields = formats[state["format"]]
    check_fields(state, {"version?": int, **fields}, f"checkpoint {str(path)!r}")
    if state.get("version", 0) > version:
        raise ConfigError(f"checkpoint {str(path)!r} has version {state['version']}, "
                          f"this gridnav reads up to {version}")
    return state


_KIND_NAMES = {int: "an integer", float: "a number", str: "a string", list: "a list", dict: "a mapping",
               torch.Tensor: "a tensor", "weights": "a mapping of finite tensors"}


def check_fields(state: dict, fields: dict, where: str, prefix: str = "") -> None:
    """Refuse ``state`` unless it holds each of ``fields`` (name → kind, a nested dict of them for a mapping;
    a name ending in ``?`` may be absent) of its kind: one line naming ``where`` and the field.
    """
    for key, kind in fields.items():
        name = key.rstrip("?")
        if name not in state:
            if key.endswith("?"):
                continue
            raise ConfigError(f"{where} lacks {prefix + name!r}")
        value = state[name]
        if isinstance(kind, dict):
            if not isinstance(value, dict):
                raise ConfigError(f"{where}: {prefix + name} is {type(value).__name__}, not a mapping")
            check_fields(value, kind, where, f"{prefix}{name}.")
            continue
        if kind == "weights":
            ok = isinstance(value, dict) and all(isinstance(t, torch.Tensor) for t in value.values())
            if ok and not all(bool(torch.isfinite(t).all()) for t in value.values() if t.is_floating_point()):
                raise ConfigError(f"{where}: {prefix + name} holds NaN or infinite weights")
        elif kind is float:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        else:
            ok = isinstance(value, kind) and not (kind is int and isinstance(value, bool))
        if not ok:
            raise ConfigError(f"{where}: {prefix + name} is {type(value).__name__}, not {_KIND_NAMES[kind]}")


@contextlib.contextmanager
def fitting(source: str):
    """Loading a checkpoint's contents into an agent: an error from torch or numpy (a shape, a missing
    key) or a ConfigError (its options, its generators) becomes one line naming the file.
    """
    try:
        yield
    except ConfigError as exc:
        raise ConfigError(f"checkpoint {source!r}: {exc}") from None
    except (RuntimeError, KeyError, ValueError, TypeError, IndexError, AttributeError) as exc:
        lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
        text = lines[1] if len(lines) > 1 and lines[0].startswith("Error(s) in loading") else \
            lines[0] if lines else type(exc).__name__
        raise ConfigError(f"checkpoint {source!r} does not fit this agent: "
                          f"{'no ' if isinstance(exc, KeyError) else ''}{text}") from None


def world_state(state: dict, source: str) -> dict | None:
    """The world generator's state the run checkpoint ``source`` holds (None where it has none)."""
    with fitting(source):
        return state_of_text(state["world_rng"]) if "world_rng" in state else None


def _to_torch(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return torch.from_numpy(np.ascontiguousarray(value))
    if isinstance(value, dict):
        return {k: _to_torch(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_to_torch(v) for v in value]
    return value


def _to_numpy(value: Any) -> Any:
    if isinstance(value, torch.Tensor):
        return value.numpy()
    if isinstance(value, dict):
        return {k: _to_numpy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_to_numpy(v) for v in value]
    return value
