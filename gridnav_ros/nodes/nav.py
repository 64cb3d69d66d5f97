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

"""The nav worlds (``world: nav_stage1`` .. ``nav_stage4``, docs/nav.md) behind ROS, as pure controllers
(no rclpy): what ``sim_node`` and ``agent_node`` run there (their nodes: :mod:`.nav_nodes`).

:class:`NavSim` owns a :class:`~gridnav_ros.core.nav.vec.VecNav` of one world stepped by continuous commands,
its episode ``i`` (the ``i``-th ``/reset_world``, from 0) seeded ``seed + i`` as ``gridnav play --seed`` seeds
its ``i``-th, so a lock-step run repeats the headless greedy evaluation episode for episode (``episode_seeds:
train``: one sequence seeded ``seed``, as ``gridnav train --env``'s environment draws its episodes).  Sim time
counts steps of ``dt``; in lock-step the world never truncates (the agent counts its steps); ``realtime`` it runs
on its own, ending an episode at the stage's ``max_steps`` too and starting the next at once, with a new goal
(TB3's environment respawning it).  :class:`NavAgentController`
drives a policy trained headless (``gridnav train --env gridnav/NavStageN-v0``) from /scan, /odom, /bumper and
/goal_pose, rebuilding the observation as ``VecNav.observe`` builds it: lock-step against sim_node, or
``realtime`` on a robot (every ``dt`` it acts on the newest messages; each new /goal_pose is an episode); in
mode train (lock-step) it trains that run's DQN with the headless learner, in the training loop's call order.
Topics: docs/ros.md, "The nav worlds".
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..core.base.errors import ConfigError
from ..core.nav.config import make_nav_config, step_rewards, wrap
from ..core.nav.stages import STAGES, make_stage
from ..core.nav.vec import VecNav
from ..core.records.metrics import EpisodeEnd
from ..core.training.learners import make_learner
from ..core.training.loop import EpisodeTally
from ..core.worlds.grid import WALL, GridMap
from ..core.worlds.rewards import Event
from .arena_sim import HUGE_FACTOR, frames_ns
from .episode import LearnerFinish, LockstepStates, Phase, StateMsgs, result_line
from .params import world_family
from .persistence import PolicyStore

#: /map's cell side (m)
MAP_RESOLUTION = 0.05
#: the sim's world never truncates an episode: the agent does, at its max_steps
NEVER = 10 ** 9


def is_nav_world(world: Any) -> bool:
    return world_family(world) == "nav"


def nav_world(stage) -> str:
    """The world of TB3 stage ``stage`` (1 .. 4: ``nav_stage1`` ..); a ConfigError names another."""
    world = f"nav_stage{stage}"
    if world not in STAGES or isinstance(stage, bool):
        raise ConfigError(f"stage {stage!r} is not a nav stage (1 .. {len(STAGES)})")
    return world


def nav_env_id(world: str) -> str:
    """The Gymnasium id (discrete actions) of nav world ``world``."""
    return f"gridnav/NavStage{STAGES[world]}-v0"


class NavSim:
    """One nav world, its clock and its episodes (see the module docstring)."""

    def __init__(self, world: str, seed: int, episode_seeds: str = "play", realtime: bool = False) -> None:
        steps = {} if realtime else {"max_steps": NEVER}        # realtime: the stage's own
        self.config = make_nav_config({"stage": world, "actions": "continuous", **steps})
        self.nav = VecNav(self.config, 1)
        self.seed = int(seed)
        self.sequence = episode_seeds == "train"     # one generator seeded ``seed``, as NavEnv.reset(seed=seed)
        if self.sequence:
            self.nav.seed([self.seed])
        self.episodes = 0               # resets so far
        self.clock = 0                  # steps of sim time since start
        self.started = False

    @property
    def stamp_ns(self) -> int:
        return frames_ns(self.clock, self.config.dt)

    @property
    def ended(self) -> bool:
        return bool(self.nav.done[0])

    def reset(self) -> None:
        """A new episode, seeded ``seed + episodes`` (``episode_seeds: train``: the next of one sequence; one step
        of sim time).
        """
        self.clock += 1
        self.nav.reset(None if self.sequence else [self.seed + self.episodes])
        self.episodes += 1
        self.started = True

    def command(self, vx: float, vy: float, wz: float) -> tuple[tuple[float, float] | None, bool]:
        """``((v, ω), limited)`` of a /cmd_vel within the robot's limits (linear.y dropped: a diff-drive or
        skid-steer base); ``(None, False)``: NaN, infinite or over ``HUGE_FACTOR`` times a limit.
        """
        c = self.config
        if not all(math.isfinite(u) for u in (vx, vy, wz)) or \
                max(abs(vx), abs(vy)) > HUGE_FACTOR * c.max_speed or abs(wz) > HUGE_FACTOR * c.max_yaw_rate:
            return None, False
        v, w = min(max(vx, c.min_speed), c.max_speed), min(max(wz, -c.max_yaw_rate), c.max_yaw_rate)
        return (v, w), (v, w) != (vx, wz) or vy != 0.0

    def step(self, v: float, w: float) -> None:
        """Lock-step: the command held for one ``dt``."""
        self.nav.step(np.array([[v, w]]))
        self.clock += 1

    def tick(self, cmd: tuple[float, float] | None) -> bool:
        """Realtime, every ``dt``: one step of ``cmd`` (None: stopped), or where the episode has ended (or none
        has begun) the next episode instead; True: a new one (a new goal).
        """
        if self.started and not self.ended:
            self.step(*(cmd or (0.0, 0.0)))
            return False
        self.reset()
        return True

    def end_line(self) -> str:
        """How the episode that has ended ended, in words."""
        nav = self.nav
        end = "goal" if nav.success[0] else "collision" if nav.collided[0] else "truncated"
        return f"episode {self.episodes} ended ({end}) after {int(nav.t[0])} steps"

    def where(self) -> str:
        (x, y, yaw), (gx, gy) = self.nav.pose[0], self.nav.goal[0]
        return f"robot at x={x:.3f} y={y:.3f} yaw={yaw:.3f}, goal x={gx:.3f} y={gy:.3f} (frame odom = map)"

    def walls(self) -> GridMap:
        """The stage's walls as a map of ``MAP_RESOLUTION`` cells over their extent (for /map)."""
        x0, y0, x1, y1 = self.nav.extent()
        rows, cols = (max(1, round(d / MAP_RESOLUTION)) for d in (y1 - y0, x1 - x0))
        cells = np.where(self.nav.walls_in(x0, y0 + rows * MAP_RESOLUTION, 1.0 / MAP_RESOLUTION, rows, cols),
                         WALL, 0).astype(np.uint8)
        free = tuple(int(v) for v in np.argwhere(cells != WALL)[0])    # (a map's start and goal: unused here)
        return GridMap(cells, free, free, resolution=MAP_RESOLUTION, origin=(x0, y0), name=self.config.stage)


