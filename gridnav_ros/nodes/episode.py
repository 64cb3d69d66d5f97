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


"""An agent node's episodes, for the grid, arena and nav agents (no rclpy).

Their :class:`Phase` (the controllers' state machine), what a controller asks of its node
(:class:`AgentPort`), the :class:`ObservedPose` it is given, how an episode starts -- the
``/reset_world`` client, :class:`ResetClient` -- and steps in lock-step (:class:`LockstepSender`),
and its ``agent/episode_result`` message (:func:`result_line`).  ``now`` is steady seconds.

One episode driven by observations instead of a pool's step: :class:`ObservedEpisode` drives
the training loop's own learner (:func:`~gridnav_ros.core.training.learners.make_learner`) and
keeps the loop's episode tally (:class:`~gridnav_ros.core.training.loop.EpisodeTally`), making the calls of
:func:`gridnav_ros.core.training.loop.run` in the same order::

    learner.start([s], [episode]); a = learner.act()
    loop: (robot moves) s2 observed -> r, terminated from the world model
          learner.feedback([s2], [s2], [r], [terminated], [truncated]); a = learner.act()

so with the same agent seed and the same observed states it produces the same
actions, updates and records as a headless run.  Truncation follows the
world's rule: not terminated and ``steps >= max_steps``.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import os
import time
from dataclasses import dataclass
from typing import Any, Mapping, Protocol

import numpy as np

from ..core.records.metrics import EpisodeEnd, EpisodeRecord
from ..core.training.learners import make_learner
from ..core.training.loop import EpisodeTally, episode_end
from .robots import MapFrame, Velocity
from .worlds import OutcomeTable

RESET_RETRY_S = 0.2
RESET_ANSWER_S = 2.0        # a reset call unanswered this long is made again
LOCKSTEP_RESEND_S = 0.25    # lock-step, stamped: a command unanswered this long is sent again
LOCKSTEP_LOST_FACTOR = 2.0  # lock-step: no state for this many odom_timeouts: the simulator is lost


class Phase(enum.Enum):
    """What the agent is doing."""

    WAITING = "waiting for /map and /goal_pose"
    DISCOVERING = "looking for the reset service and the simulator"
    RESETTING = "resetting the world"
    RUNNING = "running an episode"
    WAIT_GOAL = "waiting for a new /goal_pose"
    RETURNING = "driving to the start cell"
    DONE = "done"


class AgentPort(Protocol):
    """What a controller asks of its node (``agent_node``, or a fake in tests); the arena's asks for
    the part without the RViz view and the realtime control loop.
    """

    def send(self, velocity: Velocity, stamp: Any) -> None:
        """Publish ``velocity`` on /cmd_vel (``stamp``: the odometry stamp it answers, or None)."""

    def request_reset(self) -> bool:
        """Call the reset service asynchronously (the answer comes to :meth:`on_reset_answer`);
        False if no call could be made.
        """

    def reset_ready(self) -> bool:
        """Whether the reset service is available."""

    def cmd_ready(self) -> bool:
        """Whether a /cmd_vel publisher of the subscribers' type exists (commands would arrive)."""

    def stamped_commands(self) -> bool:
        """Whether /cmd_vel is TwistStamped (a lock-step command carries the stamp it answers)."""

    def peers_ready(self) -> bool:
        """Whether something subscribes to /cmd_vel and something publishes odometry."""

    def recorder_ready(self) -> bool:
        """Whether the first episode may begin as far as a recorder goes: none is waited for (``recorder_wait``
        0), its recorder/ready came, or the wait is over (said so).
        """

    def trainer_seen(self) -> bool:
        """Whether something publishes on trainer/run_dir (its latched message may not have arrived yet)."""

    def publish_result(self, text: str) -> None:
        """Publish one episode result (a JSON object) on agent/episode_result."""

    def publish_view(self, view, frame: MapFrame) -> None:
        """Publish a :class:`~gridnav_ros.nodes.policy_view.PolicyView` (markers, value map, greedy path)."""

    def publish_trajectory(self, poses: list[tuple[float, float, float]]) -> None:
        """Publish the current episode's poses (map frame) on /trajectory (the last TRAJECTORY_POSES)."""

    def viz_watched(self) -> tuple[bool, bool]:
        """Whether anything subscribes to (the policy view topics, /trajectory)."""

    def policy_saved(self, path: str, episode: int) -> None:
        """Announce that the policy after ``episode`` episodes is saved at ``path``."""

    def ros_time(self) -> float:
        """The node's ROS time in seconds (sim time under use_sim_time)."""

    def start_control_loop(self) -> None:
        """Start the realtime control loop (calls :meth:`AgentController.on_control`), once."""

    def log(self, level: str, text: str, throttle: float = 0.0) -> None:
        """Log ``text`` at ``level`` (debug | info | warning | error), at most every ``throttle`` s."""


