"""``agent_node``: the learner and controller, using only what a real robot offers.

Run: ``ros2 run gridnav_ros agent_node --ros-args --params-file config/train.yaml``
(or ``python -m gridnav_ros.nodes.agent_node``).

=============================  =======================  =======================================
interface                      type                     meaning
=============================  =======================  =======================================
``/map`` (in, latched)         OccupancyGrid            walls (>= 50 or unknown: obstacle)
``/goal_pose`` (in, latched)   PoseStamped              the goal cell; in goal mode each new
                                                        message starts an episode
``/odom`` (in)                 Odometry                 the pose (read as a map-frame pose)
``/cmd_vel`` (out)             Twist / TwistStamped     one action (``enable_stamped_cmd_vel``)
``reset_world`` (client)       std_srvs/Trigger         restarts an episode, when it exists
``agent/episode_result`` (out) std_msgs/String          one JSON object per episode
``agent/finish`` (service)     std_srvs/Trigger         stop, zero Twist, save; answers the path
``trainer/run_dir`` (in)       std_msgs/String          where to save when ``policy_out`` is ''
=============================  =======================  =======================================

How an episode runs
-------------------
The agent turns each observed pose into the discrete state (the cell; and the
heading bin for ``robot: ssmr``), and reads reward, termination and the
step's event off its own world model -- a core world built from /map and
/goal_pose (plus, with ``use_world``, the holes, cliffs, noise and reward of
parameter ``world`` when that world's walls match /map) -- via
:class:`~gridnav_ros.nodes.worlds.OutcomeTable`.  The agent calls are those of
``core.train.run_episode``, in the same order and with the same seed
(:class:`~gridnav_ros.nodes.episode.EpisodeRunner`).

* With a ``reset_world`` service (a simulator): every episode starts with a
  reset; ``episodes`` episodes, then the agent saves and idles.
* Without one (``reset_service: ''``, or none found within ``reset_wait`` s;
  a real robot): one episode per goal, from wherever the robot stands; the
  latched goal starts the first, each new /goal_pose message the next.

``stepping: lockstep``: one /cmd_vel per action; the next /odom is its result,
and the next command is published from that odometry callback.
``stepping: realtime``: a control loop (10 × the control rate) drives each
action to its target cell centre / heading with a proportional law
(:class:`~gridnav_ros.nodes.robots.MoveTracker`); the move is over at the
target, when the robot lands elsewhere, or after ``step_timeout``.  A move
the map says is blocked is not driven at all (it counts as a collision).

Safety: a zero Twist is published when an episode ends, when odometry is older
than ``odom_timeout`` while driving, and on shutdown (SIGINT/SIGTERM).
"""

from __future__ import annotations

import enum
import json
import math
import time
from pathlib import Path
from typing import Sequence

from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from std_msgs.msg import String
from std_srvs.srv import Trigger

from ..core.errors import ConfigError
from ..core.factory import build_agent
from ..core.metrics import PolicyScorer
from . import qos
from .common import GridnavNode, run_node
from .convert import map_from_occupancy, quaternion_to_yaw, twist_message
from .episode import EpisodeRunner
from .params import agent_specs, train_config
from .robots import MoveTracker, RobotKind, make_model
from .worlds import OutcomeTable, describe_state, model_world

NODE_NAME = "agent_node"
RESET_RETRY_S = 0.2
RUN_DIR_GRACE_S = 3.0


class Phase(enum.Enum):
    """What the agent is doing."""

    WAITING = "waiting for /map and /goal_pose"
    DISCOVERING = "looking for the reset service and the simulator"
    RESETTING = "resetting the world"
    RUNNING = "running an episode"
    WAIT_GOAL = "waiting for a new /goal_pose"
    DONE = "done"


