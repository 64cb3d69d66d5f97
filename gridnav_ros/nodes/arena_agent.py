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

"""The arena agent as a pure controller (no rclpy): what ``agent_node`` runs with ``world: arena``.

The learner is the headless one -- :class:`~gridnav_ros.core.training.learners.ObservationLearner`
over ``arena_agent(cfg, cfg.arena_config)`` with one arena -- and the calls are the training loop's
(:func:`~gridnav_ros.core.training.loop.run`), in its order, with its episode tally
(:class:`~gridnav_ros.core.training.loop.EpisodeTally`), so a lock-step run repeats
``gridnav train --world arena --envs 1`` episode for episode.

What the agent sees (:mod:`gridnav_ros.nodes.arena_sim` has the interfaces): one
*state* per stamp -- /odom, /bumper (its stamp: the contact frame, else the state's),
and /scan (obs ``scan``) or ``frame_skip`` images (obs ``pixels``).
:class:`ArenaObservation` rebuilds the core's observation from them exactly as
``VecArena.observe`` builds it (the last ``stack`` scans normalised, newest first, then
the position / size; or the step's frames), and
:func:`~gridnav_ros.core.arena.config.step_outcome` the reward, termination and truncation
from the stamps and the agent's own step count.

Lock-step: after ``/reset_world`` the start state (the newest state after the answer)
begins an episode; each complete state newer than the last answers the command sent
from the previous one (stamped commands copy the state's stamp, so a command sent again
is never a second step).  An ended episode is published on ``agent/episode_result`` and
the next begins with a reset; after ``episodes`` the n-step windows are flushed and the
policy saved (``policy.pt``).  The reset client, the resend and the policy file are the
grid agent's (:mod:`.episode`, :mod:`.persistence`), as are its phases and its node.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from ..core.arena.config import ArenaConfig, remaining_time, step_outcome
from ..core.records.metrics import EpisodeEnd
from ..core.training.factory import arena_agent
from ..core.training.learners import ObservationLearner
from ..core.training.loop import EpisodeTally
from ..core.worlds.rewards import Event
from ..core.training.config import TrainConfig
from ..core.base.errors import ConfigError
from .arena_sim import action_velocity, ns_frames, to_pixels
from .episode import LearnerFinish, LockstepStates, Phase, StateMsgs, result_line
from .persistence import PolicyStore


def arena_agent_config(p: dict[str, Any]) -> TrainConfig:
    """agent_node's training config in an arena world (one arena; checked before ROS starts)."""
    from .params import train_config

    cfg = train_config(p)
    if p["algorithm"] != "dqn":
        raise ConfigError(f"parameter algorithm={p['algorithm']!r}: the arena agent is a DQN (algorithm: dqn)")
    if p["mode"] != "train":
        raise ConfigError("parameter mode=eval is not available in the arena worlds yet (train only)")
    if p["stepping"] != "lockstep":
        raise ConfigError("parameter stepping=realtime: the arena agent runs in lockstep only (sim_node "
                          "itself runs realtime)")
    config = cfg.arena_config
    if config.obs == "state":
        raise ConfigError("parameter obs=state has no ROS interface (the obstacles' true state): use scan or pixels")
    return dataclasses.replace(cfg, num_envs=1)


class ArenaObservation:
    """The core's observation of one arena, rebuilt from the messages (see the module docstring)."""

    def __init__(self, config: ArenaConfig, scale: float) -> None:
        self.config = config
        self.scale = float(scale)
        self.range_max = np.float32(config.max_range * scale)
        self.scans = np.zeros((config.stack, config.beams), dtype=np.float32)

    def normalised(self, ranges_m) -> np.ndarray:
        r = np.asarray(ranges_m, dtype=np.float32)
        if r.shape != (self.config.beams,):
            raise ConfigError(f"/scan has {r.size} ranges, the arena's beams are {self.config.beams}")
        return r / self.range_max

    def build(self, x_m: float, y_m: float, ranges_m=None, frames=None, reset: bool = False,
              t: int = 0) -> np.ndarray:
        """The observation of a state; ``t``: its frame, counted from the episode's start."""
        c = self.config
        if c.obs == "pixels":
            return np.stack([np.asarray(f, dtype=np.uint8) for f in frames])
        scan = self.normalised(ranges_m)
        if reset:
            self.scans[:] = scan
        else:
            self.scans = np.roll(self.scans, 1, axis=0)
            self.scans[0] = scan
        pos = (np.array(to_pixels(x_m, y_m, c, self.scale)) / c.size).astype(np.float32)
        parts = [self.scans.reshape(-1), pos]
        if c.time_feature:
            parts.append(remaining_time([t], c.max_frames))
        return np.concatenate(parts)