@dataclass
class ObservedPose:
    """A pose of the robot as the agent observes it (odometry, a localisation), in the map frame."""

    x: float
    y: float
    yaw: float
    stamp: Any              # the message's header stamp, passed back with the answering command
    time_s: float           # the stamp in seconds (ROS time)


class ResetClient:
    """One ``/reset_world`` call at a time, made again until it works: after ``RESET_RETRY_S`` when it
    could not be made or was refused; after ``RESET_ANSWER_S`` unanswered (a server that died after
    the call never answers; its graph entry lingers), or answered but without the state following (it
    went out before the simulator had matched this agent's subscription: another reader let it go ahead).
    """

    def __init__(self, port, service: str, state: str = "odometry") -> None:
        self.port, self.service, self.state = port, service, state
        self.pending = False        # a call is out
        self.sent_at = 0.0
        self.ok = False             # the last call succeeded
        self.ok_at = 0.0
        self.retry_at = 0.0

    def call(self, now: float) -> None:
        """Call the service (asynchronously; the answer comes to :meth:`answered`)."""
        self.ok = False
        self.pending = self.port.request_reset()
        self.sent_at = now
        if not self.pending:
            self.retry_at = now + RESET_RETRY_S

    def answered(self, success: bool, message: str, now: float, wanted: bool = True) -> bool:
        """The service answered; whether the reset succeeded (``wanted``: the agent still waits for one)."""
        self.pending = False
        if not wanted:
            return False
        if not success:
            self.port.log("info", f"reset refused: {message}", 5.0)
            self.retry_at = now + RESET_RETRY_S
            return False
        self.ok, self.ok_at = True, now
        return True

    def due(self, now: float, waiting: bool) -> bool:
        """Whether to call again now (said why); ``waiting``: the reset's state has not arrived yet."""
        if not self.pending and not self.ok:
            return now >= self.retry_at
        if self.pending and now - self.sent_at > RESET_ANSWER_S:
            self.port.log("warning", f"no answer from {self.service} in {RESET_ANSWER_S:g} s: calling again", 10.0)
            return True
        if self.ok and waiting and now - self.ok_at > RESET_ANSWER_S:
            self.port.log("warning", f"{self.service} succeeded but no {self.state} followed in "
                                     f"{RESET_ANSWER_S:g} s: resetting again", 10.0)
            return True
        return False


class LockstepSender:
    """A lock-step command, sent again while no state answers it -- stamped ones only: the simulator takes
    a move only when its stamp is the latest state's, so a command and its copy are one step, never two
    (a flood on /cmd_vel can overflow the simulator's queue and drop the agent's command).  A command
    unanswered for long is a lost simulator (:meth:`lost`).
    """

    def __init__(self, port, state: str = "odometry") -> None:
        self.port, self.state = port, state
        self.pending: tuple | None = None   # (velocity, stamp, sent at) of the last command
        self.since = 0.0                    # when the last command was first sent (or the agent last busy)
        self.resends = 0

    def send(self, velocity, stamp: Any, now: float) -> None:
        """Publish ``velocity`` answering the state stamped ``stamp``."""
        self.port.send(velocity, stamp)
        self.pending = (velocity, stamp, now)
        self.since = now

    def answered(self) -> None:
        """A new state came: the last command is answered."""
        self.pending = None

    def restart(self, now: float) -> None:
        """Count the unanswered command as sent at ``now`` (the agent itself was busy until then)."""
        if self.pending is not None:
            self.pending = (*self.pending[:2], now)
            self.since = now

    def tick(self, now: float) -> None:
        """Send the last command again if no state answered it for ``LOCKSTEP_RESEND_S``."""
        if self.pending is None or not self.port.stamped_commands() or now - self.pending[2] <= LOCKSTEP_RESEND_S:
            return
        self.port.send(*self.pending[:2])
        self.pending = (*self.pending[:2], now)
        self.resends += 1
        if self.resends in (1, 10, 100, 1000):
            self.port.log("warning", f"lockstep: no {self.state} answered a command in {LOCKSTEP_RESEND_S:g} s: "
                                     f"sent again ({self.resends} so far)")

    def lost(self, now: float, timeout: float, episode: int) -> bool:
        """Whether the simulator is lost -- no state answered the command for ``LOCKSTEP_LOST_FACTOR`` x
        ``timeout`` s and a reset service is there (a restarted simulator): then episode ``episode`` is to
        be stopped and the world reset (said so).
        """
        if self.pending is None or now - self.since <= LOCKSTEP_LOST_FACTOR * timeout or not self.port.reset_ready():
            return False
        self.pending = None
        self.port.log("warning", f"lockstep: no {self.state} for {now - self.since:.1f} s: episode {episode} "
                                 "stopped, resetting (was the simulator restarted?)")
        return True