class AgentNode(GridnavNode):
    """The learner (see the module docstring)."""

    def __init__(self, context) -> None:
        super().__init__(NODE_NAME, agent_specs(), context)
        p = self.params
        self.cfg = self._config()
        self.robot = RobotKind(p["robot"])
        self.lockstep = p["stepping"] == "lockstep"
        self.learn = p["mode"] == "train"
        self.stamped = p["enable_stamped_cmd_vel"]
        self.phase = Phase.WAITING
        self.episode = 0
        # observations
        self.walls = self.frame = None
        self.goal_xy = None
        self.goal_seq = 0
        self.pose = None            # (x, y, quaternion)
        self.odom_count = 0
        self.odom_at = -math.inf
        self.odom_time = 0.0        # stamp of the latest odometry, seconds
        self.odom_stamp = None
        # learner
        self.world = self.model = self.table = self.scorer = self.agent = self.runner = None
        self.model_key = None
        self.model_source = ""
        self.tracker = None
        self.run_dir = None
        # reset bookkeeping
        self.use_reset: bool | None = None if p["reset_service"] else False
        self.discover_since = None
        self.reset_pending = False
        self.reset_ok = False
        self.reset_mark = 0
        self.retry_at = 0.0
        self.stale_warned = False
        self.move_started = 0.0
        self.goal_used = 0
        self.save_due = None
        self._saved: tuple[int, Path] | None = None   # (episode, path) of the last save
        self._make_interfaces()
        self.get_logger().info(
            f"{p['algorithm']} ({p['mode']}), robot {self.robot.value}, {p['stepping']}, "
            f"{p['episodes']} episodes, /cmd_vel {'TwistStamped' if self.stamped else 'Twist'}")

    # ------------------------------------------------------------- set-up
    def _config(self):
        p = self.params
        cfg = train_config(p)
        if p["mode"] == "eval":
            if not p["policy"]:
                raise ConfigError("parameter policy must name a policy file in mode eval")
            cfg.epsilon, cfg.epsilon_min, cfg.epsilon_schedule = 0.0, 0.0, "constant"
        return cfg.validate()

    def _make_interfaces(self) -> None:
        p = self.params
        cmd_type = TwistStamped if self.stamped else Twist
        self.cmd_pub = self.create_publisher(cmd_type, "cmd_vel", qos.COMMAND)
        self.result_pub = self.create_publisher(String, "agent/episode_result", qos.RESULTS)
        self.create_subscription(OccupancyGrid, "map", self._on_map, qos.LATCHED)
        self.create_subscription(PoseStamped, "goal_pose", self._on_goal, qos.LATCHED)
        self.odom_sub = self.create_subscription(Odometry, "odom", self._on_odom, qos.STATE)
        self.create_subscription(String, "trainer/run_dir", self._on_run_dir, qos.LATCHED)
        self.create_service(Trigger, "agent/finish", self._on_finish)
        self.reset_client = (self.create_client(Trigger, p["reset_service"])
                             if p["reset_service"] else None)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.1, self._on_tick, clock=steady)
        if not self.lockstep:
            self.create_timer(p["control_period"] / 10.0, self._on_control, clock=steady)
        self.zero = twist_message(0.0, 0.0, 0.0, self.stamped, p["base_frame"])

    # ------------------------------------------------------- observations
    def _on_map(self, msg: OccupancyGrid) -> None:
        try:
            self.walls, self.frame = map_from_occupancy(msg)
        except ConfigError as exc:
            self.get_logger().error(f"ignoring /map: {exc}")
            return
        self._advance()

    def _on_goal(self, msg: PoseStamped) -> None:
        self.goal_xy = (msg.pose.position.x, msg.pose.position.y)
        self.goal_seq += 1
        if self.phase is Phase.RUNNING and self.use_reset is False:
            self.get_logger().info("new /goal_pose: ending the current episode")
            self.runner.stop()
            self._end_episode()
        self._advance()

    def _on_run_dir(self, msg: String) -> None:
        if msg.data != self.run_dir:
            self.get_logger().info(f"trainer's run folder: {msg.data}")
        self.run_dir = msg.data

    def _on_odom(self, msg: Odometry) -> None:
        self.odom_at = time.monotonic()
        self.odom_count += 1
        self.stale_warned = False
        p = msg.pose.pose
        self.pose = (p.position.x, p.position.y, p.orientation)
        st = msg.header.stamp
        self.odom_stamp = st
        self.odom_time = st.sec + st.nanosec * 1e-9
        phase = self.phase
        if phase is Phase.RUNNING:
            if self.lockstep:
                self._lockstep_step()
        elif phase is Phase.RESETTING:
            self._after_reset()
        elif phase is Phase.WAITING:
            self._advance()

    def _observed_state(self) -> int | None:
        x, y, q = self.pose
        yaw = quaternion_to_yaw(q.x, q.y, q.z, q.w) if self.robot is RobotKind.SSMR else 0.0
        return self.model.state_at(x, y, yaw)

    def _pose3(self):
        x, y, q = self.pose
        return x, y, quaternion_to_yaw(q.x, q.y, q.z, q.w)

    # ---------------------------------------------------- episode control
    def _advance(self) -> None:
        """Move on from WAITING / DISCOVERING / WAIT_GOAL when what they wait for is there."""
        if self.phase is Phase.WAITING:
            if self.walls is None or self.goal_xy is None:
                return
            if self.use_reset is False and self.pose is None:
                return
            self.phase = Phase.DISCOVERING
            self.discover_since = time.monotonic()
        if self.phase is Phase.DISCOVERING:
            self._discover()
        elif self.phase is Phase.WAIT_GOAL and self.goal_seq > self.goal_used and self.pose is not None:
            self._start_episode()

    def _discover(self) -> None:
        if self.use_reset is None:
            ready = (self.reset_client.service_is_ready() and self.cmd_pub.get_subscription_count() > 0
                     and self.odom_sub.get_publisher_count() > 0)
            if ready:
                self.use_reset = True
                self.get_logger().info(f"using {self.reset_client.srv_name} to start episodes")
            elif time.monotonic() - self.discover_since > self.params["reset_wait"]:
                self.use_reset = False
                self.get_logger().info(f"no {self.params['reset_service']} service: one episode "
                                       "per /goal_pose, from where the robot stands")
            else:
                return
        if self.use_reset:
            self._request_reset()
        elif self.pose is not None:
            self._start_episode()

    def _request_reset(self) -> None:
        self.phase = Phase.RESETTING
        self.reset_pending, self.reset_ok = True, False
        self.reset_mark = self.odom_count
        future = self.reset_client.call_async(Trigger.Request())
        future.add_done_callback(self._on_reset_response)

    def _on_reset_response(self, future) -> None:
        self.reset_pending = False
        try:
            res = future.result()
        except Exception as exc:  # noqa: BLE001 - a failed call is retried
            res = None
            self.get_logger().warning(f"reset failed: {exc}", throttle_duration_sec=5.0)
        if res is None or not res.success:
            if res is not None:
                self.get_logger().info(f"reset refused: {res.message}", throttle_duration_sec=5.0)
            self.retry_at = time.monotonic() + RESET_RETRY_S
            return
        self.reset_ok = True
        if not self.lockstep:
            self.reset_mark = self.odom_count + 1      # realtime: the 2nd odometry after the answer
        self._after_reset()

    def _after_reset(self) -> None:
        if self.reset_ok and self.odom_count > self.reset_mark:
            self._start_episode()

    def _ensure_learner(self, start_state_cell) -> bool:
        """Build (or rebuild, after a new map or goal) the world model, scorer and agent."""
        goal = self.frame.cell(*self.goal_xy)
        if goal is None:
            self.get_logger().error("/goal_pose is off the map", throttle_duration_sec=5.0)
            return False
        key = (goal, self.walls.tobytes(), self.frame)
        if key == self.model_key:
            return True
        p = self.params
        try:
            world, source = model_world(self.cfg, self.robot, p["heading_bins"], self.walls,
                                        self.frame, goal, start_state_cell, p["use_world"])
        except ConfigError as exc:
            self.fail(f"cannot model the world: {exc}")
            return False
        self.world, self.model_source, self.model_key = world, source, key
        self.model = make_model(world, self.frame, p["control_period"])
        self.table = OutcomeTable(world)
        if self.agent is None or self.agent.n_states != world.n_states or \
                self.agent.n_actions != world.n_actions:
            try:
                self.agent = build_agent(self.cfg, world.n_states, world.n_actions, world)
            except ConfigError as exc:
                self.fail(str(exc))
                return False
        gamma = getattr(self.agent, "gamma", self.cfg.gamma)
        self.scorer = PolicyScorer(world, gamma) if hasattr(world, "mdp") else None
        self.runner = EpisodeRunner(self.agent, self.table, world.max_steps, learn=self.learn)
        self.tracker = MoveTracker(self.model, p["position_tolerance"], p["heading_tolerance"])
        self.cmd_msgs = [twist_message(*self.model.command(a), self.stamped, p["base_frame"])
                         for a in range(world.n_actions)]
        self.get_logger().info(f"world model from {source}: {world.grid.rows}x{world.grid.cols}, "
                               f"{world.n_states} states, goal {goal}")
        return True

    def _start_episode(self) -> None:
        x, y, _ = self.pose
        cell = self.frame.cell(x, y)
        if cell is None:
            self.get_logger().error("the robot is off the map", throttle_duration_sec=5.0)
            return
        if not self._ensure_learner(cell):
            return
        s = self._observed_state()
        self.goal_used = self.goal_seq
        a = self.runner.begin(self.episode, s, self.odom_time)
        self.phase = Phase.RUNNING
        if self.lockstep:
            self._send(self.cmd_msgs[a])
        else:
            self._begin_move(s, a)

    def _send(self, msg) -> None:
        if self.stamped and self.odom_stamp is not None:
            msg.header.stamp = self.odom_stamp
        self.cmd_pub.publish(msg)

    def _lockstep_step(self) -> None:
        s2 = self._observed_state()
        if s2 is None:
            self._off_map()
            return
        a = self.runner.step(s2, self.odom_time)
        if a is None:
            self._end_episode()
        else:
            self._send(self.cmd_msgs[a])

    def _off_map(self) -> None:
        self.get_logger().error("the robot left the map: episode stopped")
        self.runner.stop()
        self._end_episode()

    def _end_episode(self) -> None:
        self._send(self.zero)
        res = self.runner.result()
        res.start = describe_state(self.world, self.runner.start_state)
        if self.scorer is not None:
            res.greedy_steps, res.greedy_optimal = self.scorer.score(self.agent.q_values())
        self._publish_result(res)
        self.episode += 1
        every = self.params["save_every"]
        if self.learn and every and self.episode % every == 0:
            self._save()
        if self.episode >= self.params["episodes"]:
            self._done()
        elif self.use_reset:
            self._request_reset()
        else:
            self.phase = Phase.WAIT_GOAL
            self._advance()

    def _publish_result(self, res) -> None:
        p = self.params
        d = res.to_dict()
        d.update(algorithm=p["algorithm"], world=p["world"] or "map", seed=p["seed"], mode=p["mode"],
                 robot=self.robot.value, stepping=p["stepping"], model=self.model_source,
                 optimal_steps=self.scorer.optimal_steps if self.scorer else None)
        self.result_pub.publish(String(data=json.dumps(d, separators=(",", ":"))))

    def _done(self) -> None:
        self.phase = Phase.DONE
        self.get_logger().info(f"finished {self.episode} episodes")
        if not self.learn:
            return
        if not self.params["policy_out"] and self.run_dir is None:
            # a trainer may not have announced its run folder yet: give it a moment
            self.save_due = time.monotonic() + RUN_DIR_GRACE_S
            return
        self._save()

    def _save_if_due(self, now: float) -> None:
        if self.save_due is not None and (self.run_dir is not None or now >= self.save_due):
            self._save()

    # -------------------------------------------------------- realtime mode
    def _begin_move(self, s: int, a: int) -> None:
        """Start driving action ``a``; blocked moves complete at once (collisions)."""
        pose = self._pose3()
        while not self.tracker.begin(s, a, pose):
            a = self.runner.step(s, self.odom_time)
            if a is None:
                self._end_episode()
                return
        self.move_started = time.monotonic()
        self._control(pose, s)

    def _on_control(self) -> None:
        if self.phase is not Phase.RUNNING or self.pose is None:
            return
        if time.monotonic() - self.odom_at > self.params["odom_timeout"]:
            return      # the watchdog in _on_tick has stopped the robot
        pose = self._pose3()
        self._control(pose, self.model.state_at(*pose))

    def _control(self, pose, state) -> None:
        timeout = self.params["step_timeout"] or 5.0 * self.params["control_period"]
        v = None if time.monotonic() - self.move_started > timeout else self.tracker.update(pose, state)
        if v is not None:
            self._send(twist_message(*v, self.stamped, self.params["base_frame"]))
            return
        if state is None:
            self._off_map()
            return
        a = self.runner.step(state, self.odom_time)
        if a is None:
            self._end_episode()
        else:
            self._begin_move(state, a)

    # ------------------------------------------------------------ services
    def _on_tick(self) -> None:
        now = time.monotonic()
        self._save_if_due(now)
        if self.phase is Phase.DISCOVERING:
            self._discover()
        elif self.phase is Phase.RESETTING and not self.reset_pending and not self.reset_ok \
                and now >= self.retry_at:
            self._request_reset()
        elif self.phase is Phase.RUNNING and now - self.odom_at > self.params["odom_timeout"] \
                and not self.stale_warned:
            self.stale_warned = True
            self._send(self.zero)
            self.get_logger().warning(f"no odometry for {self.params['odom_timeout']} s: "
                                      "robot stopped, waiting")

    def _on_finish(self, _request, response):
        if self.phase is Phase.RUNNING:
            self.runner.stop()
        self.phase = Phase.DONE
        self._send(self.zero)
        path = self._save() if self.learn else None
        response.success = path is not None or not self.learn
        response.message = str(path) if path else ("eval mode: nothing to save" if not self.learn
                                                    else "nothing learned yet: not saved")
        return response

    def _policy_path(self) -> Path:
        p = self.params
        ext = ".pt" if p["algorithm"] == "dqn" else ".npz"
        if p["policy_out"]:
            return Path(p["policy_out"])
        if self.run_dir:
            return Path(self.run_dir) / ("policy.pt" if ext == ".pt" else "q_table.npz")
        return Path("runs") / f"policy-{Path(p['world'] or 'map').stem}-{p['algorithm']}-s{p['seed']}{ext}"

    def _save(self) -> Path | None:
        """Save the policy atomically (temp file + rename); the path, or None if nothing to save."""
        if self.agent is None:
            return None
        self.save_due = None
        path = self._policy_path()
        if self._saved == (self.episode, path):
            return path             # nothing learned since the last save
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            self.agent.save(path)
        except OSError as exc:
            self.get_logger().error(f"cannot save the policy to {path}: {exc}")
            return None
        self._saved = (self.episode, path)
        self.get_logger().info(f"policy saved to {path}")
        return path

    def on_stop(self, signal_name: str | None) -> None:
        self._send(self.zero)
        try:
            self.cmd_pub.wait_for_all_acked(Duration(seconds=0.5))
        except Exception:  # noqa: BLE001 - best effort on the way out
            pass
        if signal_name and self.learn and self.phase is not Phase.DONE and self.agent is not None:
            path = self._save()
            self.get_logger().info(f"stopped by {signal_name}; policy saved to {path}")


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``agent_node``."""
    return run_node(AgentNode, NODE_NAME, argv)


if __name__ == "__main__":
    raise SystemExit(main())
