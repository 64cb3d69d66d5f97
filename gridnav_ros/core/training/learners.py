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

"""The agent's side of the training loop: one protocol over a pool's K environments, for every agent.

:func:`~gridnav_ros.core.training.loop.run` (and the ROS ``agent_node``, which is driven by
odometry instead of a pool) makes these calls, in this order::

    learner.start(obs, episodes)      # the K first observations; the 0-based episode each env begins
    a = learner.act()                 # the K actions for the current observations
    learner.feedback(obs, final_obs, rewards, terminated, truncated)   # learn from the step
    learner.restart(mask, episodes)   # the envs in mask began new episodes (their first obs came with obs)
    learner.finish(episodes_done)     # the run ends: steps still pending in n-step windows are stored

One learner per kind of agent, each making the calls its agent was written for:

* :class:`StepLearner` -- the one-environment protocol of the tabular agents, the DQN over integer
  states and the tabular actor-critic (``begin_episode``, ``act``, ``observe``); K > 1 for the DQN
  only, with one batched forward pass per step (seed 004's parallel actors);
* :class:`BatchLearner` -- the policy agents (``act_batch``, ``observe_batch``);
* :class:`ObservationLearner` -- the DQN over observation vectors or frames (the arena's, a Box
  Gymnasium environment's): each observation stored once, ε linear in transitions;
* :class:`RandomLearner` -- uniform random actions for K environments at once (no agent).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..base.errors import ConfigError


class StepLearner:
    """An agent of the one-environment protocol over ``num_envs`` environments.

    ``learn=False`` only acts (the agent node's eval mode).
    """

    def __init__(self, agent, num_envs: int = 1, learn: bool = True) -> None:
        self.agent = agent
        self.num_envs = int(num_envs)
        self.learn = bool(learn)
        if self.num_envs > 1 and not hasattr(agent, "act_batch"):
            raise ConfigError(f"{type(agent).__name__} learns in one environment at a time, not {self.num_envs}")
        self._eps = np.zeros(self.num_envs)
        self._obs = None
        self._actions = None

    def _begin(self, k: int, episode: int) -> None:
        if self.num_envs == 1:
            self.agent.begin_episode(int(episode))
        else:
            self.agent.begin_episode(int(episode), actor=k)
        self._eps[k] = float(self.agent.epsilon)

    def start(self, obs, episodes) -> None:
        self._obs = obs
        for k in range(self.num_envs):
            self._begin(k, episodes[k])

    def act(self) -> np.ndarray:
        if self.num_envs == 1:
            self._actions = np.array([self.agent.act(self._obs[0])])
        else:
            self._actions = self.agent.act_batch(self._obs, self._eps)
        return self._actions

    def feedback(self, obs, final_obs, rewards, terminated, truncated) -> None:
        if self.learn:
            s, a = self._obs, self._actions
            if self.num_envs == 1:
                self.agent.observe(s[0], int(a[0]), rewards[0], final_obs[0], bool(terminated[0]),
                                   bool(truncated[0]))
            else:
                for k in range(self.num_envs):
                    self.agent.observe(s[k], int(a[k]), rewards[k], final_obs[k], bool(terminated[k]),
                                       bool(truncated[k]), actor=k)
        self._obs = obs

    def restart(self, mask, episodes) -> None:
        for k in np.flatnonzero(mask):
            self._begin(int(k), episodes[k])

    def finish(self, episodes_done: int) -> None:
        """Steps of unfinished episodes still in the DQN's n-step windows are stored as truncated."""
        buffer = getattr(self.agent, "buffer", None)
        if self.learn and self.num_envs > 1 and buffer is not None:
            for k in range(self.num_envs):
                buffer.flush(k)

    def epsilon(self, k: int) -> float:
        return float(self._eps[k])


class BatchLearner:
    """A policy agent (:class:`~gridnav_ros.core.agents.pg.agent.PolicyAgent`) over K environments."""

    def __init__(self, agent, num_envs: int = 1, learn: bool = True) -> None:
        self.agent = agent
        self.num_envs = int(num_envs)
        self.learn = bool(learn)
        self._obs = None

    def start(self, obs, episodes) -> None:
        self._obs = obs

    def act(self) -> np.ndarray:
        return self.agent.act_batch(self._obs, greedy=not self.learn)

    def feedback(self, obs, final_obs, rewards, terminated, truncated) -> None:
        if self.learn:
            self.agent.observe_batch(rewards, final_obs, terminated, truncated)
        self._obs = obs

    def restart(self, mask, episodes) -> None:
        """Nothing to schedule: the policy explores by sampling."""

    def finish(self, episodes_done: int) -> None:
        self.agent.next_episode = max(self.agent.next_episode, int(episodes_done))

    def epsilon(self, k: int) -> float:
        return float(self.agent.epsilon)


class ObservationLearner:
    """The observation DQN (:class:`~gridnav_ros.core.agents.dqn.observations.ObservationDQNAgent`)
    over K environments: each observation goes into the agent's store once (its row is the state
    the replay keeps); ε follows the agent's schedule in transitions (or, without one, its episode
    schedule); an environment that terminated stores no next observation (its transition does not
    bootstrap).
    """

    def __init__(self, agent, num_envs: int = 1, learn: bool = True) -> None:
        self.agent = agent
        self.num_envs = int(num_envs)
        self.learn = bool(learn)
        self.rows = np.zeros(self.num_envs, dtype=np.int64)
        self.actions = np.zeros(self.num_envs, dtype=np.int64)
        self.eps = float(agent.epsilon)
        self._obs = None

    def _episode_epsilon(self, episode) -> None:
        """Without a schedule over transitions (``epsilon_decay_steps`` 0), ε follows the episodes:
        the schedule's value for the episode that began last (one ε for all K).
        """
        if episode is not None and self.agent.config.epsilon_decay_steps <= 0:
            self.agent.epsilon = self.agent.schedule(int(episode))

    def start(self, obs, episodes=None) -> None:
        for k in range(self.num_envs):
            self.agent.buffer.flush(k)      # steps of episodes a resumed run cut: stored as truncated
        self._obs = obs
        self.rows = self.agent.store.add(obs)
        self._episode_epsilon(None if episodes is None else episodes[-1])

    def act(self) -> np.ndarray:
        self.eps = self.agent.epsilon = self.agent.step_epsilon()
        self.actions = self.agent.act_batch(self.rows, self.eps)
        return self.actions

    def feedback(self, obs, final_obs, rewards, terminated, truncated) -> None:
        terminated, truncated = np.asarray(terminated, dtype=bool), np.asarray(truncated, dtype=bool)
        next_rows = self.rows.copy()
        live = ~terminated
        if live.any():
            next_rows[live] = self.agent.store.add(np.asarray(final_obs)[live])
        if self.learn:
            for k in range(self.num_envs):
                self.agent.observe(int(self.rows[k]), int(self.actions[k]), float(rewards[k]), int(next_rows[k]),
                                   bool(terminated[k]), bool(truncated[k]), actor=k)
        self.rows = next_rows
        self._obs = obs

    def restart(self, mask, episodes=None) -> None:
        mask = np.asarray(mask, dtype=bool)
        if mask.any():
            self.rows[mask] = self.agent.store.add(np.asarray(self._obs)[mask])
            self._episode_epsilon(None if episodes is None else np.asarray(episodes)[mask].max())

    def finish(self, episodes_done: int) -> None:
        for k in range(self.num_envs):
            self.agent.buffer.flush(k)
        self.agent.next_episode = max(self.agent.next_episode, int(episodes_done))

    def epsilon(self, k: int) -> float:
        return float(self.eps)


class RandomLearner:
    """Uniformly random actions for K environments, drawn together from ``rng`` (no learning)."""

    def __init__(self, num_envs: int, n_actions: int, rng: np.random.Generator) -> None:
        self.agent = None
        self.num_envs, self.n_actions, self.rng = int(num_envs), int(n_actions), rng

    def start(self, obs, episodes) -> None:
        """Nothing to remember."""

    def act(self) -> np.ndarray:
        return self.rng.integers(self.n_actions, size=self.num_envs)

    def feedback(self, obs, final_obs, rewards, terminated, truncated) -> None:
        """Nothing to learn."""

    def restart(self, mask, episodes) -> None:
        """Nothing to schedule."""

    def finish(self, episodes_done: int) -> None:
        """Nothing pending."""

    def epsilon(self, k: int) -> float:
        return 1.0


def make_learner(agent, num_envs: int = 1, learn: bool = True, rng: np.random.Generator | None = None,
                 n_actions: int | None = None) -> Any:
    """The learner that drives ``agent`` (None: uniform random actions from ``rng``) over K environments."""
    if agent is None:
        if rng is None or n_actions is None:
            raise ConfigError("random actions need a generator and the number of actions")
        return RandomLearner(num_envs, n_actions, rng)
    if hasattr(agent, "store") and hasattr(agent, "step_epsilon"):
        return ObservationLearner(agent, num_envs, learn)
    if hasattr(agent, "observe_batch"):
        return BatchLearner(agent, num_envs, learn)
    return StepLearner(agent, num_envs, learn)


__all__ = ["BatchLearner", "ObservationLearner", "RandomLearner", "StepLearner", "make_learner"]