@dataclass
class StateMsgs:
    """The messages of one stamp (a lock-step state of the arena or nav worlds)."""

    odom: tuple | None = None           # (x, y) or (x, y, yaw), odom frame
    stamp: Any = None                   # the odometry's header stamp (copied into TwistStamped commands)
    scan: Any = None
    frames: list = dataclasses.field(default_factory=list)


class LockstepStates:
    """A lock-step agent's states assembled from their messages by stamp (the arena's and the nav world's):
    one is complete when its odometry, what :meth:`_sensed` needs and a bumper reading stamped after the last
    state and no later than it are in.  In RESETTING (the reset answered) the newest complete state begins
    an episode (``_begin``), in RUNNING the next one answers the last command (``_stepped``).
    """

    def __init__(self, params: Mapping[str, Any], port) -> None:
        self.p, self.port = params, port
        self.phase = Phase.WAITING
        self.episode = 0
        self.states: dict[int, StateMsgs] = {}
        self.bumpers: list[tuple[int, bool]] = []
        self.last_ns = -1                    # the stamp of the last state used
        self.resets = ResetClient(port, params["reset_service"] or "reset_world", state="state")
        self.sender = LockstepSender(port, state="state")
        self.session = session_id()
        self.failed: str | None = None

    def _state(self, stamp_ns: int) -> StateMsgs:
        return self.states.setdefault(stamp_ns, StateMsgs())

    def on_odom(self, stamp_ns: int, pose: tuple, stamp, now: float) -> None:
        if stamp_ns > self.last_ns:
            st = self._state(stamp_ns)
            st.odom, st.stamp = pose, stamp
            self._check(now)

    def on_scan(self, stamp_ns: int, ranges, now: float) -> None:
        if stamp_ns > self.last_ns:
            self._state(stamp_ns).scan = ranges
            self._check(now)

    def on_bumper(self, stamp_ns: int, contact: bool, now: float) -> None:
        if stamp_ns > self.last_ns:
            self.bumpers.append((stamp_ns, contact))
            self._check(now)

    def on_busy(self, now: float) -> None:
        """A call kept the node busy until ``now`` (a learning step): the resend counts from ``now``."""
        self.sender.restart(now)

    def _sensed(self, stamp_ns: int, st: StateMsgs) -> bool:
        return st.scan is not None

    def _complete(self, stamp_ns: int, st: StateMsgs):
        """The bumper reading of the state at ``stamp_ns`` when all its messages are in, else False."""
        if st.odom is None or not self._sensed(stamp_ns, st):
            return False
        for ns, contact in self.bumpers:
            if self.last_ns < ns <= stamp_ns:
                return (ns, contact)
        return False

    def _check(self, now: float) -> None:
        if self.phase is Phase.RESETTING and not self.resets.ok:
            return
        if self.phase not in (Phase.RESETTING, Phase.RUNNING):
            return
        for stamp_ns in sorted(self.states):
            bumper = self._complete(stamp_ns, self.states[stamp_ns])
            if bumper is False:
                continue
            st = self.states[stamp_ns]
            if self.phase is Phase.RESETTING and any(s > stamp_ns and self.states[s].odom is not None
                                                     for s in self.states):
                continue            # an older state: the reset's is the newest
            self._consume(stamp_ns)
            if self.phase is Phase.RESETTING:
                self._begin(stamp_ns, st, now)
            else:
                self._stepped(stamp_ns, st, bumper, now)
            return

    def _consume(self, stamp_ns: int) -> None:
        self.last_ns = stamp_ns
        self.states = {s: v for s, v in self.states.items() if s > stamp_ns}
        self.bumpers = [b for b in self.bumpers if b[0] > stamp_ns]
        self.sender.answered()

    def _request_reset(self, now: float) -> None:
        self.phase = Phase.RESETTING
        self.last_ns, self.states, self.bumpers = -1, {}, []    # (a restarted simulator's clock starts again)
        self.resets.call(now)

    def on_reset_answer(self, success: bool, message: str, now: float) -> None:
        if self.resets.answered(success, message, now, self.phase is Phase.RESETTING):
            self._check(now)

    def on_tick(self, now: float) -> None:
        """The steady-clock timer: the start, reset retries, resends, a lost simulator (``_lost``)."""
        if self.phase is Phase.WAITING and self.port.recorder_ready() and self.port.reset_ready() and \
                self.port.peers_ready():
            self._request_reset(now)
        elif self.phase is Phase.RESETTING and self.resets.due(now, waiting=True):
            self._request_reset(now)
        elif self.phase is Phase.RUNNING and self.sender.lost(now, self.p["odom_timeout"], self.episode + 1):
            self._lost(now)             # the episode in flight is recorded as stopped
        elif self.phase is Phase.RUNNING:
            self.sender.tick(now)