def nav_agent_config(p: Mapping[str, Any]):
    """``(TrainConfig, NavConfig)`` of agent_node's policy in a nav world (checked before ROS starts): in mode eval
    the run folder's config.json (``policy``: the folder or a policy file in it), else the node's parameters; in
    mode train ``gridnav train --env gridnav/NavStageN-v0``'s settings (a DQN, lock-step).
    """
    import importlib.util

    from ..core.records.runlog import read_run_config
    from ..core.training.config import make_config
    from ..core.training.factory import check_policy_file, policy_file_name, require_torch
    from .params import _options_parsed, train_config

    if p["stepping"] == "realtime" and p["reset_service"]:
        raise ConfigError(f"parameter reset_service={p['reset_service']!r} with stepping=realtime: a robot's "
                          "episodes start on each new /goal_pose (set reset_service:='')")
    train = p["mode"] == "train"
    if train and p["algorithm"] != "dqn":
        raise ConfigError(f"parameter algorithm={p['algorithm']!r}: the nav worlds train a DQN over ROS "
                          "(algorithm: dqn); train the others headless (gridnav train --env ...)")
    if train and p["stepping"] != "lockstep":
        raise ConfigError("parameter stepping=realtime: the nav worlds train in lockstep (mode eval drives a robot)")
    if not train and not p["policy"]:
        raise ConfigError("parameter policy must name a run folder of gridnav train --env gridnav/NavStageN-v0 "
                          "(or its policy file) in mode eval")
    target = Path(p["policy"])
    if not train and not target.exists():
        raise ConfigError(f"parameter policy={str(target)!r}: no such run folder or policy file")
    if importlib.util.find_spec("gymnasium") is None:
        raise ConfigError("agent_node in the nav worlds drives a policy of a Gymnasium id and gymnasium is not "
                          "installed: pip install -r requirements.txt")
    from ..gym.nav_env import NAV_IDS

    if train:
        cfg = make_config(train_config(p).to_dict(), {"env": nav_env_id(p["world"]), "num_envs": 1,
                                                      "workers": 0, "eval_episodes": 0})
        require_torch(cfg)
        try:
            if cfg.policy:
                check_policy_file(cfg.policy)           # the policy it starts from
        except ConfigError as exc:
            raise ConfigError(f"parameter policy={cfg.policy!r}: {exc}") from None
        return cfg, make_nav_config(dict(NAV_IDS[cfg.env], **({"max_steps": cfg.max_steps} if cfg.max_steps else {})))
    folder = target if target.is_dir() else target.parent
    if (folder / "config.json").is_file() or target.is_dir():
        settings = read_run_config(folder)
    else:
        settings = _options_parsed({"env": nav_env_id(p["world"]), "algo": p["algorithm"],
                                    **{k: p[f"{k}_options"] for k in ("dqn", "pg") if p[f"{k}_options"]}})
    env = settings.get("env")
    if NAV_IDS.get(env, {}).get("stage") != p["world"]:
        raise ConfigError(f"parameter policy={str(target)!r} was trained on {env or settings.get('world')!r}, "
                          f"not on world {p['world']} ({nav_env_id(p['world'])} or its Continuous id)")
    settings = dict(settings, workers=0, eval_episodes=0)
    run = make_config(settings)
    require_torch(run)
    policy = target if target.is_file() else folder / policy_file_name(run.algo, run.pg)
    if not policy.is_file():
        raise ConfigError(f"parameter policy={str(target)!r}: no {policy.name} there (a run writes it when it ends)")
    check_policy_file(str(policy))
    cfg = make_config(dict(settings, policy=str(policy)))
    steps = p["max_steps"] or cfg.max_steps
    return cfg, make_nav_config(dict(NAV_IDS[env], **({"max_steps": steps} if steps else {})))


