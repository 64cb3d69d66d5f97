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

"""The policy-gradient engine: REINFORCE, one-step actor-critic, A2C and PPO in one agent.

:class:`PolicyAgent` keeps a rollout of transitions from K environments stepped together
(``act_batch(obs)`` → K actions, ``observe_batch(rewards, next_obs, terminated, truncated)``; every
driver goes through :class:`~gridnav_ros.core.training.learners.BatchLearner`) and updates when the
rollout is due (every step for ``actor_critic``, every ``n_steps`` for ``a2c``/``ppo``, after
``episodes_per_update`` episodes for ``reinforce``): one forward pass over the rollout gives
``V(s)``, ``V(s')`` and the log-probabilities of the actions taken, :func:`~.advantages.gae` the
advantages (truncated episodes bootstrap), then the algorithm's gradient steps (:mod:`.presets`).
Observations are feature vectors or encoded integer states; actions are softmax or a diagonal
Gaussian (optionally tanh-squashed; unsquashed ones clipped for the environment and stored
unclipped, as SB3 does).  Sampling uses the agent's numpy generator, so a seed fixes the run.
Details: docs/policy_gradient.md.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from ...base.files import atomic_open
from ...base.errors import ConfigError, check_memory
from ..checkpoint import set_generator_state, state_of_text
from ..dqn.agent import configure_torch
from .advantages import gae
from .distributions import (LOG_STD_MAX, LOG_STD_MIN, categorical_entropy, categorical_log_prob, gaussian_entropy,
                            gaussian_log_prob, sample_categorical, sample_gaussian, tanh_log_det)
from .losses import clipped_surrogate, value_loss, vanilla_policy_loss
from .network import ActorCriticNet
from .optim import FlatOptimizer
from .presets import PGConfig

CHECKPOINT_FORMAT = "gridnav_ros.pg"
CHECKPOINT_VERSION = 1
#: What a policy checkpoint holds (the kinds of :data:`~gridnav_ros.core.agents.dqn.agent.CHECKPOINT_FIELDS`).
CHECKPOINT_FIELDS = {"config": dict, "n_in": int, "actions": dict, "network": "weights", "optimizer": dict,
                     "steps?": int, "updates?": int, "next_episode?": int, "episodes_in_rollout?": int,
                     "rollout?": list, "rng?": str, "episodes_done?": int, "world_rng?": str,
                     "last_stats?": dict, "replay?": dict, "stores?": dict, "sde_noise?": torch.Tensor,
                     "sde_at?": list}


@dataclass(frozen=True)
class ActionSpec:
    """The actions: ``n`` discrete ones, or a box ``low``..``high`` (continuous)."""

    n: int = 0
    low: tuple[float, ...] | None = None
    high: tuple[float, ...] | None = None

    @property
    def continuous(self) -> bool:
        return self.low is not None

    @property
    def dim(self) -> int:
        return len(self.low) if self.continuous else int(self.n)


class PolicyAgent:
    """REINFORCE / actor-critic / A2C / PPO over K environments (see the module docstring)."""

    def __init__(self, n_in: int, actions: ActionSpec, config: PGConfig, *, table: np.ndarray | None = None,
                 seed: int = 0, num_envs: int = 1) -> None:
        c = config
        if c.network != "mlp":
            raise ConfigError(f"PolicyAgent is the neural agent: network={c.network!r} is TabularActorCritic's")
        if actions.continuous and c.action == "discrete" or not actions.continuous and c.action == "gaussian":
            have = "continuous" if actions.continuous else "discrete"
            raise ConfigError(f"pg option action={c.action} does not fit this environment's {have} actions")
        if c.use_sde and not actions.continuous:
            raise ConfigError("pg option use_sde is for continuous (Gaussian) actions: this environment's are discrete")
        self.config = c
        self.actions = actions
        self.continuous = actions.continuous
        self.gamma = float(c.gamma)
        self.K = int(num_envs)
        configure_torch(int(c.threads), deterministic=False)
        torch.manual_seed(int(seed))
        self.n_in = int(n_in)
        sizes = [self.n_in, *c.hidden, 2 * actions.dim + 1]
        check_memory(f"pg hidden={list(c.hidden)} over {self.n_in:,} inputs",      # two bodies, 5 copies of each
                     40 * sum(a * b for a, b in zip(sizes, sizes[1:])))
        if c.algo in ("a2c", "ppo"):
            check_memory(f"pg n_steps={c.n_steps} x {self.K} envs (the rollout)",
                         4 * c.n_steps * self.K * (self.n_in + 8))
        self.net = ActorCriticNet(self.n_in, actions.dim, continuous=self.continuous, hidden=list(c.hidden),
                                  activation=c.activation, shared=c.shared,
                                  state_dependent_std=c.state_dependent_std, log_std_init=c.log_std_init,
                                  ortho_init=c.ortho_init, sde=c.use_sde)
        self.optimizer = FlatOptimizer(self.net, c.optimizer, lr=c.lr, eps=1e-5)   # RMSprop: α 0.99 (A3C, SB3)
        self.table = None if table is None else torch.as_tensor(np.asarray(table, dtype=np.float32))
        if self.table is not None and self.table.shape[1] != self.n_in:
            raise ConfigError(f"encoding table has {self.table.shape[1]} features, the network takes {self.n_in}")
        if self.continuous:
            self._low = np.asarray(actions.low, dtype=np.float64)
            self._high = np.asarray(actions.high, dtype=np.float64)
        self._table_np = None if self.table is None else self.table.numpy()
        self.n_states = None if self.table is None else int(self.table.shape[0])    # the protocol's sizes
        self.n_actions = int(actions.n) if not self.continuous else None
        self._policy_np = self.net.numpy_policy(features=self.net.sde)     # after the optimizer moved the weights
        self._log_std_np = self.net.numpy_log_std()
        self.rng = np.random.default_rng([int(seed), 2])
        self.epsilon = 0.0
        self.steps = 0                  # environment steps (K per batched step)
        self.updates = 0
        self.next_episode = 0           # episodes done (set by the run for checkpoints)
        self.last_stats: dict[str, float] = {}
        self._rollout: list[tuple] = []
        self._episodes_in_rollout = 0
        self._pending: tuple[np.ndarray, np.ndarray] | None = None
        self._sde_noise: np.ndarray | None = None     # gSDE: each environment's noise matrix (K, features, d)
        self._sde_at: tuple[int, int] | None = None   # (update, rollout step) it was drawn at

    # ---------------------------------------------------------------- observations
    def features_numpy(self, obs) -> np.ndarray:
        """``(B, n_in)`` float32 inputs as numpy (acting's forward pass runs in numpy)."""
        if self._table_np is not None:
            return self._table_np[np.asarray(obs, dtype=np.int64).reshape(-1)]
        return np.asarray(obs, dtype=np.float32).reshape(-1, self.n_in)

    def _env_actions(self, u: np.ndarray) -> np.ndarray:
        if not self.continuous:
            return u.astype(np.int64)
        if self.config.squash:
            return self._low + (np.tanh(u) + 1.0) * 0.5 * (self._high - self._low)
        return np.clip(u, self._low, self._high)

    # ---------------------------------------------------------------- acting
    def act_batch(self, obs, greedy: bool = False) -> np.ndarray:
        """Actions for a batch of observations: sampled (and remembered for :meth:`observe_batch`),
        or the policy's mode with ``greedy``.
        """
        x = self.features_numpy(obs)
        if self.net.sde:
            h, out = self._policy_np(x)
            mean = out.astype(np.float64)
            if greedy:
                return self._env_actions(mean)
            noise = self._sde_matrices()
            u = mean + (np.einsum("bj,bji->bi", h, noise) if len(h) == len(noise) else h @ noise[0])
            self._pending = (x, u)
            return self._env_actions(u)
        out = self._policy_np(x)
        if self.continuous:
            n = self.actions.dim
            if self._log_std_np is None:
                mean, log_std = out[:, :n], np.clip(out[:, n:], LOG_STD_MIN, LOG_STD_MAX)
            else:
                mean, log_std = out, np.clip(self._log_std_np, LOG_STD_MIN, LOG_STD_MAX)
            mean = mean.astype(np.float64)
            if greedy:
                return self._env_actions(mean)
            u = sample_gaussian(mean, np.broadcast_to(np.exp(log_std.astype(np.float64)), mean.shape), self.rng)
        else:
            logits = out.astype(np.float64)
            if greedy:
                return np.argmax(logits, axis=-1)
            u = sample_categorical(logits, self.rng)
        self._pending = (x, u)
        return self._env_actions(u)

    def _sde_matrices(self) -> np.ndarray:
        """The gSDE noise matrices, drawn anew (``W[k, j, i] ~ N(0, σ[j, i]²)`` from the agent's generator) at
        the start of each rollout and every ``sde_sample_freq`` steps into it, as SB3's ``reset_noise``.
        A batch of other than K observations shares the first environment's matrix.
        """
        t, freq = len(self._rollout), self.config.sde_sample_freq
        at = (self.updates, t)
        if self._sde_noise is None or (t == 0 or freq > 0 and t % freq == 0) and self._sde_at != at:
            std = np.exp(np.clip(self._log_std_np.astype(np.float64), LOG_STD_MIN, LOG_STD_MAX))
            self._sde_noise = std * self.rng.standard_normal((self.K, *std.shape))
            self._sde_at = at
        return self._sde_noise

    def greedy_obs(self, obs) -> np.ndarray:
        """The greedy actions of a batch of observations (the arena's evaluation calls this)."""
        return self.act_batch(obs, greedy=True)

    def observe_batch(self, rewards, next_obs, terminated, truncated) -> bool:
        """Store the step that followed :meth:`act_batch`; update when the rollout is due.

        Returns whether an update ran.
        """
        if self._pending is None:
            raise RuntimeError("observe_batch without act_batch: the step's actions are unknown")
        x, u = self._pending
        self._pending = None
        term = np.asarray(terminated, dtype=bool).reshape(-1)
        trunc = np.asarray(truncated, dtype=bool).reshape(-1)
        self._rollout.append((x, u, np.asarray(rewards, dtype=np.float64).reshape(-1), term, trunc,
                              self.features_numpy(next_obs)))
        self.steps += len(term)
        self._episodes_in_rollout += int(np.count_nonzero(term | trunc))
        c = self.config
        due = (self._episodes_in_rollout >= c.episodes_per_update if c.algo == "reinforce"
               else len(self._rollout) >= c.n_steps)
        if due:
            self.update()
        return due

    def q_values(self) -> np.ndarray | None:
        """The softmax policy's logits of every state ``(n_states, n_actions)``: its greedy policy
        follows their argmax (what the scorer checks).  None without a state table.
        """
        if self.table is None or self.continuous:
            return None
        with torch.no_grad():
            return self.net.policy(self.table).double().numpy()

    def values(self) -> np.ndarray | None:
        """The critic's ``V(s)`` of every state, or None without a state table."""
        if self.table is None:
            return None
        with torch.no_grad():
            return self.net.value(self.table).double().numpy()

    # ---------------------------------------------------------------- learning
    def _log_prob_entropy(self, out: torch.Tensor, u: torch.Tensor, entropy: bool = True,
                          features: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor | None]:
        if not self.continuous:
            return categorical_log_prob(out, u), categorical_entropy(out) if entropy else None
        mean, log_std = self.net.gaussian(out, features)
        logp = gaussian_log_prob(mean, log_std, u)
        if self.config.squash:
            logp = logp - tanh_log_det(u)
        return logp, gaussian_entropy(log_std, logp.shape) if entropy else None

    def _progress(self) -> float:
        total = self.config.total_steps
        return min(1.0, self.steps / float(total)) if total else 0.0

    def update(self) -> None:
        """The algorithm's gradient steps over the rollout held; then the rollout is emptied."""
        c = self.config
        if not self._rollout:
            return
        T = len(self._rollout)
        x = torch.from_numpy(np.concatenate([step[0] for step in self._rollout]))
        u_np = np.concatenate([step[1] for step in self._rollout])
        u = torch.as_tensor(u_np, dtype=torch.float32 if self.continuous else torch.int64)
        rewards = np.stack([step[2] for step in self._rollout])
        term = np.stack([step[3] for step in self._rollout])
        trunc = np.stack([step[4] for step in self._rollout])
        x2 = torch.from_numpy(np.concatenate([step[5] for step in self._rollout]))
        K = rewards.shape[1]
        sde = self.net.sde
        with torch.no_grad():
            out, v, feats = self.net.forward_features(x)
            nv = self.net.value(x2)
            old_logp, _ = self._log_prob_entropy(out, u, entropy=False, features=feats if sde else None)
        old_v = v.double().numpy().reshape(T, K)
        adv = gae(rewards, old_v, nv.double().numpy().reshape(T, K), term, trunc, c.gamma, c.gae_lambda)
        ret = torch.as_tensor((adv + old_v).reshape(-1), dtype=torch.float32)
        adv_t = torch.as_tensor(adv.reshape(-1), dtype=torch.float32)
        old_v_t = v
        progress = self._progress()
        lr = c.lr * (1.0 - progress) if c.lr_schedule == "linear" else c.lr
        self.optimizer.lr = lr
        clip = c.clip_range * (1.0 - progress) if c.clip_schedule == "linear" else c.clip_range
        n = T * K
        ppo = c.algo == "ppo"
        epochs = c.epochs if ppo else 1
        size = min(int(c.batch_size), n) if ppo else n
        whole = size >= n       # one minibatch: the rollout as it is (a mean does not depend on the order)
        bonus = c.ent_coef > 0
        for _ in range(epochs):
            order = None if whole else self.rng.permutation(n)
            for start in range(0, n, size):
                if order is None:
                    xb, ub, ab, rb, olp, ov = x, u, adv_t, ret, old_logp, old_v_t
                else:
                    idx = torch.from_numpy(order[start:start + size])
                    xb, ub, ab, rb, olp, ov = x[idx], u[idx], adv_t[idx], ret[idx], old_logp[idx], old_v_t[idx]
                if sde:
                    out_b, v_b, f_b = self.net.forward_features(xb)
                else:
                    (out_b, v_b), f_b = self.net(xb), None
                logp, ent = self._log_prob_entropy(out_b, ub, entropy=bonus, features=f_b)
                if c.normalize_advantage and len(ab) > 1:
                    ab = (ab - ab.mean()) / (ab.std() + 1e-8)
                if ppo:
                    log_ratio = logp - olp
                    pg_loss = clipped_surrogate(log_ratio, ab, clip)
                else:
                    pg_loss = vanilla_policy_loss(logp, ab)
                v_loss = value_loss(v_b, rb, ov, c.clip_range_vf) if ppo and c.clip_range_vf is not None \
                    else value_loss(v_b, rb)
                loss = pg_loss + c.vf_coef * v_loss
                if bonus:
                    loss = loss - c.ent_coef * ent.mean()
                self.optimizer.zero_grad()
                loss.backward()
                if c.max_grad_norm is not None:
                    self.optimizer.clip_grad_norm(c.max_grad_norm)
                self.optimizer.step()
        with torch.no_grad():           # diagnostics of the last minibatch (before its step)
            if ent is None:
                _, ent = self._log_prob_entropy(out_b.detach(), ub, entropy=True, features=f_b)
            self.last_stats = {"loss": loss.item(), "policy_loss": pg_loss.item(), "value_loss": v_loss.item(),
                               "entropy": ent.mean().item(), "lr": lr}
            if ppo:
                ratio = log_ratio.exp()
                self.last_stats.update(approx_kl=((ratio - 1.0) - log_ratio).mean().item(),
                                       clip_fraction=((ratio - 1.0).abs() > clip).float().mean().item(),
                                       clip_range=clip)
        self.updates += 1
        self._rollout.clear()
        self._episodes_in_rollout = 0

    def stats(self) -> dict[str, Any]:
        """Figures for the run's summary: updates, steps and the last update's losses."""
        return {"updates": self.updates, "env_steps": self.steps,
                **{k: round(v, 6) for k, v in self.last_stats.items()}}

    # ---------------------------------------------------------------- persistence
    def state_dict(self) -> dict[str, Any]:
        rollout = [[torch.as_tensor(np.asarray(part)) for part in step] for step in self._rollout]
        return {"format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION, "config": self.config.to_dict(),
                "n_in": self.n_in, "actions": {"n": self.actions.n, "low": self.actions.low,
                                               "high": self.actions.high},
                "network": self.net.state_dict(), "optimizer": self.optimizer.state_dict(),
                "steps": self.steps, "updates": self.updates, "next_episode": self.next_episode,
                "episodes_in_rollout": self._episodes_in_rollout, "rollout": rollout,
                "rng": json.dumps(self.rng.bit_generator.state), "last_stats": dict(self.last_stats),
                **({} if self._sde_noise is None else {"sde_noise": torch.as_tensor(self._sde_noise),
                                                       "sde_at": list(self._sde_at or (-1, -1))})}

    def save(self, path: str | Path) -> None:
        """Write the weights, optimizer, counters, rollout and generator state (atomic; no pickled objects)."""
        with atomic_open(path, "wb") as fh:
            torch.save(self.state_dict(), fh)

    def load(self, path: str | Path) -> None:
        """Restore a checkpoint written by :meth:`save` (``weights_only``: never unpickles objects)."""
        self.load_state(read_pg_checkpoint(path), path)

    def load_state(self, state: dict[str, Any], path: str = "checkpoint") -> None:
        """Restore a state read from a checkpoint or made by :meth:`state_dict` (``path``: where it came
        from, for errors).
        """
        if int(state.get("n_in", -1)) != self.n_in or state.get("actions", {}).get("n") != self.actions.n:
            raise ConfigError(f"checkpoint {str(path)!r} is for another world: {state.get('n_in')} inputs, "
                              f"{state.get('actions')}; this one has {self.n_in} inputs, {self.actions}")
        from ..dqn.agent import fitting

        with fitting(str(path)):
            self.net.load_state_dict(state["network"])
            self.optimizer.load_state_dict(state["optimizer"])
            self._rollout = [tuple(part.numpy() for part in step) for step in state.get("rollout", [])]
            if "rng" in state:
                set_generator_state(self.rng, state_of_text(state["rng"]))
        self.steps = int(state.get("steps", 0))
        self.updates = int(state.get("updates", 0))
        self.next_episode = int(state.get("next_episode", 0))
        self._episodes_in_rollout = int(state.get("episodes_in_rollout", 0))
        noise = state.get("sde_noise")
        self._sde_noise = None if noise is None or not self.net.sde else noise.double().numpy().copy()
        self._sde_at = tuple(int(v) for v in state["sde_at"]) if self._sde_noise is not None else None
        self.last_stats = {str(k): float(v) for k, v in state.get("last_stats", {}).items()
                           if isinstance(v, (int, float)) and not isinstance(v, bool)}

    # -- a run's checkpoint: the agent and the world's generator between two episodes
    CHECKPOINT = "checkpoint.pt"

    def save_run_checkpoint(self, path: str | Path, world_rng: dict | None, episodes_done: int) -> None:
        """Write :meth:`save`'s state plus the episodes done and the world generator's state (atomic)."""
        state = self.state_dict()
        state["episodes_done"] = int(episodes_done)
        if world_rng is not None:
            state["world_rng"] = json.dumps(world_rng)
        with atomic_open(path, "wb") as fh:
            torch.save(state, fh)

    def load_run_checkpoint(self, path: str | Path) -> tuple[int, dict | None]:
        """Restore a :meth:`save_run_checkpoint` file; ``(episodes done, the world generator's state)``."""
        state = read_pg_checkpoint(path)
        if "episodes_done" not in state:
            raise ConfigError(f"checkpoint {str(path)!r} is a policy, not a run checkpoint")
        from ..dqn.agent import world_state

        self.load_state(state, path)
        return int(state["episodes_done"]), world_state(state, str(path))


def read_pg_checkpoint(path: str | Path) -> dict[str, Any]:
    """Read a policy-gradient checkpoint safely (``weights_only``); ConfigError if it is not one."""
    from ..dqn.agent import read_torch_checkpoint

    return read_torch_checkpoint(path, {CHECKPOINT_FORMAT: (CHECKPOINT_VERSION, CHECKPOINT_FIELDS)}, "policy")
