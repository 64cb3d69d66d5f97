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

"""How the grid agent drives a robot in realtime (no rclpy), as :mod:`.agent_node` describes.

:class:`MoveTracker` is the closed-loop law of one move; :class:`MoveDriver` drives the episode's
moves with it, and :class:`ReturnToStart` the way back to the start cell, for an
:class:`~gridnav_ros.nodes.agent_control.AgentController` (``ctrl``), on its pose, model and phase.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.records.metrics import EpisodeEnd
from ..core.worlds.grid import HOLE, WALL
from ..core.worlds.mdp import shortest_route
from ..core.robots.ssmr import SSMRAction, wrap_angle
from ..core.worlds.pool import describe_state
from .episode import Phase
from .robots import ZERO, HolonomicModel, Pose, RobotKind, RobotModel, Velocity, cap_velocity


class MoveTracker:
    """Closed-loop execution of one action on a robot that moves continuously (realtime mode).

    :meth:`begin` aims at the state the action leads to without noise;
    :meth:`update` returns the velocity to send for the latest pose, or None
    when the move is over: the robot is within ``position_tolerance`` (of a
    cell) and ``heading_tolerance`` (of a heading bin) of the target, or it
    ended up in a state that is neither the start nor the target (the world
    deflected it).  Speeds never exceed one cell (one bin) per control period,
    and a proportional law with gain ``gain / period`` slows the robot down
    near the target, so a robot that integrates velocity arrives without
    overshoot and a stepping simulator sees exactly one move.
    """

    def __init__(self, model: RobotModel, position_tolerance: float = 0.05,
                 heading_tolerance: float = 0.05, gain: float = 3.0, *, diff_drive: bool = False,
                 max_linear: float = 0.0, max_angular: float = 0.0, max_linear_accel: float = 0.0,
                 max_angular_accel: float = 0.0, dt: float | None = None) -> None:
        self.model = model
        self.tol_xy = position_tolerance * model.frame.resolution
        bins = getattr(model, "bins", 1)
        self.tol_yaw = heading_tolerance * 2.0 * math.pi / bins
        self.k = gain / model.period
        # diff_drive: grid moves of a holonomic world driven with linear.x and angular.z only
        self.diff_drive = bool(diff_drive) and isinstance(model, HolonomicModel)
        w_nominal = getattr(model, "w_nominal", (math.pi / 2.0) / model.period)
        self.v_cap = min(model.v_nominal, max_linear) if max_linear > 0 else model.v_nominal
        self.w_cap = min(w_nominal, max_angular) if max_angular > 0 else w_nominal
        self.accel = (max_linear_accel, max_angular_accel)
        self.dt = dt if dt is not None else model.period / 10.0
        self._last: Velocity = ZERO
        self.start_state = self.target_state = -1
        self.action = -1
        self._goal_xy = (0.0, 0.0)

    def begin(self, state: int, action: int, pose: Pose) -> bool:
        """Start ``action`` from ``state``; False if a wall blocks it (nothing to drive)."""
        target = self.model.target(state, action)
        if target is None:
            return False
        self.start_state, self.target_state, self.action = state, target, action
        if isinstance(self.model, HolonomicModel):
            dx, dy = self.model.displacement(action)
            x0, y0, _ = self.model.pose(state)
            self._goal_xy = (x0 + dx, y0 + dy)      # unwrapped, for wrapping edges
        else:
            self._goal_xy = self.model.pose(target)[:2]
        return True

    def update(self, pose: Pose, state: int | None) -> Velocity | None:
        """The command for ``pose`` (whose discrete state is ``state``), or None: move over."""
        if state is not None and state != self.start_state and state != self.target_state:
            return None
        tx, ty, tyaw = self.model.pose(self.target_state)
        x, y, yaw = pose
        yaw_err = 0.0 if self.diff_drive else wrap_angle(tyaw - yaw)   # a grid move has no heading
        if state == self.target_state and math.hypot(tx - x, ty - y) < self.tol_xy \
                and abs(yaw_err) < self.tol_yaw:
            self._last = ZERO
            return None
        if self.diff_drive:
            v = self._unicycle(x, y, yaw)
        elif isinstance(self.model, HolonomicModel):
            v = self._holonomic(x, y)
        else:
            v = self._skid_steer(x, y, yaw, tyaw)
        return self._limited(v)

    def _limited(self, v: Velocity) -> Velocity:
        """``v`` within the speed caps and, from the last command, the acceleration limits."""
        vx, vy, wz = v
        speed = math.hypot(vx, vy)
        if speed > self.v_cap > 0.0:
            vx, vy = vx * self.v_cap / speed, vy * self.v_cap / speed
        wz = _clamp(wz, self.w_cap)
        a_lin, a_ang = self.accel
        lx, ly, lw = self._last
        if a_lin > 0.0:
            step = a_lin * self.dt
            vx, vy = lx + _clamp(vx - lx, step), ly + _clamp(vy - ly, step)
        if a_ang > 0.0:
            wz = lw + _clamp(wz - lw, a_ang * self.dt)
        self._last = (vx, vy, wz)
        return self._last

    def _unicycle(self, x: float, y: float, yaw: float) -> Velocity:
        """Turn to face the target cell, then drive to its centre (linear.x and angular.z only)."""
        gx, gy = self._goal_xy
        if self.model.pose(self.target_state)[:2] != self._goal_xy and \
                self.model.state_at(x, y, 0.0) == self.target_state:
            gx, gy = self.model.pose(self.target_state)[:2]   # arrived across a wrapping edge
        ex, ey = gx - x, gy - y
        dist = math.hypot(ex, ey)
        err = wrap_angle(math.atan2(ey, ex) - yaw)
        if abs(err) > TURN_FIRST_RAD and dist > self.tol_xy:
            return 0.0, 0.0, self.k * err                     # turn on the spot first
        speed = min(self.v_cap, self.k * dist) * max(0.0, math.cos(err))
        return speed, 0.0, self.k * err

    def _holonomic(self, x: float, y: float) -> Velocity:
        gx, gy = self._goal_xy
        if self.model.pose(self.target_state)[:2] != self._goal_xy and \
                self.model.state_at(x, y, 0.0) == self.target_state:
            gx, gy = self.model.pose(self.target_state)[:2]   # arrived across a wrapping edge
        vx, vy = self.k * (gx - x), self.k * (gy - y)
        return cap_velocity(vx, vy, 0.0, self.model.v_nominal, 0.0)

    def _skid_steer(self, x: float, y: float, yaw: float, tyaw: float) -> Velocity:
        m = self.model
        w_max = m.w_nominal
        if self.action in (SSMRAction.SPIN_LEFT, SSMRAction.SPIN_RIGHT):
            return 0.0, 0.0, _clamp(self.k * wrap_angle(tyaw - yaw), w_max)
        gx, gy = self._goal_xy
        ex, ey = gx - x, gy - y
        dist = math.hypot(ex, ey)
        backward = self.action == SSMRAction.BACKWARD
        if dist > 0.25 * m.frame.resolution:        # steer towards the target point
            bearing = math.atan2(ey, ex) + (math.pi if backward else 0.0)
            err = wrap_angle(bearing - yaw)
            speed = min(m.v_nominal, self.k * dist) * max(0.0, math.cos(err))
            return (-speed if backward else speed), 0.0, _clamp(self.k * err, w_max)
        along = ex * math.cos(yaw) + ey * math.sin(yaw)   # close: settle on the centre and heading
        return _clamp(self.k * along, m.v_nominal), 0.0, _clamp(self.k * wrap_angle(tyaw - yaw), w_max)


#: diff_drive: a heading error above this (rad) turns on the spot before driving
TURN_FIRST_RAD = math.radians(20.0)


def _clamp(v: float, limit: float) -> float:
    return max(-limit, min(limit, v))


class MoveDriver:
    """The episode's moves, each driven to its target by a :class:`MoveTracker`.

    A move that times out in its state counts as blocked; ``stuck_after`` such in a row end the episode
    as ``stuck``.
    """

    def __init__(self, ctrl) -> None:
        self.ctrl = ctrl
        self.tracker: MoveTracker | None = None
        self.started = 0.0               # ROS time (s) the current move began
        self.stuck: tuple = (None, 0)    # ((state, action), timeouts in a row without progress)
        self._sideways_warned = False

    def new_model(self, model) -> None:
        """A new robot model (a new map or goal): a tracker of its moves."""
        p = self.ctrl.p
        self.tracker = MoveTracker(model, p["position_tolerance"], p["heading_tolerance"],
                                   diff_drive=p["execution"] == "diff_drive",
                                   max_linear=p["max_linear_speed"], max_angular=p["max_angular_speed"],
                                   max_linear_accel=p["max_linear_accel"],
                                   max_angular_accel=p["max_angular_accel"])

    def begin(self, s: int, a: int, now: float) -> None:
        """Start driving action ``a``; moves the map shows blocked complete at once (collisions).

        In eval the policy does not change: the same blocked move ``stuck_after`` times in a row from one
        state would be chosen again up to ``max_steps``, so the episode ends there as ``stuck``.
        """
        c = self.ctrl
        pose = c.pose3()
        limit = c.p["stuck_after"]
        tries = 0                           # the blocked tries of ``a`` in a row
        while not self.tracker.begin(s, a, pose):
            tries += 1
            nxt = c.runner.step(s, c.pose.time_s)
            if nxt is None:
                c.end_episode(now)
                return
            if nxt != a:
                tries = 0
            elif not c.learn and limit and tries >= limit:
                self._end_as_stuck(f"the policy's action {a} from {describe_state(c.world, s)} is blocked on "
                                   f"the map, chosen {tries} times in a row (eval: it does not learn)", now)
                return
            a = nxt
        self.started = c.port.ros_time()
        self.control(pose, s, now)

    def step_timeout(self) -> float:
        """``step_timeout``, or 5 control periods -- longer where a speed cap makes a move slower."""
        p = self.ctrl.p
        if p["step_timeout"]:
            return p["step_timeout"]
        slow = self.ctrl.model.v_nominal / self.tracker.v_cap if self.tracker.v_cap > 0 else 1.0
        return 5.0 * p["control_period"] * max(1.0, slow)

    def track(self, pose, state: int | None) -> str:
        """One control tick of the current move: ``driving`` (a command was sent), ``stalled``
        (it timed out without leaving its state: counted in ``stuck``) or ``over``.
        """
        timed_out = self.ctrl.port.ros_time() - self.started > self.step_timeout()
        v = None if timed_out else self.tracker.update(pose, state)
        if v is not None:
            self.ctrl.port.send(v, None)
            return "driving"
        if timed_out and state == self.tracker.start_state:
            key = (state, self.tracker.action)
            self.stuck = (key, self.stuck[1] + 1) if self.stuck[0] == key else (key, 1)
            return "stalled"
        self.stuck = (None, 0)             # progress: a later timeout starts a new count
        return "over"

    def control(self, pose, state: int | None, now: float) -> None:
        """A control tick of the episode: drive on, or learn from the move's end and begin the next."""
        outcome = self.track(pose, state)
        if outcome == "driving" or (outcome == "stalled" and self._count_stuck(state, now)):
            return
        a = self.ctrl.arrived(state, now)
        if a is not None:
            self.begin(state, a, now)

    def _count_stuck(self, state: int, now: float) -> bool:
        """A move timed out without progress (counted by :meth:`track`); whether the episode ended as stuck."""
        c, tracker = self.ctrl, self.tracker
        if not self._sideways_warned and not tracker.diff_drive and c.model.command(tracker.action)[1] != 0.0:
            self._sideways_warned = True     # a holonomic move that needs linear.y made no progress
            c.port.log("warning", "commanded linear.y and the robot did not move sideways: a base "
                                  "without lateral motion (diff-drive)? set execution:=diff_drive")
        limit = c.p["stuck_after"]
        if not limit or self.stuck[1] < limit:
            return False
        c.runner.step(state, c.pose.time_s)        # the last try counts as blocked too
        self._end_as_stuck(f"the robot made no progress on action {tracker.action} from "
                           f"{describe_state(c.world, state)} {limit} times in a row", now)
        return True

    def _end_as_stuck(self, why: str, now: float) -> None:
        """End the episode as ``stuck``, with one warning saying why."""
        c = self.ctrl
        c.port.log("warning", f"{why}: episode ended as stuck")
        c.runner.stop(EpisodeEnd.STUCK)
        c.end_episode(now)