def beam_indices(angle_min: float, increment: float, count: int, beams: int) -> np.ndarray | None:
    """Which of a LaserScan's ``count`` ranges (``angle_min + j * increment``) lies at each of the policy's
    ``beams`` angles (``2 pi k / beams`` from straight ahead, the nearest within half an increment); None if one
    has no range there.
    """
    if count < 1 or not increment > 0.0:
        return None
    off = wrap(angle_min + increment * np.arange(count)[None, :] - 2.0 * math.pi * np.arange(beams)[:, None] / beams)
    idx = np.argmin(np.abs(off), axis=1)
    return idx if np.all(np.abs(off[np.arange(beams), idx]) <= 0.5 * increment + 1e-9) else None


class NavAgentController(LearnerFinish, LockstepStates):
    """A trained policy's greedy episodes in a nav world (see the module docstring); ``port``: an
    :class:`~gridnav_ros.nodes.episode.AgentPort`.  Phases: WAITING, RESETTING (the start state and its
    goal), RUNNING, DONE; realtime: WAITING / WAIT_GOAL (for a /goal_pose not yet driven to), RUNNING, DONE.
    """

    def __init__(self, params: Mapping[str, Any], setup, port) -> None:
        from ..core.training.factory import build_run

        super().__init__(params, port)
        self.cfg, self.config = setup
        parts = build_run(self.cfg)
        parts.pool.close()
        self.agent = parts.agent
        self.learn = params["mode"] == "train"      # the headless learner, as gridnav train's loop calls it
        self.learner = make_learner(self.agent, 1) if self.learn else None
        self.store = PolicyStore(params, self.cfg, port) if self.learn else None
        self.started = False                # training: an episode has begun (there is something to save)
        self.stage = make_stage(self.config.stage, self.config.robot_radius, self.config.start)
        self.tally = EpisodeTally(1)
        self.goal: tuple[int, float, float] | None = None      # the latest /goal_pose: (stamp, x, y)
        self.target = np.zeros(2)           # this episode's goal
        self.command = np.zeros(2)          # the last (v, ω) sent
        self.distance = self.start_distance = np.zeros(1)
        self.steps, self.episode_start_ns, self.episode_t0 = 0, 0, time.perf_counter()
        self.realtime = params["stepping"] == "realtime"
        self.live = StateMsgs()             # realtime: the newest /odom and /scan, and when each came
        self.odom_ns, self.odom_at, self.scan_at, self.goal_at = -1, -math.inf, -math.inf, math.inf
        self.goals = self.goal_used = 0     # realtime: /goal_pose messages so far, the last one driven to
        self.contact: bool | None = None    # realtime: the last /bumper (None: no bumper, the laser decides)
        self.stale = False

    # ----------------------------------------------------------- messages
    def on_goal(self, stamp_ns: int, x: float, y: float, now: float) -> None:
        self.goal = (stamp_ns, float(x), float(y))
        self.goals, self.goal_at = self.goals + 1, now
        if not self.realtime:
            self._check(now)

    def on_odom(self, stamp_ns: int, pose: tuple, stamp, now: float) -> None:
        if not self.realtime:
            return super().on_odom(stamp_ns, pose, stamp, now)
        self.live.odom, self.live.stamp, self.odom_ns, self.odom_at = pose, stamp, stamp_ns, now
        self._arrived(now)

    def on_scan(self, stamp_ns: int, ranges, now: float) -> None:
        if not self.realtime:
            return super().on_scan(stamp_ns, ranges, now)
        self.live.scan, self.scan_at = ranges, now
        self._arrived(now)

    def on_bumper(self, stamp_ns: int, contact: bool, now: float) -> None:
        if not self.realtime:
            return super().on_bumper(stamp_ns, contact, now)
        self.contact = contact
        self._arrived(now)

    def on_run_dir(self, path: str) -> None:
        """Training: the policy goes into the trainer's run folder (an evaluation writes none)."""
        if self.store is not None:
            self.store.on_run_dir(path)

    def _sensed(self, stamp_ns: int, st: StateMsgs) -> bool:
        """The scan; a start state also a /goal_pose stamped no earlier (the episode's goal)."""
        return st.scan is not None and (self.phase is Phase.RUNNING or
                                        (self.goal is not None and self.goal[0] >= stamp_ns))

    # ------------------------------------------------------------ episodes
    def observe(self, st: StateMsgs) -> tuple[np.ndarray, np.ndarray]:
        """``(obs, heading)`` of a state, as ``VecNav.observe`` builds them; sets ``distance``."""
        c = self.config
        x, y, yaw = st.odom
        d = self.target[None] - np.array([[x, y]])
        self.distance = np.hypot(*d.T)
        heading = wrap(np.arctan2(d[:, 1], d[:, 0]) - yaw)
        obs = np.concatenate([np.asarray(st.scan, dtype=np.float64)[None] / c.max_range,
                              (self.distance / c.max_range)[:, None], (heading / math.pi)[:, None],
                              self.command[None] / [c.max_speed, c.max_yaw_rate]], axis=1).astype(np.float32)
        return obs, heading

    def _begin(self, stamp_ns: int, st: StateMsgs, now: float) -> None:
        self.target, self.goal_used = np.array(self.goal[1:]), self.goals
        self.command = np.zeros(2)
        obs, _ = self.observe(st)
        self.start_distance = self.distance
        if self.learn:
            self.learner.start(obs, np.array([self.episode]))
            self.started = True
        self.tally.begin(0, {"x": st.odom[0], "y": st.odom[1], "goal": list(self.goal[1:])})
        self.episode_t0, self.episode_start_ns, self.steps = time.perf_counter(), stamp_ns, 0
        self.phase = Phase.RUNNING
        self._act(obs, st, now)

    def _act(self, obs: np.ndarray, st: StateMsgs, now: float) -> None:
        c = self.config
        a = self.learner.act()[0] if self.learn else self.agent.greedy_obs(obs)[0]
        self.command = c.unit_command(np.asarray(a, dtype=np.float32))[0] if c.continuous else \
            np.array([c.forward_speed, c.yaw_rates()[int(a)]])
        self.sender.send((float(self.command[0]), 0.0, float(self.command[1])), None if self.realtime else st.stamp,
                         now)

    def _stepped(self, stamp_ns: int, st: StateMsgs, bumper, now: float) -> None:
        c = self.config
        before = self.distance
        obs, heading = self.observe(st)
        goal, hit = self.distance < c.goal_radius, np.array([bool(bumper[1])])
        reward = step_rewards(c, self.stage, goal, hit, heading, self.command[1:], self.distance, before,
                              self.start_distance, np.array([np.min(st.scan)]))
        event = Event.GOAL if goal[0] else Event.COLLISION if hit[0] else Event.MOVE
        terminated = bool(goal[0] or hit[0])
        if self.learn:
            self.learner.feedback(obs, obs, reward, [terminated], [self.steps + 1 >= c.max_steps])   # (TimeLimit's)
        self.tally.add(reward, [event])
        self.steps += 1
        if terminated or self.steps >= c.max_steps:
            self._end_episode(event, terminated, stamp_ns, now)
        else:
            self._act(obs, st, now)

    def _end_episode(self, event: int, terminated: bool, stamp_ns: int, now: float,
                     end: EpisodeEnd | None = None) -> None:
        self.episode += 1
        rec = self.tally.record(0, self.episode, event, terminated, self.learner.epsilon(0) if self.learn else 0.0,
                                time.perf_counter() - self.episode_t0,
                                sim_time_s=(stamp_ns - self.episode_start_ns) / 1e9, time=time.time())
        if end is not None:
            rec.end, rec.success = end, False
        if self.realtime:
            self.port.send((0.0, 0.0, 0.0), None)
        # (no step_cap: that marks the arena's survival task, where reaching the cap is the success)
        self.port.publish_result(result_line(rec, self.p, stepping=self.p["stepping"], session=self.session,
                                             env=self.cfg.env))
        if self.episode >= self.p["episodes"]:
            self.phase = Phase.DONE
            self.port.log("info", f"finished {self.episode} episodes")
            if self.learn:
                self.learner.finish(self.episode)
                if not self.store.defer(now):      # (deferred: a trainer may not have announced its run folder)
                    self.save()
        elif self.realtime:
            self.phase = Phase.WAIT_GOAL
        else:
            self._request_reset(now)

    # ------------------------------------------------------------ realtime
    def _hit(self) -> bool:
        """A collision: the last /bumper where one came, else the laser's minimum under the robot's radius."""
        return self.contact if self.contact is not None else bool(np.min(self.live.scan) < self.config.robot_radius)

    def _arrived(self, now: float) -> None:
        """A new pose or reading in an episode: it ends there at the goal or in a collision, between two steps."""
        if self.phase is Phase.RUNNING and (self._hit() or
                                            np.hypot(*(self.target - self.live.odom[:2])) < self.config.goal_radius):
            self._stepped(self.odom_ns, self.live, (self.odom_ns, self._hit()), now)

    def on_control(self, now: float) -> None:
        """Realtime, every ``dt``: begin an episode for a new /goal_pose (on /odom and /scan that came after it),
        or step the running one on the newest /odom and /scan; stale ones (``odom_timeout``) stop the robot.
        """
        fresh = now - max(self.odom_at, self.scan_at) <= self.p["odom_timeout"] and \
            now - min(self.odom_at, self.scan_at) <= self.p["odom_timeout"]
        if self.phase is Phase.RUNNING and not fresh:
            if not self.stale:
                self.port.send((0.0, 0.0, 0.0), None)
                self.port.log("warning", f"no /odom or /scan for {self.p['odom_timeout']:g} s: robot stopped, waiting")
            self.stale = True
        elif self.phase is Phase.RUNNING:
            self.stale = False
            self._stepped(self.odom_ns, self.live, (self.odom_ns, self._hit()), now)
        elif self.phase in (Phase.WAITING, Phase.WAIT_GOAL) and self.goals > self.goal_used and fresh and \
                min(self.odom_at, self.scan_at) > self.goal_at and self.port.peers_ready():
            self._begin(self.odom_ns, self.live, now)

    def on_tick(self, now: float) -> None:
        if self.store is not None and self.store.due(now):
            self.save()
        if not self.realtime:
            super().on_tick(now)

    def _lost(self, now: float) -> None:
        if self.learn:
            self.agent.buffer.flush(0)      # the episode in flight is recorded as stopped, as the arena's
        self._end_episode(Event.MOVE, False, self.last_ns, now, EpisodeEnd.STOPPED)

    # ------------------------------------------------------------ finishing
    def finish(self) -> tuple[bool, str]:
        """The trainer's agent/finish: stop (training: and save); ``(success, message)``."""
        if self.learn:
            return super().finish()
        self.stop(None)
        return True, f"evaluated {self.episode} episodes (nothing learned: nothing saved)"

    def stop(self, signal_name: str | None) -> Path | None:
        """Shutting down (training, on a signal: the policy saved)."""
        saved = super().stop(signal_name) if self.learn else None
        self.phase = Phase.DONE
        if self.realtime:
            self.port.send((0.0, 0.0, 0.0), None)
        return saved


__all__ = ["NavAgentController", "NavSim", "beam_indices", "is_nav_world", "nav_agent_config", "nav_env_id",
           "nav_world"]
