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

"""Off-policy continuous control: TD3 (Fujimoto et al. 2018) and SAC (Haarnoja et al. 2018) in one agent.

:class:`OffPolicyAgent` has :class:`~.agent.PolicyAgent`'s faces (``act_batch``, ``observe_batch``,
``greedy_obs``; :class:`~gridnav_ros.core.training.learners.BatchLearner` drives it) and its checkpoint
format, with a replay ring instead of a rollout: the DQN's :class:`~..dqn.replay.ReplayBuffer` (one-step
transitions) over rows of two :class:`~..dqn.observations.ObservationStore` (observations, actions).
Actions live in [-1, 1] and are scaled to the environment's bounds.  Both learn twin critics
(:class:`TwinQ`, the clipped double-Q target ``min(Q1, Q2)``) with soft targets ``θ' ← (1−τ)θ' + τθ``
(one operation on a flat buffer).  TD3: a deterministic tanh actor, Gaussian exploration noise, target
policy smoothing (clipped noise on the target action), actor and target updates every ``policy_delay``
critic updates.  SAC: a tanh-squashed Gaussian actor, the entropy temperature α learnt toward
``−dim(actions)`` (``ent_auto``).  Every random number comes from the agent's numpy generator (the
ring samples from it too), so a seed fixes the run and a checkpoint resumes it exactly.
Formulas and options: docs/policy_gradient.md.
"""

from __future__ import annotations

import copy
import json
import math
from typing import Any

import numpy as np
import torch
from torch import nn

from ...base.errors import ConfigError, check_memory
from ...base.files import atomic_open
from ..checkpoint import set_generator_state, state_of_text
from ..dqn.agent import _to_numpy, _to_torch, configure_torch, fitting
from ..dqn.observations import ObservationStore
from ..dqn.replay import ReplayBuffer
from .agent import CHECKPOINT_FORMAT, CHECKPOINT_VERSION, ActionSpec, PolicyAgent
from .distributions import LOG_STD_MAX, LOG_STD_MIN, gaussian_log_prob, tanh_log_det
from .network import TwinMLP, mlp
from .optim import FlatOptimizer, flatten_parameters
from .presets import PGConfig


