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

"""DQN on Box observations (CartPole): the core's DQN, fed through an observation ring.

The core's :class:`~gridnav_ros.core.agents.dqn.DQNAgent` learns over *integer*
states: its Q-network looks each state's features up in an encoding table,
and its replay buffer stores state numbers.  :class:`BoxDQNAgent` keeps that
machinery unchanged and makes the table an **observation ring**: every
observation the world returns is written into the next row of the table and
the agent sees that row's number as the state.  The replay buffer then
stores row numbers, and a sampled transition's features are exactly the
observations it was made of.  The ring holds ``2 · buffer_size + 2``
observations, so no transition still in the replay buffer points at an
overwritten row.

    world = BoxObservationRing(make_gym_world("CartPole-v1", seed=1), capacity)
    agent = BoxDQNAgent(world, {"hidden": [32, 32], "gamma": 0.95, ...}, seed=1)
    train(world, agent, episodes)               # the core's loop, unchanged

``q_values()`` of this agent is over ring rows, not states: there is no
table of states to score, so Box runs are not compared with an optimum.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from .agent import DQNAgent
from .presets import DQNConfig, make_config


class BoxObservationRing:
    """A world whose observations are vectors, seen as integer ring rows.

    Wraps a Box-observation :class:`~gridnav_ros.core.worlds.gym_env.GymWorld` (anything with
    ``reset``/``step`` returning float vectors): ``reset``/``step`` return
    the row where the observation was written.  :meth:`attach` points the
    rows at an agent's network tables.
    """

    def __init__(self, world, rows: int) -> None:
        self.world = world
        self.rows = int(rows)
        self.obs_dim = int(world.obs_dim)
        self.table = torch.zeros(self.rows, self.obs_dim)
        self._next = 0

    @property
    def n_states(self) -> int:
        return self.rows

    @property
    def n_actions(self) -> int:
        return int(self.world.n_actions)

    @property
    def max_steps(self):
        return self.world.max_steps

    def _store(self, obs) -> int:
        row = self._next
        self.table[row] = torch.as_tensor(np.asarray(obs, dtype=np.float32))
        self._next = (row + 1) % self.rows
        return row

    def reset(self, **kwargs):
        obs, info = self.world.reset(**kwargs)
        info["observation"] = obs
        return self._store(obs), info

    def step(self, action: int):
        obs, r, term, trunc, info = self.world.step(action)
        info["observation"] = obs
        return self._store(obs), r, term, trunc, info

    def reseed(self, seed: int | None) -> None:
        self.world.reseed(seed)

    def render(self):
        return self.world.render()

    def close(self) -> None:
        self.world.close()


class BoxDQNAgent(DQNAgent):
    """:class:`~gridnav_ros.core.agents.dqn.DQNAgent` over a :class:`BoxObservationRing`'s rows.

    ``options`` are the core's DQN options (:mod:`gridnav_ros.core.agents.dqn.presets`);
    ``encoding`` is ignored (the observation is the input).  Use
    :func:`box_ring_rows` to size the ring for the buffer.
    """

    def __init__(self, ring: BoxObservationRing, options: DQNConfig | dict | None = None, *,
                 seed: int = 0) -> None:
        self.ring = ring
        config = options if isinstance(options, DQNConfig) else make_config(dict(options or {}))
        super().__init__(ring.rows, ring.n_actions, config, world=None, seed=seed)

    def _encoding_table(self) -> np.ndarray:
        """A zero table of the ring's shape: :meth:`_build` then points both networks at the
        ring's own (shared, mutable) tensor (the one-hot table of the ring's rows would be rows²).
        """
        return np.zeros((self.ring.rows, self.ring.obs_dim), dtype=np.float32)

    def _build(self) -> None:
        super()._build()
        for net in (self.online, self.target):
            net.input.table = self.ring.table            # rows = observations, shared

    def q_of(self, observations) -> np.ndarray:
        """Q-values ``(B, n_actions)`` of raw observation vectors."""
        x = torch.as_tensor(np.asarray(observations, dtype=np.float32)).reshape(-1, self.ring.obs_dim)
        with torch.inference_mode():
            return self.online.forward_features(x).double().numpy()

    def greedy_obs(self, observations) -> np.ndarray:
        """The greedy actions of raw observation vectors (an evaluation's)."""
        return np.argmax(self.q_of(observations), axis=1)

    def save(self, path, include_replay: bool = False) -> None:
        """The weights, optimizer, counters and generators; never the replay, whose rows name ring
        observations that are not saved (a resumed run refills its buffer, as the arena's DQN does).
        """
        super().save(path, include_replay=False)


def box_ring_rows(options: dict[str, Any] | DQNConfig) -> int:
    """Ring rows enough for the replay buffer of ``options`` (2 · buffer_size + n_step + 2)."""
    c = options if isinstance(options, DQNConfig) else make_config(dict(options))
    return 2 * int(c.buffer_size) + int(c.n_step) + 2


def make_box_dqn(world, options: dict[str, Any] | DQNConfig | None = None, seed: int = 0):
    """``(ring_world, agent)`` for DQN on a Box-observation world (e.g. CartPole's ``GymWorld``); ``options``:
    DQN options or a config (a TrainConfig's ``dqn_config``).
    """
    config = options if isinstance(options, DQNConfig) else make_config(dict(options or {}))
    ring = BoxObservationRing(world, box_ring_rows(config))
    return ring, BoxDQNAgent(ring, config, seed=seed)
