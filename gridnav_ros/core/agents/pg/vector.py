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

"""K environments stepped together, driven by a :class:`~.agent.PolicyAgent`: A2C and PPO's loop.

:func:`train_vector` takes any *pool* with

* ``num_envs``;
* ``reset() -> obs`` (K observations);
* ``step(actions) -> (obs, rewards, terminated, truncated, final_obs, successes)``: ``obs`` are
  the observations to act on next (already reset where an episode ended), ``final_obs`` those
  the step reached (the last observation of an ended episode: truncated episodes bootstrap
  from it), ``successes`` whether each ended episode counts as a success;

(:class:`gridnav_ros.gym.pool.EnvPool` over Gymnasium environments is one; a pool may name
``success_end`` and ``failure_end``, the :class:`~gridnav_ros.core.records.metrics.EpisodeEnd` of its
successful and terminated episodes, default goal and hole) and emits one
:class:`~gridnav_ros.core.records.metrics.EpisodeRecord` per finished episode, in the order they
finish (by environment index within a step).  An episode's ``wall_time_s`` is the time since
the previous episode ended (episodes overlap), so the records' times add up to the run's.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from ...records.metrics import EpisodeEnd, EpisodeRecord


def train_vector(pool, agent, *, episodes: int | None = None, steps: int | None = None,
                 callback: Callable[[EpisodeRecord], None] | None = None,
                 stop: Callable[[], bool] | None = None, start_episode: int = 0,
                 learn: bool = True, greedy: bool = False) -> int:
    """Run until ``episodes`` episodes have finished, or ``steps`` environment steps were taken,
    or ``stop()`` says so (checked after every step); returns the episodes finished.

    ``learn=False`` only acts (an evaluation); ``greedy`` acts by the policy's mode.
    """
    if episodes is None and steps is None and stop is None:
        raise ValueError("train_vector needs episodes, steps or stop")
    K = int(pool.num_envs)
    failure = getattr(pool, "failure_end", EpisodeEnd.HOLE)     # how a terminated, unsuccessful episode ended
    success_end = getattr(pool, "success_end", EpisodeEnd.GOAL)  # and a successful one
    obs = pool.reset()
    ret = np.zeros(K)
    length = np.zeros(K, dtype=np.int64)
    last_end = time.perf_counter()
    done_eps = 0
    taken = 0
    while True:
        actions = agent.act_batch(obs, greedy=greedy)
        obs, rewards, term, trunc, final, success = pool.step(actions)
        if learn and not greedy:
            agent.observe_batch(rewards, final, term, trunc)
        ret += rewards
        length += 1
        taken += K
        ended = np.flatnonzero(term | trunc)
        now = time.perf_counter()
        for k in ended:
            done_eps += 1
            ok = bool(success[k])
            end = success_end if ok else failure if term[k] else EpisodeEnd.TRUNCATED
            hit = int(failure is EpisodeEnd.COLLISION and bool(term[k]))
            rec = EpisodeRecord(start_episode + done_eps, int(length[k]), float(ret[k]), ok, hit,
                                float(agent.epsilon), now - last_end, end=end)
            ret[k], length[k], last_end = 0.0, 0, now
            if callback is not None:
                callback(rec)
            if episodes is not None and done_eps >= episodes:
                return done_eps
        if steps is not None and taken >= steps or stop is not None and stop():
            return done_eps