class ReturnToStart:
    """No reset service, ``reset_mode: drive_to_start``: to the next start cell (the fixed start, or a
    seeded random free cell) along the agent's grid, routing around moves found blocked.
    """

    def __init__(self, ctrl) -> None:
        self.ctrl = ctrl
        cfg = ctrl.cfg
        self.home: tuple[int, int] | None = tuple(cfg.start) if cfg.start else None
        self.target: tuple[int, int] | None = None
        self.blocked: set[tuple[int, int]] = set()     # moves found blocked on the way there
        self.rng = np.random.default_rng([int(cfg.seed), 2])

    def begin(self, now: float) -> None:
        """Choose the next episode's start cell and drive there (or begin the episode, already there)."""
        c = self.ctrl
        cell = c.usable_cell() if c.pose is not None else None
        if cell is None:
            c.phase = Phase.DISCOVERING         # until the pose is usable (said once)
            return
        if not c.ensure_learner(cell):
            c.phase = Phase.WAIT_GOAL
            return
        if self.home is None:
            self.home = cell
        target = self._pick()
        if target is None:
            c.port.log("warning", "no free cell to start from: waiting for a new /goal_pose")
            c.phase = Phase.WAIT_GOAL
            return
        if c.state(*c.pose3()) in self.target_states(target):
            c.start_episode(now)
            return
        self.target = target
        self.blocked = set()
        c.driver.stuck = (None, 0)
        c.phase = Phase.RETURNING
        c.port.log("info", f"driving to the start cell {target} for episode {c.episode + 1}")
        self.step(c.state(*c.pose3()), now)

    def _pick(self) -> tuple[int, int] | None:
        """The fixed start (the ``start`` parameter, else the first episode's start), or a random free cell."""
        grid = self.ctrl.world.grid
        if not self.ctrl.cfg.random_start:
            home = tuple(self.home)
            if grid.cells[home] == WALL or home == tuple(grid.goal):
                self.ctrl.port.log("warning", f"the start cell {home} is blocked or the goal in the agent's grid")
                return None
            return home
        free = [c for c in grid.free_cells() if tuple(c) != tuple(grid.goal)]
        return tuple(free[int(self.rng.integers(len(free)))]) if free else None

    def target_states(self, cell: tuple[int, int]) -> list[int]:
        """The states to drive to: the cell; for ssmr at the fixed start, with the world's start heading."""
        world = self.ctrl.world
        bins = getattr(world, "heading_bins", None)
        if self.ctrl.robot is RobotKind.SSMR and bins:
            if not self.ctrl.cfg.random_start:
                return [world.state_of(cell, world.start_heading)]
            return [world.state_of(cell, h) for h in range(bins)]
        return [world.state_of(cell)]

    def route_step(self, s: int, a: int) -> int | None:
        """Where the robot model takes ``a`` from ``s``; None into a wall, a hole, or into the goal from elsewhere."""
        world = self.ctrl.world
        s2 = self.ctrl.model.target(s, a)
        if s2 is None or s2 == s or (s, a) in self.blocked:
            return None
        cell = tuple(world.cell_of(s2))
        grid = world.grid
        if grid.cells[cell] == HOLE or (cell == tuple(grid.goal) and tuple(world.cell_of(s)) != cell):
            return None         # into a hole, or back into the goal (turning on it, to leave, is fine)
        return s2

    def step(self, state: int | None, now: float) -> None:
        """At ``state`` on the way to the start cell: begin the episode there, or the next move."""
        c = self.ctrl
        if state is None:
            c.port.log("error", "the robot left the map while driving to the start cell")
            self.give_up(now)
            return
        targets = self.target_states(self.target)
        if state in targets:
            c.port.send(ZERO, None)
            c.start_episode(now)
            return
        route = shortest_route(state, targets, c.world.n_actions, self.route_step)
        if not route or not c.driver.tracker.begin(state, route[0], c.pose3()):
            c.port.log("warning", f"no route from {describe_state(c.world, state)} to the start "
                                  f"cell {self.target} in the agent's grid")
            self.give_up(now)
            return
        c.driver.started = c.port.ros_time()

    def control(self, pose, state: int | None, now: float) -> None:
        """A control tick on the way: drive on, or route on from where the move ended."""
        driver = self.ctrl.driver
        outcome = driver.track(pose, state)
        if outcome == "driving":
            return
        if outcome == "stalled" and driver.stuck[1] >= max(1, self.ctrl.p["stuck_after"]):
            # something the map does not show: route around it
            self.ctrl.port.log("warning", f"no progress on action {driver.tracker.action} from "
                                          f"{describe_state(self.ctrl.world, state)} towards the start cell "
                                          f"{self.target}: taken as blocked, finding another way")
            self.blocked.add(driver.stuck[0])
            driver.stuck = (None, 0)
        self.step(state, now)

    def give_up(self, now: float) -> None:
        """The start cell cannot be reached: the next episode begins where the robot stands."""
        c = self.ctrl
        c.port.send(ZERO, None)
        state = c.state(*c.pose3()) if c.pose is not None else None
        if state is None or c.world.is_goal(state):      # no episode can begin off the map or at the goal
            c.port.log("warning", "cannot reach the start cell: waiting for a new /goal_pose")
            c.goal_used = c.goal_seq
            c.phase = Phase.WAIT_GOAL
            return
        c.port.log("warning", f"cannot reach the start cell {self.target}: episode "
                              f"{c.episode + 1} begins where the robot stands")
        c.start_episode(now)