class LearnerFinish:
    """save / finish / stop of a lock-step controller that trains a learner (its ``learner``, ``store``,
    ``agent``, ``started``, ``episode`` and ``phase``): the arena's and the nav worlds' agents.
    """

    def save(self):
        """Write the policy; its path, or None: nothing learned yet."""
        return self.store.save(self.agent if self.started else None, self.episode, self.phase is Phase.DONE)

    def finish(self) -> tuple[bool, str]:
        """The trainer's agent/finish: stop and save; ``(success, message)``."""
        if self.phase is not Phase.DONE:
            self.learner.finish(self.episode)
        self.phase = Phase.DONE
        path = self.save()
        return (True, str(path)) if path else (False, "nothing learned yet: not saved")

    def stop(self, signal_name: str | None):
        """Shutting down: on a signal, the policy saved (its path, else None)."""
        if signal_name and self.phase is not Phase.DONE and self.started:
            self.learner.finish(self.episode)
            self.phase = Phase.DONE
            return self.save()
        return None


class ObservedEpisode:
    """The learner's side of one episode at a time (see the module docstring)."""

    def __init__(self, agent, table: OutcomeTable, max_steps: int | None, learn: bool = True) -> None:
        self.agent = agent
        self.learner = make_learner(agent, 1, learn=learn)
        self.tally = EpisodeTally(1)
        self.table = table
        self.max_steps = max_steps
        self.active = False
        self.episode = 0
        self.state = self.action = -1
        self.start_state = -1
        self._end = EpisodeEnd.STOPPED
        self._event = 0
        self._t0 = time.perf_counter()
        self._sim0 = self._sim = 0.0

    @property
    def steps(self) -> int:
        """The running (or last) episode's steps so far."""
        return int(self.tally.steps[0])

    @property
    def collisions(self) -> int:
        """The running (or last) episode's blocked moves so far."""
        return int(self.tally.collisions[0])

    def begin(self, episode: int, state: int, sim_time: float = 0.0) -> int:
        """Start episode ``episode`` (0-based) in ``state``; returns the first action."""
        self.learner.start(np.array([state], dtype=np.int64), [episode])
        self.tally.begin(0)
        self.episode = episode
        self.active = True
        self._t0 = time.perf_counter()
        self._sim0 = self._sim = sim_time
        self.start_state = self.state = state
        self.action = int(self.learner.act()[0])
        return self.action

    def step(self, s2: int, sim_time: float = 0.0) -> int | None:
        """The robot was observed in ``s2`` after the last action: learn; the next action or None (ended)."""
        r, terminated, event = self.table.lookup(self.state, self.action, s2)
        truncated = (not terminated) and self.max_steps is not None and self.steps + 1 >= self.max_steps
        obs = np.array([s2], dtype=np.int64)
        self.learner.feedback(obs, obs, np.array([r]), np.array([terminated]), np.array([truncated]))
        self.tally.add(np.array([r]), [event])
        self._sim = sim_time
        self.state = s2
        if terminated or truncated:
            self.active = False
            self._event = int(event)
            self._end = episode_end(int(event), bool(terminated))[1]
            return None
        self.action = int(self.learner.act()[0])
        return self.action

    def stop(self, end: EpisodeEnd = EpisodeEnd.STOPPED) -> None:
        """End the running episode early: ``stopped`` (shutdown, a new goal) or ``stuck``."""
        if self.active:
            self.active = False
            self._end = end

    def result(self) -> EpisodeRecord:
        """The record of the episode that just ended (``episode`` is 1-based)."""
        rec = self.tally.record(0, self.episode + 1, self._event, self._end is EpisodeEnd.HOLE,
                                self.learner.epsilon(0), time.perf_counter() - self._t0,
                                sim_time_s=self._sim - self._sim0, time=time.time())
        rec.end, rec.success = self._end, self._end is EpisodeEnd.GOAL
        return rec


def session_id() -> str:
    """An agent process's name in its results (tells the trainer a restarted agent apart)."""
    return f"{os.getpid()}-{time.time_ns()}"


def result_line(rec: EpisodeRecord, p: Mapping[str, Any], **context) -> str:
    """The ``agent/episode_result`` message of ``rec``: the record plus the run's ``context``, one JSON object."""
    d = rec.to_dict()
    d.update(algorithm=p["algorithm"], world=p["world"] or "map", seed=p["seed"], mode=p["mode"], **context)
    d.setdefault("optimal_steps", None)
    return json.dumps(d, separators=(",", ":"))
