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

"""The grid agent's episode logic as a pure controller (no rclpy): what ``agent_node`` does, testable without DDS.

:class:`AgentController` holds the learner and the episode state machine;
``agent_node`` only turns messages into calls of it and carries out what it
asks through an :class:`AgentPort`.  Every call that depends on time takes
``now``, seconds of the steady (monotonic) clock, so the watchdogs, retries
and timeouts run in tests on a fake clock.  Its parts: the realtime driving
(:mod:`.agent_motion`), the RViz view (:mod:`.policy_view`), and -- shared with the
arena agent -- the reset client and lock-step resend (:mod:`.episode`) and the
policy and checkpoint files (:mod:`.persistence`).

Phases (:class:`Phase`)::

    WAITING      no /map, no /goal_pose, or (without a reset service) no pose yet
    DISCOVERING  looking for the reset service and the simulator (at most reset_wait s)
    RESETTING    a reset was requested; the episode starts on the odometry after it
    RUNNING      an episode is being driven
    WAIT_GOAL    (no reset service) the episode is over; the next /goal_pose starts one
    RETURNING    (no reset service, reset_mode drive_to_start) driving to the next start cell
    DONE         all episodes done (or finished by the trainer); the policy is saved

Clocks: the watchdogs (``odom_timeout``, the reset retry, ``reset_wait``, the status messages)
run on the steady clock, the robot's motion (stamps, ``sim_time_s``, ``step_timeout``) on ROS
time, which is sim time under ``use_sim_time``: docs/ros.md says why.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..core.base.errors import ConfigError
from ..core.records.metrics import EpisodeRecord, PolicyScorer
from ..core.records.tensorboard import has_loss, training_loss
from ..core.training.config import TrainConfig
from ..core.training.factory import build_agent, check_policy_file, preload
from ..core.worlds.grid import WALL
from ..core.worlds.pool import describe_state
from .agent_motion import MoveDriver, ReturnToStart
from .episode import (AgentPort, LockstepSender, ObservedEpisode, ObservedPose, Phase, ResetClient, result_line,
                      session_id)
from .persistence import PolicyStore
from .policy_view import AgentView
from .robots import ZERO, MapFrame, RobotKind, make_model
from .worlds import OutcomeTable, agent_map, model_world

STREAMING_ODOM = 3      # odometry messages before any command: not a lock-step sim
JUMP_CELLS = 1.5        # realtime: a pose change between two messages above this many cells is logged


def _grid_words(frame: MapFrame) -> str:
    return (f"{frame.rows}x{frame.cols} cells of {frame.resolution:g} m from ({frame.origin_x:g}, "
            f"{frame.origin_y:g})")


def agent_config(p: dict[str, Any]) -> TrainConfig:
    """The training config of agent_node's checked parameters (eval mode: greedy, a policy required)."""
    from .params import train_config

    cfg = train_config(p)
    if p["mode"] == "eval":
        if not p["policy"]:
            raise ConfigError("parameter policy must name a policy file in mode eval")
        cfg = dataclasses.replace(cfg, epsilon=0.0, epsilon_min=0.0, epsilon_schedule="constant")
    if p["policy"]:
        check_policy_file(p["policy"])
    preload(cfg)            # torch, if the agent needs it: at start, not in the middle of an episode
    return cfg


