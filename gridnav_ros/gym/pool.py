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

"""K Gymnasium environments in one process, reset in the same step an episode ends.

:class:`EnvPool` is the pool :func:`gridnav_ros.core.agents.pg.vector.train_vector` drives: K
``gymnasium.make`` environments (what SB3's ``DummyVecEnv`` holds), environment ``k``
seeded ``seed + k`` at the first reset and continuing its own generator afterwards.
It returns the last observation of an ended episode beside the first of the next one
(Gymnasium's own vector envs either reset one step later -- ``CartPoleVectorEnv`` --
or copy every observation and merge every info dict, which costs more than
CartPole's physics).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from ..core.base.errors import ConfigError
from .adapter import gym_spec, make_env, parse_success


class EnvPool:
    """``num_envs`` copies of Gymnasium environment ``env_id``."""

    def __init__(self, env_id: str, num_envs: int, seed: int = 0, max_steps: int | None = None,
                 success: str | None = None, **env_kwargs: Any) -> None:
        bare, spec = gym_spec(env_id, max_steps)
        kwargs = dict(env_kwargs)
        if max_steps is not None:
            kwargs["max_episode_steps"] = int(max_steps)
        self.name = env_id
        self.num_envs = int(num_envs)
        self.envs = [make_env(bare, kwargs) for _ in range(self.num_envs)]
        self.max_steps = spec.max_episode_steps if max_steps is None else int(max_steps)
        self.rule = parse_success(success, bare)
        env = self.envs[0]
        self.observation_space = env.observation_space
        self.action_space = env.action_space
        if isinstance(self.observation_space, spaces.Discrete):
            self.n_states = int(self.observation_space.n)
            self._offset = int(getattr(self.observation_space, "start", 0))
            self.obs_dim = None
        elif isinstance(self.observation_space, spaces.Box):
            self.n_states = None
            self.obs_dim = int(np.prod(self.observation_space.shape))
        else:
            raise ConfigError(f"environment {env_id!r} has observation space {self.observation_space}; "
                              "policy agents take Box or Discrete observations")
        if not isinstance(self.action_space, (spaces.Discrete, spaces.Box)):
            raise ConfigError(f"environment {env_id!r} has action space {self.action_space}; "
                              "policy agents take Discrete or Box actions")
        self._seed = int(seed)
        for k, e in enumerate(self.envs):
            e.action_space.seed(self._seed + k)

    @property
    def continuous(self) -> bool:
        return isinstance(self.action_space, spaces.Box)

    def _obs(self, obs) -> np.ndarray:
        if self.obs_dim is None:
            return np.int64(int(obs) - self._offset)
        return np.asarray(obs, dtype=np.float32).reshape(-1)

    def reset(self) -> np.ndarray:
        seed, self._seed = self._seed, None
        return np.stack([self._obs(e.reset(seed=None if seed is None else seed + k)[0])
                         for k, e in enumerate(self.envs)])

    def step(self, actions):
        K = self.num_envs
        obs = []
        final = []
        rewards = np.empty(K)
        term = np.zeros(K, dtype=bool)
        trunc = np.zeros(K, dtype=bool)
        success = np.zeros(K, dtype=bool)
        discrete = not self.continuous
        for k, e in enumerate(self.envs):
            a = int(actions[k]) if discrete else np.asarray(actions[k], dtype=np.float32)
            o, r, te, tr, _ = e.step(a)
            o = self._obs(o)
            rewards[k], term[k], trunc[k] = r, te, tr
            final.append(o)
            if te or tr:
                success[k] = self.rule.success(float(r), bool(te), bool(tr))
                o = self._obs(e.reset()[0])
            obs.append(o)
        return np.stack(obs), rewards, term, trunc, np.stack(final), success

    def close(self) -> None:
        for e in self.envs:
            e.close()
