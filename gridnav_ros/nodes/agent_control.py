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

"""The agent's episode logic as a pure controller (no rclpy): what ``agent_node`` does, testable without DDS.

:class:`AgentController` holds the learner and the episode state machine;
``agent_node`` only turns messages into calls of it and carries out what it
asks through an :class:`AgentPort` (publish a velocity, call the reset
service, publish a result, log).  Every call that depends on time takes
``now``, seconds of the steady (monotonic) clock, so the watchdogs, retries
and timeouts run in tests on a fake clock.

Phases (:class:`Phase`)::

    WAITING      no /map, no /goal_pose, or (without a reset service) no pose yet
    DISCOVERING  looking for the reset service and the simulator (at most reset_wait s)
    RESETTING    a reset was requested; the episode starts on the odometry after it
    RUNNING      an episode is being driven
    WAIT_GOAL    (no reset service) the episode is over; the next /goal_pose starts one
    RETURNING    (no reset service, reset_mode drive_to_start) driving to the next start cell
    DONE         all episodes done (or finished by the trainer); the policy is saved

Clocks: the watchdogs -- ``odom_timeout``, the reset retry, ``reset_wait``,
the status messages -- run on the steady clock: they exist to notice that a
peer has stopped, and a stopped simulator also stops sim time, so a sim-time
watchdog would never fire.  Everything the robot's motion is measured in --
odometry stamps, ``sim_time_s``, the realtime ``step_timeout`` -- is ROS time,
which is sim time under ``use_sim_time``.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from ..core.training.config import TrainConfig
from ..core.base.errors import ConfigError
from ..core.training.factory import build_agent, check_policy_file, checkpoint_file_name, policy_file_name, preload
from ..core.worlds.grid import HOLE, WALL
from ..core.worlds.mdp import shortest_route
from ..core.records.metrics import EpisodeEnd, EpisodeRecord, PolicyScorer
from ..core.records.tensorboard import has_loss, training_loss
from ..core.worlds.pool import describe_state
from .episode import ObservedEpisode
from .robots import MapFrame, MoveTracker, RobotKind, Velocity, make_model
from .worlds import OutcomeTable, agent_map, model_world

RESET_RETRY_S = 0.2
RESET_ANSWER_S = 2.0    # a reset call unanswered this long is made again
STREAMING_ODOM = 3      # odometry messages before any command: not a lock-step sim
RUN_DIR_GRACE_S = 3.0   # no trainer seen this long after the map and goal: none will announce a run folder
RUN_DIR_WAIT_S = 30.0   # a trainer is seen on trainer/run_dir: wait this long for its (latched) message
UNWATCHED_VIEW_FACTOR = 10  # nothing subscribes to the RViz topics: a view every this many viz_periods
ZERO: Velocity = (0.0, 0.0, 0.0)
LOCKSTEP_LOST_FACTOR = 2.0  # lock-step: no odometry for this many odom_timeouts: stop the episode, reset
LOCKSTEP_RESEND_S = 0.25    # lock-step, stamped: a command unanswered this long is sent again
JUMP_CELLS = 1.5        # realtime: a pose change between two messages above this many cells is logged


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
    """What the controller asks of its node (``agent_node``, or a fake in tests)."""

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


def phase_moves(phase: Phase) -> bool:
    """Whether the agent drives the robot in ``phase`` (its pose should change continuously)."""
    return phase in (Phase.RUNNING, Phase.RETURNING)


@dataclass
class Pose:
    x: float
    y: float
    yaw: float
    stamp: Any              # the message's header stamp, passed back with the answering command
    time_s: float           # the stamp in seconds (ROS time)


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
        self.pose: Pose | None = None
        self.odom_count = 0
        self.odom_at = -math.inf
        self.run_dir: str | None = None
        # learner
        self.world = self.model = self.table = self.scorer = self.agent = self.runner = None
        self.agents: dict[tuple[int, int], Any] = {}     # one learner per goal cell
        # drive_to_start (no reset service): where episodes begin, and the route there
        self.drive_to_start = params["reset_mode"] == "drive_to_start"
        self.home: tuple[int, int] | None = tuple(cfg.start) if cfg.start else None
        self.return_target: tuple[int, int] | None = None
        self.return_blocked: set[tuple[int, int]] = set()     # moves found blocked on the way there
        self.start_rng = np.random.default_rng([int(cfg.seed), 2])
        self.tracker: MoveTracker | None = None
        self.model_key = None
        self.model_source = ""
        # reset and watchdog bookkeeping
        self.use_reset: bool | None = None if params["reset_service"] else False
        self.discover_since: float | None = None
        self.reset_pending = False
        self.reset_sent_at = 0.0
        self.reset_ok = False
        self.reset_ok_at = 0.0
        self.reset_mark = 0
        self.retry_at = 0.0
        self.stale_warned = False
        self.move_started = 0.0          # ROS time (s) the current realtime move began
        self._pending: tuple | None = None   # lock-step: (velocity, stamp, sent at) of the last command
        self.resends = 0
        self._stuck: tuple = (None, 0)   # ((state, action), timeouts in a row without progress)
        self._sideways_warned = False
        self.save_due: float | None = None
        self._saved: tuple[int, Path] | None = None
        self.status_at = now + params["status_period"] if params["status_period"] else math.inf
        self.failed: str | None = None   # a fatal configuration problem (the node exits 2)
        self.resume_decided = False
        self.resume_path: Path | None = None     # a checkpoint to load when the learner is built
        self.resumed_from: int | None = None
        self.session = f"{os.getpid()}-{time.time_ns()}"    # tells the trainer a restarted agent apart
        # RViz: what the agent learned, throttled to one view (and one trajectory) per viz_period
        self.viewer = None
        self.trajectory: list[tuple[float, float, float]] = []
        self.view_due = self.trajectory_due = -math.inf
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
            self._end_episode(now)
        self._advance(now)

    def on_run_dir(self, path: str) -> None:
        if path != self.run_dir:
            self.port.log("info", f"trainer's run folder: {path}")
        self.run_dir = path

    def on_pose(self, pose: Pose, now: float) -> None:
        """A new pose of the robot (odometry): drive the state machine (the lock-step hot path)."""
        self.odom_at = now
        self._pending = None
        self.odom_count += 1
        self.stale_warned = False
        last = self.pose
        if last is not None and not self.lockstep and phase_moves(self.phase) and \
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
            if self.p["visualize"] and self._moved_since(self.trajectory[-1], pose):    # (begun with the start pose)
                self.trajectory.append((pose.x, pose.y, pose.yaw))
            if self.lockstep:
                self._lockstep_step(now)
        elif phase is Phase.RESETTING:
            self._after_reset(now)
        elif phase in (Phase.WAITING, Phase.WAIT_GOAL):
            self._advance(now)

    def _moved_since(self, last: tuple[float, float, float], pose: Pose) -> bool:
        """Whether ``pose`` is worth a /trajectory point after ``last``: a twentieth of a cell or 0.1 rad
        (a robot's 50 Hz odometry of a standing robot adds nothing).
        """
        return math.hypot(pose.x - last[0], pose.y - last[1]) > 0.05 * self.frame.resolution \
            or abs(math.remainder(pose.yaw - last[2], math.tau)) > 0.1

    def _state(self, x: float, y: float, yaw: float) -> int | None:
        return self.model.state_at(x, y, yaw if self.robot is RobotKind.SSMR else 0.0)

    def _pose3(self) -> tuple[float, float, float]:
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
        if not self.port.cmd_ready():
            missing.append("a /cmd_vel subscriber (the robot's base or a sim)")
        if self.phase is Phase.DISCOVERING:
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
            self._start_episode(now)

    def _to_realtime(self, why: str) -> None:
        """``stepping: lockstep`` cannot work here: drive in realtime instead, and say so."""
        self.lockstep = False
        self.port.log("warning", f"stepping is lockstep but {why}: switching to realtime "
                                 "(set stepping:=realtime to say so)")
        self.port.start_control_loop()

    def _decide_resume(self, now: float) -> bool:
        """Before the first episode: whether to wait (for a trainer's run folder), and which checkpoint to load."""
        if self.resume_decided:
            return True
        p = self.p
        wanted = self.learn and p["resume"] and p["checkpoint_every"] > 0
        if wanted and not p["policy_out"] and self.run_dir is None:
            # a trainer may announce its run folder (and a checkpoint in it) in a moment; one that is
            # seen already is waited for longer (a busy machine can deliver its message late)
            waited = now - self.discover_since
            if waited < RUN_DIR_GRACE_S or (waited < RUN_DIR_WAIT_S and self.port.trainer_seen()):
                return False
            if waited >= RUN_DIR_WAIT_S:
                self.port.log("warning", f"a trainer publishes trainer/run_dir but no run folder came in "
                                         f"{RUN_DIR_WAIT_S:.0f} s: starting without looking for a checkpoint")
        self.resume_decided = True
        path = self.checkpoint_path()
        if wanted and path.is_file():
            self.resume_path = path
        return True

    def _discover(self, now: float) -> None:
        if not self._decide_resume(now):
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
        elif self.pose is not None:
            self._next_episode(now)

    def _next_episode(self, now: float) -> None:
        """No reset service: begin the next episode here, or drive to its start cell first."""
        if self.drive_to_start:
            self._begin_return(now)
        else:
            self._start_episode(now)

    def _request_reset(self, now: float) -> None:
        self.phase = Phase.RESETTING
        self.reset_ok = False
        self.reset_mark = self.odom_count
        self.reset_pending = self.port.request_reset()
        self.reset_sent_at = now
        if not self.reset_pending:
            self.retry_at = now + RESET_RETRY_S

    def on_reset_answer(self, success: bool, message: str, now: float) -> None:
        """The reset service answered (``success`` False: refused or failed; retried)."""
        self.reset_pending = False
        if self.phase is not Phase.RESETTING:
            return
        if not success:
            self.port.log("info", f"reset refused: {message}", 5.0)
            self.retry_at = now + RESET_RETRY_S
            return
        self.reset_ok = True
        self.reset_ok_at = now
        if not self.lockstep:
            self.reset_mark = self.odom_count + 1      # realtime: the 2nd odometry after the answer
        self._after_reset(now)

    def _after_reset(self, now: float) -> None:
        if self.reset_ok and self.odom_count > self.reset_mark:
            self._start_episode(now)

    def _fail(self, message: str) -> None:
        self.failed = message
        self.phase = Phase.DONE

    def _ensure_learner(self, start_cell: tuple[int, int]) -> bool:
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
            world, source = model_world(self.cfg, self.walls,
                                        self.frame, goal, start_cell, p["use_world"])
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
            if not self.learn and hasattr(agent, "explore"):
                agent.explore = False       # a policy agent in eval: its greedy action, not a sample
            self.agents[goal] = agent
            if self.resume_path is not None and not self._resume(agent, world):
                return False
            if len(self.agents) > 1:
                self.port.log("info", f"a new goal {goal}: a learner of its own ({len(self.agents)} goals so far)")
        self.agent = agent
        gamma = getattr(self.agent, "gamma", self.cfg.discount)
        self.scorer = PolicyScorer(world, gamma) if hasattr(world, "mdp") else None
        self.runner = ObservedEpisode(self.agent, self.table, world.max_steps, learn=self.learn)
        self.tracker = MoveTracker(self.model, p["position_tolerance"], p["heading_tolerance"],
                                   diff_drive=p["execution"] == "diff_drive",
                                   max_linear=p["max_linear_speed"], max_angular=p["max_angular_speed"],
                                   max_linear_accel=p["max_linear_accel"],
                                   max_angular_accel=p["max_angular_accel"])
        self.port.log("info", f"world model from {source}: {world.grid.rows}x{world.grid.cols}, "
                              f"{world.n_states} states, goal {goal}")
        return True

    def _resume(self, agent, world) -> bool:
        """Load the checkpoint a killed run left (once); False (the node fails) if it cannot be."""
        from ..core.agents.checkpoint import load_checkpoint, set_generator_state

        path, self.resume_path = self.resume_path, None
        try:
            done, world_rng = load_checkpoint(path, agent)
            if world_rng is not None:
                set_generator_state(world.np_random, world_rng)
        except ConfigError as exc:
            self._fail(f"cannot resume: {exc} (remove it, or set resume:=false to start over)")
            return False
        self.episode = self.resumed_from = done
        eps = f"ε {agent.schedule(done):.3g}; " if hasattr(agent, "schedule") else ""
        self.port.log("warning", f"resuming a killed run from {path}: {done} episodes done, "
                                 f"{eps}episode {done + 1} is next")
        return True

    def checkpoint_path(self) -> Path:
        """checkpoint.npz (checkpoint.pt: a neural policy agent) in the trainer's run folder, else
        ``<policy>.checkpoint.npz`` (``.pt``) beside the policy.
        """
        policy = self.policy_path()
        name = checkpoint_file_name(self.p["algorithm"], self.cfg.pg)
        if self.run_dir and not self.p["policy_out"]:
            return policy.with_name(name)
        return policy.with_name(f"{policy.stem}.{name}")

    def _checkpoint(self) -> None:
        """Write the learner's state after ``self.episode`` episodes (tabular and policy agents, train mode)."""
        from ..core.agents.checkpoint import save_checkpoint
        from ..core.agents.checkpoint import resumable

        if not (self.learn and self.p["checkpoint_every"] and resumable(self.agent)):
            return
        try:
            save_checkpoint(self.checkpoint_path(), self.agent, self.world.np_random.bit_generator.state,
                            self.episode)
        except OSError as exc:
            self.port.log("error", f"cannot write the checkpoint {self.checkpoint_path()}: {exc}", 30.0)

    def _start_episode(self, now: float) -> None:
        if not self.port.cmd_ready():
            return                  # waiting_for() says so; the next pose or tick tries again
        cell = self.frame.cell(self.pose.x, self.pose.y)
        if cell is None:
            self.port.log("error", "the robot is off the map", 5.0)
            return
        if not self._ensure_learner(cell):
            return
        if self.home is None:
            self.home = cell            # drive_to_start returns here (the first episode's start)
        s = self._state(*self._pose3())
        self.goal_used = self.goal_seq
        a = self.runner.begin(self.episode, s, self.pose.time_s)
        self.phase = Phase.RUNNING
        self.trajectory = [self._pose3()]
        self._stuck = (None, 0)
        if self.lockstep:
            self._lockstep_send(self.model.command(a), now)
        else:
            self._begin_move(s, a, now)

    def _lockstep_step(self, now: float) -> None:
        a = self._arrived(self._state(*self._pose3()), now)
        if a is not None:
            self._lockstep_send(self.model.command(a), now)

    def _lockstep_send(self, velocity: Velocity, now: float) -> None:
        self.port.send(velocity, self.pose.stamp)
        self._pending = (velocity, self.pose.stamp, now)

    def _resend(self, now: float) -> None:
        """Lock-step: no odometry answered the last command for LOCKSTEP_RESEND_S: send it again.

        Only stamped commands: the simulator takes a move only when its stamp is
        that of the latest odometry, so a command that did arrive and a copy of
        it are one step, never two (a flood on /cmd_vel can overflow the
        simulator's queue and drop the agent's command).
        """
        velocity, stamp, _ = self._pending
        self.port.send(velocity, stamp)
        self._pending = (velocity, stamp, now)
        self.resends += 1
        if self.resends in (1, 10, 100, 1000):
            self.port.log("warning", f"lockstep: no odometry answered a command in {LOCKSTEP_RESEND_S:g} s: "
                                     f"sent again ({self.resends} so far)")

    def _arrived(self, state: int | None, now: float) -> int | None:
        """The robot's move ended in ``state`` (None: off the map): learn; the next action.

        None when the episode is over (it has been ended then).
        """
        if state is None:
            self._off_map(now)
            return None
        a = self.runner.step(state, self.pose.time_s)
        if a is None:
            self._end_episode(now)
        return a

    def _off_map(self, now: float) -> None:
        self.port.log("error", "the robot left the map: episode stopped")
        self.runner.stop()
        self._end_episode(now)

    def _end_episode(self, now: float) -> None:
        self.port.send(ZERO, self.pose.stamp if self.pose else None)
        rec = self.runner.result()
        start = self.runner.start_state
        rec.start = describe_state(self.world, start)
        last = self.episode + 1 >= self.p["episodes"]
        view_due = self.p["visualize"] and (now >= self.view_due or last)
        Q = self.agent.q_values() if self.scorer is not None or view_due else None
        if self.scorer is not None:          # from where this episode began
            rec.greedy_steps, rec.greedy_optimal = self.scorer.score(Q, start)
            rec.extra["optimal_steps"] = self.scorer.optimal_from(start)
        self.port.publish_result(self.result_json(rec))
        if view_due:
            self._publish_view(Q, start, now, last)
        self.episode += 1
        every = self.p["save_every"]
        if self.learn and every and self.episode % every == 0:
            self.save()
        every = self.p["checkpoint_every"]
        if every and self.episode % every == 0 and self.episode < self.p["episodes"]:
            self._checkpoint()
        if self.episode >= self.p["episodes"]:
            self._done(now)
        elif self.use_reset:
            self._request_reset(now)
        elif self.drive_to_start:
            self._begin_return(now)
        else:
            self.phase = Phase.WAIT_GOAL
            self._advance(now)

    def _publish_view(self, Q, start: int, now: float, last: bool) -> None:
        """The policy view of ``Q`` (greedy path from ``start``) and the episode's trajectory, for RViz."""
        watched, _ = self.port.viz_watched()
        self.view_due = now + self.p["viz_period"] * (1 if watched else UNWATCHED_VIEW_FACTOR)
        self.port.publish_trajectory(self.trajectory)
        if Q is None:
            return              # a continuous policy: no table of actions to draw
        from .policy_view import PolicyViewer

        if self.viewer is None or self.viewer.model is not self.model:
            self.viewer = PolicyViewer(self.world, self.model, self.frame)
        values = getattr(self.agent, "values", None)
        V = values() if values is not None else None
        path, reached = self.scorer.greedy_path(Q, start) if self.scorer is not None else ([], False)
        view = self.viewer.view(Q, V, path, reached)
        self.port.publish_view(view, self.frame)
        self.port.log("info", view.scale_line(), 0.0 if last else 60.0)

    def result_json(self, rec: EpisodeRecord) -> str:
        """The agent/episode_result line of ``rec``: the record plus the run's context."""
        p = self.p
        d = rec.to_dict()
        d.update(algorithm=p["algorithm"], world=p["world"] or "map", seed=p["seed"], mode=p["mode"],
                 robot=self.robot.value, stepping=p["stepping"], model=self.model_source, session=self.session)
        if self.resumed_from is not None:
            d["resumed_from"] = self.resumed_from
        if has_loss(self.agent):
            d["loss"] = training_loss(self.agent)      # the last update's (None before the first)
        d.setdefault("optimal_steps", None)
        return json.dumps(d, separators=(",", ":"))

    def _done(self, now: float) -> None:
        self.phase = Phase.DONE
        self.port.log("info", f"finished {self.episode} episodes")
        if not self.learn:
            return
        if not self.p["policy_out"] and self.run_dir is None:
            # a trainer may not have announced its run folder yet: give it a moment
            self.save_due = now + RUN_DIR_GRACE_S
            return
        self.save()

    # -------------------------------------------------------- realtime mode
    def _begin_move(self, s: int, a: int, now: float) -> None:
        """Start driving action ``a``; blocked moves complete at once (collisions)."""
        pose = self._pose3()
        while not self.tracker.begin(s, a, pose):
            a = self.runner.step(s, self.pose.time_s)
            if a is None:
                self._end_episode(now)
                return
        self.move_started = self.port.ros_time()
        self._control(pose, s, now)

    def on_control(self, now: float) -> None:
        """The realtime control loop's tick (10 per control period, on the ROS clock)."""
        if self.phase not in (Phase.RUNNING, Phase.RETURNING) or self.pose is None:
            return
        if now - self.odom_at > self.p["odom_timeout"]:
            return      # the watchdog in on_tick has stopped the robot
        pose = self._pose3()
        if self.phase is Phase.RETURNING:
            self._return_control(pose, self._state(*pose), now)
        else:
            self._control(pose, self._state(*pose), now)

    def step_timeout(self) -> float:
        """``step_timeout``, or 5 control periods -- longer where a speed cap makes a move slower."""
        if self.p["step_timeout"]:
            return self.p["step_timeout"]
        slow = self.model.v_nominal / self.tracker.v_cap if self.tracker.v_cap > 0 else 1.0
        return 5.0 * self.p["control_period"] * max(1.0, slow)

    def _track(self, pose, state: int | None) -> str:
        """One control tick of the current move: ``driving`` (a command was sent), ``stalled``
        (it timed out without leaving its state: counted in ``_stuck``) or ``over``.
        """
        elapsed = self.port.ros_time() - self.move_started
        timed_out = elapsed > self.step_timeout()
        v = None if timed_out else self.tracker.update(pose, state)
        if v is not None:
            self.port.send(v, None)
            return "driving"
        if timed_out and state == self.tracker.start_state:
            key = (state, self.tracker.action)
            self._stuck = (key, self._stuck[1] + 1) if self._stuck[0] == key else (key, 1)
            return "stalled"
        self._stuck = (None, 0)             # progress: a later timeout starts a new count
        return "over"

    def _control(self, pose, state: int | None, now: float) -> None:
        outcome = self._track(pose, state)
        if outcome == "driving" or (outcome == "stalled" and self._count_stuck(state, now)):
            return
        a = self._arrived(state, now)
        if a is not None:
            self._begin_move(state, a, now)

    def _count_stuck(self, state: int, now: float) -> bool:
        """A move timed out without progress (counted by :meth:`_track`); whether the episode ended as stuck.

        Each such timeout counts once as blocked (a collision); the same move from the
        same state ``stuck_after`` times in a row ends the episode as ``stuck`` (instead of
        pushing into an obstacle until ``max_steps``).
        """
        if not self._sideways_warned and not self.tracker.diff_drive and \
                self.model.command(self.tracker.action)[1] != 0.0:
            self._sideways_warned = True     # a holonomic move that needs linear.y made no progress
            self.port.log("warning", "commanded linear.y and the robot did not move sideways: a base "
                                     "without lateral motion (diff-drive)? set execution:=diff_drive")
        limit = self.p["stuck_after"]
        if not limit or self._stuck[1] < limit:
            return False
        self.port.log("warning", f"the robot made no progress on action {self.tracker.action} from "
                                 f"{describe_state(self.world, state)} {limit} times in a row: "
                                 "episode ended as stuck")
        self.runner.step(state, self.pose.time_s)        # the last try counts as blocked too
        self.runner.stop(EpisodeEnd.STUCK)
        self._end_episode(now)
        return True

    # ------------------------------------------------ drive_to_start (no reset service)
    def _begin_return(self, now: float) -> None:
        """Choose the next episode's start cell and drive there along the agent's own grid."""
        cell = self.frame.cell(self.pose.x, self.pose.y) if self.pose is not None else None
        if cell is None:
            self.port.log("error", "the robot is off the map: cannot drive to a start cell", 5.0)
            self.phase = Phase.WAIT_GOAL
            return
        if not self._ensure_learner(cell):
            self.phase = Phase.WAIT_GOAL
            return
        if self.home is None:
            self.home = cell
        target = self._pick_start()
        if target is None:
            self.port.log("warning", "no free cell to start from: waiting for a new /goal_pose")
            self.phase = Phase.WAIT_GOAL
            return
        if self._state(*self._pose3()) in self._target_states(target):
            self._start_episode(now)
            return
        self.return_target = target
        self.return_blocked = set()
        self._stuck = (None, 0)
        self.phase = Phase.RETURNING
        self.port.log("info", f"driving to the start cell {target} for episode {self.episode + 1}")
        self._return_step(self._state(*self._pose3()), now)

    def _pick_start(self) -> tuple[int, int] | None:
        """The fixed start (the ``start`` parameter, else the first episode's start), or a random free cell."""
        grid = self.world.grid
        if not self.cfg.random_start:
            home = tuple(self.home)
            if grid.cells[home] == WALL or home == tuple(grid.goal):
                self.port.log("warning", f"the start cell {home} is blocked or the goal in the agent's grid")
                return None
            return home
        free = [c for c in grid.free_cells() if tuple(c) != tuple(grid.goal)]
        return tuple(free[int(self.start_rng.integers(len(free)))]) if free else None

    def _target_states(self, cell: tuple[int, int]) -> list[int]:
        """The states to drive to: the cell; for ssmr at the fixed start, with the world's start heading."""
        bins = getattr(self.world, "heading_bins", None)
        if self.robot is RobotKind.SSMR and bins:
            if not self.cfg.random_start:
                return [self.world.state_of(cell, self.world.start_heading)]
            return [self.world.state_of(cell, h) for h in range(bins)]
        return [self.world.state_of(cell)]

    def _route_step(self, s: int, a: int) -> int | None:
        """Where the robot model takes ``a`` from ``s``; None into a wall, a hole, or into the goal from elsewhere."""
        s2 = self.model.target(s, a)
        if s2 is None or s2 == s or (s, a) in self.return_blocked:
            return None
        cell = tuple(self.world.cell_of(s2))
        grid = self.world.grid
        if grid.cells[cell] == HOLE or (cell == tuple(grid.goal) and tuple(self.world.cell_of(s)) != cell):
            return None         # into a hole, or back into the goal (turning on it, to leave, is fine)
        return s2

    def _return_step(self, state: int | None, now: float) -> None:
        """At ``state`` on the way to the start cell: begin the episode there, or the next move."""
        if state is None:
            self.port.log("error", "the robot left the map while driving to the start cell")
            self._give_up_return(now)
            return
        if state in self._target_states(self.return_target):
            self.port.send(ZERO, None)
            self._start_episode(now)
            return
        route = shortest_route(state, self._target_states(self.return_target), self.world.n_actions,
                               self._route_step)
        if not route or not self.tracker.begin(state, route[0], self._pose3()):
            self.port.log("warning", f"no route from {describe_state(self.world, state)} to the start "
                                     f"cell {self.return_target} in the agent's grid")
            self._give_up_return(now)
            return
        self.move_started = self.port.ros_time()

    def _return_control(self, pose, state: int | None, now: float) -> None:
        outcome = self._track(pose, state)
        if outcome == "driving":
            return
        if outcome == "stalled" and self._stuck[1] >= max(1, self.p["stuck_after"]):
            # something the map does not show: route around it
            self.port.log("warning", f"no progress on action {self.tracker.action} from "
                                     f"{describe_state(self.world, state)} towards the start cell "
                                     f"{self.return_target}: taken as blocked, finding another way")
            self.return_blocked.add(self._stuck[0])
            self._stuck = (None, 0)
        self._return_step(state, now)

    def _give_up_return(self, now: float) -> None:
        """The start cell cannot be reached: the next episode begins where the robot stands."""
        self.port.send(ZERO, None)
        state = self._state(*self._pose3()) if self.pose is not None else None
        if state is None or self.world.is_goal(state):      # no episode can begin off the map or at the goal
            self.port.log("warning", "cannot reach the start cell: waiting for a new /goal_pose")
            self.goal_used = self.goal_seq
            self.phase = Phase.WAIT_GOAL
            return
        self.port.log("warning", f"cannot reach the start cell {self.return_target}: episode "
                                 f"{self.episode + 1} begins where the robot stands")
        self._start_episode(now)

    # ------------------------------------------------------------ the clock
    def on_tick(self, now: float) -> None:
        """The steady-clock housekeeping timer (every 0.1 s): watchdog, retries, status, saving."""
        if self.save_due is not None and (self.run_dir is not None or now >= self.save_due):
            self.save()
        if self._pending is not None and self.phase is Phase.RUNNING and self.port.stamped_commands() \
                and now - self._pending[2] > LOCKSTEP_RESEND_S:
            self._resend(now)
        if self.phase is Phase.DISCOVERING:
            self._discover(now)
        elif self.phase is Phase.RESETTING and not self.reset_pending and not self.reset_ok \
                and now >= self.retry_at:
            self._request_reset(now)
        elif self.phase is Phase.RESETTING and self.reset_pending and now - self.reset_sent_at > RESET_ANSWER_S:
            # a server that died after the call never answers (its graph entry lingers): call again
            self.port.log("warning", f"no answer from {self.p['reset_service']} in {RESET_ANSWER_S:g} s: "
                                     "calling again", 10.0)
            self._request_reset(now)
        elif self.phase is Phase.RESETTING and self.reset_ok and self.odom_count <= self.reset_mark \
                and now - self.reset_ok_at > RESET_ANSWER_S:
            # the reset's odometry went out before the simulator had matched this node's subscription
            # (another /odom reader -- a recorder, RViz -- let it go ahead): it never comes, reset again
            self.port.log("warning", f"{self.p['reset_service']} succeeded but no odometry followed in "
                                     f"{RESET_ANSWER_S:g} s: resetting again", 10.0)
            self._request_reset(now)
        elif self.phase in (Phase.RUNNING, Phase.RETURNING) and now - self.odom_at > self.p["odom_timeout"] \
                and not self.stale_warned:
            self.stale_warned = True
            self.port.send(ZERO, None)
            self.port.log("warning", f"no odometry for {self.p['odom_timeout']:g} s: robot stopped, "
                                     "waiting")
        if self.phase is Phase.RUNNING and self.lockstep and self.use_reset and \
                now - self.odom_at > LOCKSTEP_LOST_FACTOR * self.p["odom_timeout"] and self.port.reset_ready():
            # lock-step and nothing answers: the simulator was restarted (or lost the command);
            # the episode in flight is recorded as stopped and a reset starts the next one
            self.port.log("warning", f"lockstep: no odometry for {now - self.odom_at:.1f} s: episode "
                                     f"{self.episode + 1} stopped, resetting (was the simulator restarted?)")
            self.runner.stop()
            self._end_episode(now)
        if self.phase is Phase.RUNNING and self.p["visualize"] and now >= self.trajectory_due:
            self.trajectory_due = now + self.p["viz_period"]
            if self.port.viz_watched()[1]:          # live, for a viewer; the episode's end publishes it anyway
                self.port.publish_trajectory(self.trajectory)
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
            self._checkpoint()          # the episodes done so far; the one in flight is lost
            path = self.save()
            self.port.log("info", f"stopped by {signal_name}; policy saved to {path}")
            return path
        return None

    def policy_path(self) -> Path:
        p = self.p
        if p["policy_out"]:
            return Path(p["policy_out"])
        name = policy_file_name(p["algorithm"], self.cfg.pg)
        if self.run_dir:
            return Path(self.run_dir) / name
        return Path("runs") / (f"policy-{Path(p['world'] or 'map').stem}-{p['algorithm']}-s{p['seed']}"
                               f"{Path(name).suffix}")

    def save(self) -> Path | None:
        """Write the policy atomically; its path, or None: nothing to write yet (or it failed)."""
        if self.agent is None:
            return None
        self.save_due = None
        path = self.policy_path()
        if self.phase is Phase.DONE:        # the run is complete: nothing to resume
            try:
                self.checkpoint_path().unlink(missing_ok=True)
            except OSError:
                pass
        if self._saved == (self.episode, path):
            return path             # nothing learned since the last save
        try:
            self.agent.save(path)
            for goal, agent in self.agents.items():     # the other goals' learners, beside it
                if agent is not self.agent:
                    agent.save(path.with_name(f"{path.stem}-goal{goal[0]}_{goal[1]}{path.suffix}"))
        except OSError as exc:
            self.port.log("error", f"cannot save the policy to {path}: {exc}")
            return None
        self._saved = (self.episode, path)
        self.port.log("info", f"policy saved to {path}")
        self.port.policy_saved(str(path.resolve()), self.episode)
        return path