class ArenaAgentController(LearnerFinish, LockstepStates):
    """The arena learner and its episode loop (see the module docstring); ``port``: an
    :class:`~gridnav_ros.nodes.episode.AgentPort`.  Phases: WAITING (for the reset service and
    the simulator), RESETTING (the start state after the reset begins the episode), RUNNING, DONE.
    """

    def __init__(self, params: dict[str, Any], cfg: TrainConfig, port) -> None:
        super().__init__(params, port)
        self.cfg = cfg
        self.config = cfg.arena_config
        self.scale = params["arena_scale"]
        self.agent = arena_agent(cfg, self.config)
        self.learner = ObservationLearner(self.agent, 1)
        self.tally = EpisodeTally(1, survival=True)
        self.episode_t0 = time.perf_counter()
        self.obs = ArenaObservation(self.config, self.scale)
        self.started = False
        self.episode_start_ns = 0
        self.steps = 0
        self.store = PolicyStore(params, cfg, port)

    # ----------------------------------------------------------- messages
    def on_image(self, stamp_ns: int, frame: np.ndarray, now: float) -> None:
        if stamp_ns > self.last_ns:
            self._state(stamp_ns).frames.append(frame)
            self._check(now)

    def on_run_dir(self, path: str) -> None:
        self.store.on_run_dir(path)

    def _sensed(self, stamp_ns: int, st: StateMsgs) -> bool:
        if self.config.obs == "pixels":
            return len(st.frames) >= self.config.frame_skip
        return st.scan is not None

    # ------------------------------------------------------------ episodes
    def _observation(self, st: StateMsgs, reset: bool, t: int) -> np.ndarray:
        return self.obs.build(st.odom[0], st.odom[1], st.scan, st.frames[:self.config.frame_skip], reset, t)

    def _begin(self, stamp_ns: int, st: StateMsgs, now: float) -> None:
        obs = self._observation(st, True, 0)[None]
        self.learner.start(obs)             # one arena: its new episode's first observation
        self.started = True
        self.tally.begin(0, {"x": st.odom[0], "y": st.odom[1]})
        self.episode_t0 = time.perf_counter()
        self.episode_start_ns = stamp_ns
        self.steps = 0
        self.phase = Phase.RUNNING
        self._act(st, now)

    def _act(self, st: StateMsgs, now: float) -> None:
        action = int(self.learner.act()[0])
        vx, vy = action_velocity(action, self.config, self.scale)
        self.sender.send((vx, vy, 0.0), st.stamp, now)

    def _stepped(self, stamp_ns: int, st: StateMsgs, bumper, now: float) -> None:
        c = self.config
        start = self.steps * c.frame_skip
        end = start + c.frame_skip
        contact = ns_frames(bumper[0] - self.episode_start_ns, c.dt) if bumper[1] else None
        reward, terminated, truncated = step_outcome(c, start, end, contact)
        obs = self._observation(st, False, contact if terminated else end)[None]
        r, term, trunc = np.array([reward]), np.array([terminated]), np.array([truncated])
        self.learner.feedback(obs, obs, r, term, trunc)
        event = Event.COLLISION if terminated else Event.MOVE
        self.tally.add(r, [event])
        self.steps += 1
        if not (terminated or truncated):
            self._act(st, now)
            return
        self._end_episode(event, terminated, contact if terminated else end, stamp_ns, now)

    def _end_episode(self, event: int, terminated: bool, frames: int, stamp_ns: int, now: float,
                     end: EpisodeEnd | None = None) -> None:
        """Record the episode that ended (``end``: stopped early), then reset for the next or finish."""
        self.episode += 1
        rec = self.tally.record(0, self.episode, event, terminated, self.learner.epsilon(0),
                                time.perf_counter() - self.episode_t0, extra={"arena": 0, "frames": frames},
                                sim_time_s=(stamp_ns - self.episode_start_ns) / 1e9, time=time.time())
        if end is not None:
            rec.end, rec.success = end, False
        self.port.publish_result(self.result_json(rec))
        if self.episode >= self.p["episodes"]:
            self.learner.finish(self.episode)
            self.phase = Phase.DONE
            self.port.log("info", f"finished {self.episode} episodes")
            if not self.store.defer(now):      # (deferred: a trainer may not have announced its run folder)
                self.save()
        else:
            self._request_reset(now)

    def result_json(self, rec) -> str:
        return result_line(rec, self.p, stepping=self.p["stepping"], obs=self.config.obs,
                           step_cap=self.config.max_steps, session=self.session)

    # --------------------------------------------------------------- resets
    def on_tick(self, now: float) -> None:
        """The steady-clock timer: a deferred save, then :meth:`LockstepStates.on_tick`."""
        if self.store.due(now):
            self.save()
        super().on_tick(now)

    def _lost(self, now: float) -> None:
        self.agent.buffer.flush(0)          # the episode in flight is recorded as stopped, as the grid's
        self._end_episode(Event.MOVE, False, self.steps * self.config.frame_skip, self.last_ns, now,
                          EpisodeEnd.STOPPED)


__all__ = ["ArenaAgentController", "ArenaObservation", "arena_agent_config"]