class AgentController:
    """The learner and its episode state machine (see the module docstring).

    ``params`` are agent_node's checked parameters (:func:`~gridnav_ros.nodes.params.agent_specs`);
    ``dynamic`` ones are read from it at each use, so ``ros2 param set`` takes effect.
    """

    def __init__(self, params: dict[str, Any], cfg: TrainConfig, port: AgentPort, now: float) -> None:
        self.p = params
        self.cfg = cfg
        self.port = port
        self.robot = RobotKind(params["robot"])
        self.lockstep = params["stepping"] == "lockstep"
        self.learn = params["mode"] == "train"
        self.phase = Phase.WAITING
        self.episode = 0
        # observations
        self.walls: np.ndarray | None = None
        self.frame: MapFrame | None = None
        self.goal_xy: tuple[float, float] | None = None
        self.goal_seq = 0
        self.goal_used = 0
        self.pose: ObservedPose | None = None
        self.unusable = ""      # why the pose cannot start an episode ('' : it can)
        self.odom_count = 0
        self.odom_at = -math.inf
        # learner
        self.world = self.model = self.table = self.scorer = self.agent = self.runner = None
        self.agents: dict[tuple[int, int], Any] = {}     # one learner per goal cell
        self.model_key = None
        self.model_source = ""
        # the parts: driving, the way back to the start (drive_to_start), RViz, files, the simulator link
        self.drive_to_start = params["reset_mode"] == "drive_to_start"
        self.driver = MoveDriver(self)
        self.returns = ReturnToStart(self)
        self.view = AgentView(params, port)
        self.store = PolicyStore(params, cfg, port)
        self.resets = ResetClient(port, params["reset_service"])
        self.sender = LockstepSender(port)
        # reset and watchdog bookkeeping
        self.use_reset: bool | None = None if params["reset_service"] else False
        self.discover_since: float | None = None
        self.reset_mark = 0              # the odometry count the reset's odometry must pass
        self.stale_warned = False
        self.status_at = now + params["status_period"] if params["status_period"] else math.inf
        self.failed: str | None = None   # a fatal configuration problem (the node exits 2)
        self.resumed_from: int | None = None
        self.session = session_id()
        if self.lockstep and self.use_reset is False:
            self._to_realtime("reset_service is '': without a simulator that resets and answers "
                              "each command, stepping cannot be lockstep")

    # ------------------------------------------------------- observations
    def on_map(self, values: np.ndarray, frame: MapFrame, now: float) -> None:
        """A /map: occupancy ``values`` (top row first) in ``frame``; the agent's cells are built from it."""
        p = self.p
        try:
            walls, cells = agent_map(values, frame, p["cell_size"], p["robot_radius"], p["unknown_blocked"])
        except ConfigError as exc:
            self._fail(f"cannot use /map: {exc}")
            return
        if self.lockstep and cells.rows != frame.rows:
            self._fail(f"cell_size={p['cell_size']:g} makes {cells.resolution:g} m agent cells over a "
                       f"{frame.resolution:g} m /map, but a lock-step simulator moves one map cell per "
                       "command: set stepping:=realtime (a robot) or cell_size:=0")
            return
        if self.agents and cells != self.frame:       # learning has begun on another grid: it stays
            self.port.log("warning", f"ignoring a /map whose agent grid is {_grid_words(cells)}: this run learns "
                                     f"on {_grid_words(self.frame)} (a Q-table does not carry over to other "
                                     "cells); restart the run to learn on the new map", 30.0)
            return
        if self.walls is None and (cells.rows != frame.rows or p["robot_radius"]):    # the first map, once
            self.port.log("info", f"/map {frame.rows}x{frame.cols} at {frame.resolution:g} m: agent grid "
                                  f"{cells.rows}x{cells.cols} of {cells.resolution:g} m cells, obstacles "
                                  f"inflated by {p['robot_radius']:g} m")
        self.walls, self.frame = walls, cells
        self._advance(now)

    def on_goal(self, x: float, y: float, now: float) -> None:
        if not (math.isfinite(x) and math.isfinite(y)):
            self.port.log("warning", f"ignoring a /goal_pose at ({x}, {y}): not finite", 5.0)
            return
        if self.frame is not None and self.frame.cell(x, y) is None:
            kept = "the last goal stays" if self.goal_xy is not None else "waiting for one on the map"
            self.port.log("warning", f"ignoring a /goal_pose at ({x:.3f}, {y:.3f}): off the map; {kept}", 5.0)
            return
        self.goal_xy = (x, y)
        self.goal_seq += 1
        if self.phase is Phase.RUNNING and self.use_reset is False:
            self.port.log("info", "new /goal_pose: ending the current episode")
            self.runner.stop()
            self.end_episode(now)
        self._advance(now)

    def on_run_dir(self, path: str) -> None:
        self.store.on_run_dir(path)

    def on_pose(self, pose: ObservedPose, now: float) -> None:
        """A new pose of the robot (odometry): drive the state machine (the lock-step hot path)."""
        self.odom_at = now
        self.sender.answered()
        self.odom_count += 1
        self.stale_warned = False
        last = self.pose
        if last is not None and not self.lockstep and self.phase in (Phase.RUNNING, Phase.RETURNING) and \
                getattr(self.world, "edges", "bounded") != "wrap":
            jump = math.hypot(pose.x - last.x, pose.y - last.y)
            if jump > JUMP_CELLS * self.frame.resolution:
                self.port.log("warning", f"the pose jumped {jump:.3f} m between two messages (more than one "
                                         f"move, {JUMP_CELLS:g} x {self.frame.resolution:g} m cells): a "
                                         "localisation correction, or a robot moved by hand?", 5.0)
        self.pose = pose
        phase = self.phase
        if self.lockstep and phase in (Phase.WAITING, Phase.DISCOVERING) and \
                self.odom_count >= STREAMING_ODOM:
            self._to_realtime(f"odometry arrives by itself ({self.odom_count} messages before any "
                              "command): a robot or a realtime sim, not a lock-step one")
        if phase is Phase.RUNNING:
            self.view.moved(pose, self.frame.resolution)
            if self.lockstep:
                a = self.arrived(self.state(*self.pose3()), now)
                if a is not None:
                    self.sender.send(self.model.command(a), pose.stamp, now)
        elif phase is Phase.RESETTING:
            self._after_reset(now)
        elif phase in (Phase.WAITING, Phase.WAIT_GOAL):
            self._advance(now)

    def on_busy(self, now: float) -> None:
        """A call kept the node busy until ``now`` (a learner built: seconds on a busy machine), a wait of its
        own, not the simulator's silence: the odometry watchdogs and the lock-step resend count from ``now``.
        """
        if self.pose is not None:
            self.odom_at = now
        self.sender.restart(now)

    def state(self, x: float, y: float, yaw: float) -> int | None:
        """The world model's state of a pose (None: off the map)."""
        return self.model.state_at(x, y, yaw if self.robot is RobotKind.SSMR else 0.0)

    def pose3(self) -> tuple[float, float, float]:
        return self.pose.x, self.pose.y, self.pose.yaw

    # ---------------------------------------------------- episode control
    def waiting_for(self) -> list[str]:
        """What the agent still needs before it can run an episode (empty when it can)."""
        if self.phase in (Phase.RUNNING, Phase.RETURNING, Phase.DONE):
            return []
        missing = []
        if self.walls is None:
            missing.append("/map")
        if self.goal_xy is None:
            missing.append("/goal_pose")
        if self.pose is None:
            missing.append(f"a pose on {self.p['pose_topic']}")
        elif self.unusable:
            missing.append(f"a pose on a free cell ({self.unusable})")
        if not self.port.cmd_ready():
            missing.append("a /cmd_vel subscriber (the robot's base or a sim)")
        if self.phase is Phase.DISCOVERING and not self.port.recorder_ready():
            missing.append("recorder_node (recorder/ready)")
        elif self.phase is Phase.DISCOVERING and self.use_reset is None:
            missing.append(f"the reset service {self.p['reset_service']} and a simulator")
        elif self.phase is Phase.RESETTING:
            missing.append("the reset service's answer and the odometry after it")
        elif self.phase is Phase.WAIT_GOAL:
            missing.append("a new /goal_pose")
        return missing

    def _advance(self, now: float) -> None:
        """Move on from WAITING / DISCOVERING / WAIT_GOAL when what they wait for is there."""
        if self.phase is Phase.WAITING:
            if self.walls is None or self.goal_xy is None:
                return
            if self.use_reset is False and self.pose is None:
                return
            self.phase = Phase.DISCOVERING
            self.discover_since = now
        if self.phase is Phase.DISCOVERING:
            self._discover(now)
        elif self.phase is Phase.WAIT_GOAL and self.goal_seq > self.goal_used and self.pose is not None:
            self.start_episode(now)

    def _to_realtime(self, why: str) -> None:
        """``stepping: lockstep`` cannot work here: drive in realtime instead, and say so."""
        self.lockstep = False
        self.port.log("warning", f"stepping is lockstep but {why}: switching to realtime "
                                 "(set stepping:=realtime to say so)")
        self.port.start_control_loop()

    def _discover(self, now: float) -> None:
        if not self.port.recorder_ready():
            self.discover_since = now           # (the simulator is looked for once the recorder records)
            return
        if not self.store.decide_resume(now, self.discover_since):
            return
        if self.use_reset is None:
            if self.port.reset_ready() and self.port.peers_ready():
                self.use_reset = True
                self.port.log("info", f"using {self.p['reset_service']} to start episodes")
            elif now - self.discover_since > self.p["reset_wait"]:
                self.use_reset = False
                self.port.log("info", f"no {self.p['reset_service']} service: one episode per "
                                      "/goal_pose, from where the robot stands")
                if self.lockstep:
                    self._to_realtime(f"no {self.p['reset_service']} service answered in "
                                      f"{self.p['reset_wait']:g} s")
            else:
                return
        if self.use_reset:
            self._request_reset(now)
        elif self.pose is not None and self.usable_cell() is not None:
            if self.drive_to_start:
                self.returns.begin(now)         # no reset service: to the start cell first
            else:
                self.start_episode(now)

    def _request_reset(self, now: float) -> None:
        self.phase = Phase.RESETTING
        self.reset_mark = self.odom_count
        self.resets.call(now)

    def on_reset_answer(self, success: bool, message: str, now: float) -> None:
        """The reset service answered (``success`` False: refused or failed; retried)."""
        if not self.resets.answered(success, message, now, self.phase is Phase.RESETTING):
            return
        if not self.lockstep:
            self.reset_mark = self.odom_count + 1      # realtime: the 2nd odometry after the answer
        self._after_reset(now)

    def _after_reset(self, now: float) -> None:
        if self.resets.ok and self.odom_count > self.reset_mark:
            self.start_episode(now)

    def _fail(self, message: str) -> None:
        self.failed = message
        self.phase = Phase.DONE

    def ensure_learner(self, start_cell: tuple[int, int]) -> bool:
        """Build (or rebuild, after a new map or goal) the world model, scorer and agent."""
        goal = self.frame.cell(*self.goal_xy)
        if goal is None:
            self.port.log("error", f"/goal_pose ({self.goal_xy[0]:.3f}, {self.goal_xy[1]:.3f}) "
                                   "is off the map: waiting for another goal", 5.0)
            return False
        key = (goal, self.walls.tobytes(), self.frame)
        if key == self.model_key:
            return True
        p = self.p
        try:
            world, source = model_world(self.cfg, self.walls, self.frame, goal, start_cell, p["use_world"])
        except ConfigError as exc:
            self.port.log("error", f"cannot model the world: {exc}", 5.0)
            return False
        self.world, self.model_source, self.model_key = world, source, key
        self.model = make_model(world, self.frame, p["control_period"])
        self.table = OutcomeTable(world)
        agent = self.agents.get(goal)      # one learner per goal: Q-values are the values of one goal
        if agent is None or agent.n_states != world.n_states or agent.n_actions != world.n_actions:
            try:
                agent = build_agent(self.cfg, world.n_states, world.n_actions, world)
            except ConfigError as exc:
                self._fail(str(exc))
                return False
            self.agents[goal] = agent
            if self.store.resume_path is not None:
                try:
                    self.episode = self.resumed_from = self.store.resume(agent, world)
                except ConfigError as exc:
                    self._fail(str(exc))
                    return False
            if len(self.agents) > 1:
                self.port.log("info", f"a new goal {goal}: a learner of its own ({len(self.agents)} goals so far)")
        self.agent = agent
        gamma = getattr(self.agent, "gamma", self.cfg.discount)
        self.scorer = PolicyScorer(world, gamma) if hasattr(world, "mdp") else None
        self.runner = ObservedEpisode(self.agent, self.table, world.max_steps, learn=self.learn)
        self.driver.new_model(self.model)
        self.port.log("info", f"world model from {source}: {world.grid.rows}x{world.grid.cols}, "
                              f"{world.n_states} states, goal {goal}")
        return True

    def start_episode(self, now: float) -> None:
        if not self.port.cmd_ready():
            return                  # waiting_for() says so; the next pose or tick tries again
        cell = self.usable_cell()
        if cell is None or not self.ensure_learner(cell):
            return
        if self.returns.home is None:
            self.returns.home = cell    # drive_to_start returns here (the first episode's start)
        s = self.state(*self.pose3())
        self.goal_used = self.goal_seq
        a = self.runner.begin(self.episode, s, self.pose.time_s)
        self.phase = Phase.RUNNING
        self.view.begin(self.pose3())
        self.driver.stuck = (None, 0)
        if self.lockstep:
            self.sender.send(self.model.command(a), self.pose.stamp, now)
        else:
            self.driver.begin(s, a, now)

    def usable_cell(self) -> tuple[int, int] | None:
        """The robot's cell, where an episode (or the drive to its start) may begin; None (said once) if the
        pose is off the map or in an obstacle: such a pose is not where the robot is, or not a place to start.
        """
        cell = self.frame.cell(self.pose.x, self.pose.y)
        if cell is None:
            where = "off the map"
        else:
            where = f"in cell {cell}, an obstacle of the agent's grid" if self.walls[cell] == WALL else ""
        if where and where != self.unusable:
            self.port.log("warning", f"the pose on {self.p['pose_topic']} ({self.pose.x:.3f}, {self.pose.y:.3f}) "
                                     f"is {where}: waiting for a pose on a free cell before an episode (is it in "
                                     f"the map frame? without the TF {self.p['map_frame']} -> odom give a "
                                     "map-frame pose, e.g. pose_topic:=amcl_pose)")
        self.unusable = where
        return None if where else cell

    def arrived(self, state: int | None, now: float) -> int | None:
        """The robot's move ended in ``state`` (None: off the map): learn; the next action.

        None when the episode is over (it has been ended then).
        """
        if state is None:
            self.port.log("error", "the robot left the map: episode stopped")
            self.runner.stop()
            self.end_episode(now)
            return None
        a = self.runner.step(state, self.pose.time_s)
        if a is None:
            self.end_episode(now)
        return a

    def end_episode(self, now: float) -> None:
        self.port.send(ZERO, self.pose.stamp if self.pose else None)
        rec = self.runner.result()
        start = self.runner.start_state
        rec.start = describe_state(self.world, start)
        rec.extra["goal"] = [int(v) for v in self.world.grid.goal]      # the one driven (goals may alternate)
        last = self.episode + 1 >= self.p["episodes"]
        view_due = self.view.due(now, last)
        Q = self.agent.q_values() if self.scorer is not None or view_due else None
        if self.scorer is not None:          # from where this episode began
            rec.greedy_steps, rec.greedy_optimal = self.scorer.score(Q, start)
            rec.extra["optimal_steps"] = self.scorer.optimal_from(start)
        self.port.publish_result(self.result_json(rec))
        if view_due:
            self.view.publish(self, Q, start, now, last)
        self.episode += 1
        every = self.p["save_every"]
        if self.learn and every and self.episode % every == 0:
            self.save()
        every = self.p["checkpoint_every"]
        if every and self.episode % every == 0 and self.episode < self.p["episodes"]:
            self.store.checkpoint(self.agent, self.world, self.episode)
        if self.episode >= self.p["episodes"]:
            self._done(now)
        elif self.use_reset:
            self._request_reset(now)
        elif self.drive_to_start:
            self.returns.begin(now)
        else:
            self.phase = Phase.WAIT_GOAL
            self._advance(now)

    def result_json(self, rec: EpisodeRecord) -> str:
        """The agent/episode_result line of ``rec``: the record plus the run's context."""
        extra: dict[str, Any] = {} if self.resumed_from is None else {"resumed_from": self.resumed_from}
        if has_loss(self.agent):
            extra["loss"] = training_loss(self.agent)      # the last update's (None before the first)
        return result_line(rec, self.p, robot=self.robot.value, stepping=self.p["stepping"],
                           model=self.model_source, session=self.session, **extra)

    def _done(self, now: float) -> None:
        self.phase = Phase.DONE
        self.port.log("info", f"finished {self.episode} episodes")
        if self.learn and not self.store.defer(now):    # (deferred: a trainer may not have announced its run folder)
            self.save()

    # -------------------------------------------------------- realtime mode
    def on_control(self, now: float) -> None:
        """The realtime control loop's tick (10 per control period, on the ROS clock)."""
        if self.phase not in (Phase.RUNNING, Phase.RETURNING) or self.pose is None:
            return
        if now - self.odom_at > self.p["odom_timeout"]:
            return      # the watchdog in on_tick has stopped the robot
        pose = self.pose3()
        if self.phase is Phase.RETURNING:
            self.returns.control(pose, self.state(*pose), now)
        else:
            self.driver.control(pose, self.state(*pose), now)

    # ------------------------------------------------------------ the clock
    def on_tick(self, now: float) -> None:
        """The steady-clock housekeeping timer (every 0.1 s): watchdog, retries, status, saving."""
        if self.store.due(now):
            self.save()
        if self.phase is Phase.RUNNING:
            self.sender.tick(now)
        if self.phase is Phase.DISCOVERING:
            self._discover(now)
        elif self.phase is Phase.RESETTING and self.resets.due(now, self.odom_count <= self.reset_mark):
            self._request_reset(now)
        elif self.phase in (Phase.RUNNING, Phase.RETURNING) and now - self.odom_at > self.p["odom_timeout"] \
                and not self.stale_warned:
            self.stale_warned = True
            self.port.send(ZERO, None)
            self.port.log("warning", f"no odometry for {self.p['odom_timeout']:g} s: robot stopped, "
                                     "waiting")
        if self.phase is Phase.RUNNING and self.lockstep and self.use_reset and \
                self.sender.lost(now, self.p["odom_timeout"], self.episode + 1):
            # the episode in flight is recorded as stopped and a reset starts the next one
            self.runner.stop()
            self.end_episode(now)
        if self.phase is Phase.RUNNING:
            self.view.tick(now)
        if now >= self.status_at:
            missing = self.waiting_for()
            if missing:
                self.port.log("info", f"still waiting for {', '.join(missing)}")
            period = self.p["status_period"]
            self.status_at = now + period if period else math.inf

    # ------------------------------------------------------------ finishing
    def finish(self) -> tuple[bool, str]:
        """The trainer's agent/finish: stop, zero Twist, save; ``(success, message)``."""
        if self.phase is Phase.RUNNING:
            self.runner.stop()
        self.phase = Phase.DONE
        self.port.send(ZERO, None)
        if not self.learn:
            return True, "eval mode: nothing to save"
        path = self.save()
        return (True, str(path)) if path else (False, "nothing learned yet: not saved")

    def stop(self, signal_name: str | None) -> Path | None:
        """Shutting down: a zero Twist, and (on a signal, in train mode) the policy saved."""
        self.port.send(ZERO, None)
        if signal_name and self.learn and self.phase is not Phase.DONE and self.agent is not None:
            self.store.checkpoint(self.agent, self.world, self.episode)  # the episodes done; the one in flight is lost
            path = self.save()
            self.port.log("info", f"stopped by {signal_name}; policy saved to {path}")
            return path
        return None

    def save(self) -> Path | None:
        """Write the policy (and the other goals' learners beside it); its path, or None: nothing to write yet."""
        return self.store.save(self.agent, self.episode, self.phase is Phase.DONE, self.agents)