class TwinQ(nn.Module):
    """The twin critics ``Q1, Q2`` of ``(x, a)`` in one batched pass: a :class:`~.network.TwinMLP` and a
    linear head each; ``forward`` gives ``(2, B)``.
    """

    def __init__(self, n_in: int, hidden: list[int], activation: str) -> None:
        super().__init__()
        self.body = TwinMLP(n_in, hidden, activation)
        bound = 1.0 / math.sqrt(self.body.width)           # nn.Linear's default initialisation
        self.head_w = nn.Parameter(torch.empty(2, self.body.width, 1).uniform_(-bound, bound))
        self.head_b = nn.Parameter(torch.empty(2, 1, 1).uniform_(-bound, bound))

    def forward(self, x: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        h = self.body(torch.cat([x, a], dim=-1))
        return torch.baddbmm(self.head_b, h, self.head_w).squeeze(-1)


class OffPolicyAgent(PolicyAgent):
    """TD3 or SAC (``config.algo``) over K environments (see the module docstring)."""

    def __init__(self, n_in: int, actions: ActionSpec, config: PGConfig, *, seed: int = 0,
                 num_envs: int = 1) -> None:
        c = config
        if not actions.continuous:
            raise ConfigError(f"algorithm {c.algo!r} learns continuous actions: this environment's {actions.n} "
                              "actions are discrete (use dqn or ppo; in the arena, pg action=gaussian)")
        low, high = np.asarray(actions.low, dtype=np.float64), np.asarray(actions.high, dtype=np.float64)
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise ConfigError(f"algorithm {c.algo!r} needs finite action bounds, not {low} .. {high}")
        self.config, self.actions, self.continuous = c, actions, True
        self.gamma, self.K, self.n_in, d = float(c.gamma), int(num_envs), int(n_in), actions.dim
        self.table = self._table_np = self.n_states = self.n_actions = None
        self._low, self._high = low, high
        self.sac = c.algo == "sac"
        configure_torch(int(c.threads), deterministic=False)
        torch.manual_seed(int(seed))
        check_memory(f"{c.algo} buffer_size={c.buffer_size:,} over {self.n_in} inputs",
                     c.buffer_size * (8 * self.n_in + 4 * d + 32))
        body, width = mlp(self.n_in, list(c.hidden), c.activation)
        self.net = nn.ModuleDict({"actor": nn.Sequential(body, nn.Linear(width, 2 * d if self.sac else d)),
                                  "critic": TwinQ(self.n_in + d, list(c.hidden), c.activation)})
        self.net["critic_target"] = copy.deepcopy(self.net["critic"])
        if not self.sac:
            self.net["actor_target"] = copy.deepcopy(self.net["actor"])
        self.log_alpha = nn.Parameter(torch.tensor([math.log(c.ent_coef) if self.sac else 0.0]))
        self.net.register_parameter("log_alpha", self.log_alpha)
        self.optimizers = {name: FlatOptimizer(self.net[name], "adam", lr=c.lr, eps=1e-8)   # torch's Adam eps
                           for name in ("actor", "critic")}
        self.targets = [(flatten_parameters(self.net[name + "_target"], grad=False)[0], self.optimizers[name].flat)
                        for name in (("critic",) if self.sac else ("critic", "actor"))]
        if self.sac and c.ent_auto:
            temperature = nn.Module()
            temperature.log_alpha = self.log_alpha
            self.optimizers["alpha"] = FlatOptimizer(temperature, "adam", lr=c.lr, eps=1e-8)
        self.target_entropy = -float(d)
        self.rng = np.random.default_rng([int(seed), 2])
        self.obs_store = ObservationStore(2 * c.buffer_size, (self.n_in,))    # each step: obs and next obs
        self.action_store = ObservationStore(c.buffer_size, (d,))
        self.buffer = ReplayBuffer(c.buffer_size, gamma=c.gamma, n_step=1, rng=self.rng)
        self.epsilon = 0.0
        self.steps = self.updates = self.next_episode = 0
        self.last_stats: dict[str, float] = {}
        self._pending: tuple[np.ndarray, np.ndarray] | None = None

    # ---------------------------------------------------------------- acting
    def _actor(self, x: torch.Tensor, noise: np.ndarray | None = None,
               target: bool = False) -> tuple[torch.Tensor, torch.Tensor | None]:
        """Actions in [-1, 1] of ``x``: TD3's ``tanh`` output; SAC's mode (``noise`` None) or its sample
        ``tanh(μ + σ ε)`` and log-probability.
        """
        out = self.net["actor_target" if target else "actor"](x)
        if not self.sac:
            return torch.tanh(out), None
        d = self.actions.dim
        mean, log_std = out[:, :d], out[:, d:].clamp(LOG_STD_MIN, LOG_STD_MAX)
        if noise is None:
            return torch.tanh(mean), None
        u = mean + log_std.exp() * torch.from_numpy(noise.astype(np.float32))
        return torch.tanh(u), gaussian_log_prob(mean, log_std, u) - tanh_log_det(u)

    def act_batch(self, obs, greedy: bool = False) -> np.ndarray:
        """Actions for a batch of observations: uniform before ``learning_starts``, then the policy's with
        its exploration (remembered for :meth:`observe_batch`), or its mode with ``greedy``.
        """
        x = self.features_numpy(obs)
        shape = (len(x), self.actions.dim)
        if not greedy and self.steps < self.config.learning_starts:
            a = self.rng.uniform(-1.0, 1.0, size=shape)
        else:
            noise = None if greedy or not self.sac else self.rng.standard_normal(shape)
            with torch.no_grad():
                a = self._actor(torch.from_numpy(x), noise)[0].double().numpy()
            if not greedy and not self.sac:
                a = np.clip(a + self.config.action_noise * self.rng.standard_normal(shape), -1.0, 1.0)
        if not greedy:
            self._pending = (x, a.astype(np.float32))
        return self._low + (a + 1.0) * 0.5 * (self._high - self._low)

    def observe_batch(self, rewards, next_obs, terminated, truncated) -> bool:
        """Store the K transitions that followed :meth:`act_batch` in the ring; learn once it holds
        ``learning_starts`` steps.  Returns whether gradient steps ran.
        """
        if self._pending is None:
            raise RuntimeError("observe_batch without act_batch: the step's actions are unknown")
        x, a = self._pending
        self._pending = None
        rows, rows2 = self.obs_store.add(x), self.obs_store.add(self.features_numpy(next_obs))
        arows = self.action_store.add(a)
        r = np.asarray(rewards, dtype=np.float64).reshape(-1)
        term, trunc = np.asarray(terminated, dtype=bool).reshape(-1), np.asarray(truncated, dtype=bool).reshape(-1)
        for k in range(len(r)):
            self.buffer.add(rows[k], arows[k], r[k], rows2[k], bool(term[k]), bool(trunc[k]), actor=k)
        self.steps += len(r)
        if self.steps < self.config.learning_starts:
            return False
        for _ in range(self.config.gradient_steps):
            self.update()
        return True

    def q_values(self) -> None:
        """No table of states: the agent acts on vectors."""
        return None

    def values(self) -> None:
        return None

    # ---------------------------------------------------------------- learning
    def _step(self, name: str, loss: torch.Tensor) -> None:
        opt = self.optimizers[name]
        opt.zero_grad()
        loss.backward()
        opt.step()

    def update(self) -> None:
        """One gradient step on a minibatch from the ring (critics; actor and targets when due)."""
        c = self.config
        b = self.buffer.sample(c.batch_size)
        s = torch.from_numpy(self.obs_store.get(b.states))
        s2 = torch.from_numpy(self.obs_store.get(b.next_states))
        a = torch.from_numpy(self.action_store.get(b.actions))
        r, disc = torch.from_numpy(b.returns), torch.from_numpy(b.discounts)
        shape = (len(b.returns), self.actions.dim)
        alpha = self.log_alpha.detach().exp()
        if self.sac:
            a_pi, logp = self._actor(s, self.rng.standard_normal(shape))
            if "alpha" in self.optimizers:
                self._step("alpha", -(self.log_alpha * (logp.detach() + self.target_entropy)).mean())
        with torch.no_grad():
            if self.sac:
                a2, logp2 = self._actor(s2, self.rng.standard_normal(shape))
                q2 = self.net["critic_target"](s2, a2).min(0).values - alpha * logp2
            else:
                noise = np.clip(c.target_noise * self.rng.standard_normal(shape), -c.noise_clip, c.noise_clip)
                a2 = (self._actor(s2, target=True)[0] + torch.from_numpy(noise.astype(np.float32))).clamp(-1.0, 1.0)
                q2 = self.net["critic_target"](s2, a2).min(0).values
            y = r + disc * q2
        critic_loss = 0.5 * ((self.net["critic"](s, a) - y) ** 2).mean(-1).sum()
        self._step("critic", critic_loss)
        self.updates += 1
        stats = {"critic_loss": critic_loss.item()}
        if self.sac or self.updates % c.policy_delay == 0:
            if self.sac:
                actor_loss = (alpha * logp - self.net["critic"](s, a_pi).min(0).values).mean()
                stats["ent_coef"] = alpha.item()
            else:
                actor_loss = -self.net["critic"](s, self._actor(s)[0])[0].mean()
            self._step("actor", actor_loss)
            stats["actor_loss"] = actor_loss.item()
            for target, online in self.targets:
                target.mul_(1.0 - c.tau).add_(online, alpha=c.tau)
        self.last_stats.update(stats)

    # ---------------------------------------------------------------- persistence
    def save(self, path) -> None:
        """Write the policy (weights, optimizers, counters, generator) without the replay ring (atomic)."""
        state = self.state_dict()
        del state["replay"], state["stores"]
        with atomic_open(path, "wb") as fh:
            torch.save(state, fh)

    def state_dict(self) -> dict[str, Any]:
        stores = {name: {"data": torch.from_numpy(st.data[:min(st.written, st.rows)].copy()), "next": st._next,
                         "written": st.written}
                  for name, st in (("obs", self.obs_store), ("action", self.action_store))}
        return {"format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION, "config": self.config.to_dict(),
                "n_in": self.n_in, "actions": {"n": self.actions.n, "low": self.actions.low,
                                               "high": self.actions.high},
                "network": self.net.state_dict(),
                "optimizer": {name: opt.state_dict() for name, opt in self.optimizers.items()},
                "steps": self.steps, "updates": self.updates, "next_episode": self.next_episode,
                "replay": _to_torch(self.buffer.state_dict()), "stores": stores,
                "rng": json.dumps(self.rng.bit_generator.state), "last_stats": dict(self.last_stats)}

    def load_state(self, state: dict[str, Any], path: str = "checkpoint") -> None:
        """Restore a state read from a checkpoint or made by :meth:`state_dict` (``path``: where it came
        from, for errors).
        """
        if state.get("config", {}).get("algo") != self.config.algo or int(state.get("n_in", -1)) != self.n_in:
            raise ConfigError(f"checkpoint {str(path)!r} is not a {self.config.algo} policy over {self.n_in} inputs")
        with fitting(str(path)):
            self.net.load_state_dict(state["network"])
            for name, opt in self.optimizers.items():
                opt.load_state_dict(state["optimizer"][name])
            if "replay" in state:
                self.buffer.load_state_dict(_to_numpy(state["replay"]))
                for name, st in (("obs", self.obs_store), ("action", self.action_store)):
                    saved = state["stores"][name]
                    data = saved["data"].numpy()
                    st.data[:] = 0
                    st.data[:len(data)] = data
                    st._next, st.written = int(saved["next"]), int(saved["written"])
            if "rng" in state:
                set_generator_state(self.rng, state_of_text(state["rng"]))
        self.steps = int(state.get("steps", 0))
        self.updates = int(state.get("updates", 0))
        self.next_episode = int(state.get("next_episode", 0))
        self.last_stats = {str(k): float(v) for k, v in state.get("last_stats", {}).items()
                           if isinstance(v, (int, float)) and not isinstance(v, bool)}
