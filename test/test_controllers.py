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

"""The agent's and the trainer's logic without DDS: AgentController, ArenaAgentController and
TrainerController on a fake port and a fake clock (watchdog, reset retry, goal change, save_every,
status, timeouts).
"""

from __future__ import annotations

import errno
import importlib.util
import json
import os

import numpy as np
import pytest

from gridnav_ros.core.worlds.grid import grid_values
from gridnav_ros.core.base.errors import ConfigError
from gridnav_ros.core.records.metrics import EpisodeEnd, EpisodeRecord
from gridnav_ros.core.worlds.registry import make_world
from gridnav_ros.nodes.agent_control import AgentController, agent_config
from gridnav_ros.nodes.episode import LOCKSTEP_RESEND_S, RESET_ANSWER_S, RESET_RETRY_S, ObservedPose, Phase
from gridnav_ros.nodes.params import agent_specs, trainer_specs, validate
from gridnav_ros.nodes.persistence import RUN_DIR_GRACE_S, RUN_DIR_WAIT_S
from gridnav_ros.nodes.trainer_control import TrainerController, trainer_setup
from gridnav_ros.nodes.worlds import map_frame

ZERO = (0.0, 0.0, 0.0)


class FakeAgentPort:
    """Records what the controller asks; plays a lock-step sim of ``world`` when ``sim`` is set."""

    def __init__(self, reset_ready=True, peers_ready=True):
        self.sent: list[tuple] = []
        self.results: list[dict] = []
        self.logs: list[tuple[str, str]] = []
        self.resets = 0
        self.saved: list[tuple[str, int]] = []
        self._reset_ready, self._peers_ready = reset_ready, peers_ready
        self.time = 0.0
        self.control_loop = False
        self.cmd = True
        self.stamped = False
        self.trainer = False
        self.views: list = []
        self.trajectories: list[list[tuple]] = []
        self.watched = (True, True)
        self.recorder = True

    def send(self, velocity, stamp):
        self.sent.append(velocity)

    def request_reset(self):
        if not self._reset_ready:
            return False
        self.resets += 1
        return True

    def reset_ready(self):
        return self._reset_ready

    def cmd_ready(self):
        return self.cmd

    def stamped_commands(self):
        return self.stamped

    def peers_ready(self):
        return self._peers_ready

    def recorder_ready(self):
        return self.recorder

    def trainer_seen(self):
        return self.trainer

    def publish_result(self, text):
        self.results.append(json.loads(text))

    def publish_view(self, view, frame):
        self.views.append(view)

    def publish_trajectory(self, poses):
        self.trajectories.append(list(poses))

    def viz_watched(self):
        return self.watched

    def policy_saved(self, path, episode):
        self.saved.append((path, episode))

    def ros_time(self):
        return self.time

    def start_control_loop(self):
        self.control_loop = True

    def log(self, level, text, throttle=0.0):
        self.logs.append((level, text))

    def said(self, fragment, level=None):
        return [t for lv, t in self.logs if fragment in t and (level is None or lv == level)]


def _params(tmp_path, **overrides):
    values = {"world": "grid4", "algorithm": "q_learning", "episodes": 3, "seed": 1,
              "policy_out": str(tmp_path / "q.npz"), "status_period": 5.0, **overrides}
    return validate(agent_specs(), values)


def _controller(tmp_path, port, now=0.0, **overrides):
    p = _params(tmp_path, **overrides)
    return AgentController(p, agent_config(p), port, now)


def _observe_world(ctrl, world, now):
    frame = map_frame(world.grid)
    ctrl.on_map(grid_values(world.grid), frame, now)
    gx, gy = frame.centre(*world.grid.goal)
    ctrl.on_goal(gx, gy, now)
    return frame


def _pose(frame, cell, t=0.0):
    x, y = frame.centre(*cell)
    return ObservedPose(x, y, 0.0, None, t)


def test_reset_refused_is_retried_then_the_episode_starts(tmp_path):
    port = FakeAgentPort()
    ctrl = _controller(tmp_path, port)
    world = make_world("grid4")
    frame = _observe_world(ctrl, world, 0.0)
    assert ctrl.phase is Phase.RESETTING and port.resets == 1
    ctrl.on_reset_answer(False, "nothing subscribes to /odom yet", 0.1)
    ctrl.on_tick(0.1 + RESET_RETRY_S / 2)
    assert port.resets == 1                         # not yet: the retry waits
    ctrl.on_tick(0.1 + RESET_RETRY_S + 0.01)
    assert port.resets == 2 and ctrl.phase is Phase.RESETTING
    ctrl.on_reset_answer(True, "robot at (0, 0)", 0.5)
    assert ctrl.phase is Phase.RESETTING            # lockstep: the odometry after the answer starts it
    ctrl.on_pose(_pose(frame, world.grid.start), 0.6)
    assert ctrl.phase is Phase.RUNNING and len(port.sent) == 1 and port.sent[0] != ZERO


def test_a_reset_whose_odometry_never_comes_is_made_again(tmp_path):
    """The simulator answered the reset but its odometry went out before it had matched this agent's
    subscription (another /odom reader, a recorder, let the reset go ahead): reset again.
    """
    port = FakeAgentPort()
    ctrl = _controller(tmp_path, port)
    world = make_world("grid4")
    frame = _observe_world(ctrl, world, 0.0)
    ctrl.on_reset_answer(True, "robot at (0, 0)", 0.1)
    ctrl.on_tick(0.1 + RESET_ANSWER_S - 0.05)
    assert port.resets == 1 and ctrl.phase is Phase.RESETTING       # not yet
    ctrl.on_tick(0.1 + RESET_ANSWER_S + 0.05)
    assert port.resets == 2 and port.said("no odometry followed", "warning")
    ctrl.on_reset_answer(True, "robot at (0, 0)", 2.2)
    ctrl.on_pose(_pose(frame, world.grid.start), 2.3)
    assert ctrl.phase is Phase.RUNNING
    ctrl.on_tick(2.3 + 0.5)                                          # running: no more resets
    assert port.resets == 2


def test_lockstep_episodes_follow_the_world_and_save_every(tmp_path):
    port = FakeAgentPort()
    ctrl = _controller(tmp_path, port, save_every=2, episodes=3)
    world = make_world("grid4", seed=1)
    frame = _observe_world(ctrl, world, 0.0)
    now = 0.0
    for episode in range(3):
        ctrl.on_reset_answer(True, "", now)
        s, _ = world.reset()
        ctrl.on_pose(_pose(frame, world.cell_of(s)), now)
        while ctrl.phase is Phase.RUNNING:
            action = ctrl.model.decode(*port.sent[-1]).action
            s = world.step(action)[0]
            now += 0.001
            ctrl.on_pose(_pose(frame, world.cell_of(s)), now)
        if episode == 1:
            assert port.saved and port.saved[-1][1] == 2     # save_every 2: after episode 2
            assert (tmp_path / "q.npz").is_file()
    assert [r["episode"] for r in port.results] == [1, 2, 3]
    assert all(r["end"] in ("goal", "truncated") for r in port.results)
    assert ctrl.phase is Phase.DONE and port.saved[-1][1] == 3
    assert port.sent[-1] == ZERO                            # stopped at the end


def _driving(tmp_path, **overrides):
    """A realtime agent without a reset service (a robot), in its first episode on grid4."""
    port = FakeAgentPort(reset_ready=False)
    ctrl = _controller(tmp_path, port, reset_service="", stepping="realtime", **overrides)
    world = make_world("grid4")
    frame = _observe_world(ctrl, world, 0.0)
    ctrl.on_pose(_pose(frame, world.grid.start), 0.0)
    assert ctrl.phase is Phase.RUNNING
    return port, ctrl, world, frame


def test_odometry_watchdog_stops_the_robot_once(tmp_path):
    port, ctrl, world, frame = _driving(tmp_path, odom_timeout=0.5)
    n = len(port.sent)
    ctrl.on_tick(0.4)
    assert len(port.sent) == n                      # fresh enough
    ctrl.on_tick(0.6)
    ctrl.on_tick(0.7)
    assert port.sent[n:] == [ZERO]                  # one zero Twist, one warning
    assert len(port.said("no odometry for 0.5 s", "warning")) == 1
    ctrl.on_control(0.8)
    assert port.sent[n:] == [ZERO]                  # the control loop does not drive on stale odometry
    ctrl.on_pose(_pose(frame, world.grid.start, 0.9), 0.9)
    ctrl.on_control(0.95)
    assert len(port.sent) > n + 1 and port.sent[-1] != ZERO    # driving again
    ctrl.on_tick(1.6)
    assert len(port.said("no odometry", "warning")) == 2


def test_a_new_goal_ends_the_episode_and_starts_the_next(tmp_path):
    port, ctrl, world, frame = _driving(tmp_path, episodes=5)
    gx, gy = frame.centre(0, 3)
    ctrl.on_goal(gx, gy, 1.0)
    assert [r["end"] for r in port.results] == ["stopped"]
    assert ctrl.phase is Phase.RUNNING and ctrl.world.grid.goal == (0, 3)     # the next goal's episode
    ctrl.on_goal(float("nan"), 0.0, 2.0)
    assert len(port.results) == 1 and port.said("not finite", "warning")
    off = frame.centre(0, 0)
    ctrl.on_goal(off[0] - 10.0, off[1], 3.0)                 # off the map: refused, the episode goes on
    assert len(port.results) == 1 and port.said("off the map; the last goal stays", "warning")
    assert ctrl.phase is Phase.RUNNING and ctrl.world.grid.goal == (0, 3)


def test_agent_says_what_it_waits_for(tmp_path):
    port = FakeAgentPort(reset_ready=False, peers_ready=False)
    ctrl = _controller(tmp_path, port, status_period=2.0, reset_wait=100.0)
    ctrl.on_tick(1.0)
    assert not port.said("still waiting")
    ctrl.on_tick(2.1)
    assert port.said("still waiting for /map, /goal_pose, a pose on odom")
    world = make_world("grid4")
    _observe_world(ctrl, world, 3.0)
    ctrl.on_tick(4.2)
    assert port.said("still waiting for a pose on odom, the reset service reset_world and a simulator")
    assert ctrl.phase is Phase.DISCOVERING
    ctrl.on_tick(102.9)
    assert ctrl.use_reset is None               # reset_wait (100 s) runs from when map and goal came
    ctrl.on_tick(103.1)
    assert ctrl.use_reset is False and port.said("no reset_world service")


def test_finish_and_stop_save_the_policy(tmp_path):
    assert _controller(tmp_path, FakeAgentPort()).finish() == (False, "nothing learned yet: not saved")
    port = FakeAgentPort()
    ctrl = _controller(tmp_path, port)
    world = make_world("grid4")
    frame = _observe_world(ctrl, world, 0.0)
    ctrl.on_reset_answer(True, "", 0.0)
    ctrl.on_pose(_pose(frame, world.grid.start), 0.0)
    ok, path = ctrl.finish()
    assert ok and path == str(tmp_path / "q.npz") and (tmp_path / "q.npz").is_file()
    assert ctrl.phase is Phase.DONE and port.sent[-1] == ZERO


def test_eval_mode_needs_a_readable_policy(tmp_path):
    with pytest.raises(ConfigError, match="policy must name a policy file"):
        agent_config(_params(tmp_path, mode="eval"))
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(ConfigError, match="bad.npz"):
        agent_config(_params(tmp_path, mode="eval", policy=str(bad)))
    cfg = agent_config(_params(tmp_path, mode="eval", policy=str(_saved_q(tmp_path))))
    assert cfg.epsilon == 0.0 and cfg.epsilon_schedule == "constant"


def _saved_q(tmp_path):
    from gridnav_ros.core.agents.tabular import TabularAgent

    path = tmp_path / "good.npz"
    TabularAgent(16, 4).save(path)
    return path


# ------------------------------------------------------------------ trainer

class FakeTrainerPort:
    def __init__(self, finish_ready=True):
        self.stats: list[dict] = []
        self.printed: list[str] = []
        self.logs: list[tuple[str, str]] = []
        self.finish_requests = 0
        self.finish_ready = finish_ready

    def publish_stats(self, line):
        self.stats.append(json.loads(line))

    def print_line(self, line):
        self.printed.append(line)

    def request_finish(self):
        self.finish_requests += 1
        return self.finish_ready

    def log(self, level, text, throttle=0.0):
        self.logs.append((level, text))

    def said(self, fragment, level=None):
        return [t for lv, t in self.logs if fragment in t and (level is None or lv == level)]

    def quiet_node(self):
        return "agent_node is gone"


def _trainer(tmp_path, port, now=0.0, **overrides):
    p = validate(trainer_specs(), {"world": "grid4", "episodes": 2, "run_dir": str(tmp_path / "run"),
                                   "plot": False, **overrides})
    return TrainerController(p, trainer_setup(p), port, now)


def _raw(episode, steps=6, success=True, start=(0, 0), greedy=6, **extra):
    rec = EpisodeRecord(episode, steps, 1.0, success, 0, 0.5, 0.01, greedy_steps=greedy, greedy_optimal=True,
                        end=EpisodeEnd.GOAL, sim_time_s=float(steps), start={"cell": list(start)}, time=1.0,
                        extra={"algorithm": "q_learning", "world": "grid4", "seed": 1, **extra})
    return json.dumps(rec.to_dict())


def test_trainer_records_finishes_and_summarises(tmp_path):
    port = FakeTrainerPort()
    t = _trainer(tmp_path, port)
    t.on_result(_raw(1), 1.0)
    t.on_result(_raw(1), 1.1)                  # a repeat (transient-local history): dropped
    t.on_result("{not json", 1.2)              # malformed: dropped with a warning
    assert [s["episode"] for s in port.stats] == [1] and port.printed == [json.dumps(port.stats[0],
                                                                                     separators=(",", ":"))]
    assert port.stats[0]["optimal_steps"] == 6 and port.stats[0]["convergence_episode"] == 1
    t.on_result(_raw(2), 2.0)
    assert port.finish_requests == 1 and not t.done
    t.on_result(_raw(3), 2.1)                  # after the request: ignored
    t.on_finish_answer(True, str(tmp_path / "run" / "q_table.npz"))
    assert t.done and t.exit_code == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["episodes"] == 2 and summary["interrupted"] is False
    assert [json.loads(x)["episode"] for x in (tmp_path / "run" / "episodes.jsonl").read_text().splitlines()] == [1, 2]


def test_trainer_finish_timeout(tmp_path):
    port = FakeTrainerPort()
    t = _trainer(tmp_path, port, episodes=1, finish_timeout=3.0)
    t.on_result(_raw(1), 10.0)
    t.on_tick(12.0)
    assert not t.done
    t.on_tick(13.5)
    assert t.done and t.exit_code == 0 and any("did not confirm" in x for _, x in port.logs)


def test_trainer_idle_timeout_exits_1_naming_the_agent(tmp_path):
    port = FakeTrainerPort()
    t = _trainer(tmp_path, port, idle_timeout=30.0)
    t.on_tick(29.0)
    assert not t.done
    t.on_tick(31.0)
    assert t.done and t.exit_code == 1
    assert any("no episode result from agent_node for 30 s (agent_node is gone)" in x
               for lv, x in port.logs if lv == "error")
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["interrupted"] is True


def test_trainer_stop_names_the_announced_policy_and_exits_0(tmp_path):
    port = FakeTrainerPort()
    t = _trainer(tmp_path, port, episodes=10)
    t.on_result(_raw(1), 1.0)
    policy = tmp_path / "run" / "q_table.npz"
    policy.write_bytes(b"x")
    assert not t.policy_current()
    t.on_policy(json.dumps({"path": str(policy), "episode": 1}))
    assert t.policy_current()
    t.stop()
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert t.exit_code == 0 and summary["policy"] == str(policy) and summary["interrupted"] is True


def test_trainer_copies_a_policy_saved_elsewhere(tmp_path):
    port = FakeTrainerPort()
    t = _trainer(tmp_path, port, episodes=1)
    elsewhere = tmp_path / "elsewhere.npz"
    elsewhere.write_bytes(b"policy")
    t.on_result(_raw(1), 1.0)
    t.on_finish_answer(True, str(elsewhere))
    copied = tmp_path / "run" / "q_table.npz"
    assert copied.read_bytes() == b"policy"
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["policy"] == str(copied.resolve())


#: A maze in agent cells; the map served is 0.04 m (5 x 5 map cells per agent cell of 0.2 m), with no start
#: or goal of its own.  Agent-cell optima, counted by hand: (1, 1) -> (4, 4) 6 moves, (4, 4) -> (1, 4) 9.
COARSE = ["######", "#....#", "#.##.#", "#...##", "##...#", "######"]


def _fine_map(tmp_path):
    cells = np.array([[0 if ch == "#" else 254 for ch in row] for row in COARSE], dtype=np.uint8)
    fine = cells.repeat(5, axis=0).repeat(5, axis=1)
    (tmp_path / "fine.pgm").write_bytes(f"P5\n{fine.shape[1]} {fine.shape[0]}\n255\n".encode() + fine.tobytes())
    path = tmp_path / "fine.yaml"
    path.write_text("image: fine.pgm\nresolution: 0.04\norigin: [-1.0, 0.5, 0.0]\n")
    return path


def test_trainer_scores_each_goal_driven_on_the_agents_coarse_cells(tmp_path):
    """start/goal and cell_size as the agent reads them; records for two goals, and one from another grid."""
    fine = str(_fine_map(tmp_path))
    port = FakeTrainerPort()
    t = _trainer(tmp_path, port, world=fine, cell_size=0.2, start=[1, 1], goal=[4, 4], episodes=5)
    assert t.optimal_steps == 6                                        # not the 0.04 m map's optimum
    for i, (start, goal) in enumerate([((1, 1), [4, 4]), ((4, 4), [1, 4]), ((1, 4), [4, 4]),
                                       ((9, 9), [4, 4]), ((4, 4), [1, 4])]):
        t.on_result(_raw(i + 1, start=start, goal=goal, optimal_steps=42, greedy=10), 1.0 + i)
    assert [s["goal"] for s in port.stats] == [[4, 4], [1, 4], [4, 4], [4, 4], [1, 4]]
    assert [s["optimal_steps"] for s in port.stats] == [6, 9, 9, 42, 9]     # (9, 9): not a cell here
    assert len(port.said("cannot place episode 4's start", "warning")) == 1
    t.on_finish_answer(True, "")
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert (summary["goal"], summary["optimal_steps"], summary["greedy_gap"]) == ([1, 4], 9, 1)
    assert summary["goals"] == [{"goal": [4, 4], "episodes": 3}, {"goal": [1, 4], "episodes": 2}]
    # the map names no start or goal, and neither does the trainer: each record's own are used
    port = FakeTrainerPort()
    t = _trainer(tmp_path, port, world=fine, cell_size=0.2, run_dir=str(tmp_path / "run2"))
    assert t.optimal_steps is None
    t.on_result(_raw(1, start=(4, 4), goal=[1, 4]), 1.0)
    assert port.stats[0]["optimal_steps"] == 9 and not port.said("cannot place")
    # start and goal read as cells of the 0.04 m map: refused, saying what the trainer needs
    with pytest.raises(ConfigError, match=r"inside an obstacle: start and goal are cells .*cell_size, robot_radius"):
        _trainer(tmp_path, FakeTrainerPort(), world=fine, start=[1, 1], goal=[4, 4], run_dir=str(tmp_path / "r3"))


def test_trainer_setup_refuses_a_run_folder_that_cannot_be(tmp_path):
    afile = tmp_path / "file"
    afile.write_text("x")
    for bad in (str(afile), str(afile / "sub"), "/proc/gridnav_x"):
        with pytest.raises(ConfigError, match="run folder"):
            trainer_setup(validate(trainer_specs(), {"world": "grid4", "run_dir": bad}))


def test_a_move_without_progress_counts_as_blocked_then_ends_as_stuck(tmp_path):
    """Eval mode: the greedy move (right, from the start) meets a wall the map does not show."""
    from gridnav_ros.core.agents.tabular import TabularAgent

    policy = TabularAgent(16, 4)
    policy.Q[0, 3] = 1.0                        # right
    policy.save(tmp_path / "right.npz")
    port, ctrl, world, frame = _driving(tmp_path, step_timeout=1.0, stuck_after=3, episodes=2, mode="eval",
                                        policy=str(tmp_path / "right.npz"))
    start = _pose(frame, world.grid.start)
    t = 0.0
    for attempt in range(1, 10):            # the robot never moves: a wall the map does not show
        t += 1.1
        port.time = t
        ctrl.on_pose(ObservedPose(start.x, start.y, start.yaw, None, t), t)
        ctrl.on_control(t)
        if port.results:
            break
        assert ctrl.runner.collisions == attempt    # each timeout counted once as blocked
    result = port.results[-1]
    assert result["end"] == "stuck" and result["collisions"] == 3 and result["steps"] == 3
    assert port.sent[-1] == ZERO and port.said("episode ended as stuck", "warning")
    assert ctrl.phase is Phase.WAIT_GOAL        # a robot: the next goal starts the next episode


def test_an_eval_policy_whose_move_the_map_blocks_ends_as_stuck_not_at_max_steps(tmp_path):
    """Eval mode: the greedy move from the start is off the map; the same blocked move is chosen again and again."""
    from gridnav_ros.core.agents.tabular import TabularAgent

    world = make_world("grid4")
    (r, c), (rows, cols) = world.grid.start, world.grid.cells.shape
    blocked = next(a for a, (dr, dc) in enumerate(world.moves) if not (0 <= r + dr < rows and 0 <= c + dc < cols))
    policy = TabularAgent(16, 4)
    policy.Q[world.start_state, blocked] = 1.0
    policy.save(tmp_path / "blocked.npz")
    port = FakeAgentPort(reset_ready=False)
    ctrl = _controller(tmp_path, port, reset_service="", stepping="realtime", stuck_after=3, episodes=2,
                       mode="eval", max_steps=50, policy=str(tmp_path / "blocked.npz"))
    frame = _observe_world(ctrl, world, 0.0)
    ctrl.on_pose(_pose(frame, world.grid.start), 0.0)      # the episode begins: its first move is blocked
    assert ctrl.phase is Phase.WAIT_GOAL and len(port.results) == 1
    result = port.results[-1]
    assert result["end"] == "stuck" and result["collisions"] == 3 and result["steps"] == 3, result
    assert port.sent[-1] == ZERO and port.said("is blocked on the map, chosen 3 times in a row", "warning")


def test_lockstep_without_a_lockstep_sim_switches_to_realtime_and_says_so(tmp_path):
    port = FakeAgentPort(reset_ready=False, peers_ready=False)
    ctrl = _controller(tmp_path, port, reset_wait=100.0)          # stepping: lockstep (the default)
    world = make_world("grid4")
    frame = _observe_world(ctrl, world, 0.0)
    for i in range(3):                                            # odometry at its own rate, no command sent
        ctrl.on_pose(_pose(frame, world.grid.start, 0.1 * i), 0.1 * i)
    assert not ctrl.lockstep and port.control_loop
    assert port.said("odometry arrives by itself", "warning") and port.said("stepping:=realtime")
    port = FakeAgentPort(reset_ready=False)
    ctrl = _controller(tmp_path, port, reset_service="")           # a robot: no reset service
    assert not ctrl.lockstep and port.control_loop and port.said("reset_service is ''")
    port = FakeAgentPort(reset_ready=False, peers_ready=False)
    ctrl = _controller(tmp_path, port, reset_wait=1.0)
    _observe_world(ctrl, world, 0.0)
    ctrl.on_pose(_pose(frame, world.grid.start), 0.0)
    ctrl.on_tick(1.5)                                             # no reset service within reset_wait
    assert not ctrl.lockstep and port.said("no reset_world service answered in 1 s")


def test_no_command_is_driven_before_someone_takes_cmd_vel(tmp_path):
    port = FakeAgentPort(reset_ready=False)
    port.cmd = False
    ctrl = _controller(tmp_path, port, reset_service="", stepping="realtime", status_period=1.0)
    world = make_world("grid4")
    frame = _observe_world(ctrl, world, 0.0)
    ctrl.on_pose(_pose(frame, world.grid.start), 0.0)
    ctrl.on_tick(1.1)
    assert ctrl.phase is not Phase.RUNNING and port.said("a /cmd_vel subscriber")
    port.cmd = True
    ctrl.on_tick(1.2)
    assert ctrl.phase is Phase.RUNNING


def test_the_cmd_vel_type_is_the_peers():
    from gridnav_ros.nodes.distro import TWIST, TWIST_STAMPED, choose_stamped

    assert choose_stamped({TWIST}, True) == (False, False)
    assert choose_stamped({TWIST_STAMPED, "std_msgs/msg/String"}, False) == (True, False)
    assert choose_stamped({TWIST, TWIST_STAMPED}, False) == (False, True)
    assert choose_stamped(set(), True) == (None, False)


def test_a_base_that_does_not_move_sideways_is_reported(tmp_path):
    """Holonomic execution on a diff-drive base: linear.y is commanded, the pose does not follow."""
    from gridnav_ros.core.agents.tabular import TabularAgent

    policy = TabularAgent(16, 4)
    policy.Q[0, 1] = 1.0                        # down: linear.y < 0 for a holonomic robot
    policy.save(tmp_path / "down.npz")
    port, ctrl, world, frame = _driving(tmp_path, step_timeout=1.0, mode="eval", policy=str(tmp_path / "down.npz"))
    assert port.sent[-1][1] < 0.0               # the command asks for sideways motion
    start = _pose(frame, world.grid.start)
    port.time = 1.5
    ctrl.on_pose(ObservedPose(start.x, start.y, start.yaw, None, 1.5), 1.5)
    ctrl.on_control(1.5)
    assert port.said("did not move sideways", "warning") and port.said("execution:=diff_drive")


def test_lockstep_resends_an_unanswered_stamped_command_once_per_period(tmp_path):
    """A command lost on the way (a flood overflowing the sim's queue) is sent again, same stamp."""
    for stamped in (True, False):
        port = FakeAgentPort()
        port.stamped = stamped
        ctrl = _controller(tmp_path, port)
        world = make_world("grid4")
        frame = _observe_world(ctrl, world, 0.0)
        ctrl.on_reset_answer(True, "", 0.0)
        ctrl.on_pose(ObservedPose(*frame.centre(*world.grid.start), 0.0, "stamp-1", 0.0), 0.0)
        assert ctrl.phase is Phase.RUNNING and len(port.sent) == 1
        ctrl.on_tick(LOCKSTEP_RESEND_S / 2)
        assert len(port.sent) == 1
        ctrl.on_tick(LOCKSTEP_RESEND_S + 0.01)
        # stamped: the same move with the same stamp (the sim takes it at most once); a plain
        # Twist copy would be a second step, so it is never re-sent
        assert len(port.sent) == (2 if stamped else 1)
        if stamped:
            assert port.sent[1] == port.sent[0] and port.said("sent again (1 so far)", "warning")


class Holonomic:
    """A robot that integrates the agent's body velocities exactly (yaw stays 0).

    ``hidden`` cells (obstacles the map does not show) stop it.
    """

    def __init__(self, frame, cell, hidden=()):
        self.frame, self.hidden = frame, set(hidden)
        self.x, self.y = frame.centre(*cell)

    def advance(self, v, dt):
        x, y = self.x + v[0] * dt, self.y + v[1] * dt
        if self.frame.cell(x, y) not in self.hidden:
            self.x, self.y = x, y


def _drive(ctrl, port, robot, until, dt=0.05, limit=200_000):
    t = port.time
    for _ in range(limit):
        if until():
            return
        if ctrl.phase is Phase.WAIT_GOAL:
            raise AssertionError(f"waiting for a goal: {port.logs[-3:]}")
        t += dt
        port.time = t
        robot.advance(port.sent[-1] if port.sent else ZERO, dt)
        ctrl.on_pose(ObservedPose(robot.x, robot.y, 0.0, None, t), t)
        ctrl.on_control(t)
    raise AssertionError(f"not done after {limit} steps: {ctrl.phase}")


def test_drive_to_start_runs_episodes_unattended(tmp_path):
    port = FakeAgentPort(reset_ready=False)
    ctrl = _controller(tmp_path, port, reset_service="", stepping="realtime", reset_mode="drive_to_start",
                       episodes=4, algorithm="dyna_q", planning_steps=20)
    world = make_world("grid4")
    frame = _observe_world(ctrl, world, 0.0)
    robot = Holonomic(frame, world.grid.start)
    ctrl.on_pose(ObservedPose(robot.x, robot.y, 0.0, None, 0.0), 0.0)
    assert ctrl.phase is Phase.RUNNING                  # at the start already: the first episode begins
    _drive(ctrl, port, robot, lambda: ctrl.phase is Phase.DONE)
    assert [r["episode"] for r in port.results] == [1, 2, 3, 4]
    assert all(r["start"]["cell"] == [0, 0] for r in port.results)     # driven back to the start each time
    assert len(port.said("driving to the start cell (0, 0)")) == 3
    assert all(r["end"] == "goal" for r in port.results)


def test_drive_to_start_with_random_start_goes_to_seeded_free_cells(tmp_path):
    starts = []
    for _ in range(2):
        port = FakeAgentPort(reset_ready=False)
        ctrl = _controller(tmp_path, port, reset_service="", stepping="realtime", reset_mode="drive_to_start",
                           random_start=True, episodes=4, seed=3)
        world = make_world("grid4")
        frame = _observe_world(ctrl, world, 0.0)
        robot = Holonomic(frame, world.grid.start)
        ctrl.on_pose(ObservedPose(robot.x, robot.y, 0.0, None, 0.0), 0.0)
        _drive(ctrl, port, robot, lambda: ctrl.phase is Phase.DONE)
        starts.append([tuple(r["start"]["cell"]) for r in port.results])
    assert starts[0] == starts[1]                       # seeded
    assert len(set(starts[0])) > 1 and (3, 3) not in starts[0]


def test_each_goal_has_its_own_learner_and_file(tmp_path):
    port, ctrl, world, frame = _driving(tmp_path)
    first = ctrl.agent
    ctrl.agent.Q[:] = 7.0
    ctrl.on_goal(*frame.centre(0, 3), 1.0)              # a new goal: the episode ends, the next one starts
    assert ctrl.agent is not first and ctrl.world.grid.goal == (0, 3) and not (ctrl.agent.Q == 7.0).any()
    ctrl.on_goal(*frame.centre(*world.grid.goal), 2.0)  # back to the first goal: its learner again
    assert ctrl.agent is first
    path = ctrl.save()
    assert path == tmp_path / "q.npz" and (tmp_path / "q-goal0_3.npz").is_file()


def test_coarse_agent_cells_over_a_fine_map(tmp_path):
    from gridnav_ros.nodes.robots import MapFrame

    values = np.zeros((8, 8), dtype=np.int8)
    values[0, 7] = 100                                  # one occupied cell, top right
    fine = MapFrame(8, 8, 0.1, -1.0, 2.0)
    port = FakeAgentPort(reset_ready=False)
    ctrl = _controller(tmp_path, port, reset_service="", stepping="realtime", cell_size=0.2, world="")
    ctrl.on_map(values, fine, 0.0)
    assert ctrl.frame == MapFrame(4, 4, pytest.approx(0.2), -1.0, 2.0)
    assert ctrl.walls.tolist() == [[0, 0, 0, 1]] + [[0, 0, 0, 0]] * 3
    assert port.said("agent grid 4x4 of 0.2 m cells")
    port = FakeAgentPort()
    ctrl = _controller(tmp_path, port, cell_size=0.2, world="")          # lockstep: refused, one line
    ctrl.on_map(values, fine, 0.0)
    assert ctrl.failed and "set stepping:=realtime" in ctrl.failed and "\n" not in ctrl.failed


def test_a_pose_in_an_obstacle_or_off_the_map_starts_no_episode(tmp_path):
    """An odometry frame taken as the map frame (no TF) can put the robot in a wall: it waits, saying so once."""
    maze = tmp_path / "block.txt"
    maze.write_text("S...\n.##.\n.##.\n...G\n")          # from (1, 1) every move but two meets a wall
    world = make_world(str(maze))
    for mode in ("wait_for_goal", "drive_to_start"):
        port = FakeAgentPort(reset_ready=False)
        ctrl = _controller(tmp_path, port, reset_service="", stepping="realtime", world=str(maze),
                           reset_mode=mode, status_period=1.0)
        frame = _observe_world(ctrl, world, 0.0)         # the world's own walls: its model is used
        for t in (0.1, 0.2):
            ctrl.on_pose(_pose(frame, (1, 1), t), t)
            ctrl.on_tick(t)
        ctrl.on_pose(ObservedPose(-5.0, 0.1, 0.0, None, 0.3), 0.3)
        ctrl.on_tick(1.1)
        assert ctrl.phase is not Phase.RUNNING and not port.results and not port.sent
        assert len(port.said("is in cell (1, 1), an obstacle of the agent's grid: waiting for a pose on a "
                             "free cell", "warning")) == 1
        assert port.said("is off the map: waiting", "warning") and port.said("still waiting for a pose on a free "
                                                                             "cell (off the map)")
        ctrl.on_pose(_pose(frame, (0, 0), 1.2), 1.2)
        ctrl.on_tick(1.2)
        assert ctrl.phase in (Phase.RUNNING, Phase.RETURNING) and port.sent, (mode, port.logs[-3:])
        assert port.said(f"world model from world {maze}")


def test_a_map_of_another_grid_is_ignored_once_learning_has_begun(tmp_path):
    from gridnav_ros.nodes.robots import MapFrame

    port = FakeAgentPort(reset_ready=False)
    ctrl = _controller(tmp_path, port, reset_service="", stepping="realtime", world="")
    ctrl.on_map(np.zeros((10, 10), dtype=np.int8), MapFrame(10, 10, 0.16), 0.0)
    world = make_world("grid4")
    frame = _observe_world(ctrl, world, 0.0)            # before the first episode: a new map is taken
    assert ctrl.frame == frame
    ctrl.on_pose(_pose(frame, world.grid.start), 0.0)
    assert ctrl.phase is Phase.RUNNING
    ctrl.on_map(np.zeros((10, 10), dtype=np.int8), MapFrame(10, 10, 0.16), 1.0)
    assert ctrl.frame == frame and ctrl.phase is Phase.RUNNING
    assert port.said("ignoring a /map whose agent grid is 10x10 cells of 0.16 m from (0, 0): this run learns on "
                     "4x4 cells", "warning")
    walls = grid_values(world.grid)
    walls[2, 2] = 100
    ctrl.on_map(walls, frame, 2.0)                      # the same grid, a new obstacle: taken
    assert ctrl.walls[2, 2] != 0 and ctrl.phase is Phase.RUNNING


def test_a_pose_jump_of_more_than_one_move_is_logged(tmp_path):
    port, ctrl, world, frame = _driving(tmp_path)
    x, y = frame.centre(*world.grid.start)
    ctrl.on_pose(ObservedPose(x + 0.5 * frame.resolution, y, 0.0, None, 0.1), 0.1)
    assert not port.said("the pose jumped")
    ctrl.on_pose(ObservedPose(x + 2.5 * frame.resolution, y, 0.0, None, 0.2), 0.2)
    assert port.said("the pose jumped 0.320 m", "warning")


def test_lockstep_recovers_when_the_simulator_stops_answering(tmp_path):
    """A simulator killed and restarted: the episode in flight is recorded as stopped, a reset follows."""
    port = FakeAgentPort()
    ctrl = _controller(tmp_path, port, odom_timeout=0.5)
    world = make_world("grid4")
    frame = _observe_world(ctrl, world, 0.0)
    ctrl.on_reset_answer(True, "", 0.0)
    ctrl.on_pose(_pose(frame, world.grid.start), 0.0)
    assert ctrl.phase is Phase.RUNNING and port.resets == 1
    ctrl.on_tick(0.6)                               # stale: the robot is stopped, nothing else yet
    assert ctrl.phase is Phase.RUNNING and port.said("no odometry for 0.5 s")
    port._reset_ready = False
    ctrl.on_tick(1.5)                               # the simulator is gone: keep waiting
    assert ctrl.phase is Phase.RUNNING
    port._reset_ready = True                        # a new simulator offers /reset_world
    ctrl.on_tick(1.6)
    assert ctrl.phase is Phase.RESETTING and port.resets == 2
    assert [r["end"] for r in port.results] == ["stopped"] and port.said("was the simulator restarted?")
    ctrl.on_reset_answer(True, "", 1.7)
    ctrl.on_pose(_pose(frame, world.grid.start, 1.7), 1.7)
    assert ctrl.phase is Phase.RUNNING and ctrl.episode == 1   # the count goes on


def _lockstep_episodes(ctrl, port, world, frame, count, now=0.0):
    """Run ``count`` lock-step episodes of ``ctrl`` in ``world`` (the test is the simulator)."""
    for _ in range(count):
        ctrl.on_reset_answer(True, "", now)
        s, _ = world.reset()
        ctrl.on_pose(_pose(frame, world.cell_of(s)), now)
        while ctrl.phase is Phase.RUNNING:
            s = world.step(ctrl.model.decode(*port.sent[-1]).action)[0]
            now += 0.001
            ctrl.on_pose(_pose(frame, world.cell_of(s)), now)
    return now


@pytest.mark.parametrize("broken", ["publish_view", "viz_watched"])
def test_a_view_that_fails_is_switched_off_and_training_goes_on(tmp_path, broken):
    """An exception in the RViz view (a message package that does not import, a publish that fails)
    switches it off with one warning; every episode is still learned and reported.
    """
    port = FakeAgentPort()

    def fails(*args):
        raise ModuleNotFoundError("No module named 'visualization_msgs'")

    setattr(port, broken, fails)
    ctrl = _controller(tmp_path, port, episodes=5, viz_period=0.0)
    world = make_world("grid4", seed=1)
    frame = _observe_world(ctrl, world, 0.0)
    _lockstep_episodes(ctrl, port, world, frame, 5)
    assert [r["episode"] for r in port.results] == [1, 2, 3, 4, 5] and ctrl.phase is Phase.DONE
    off = port.said("the RViz view is off (ModuleNotFoundError: No module named 'visualization_msgs')", "warning")
    assert len(off) == 1 and not port.views and not port.said("dropped")


def test_a_killed_agent_resumes_from_its_checkpoint_and_removes_it_when_done(tmp_path):
    settings = dict(episodes=6, checkpoint_every=2, algorithm="dyna_q", planning_steps=5)
    port = FakeAgentPort()
    ctrl = _controller(tmp_path, port, **settings)
    world = make_world("grid4", seed=1)
    frame = _observe_world(ctrl, world, 0.0)
    ctrl.on_tick(RUN_DIR_GRACE_S)                   # (policy_out is set: no wait for a run folder)
    _lockstep_episodes(ctrl, port, world, frame, 3)
    checkpoint = tmp_path / "q.checkpoint.npz"
    assert checkpoint.is_file() and [r["episode"] for r in port.results] == [1, 2, 3]
    # killed after episode 3 (the checkpoint holds 2); started again with the same parameters
    port2 = FakeAgentPort()
    ctrl2 = _controller(tmp_path, port2, **settings)
    _observe_world(ctrl2, world, 0.0)
    _lockstep_episodes(ctrl2, port2, world, frame, 4)
    assert [r["episode"] for r in port2.results] == [3, 4, 5, 6]
    assert {r["resumed_from"] for r in port2.results} == {2}
    assert port2.said("resuming a killed run from") and ctrl2.phase is Phase.DONE
    assert not checkpoint.exists() and (tmp_path / "q.npz").is_file()     # complete: nothing to resume
    port3 = FakeAgentPort()                          # a corrupt checkpoint: one line, the node fails
    checkpoint.write_bytes(b"PK\x03\x04 not really")
    ctrl3 = _controller(tmp_path, port3, **settings)
    _observe_world(ctrl3, world, 0.0)
    ctrl3.on_reset_answer(True, "", 0.0)
    ctrl3.on_pose(_pose(frame, world.grid.start), 0.0)
    assert ctrl3.failed and "cannot resume" in ctrl3.failed and "resume:=false" in ctrl3.failed


def test_a_restarted_agent_waits_for_a_trainer_it_sees_before_it_decides_not_to_resume(tmp_path):
    """A busy machine can deliver the trainer's latched run folder after the grace period: a trainer that
    is seen on trainer/run_dir is waited for (up to RUN_DIR_WAIT_S), and its checkpoint is found.
    """
    settings = dict(episodes=6, checkpoint_every=2, policy_out="")
    run = tmp_path / "run"
    run.mkdir()
    port = FakeAgentPort()
    ctrl = _controller(tmp_path, port, **settings)
    ctrl.on_run_dir(str(run))
    world = make_world("grid4", seed=1)
    frame = _observe_world(ctrl, world, 0.0)
    ctrl.on_tick(0.1)
    _lockstep_episodes(ctrl, port, world, frame, 3, now=0.1)
    assert (run / "checkpoint.npz").is_file()
    port2 = FakeAgentPort()                          # killed; started again: the trainer is seen, its message late
    port2.trainer = True
    ctrl2 = _controller(tmp_path, port2, **settings)
    _observe_world(ctrl2, world, 0.0)
    ctrl2.on_tick(RUN_DIR_GRACE_S + 2.0)
    assert ctrl2.phase is Phase.DISCOVERING and port2.resets == 0       # still waiting for the run folder
    ctrl2.on_run_dir(str(run))
    ctrl2.on_tick(RUN_DIR_GRACE_S + 2.1)
    _lockstep_episodes(ctrl2, port2, world, frame, 4, now=RUN_DIR_GRACE_S + 2.1)
    assert port2.said("resuming a killed run from") and [r["episode"] for r in port2.results] == [3, 4, 5, 6]
    port3 = FakeAgentPort()                          # a trainer seen whose message never comes: go on, say so
    port3.trainer = True
    ctrl3 = _controller(tmp_path, port3, **settings)
    _observe_world(ctrl3, world, 0.0)
    ctrl3.on_tick(RUN_DIR_WAIT_S - 0.1)
    assert port3.resets == 0
    ctrl3.on_tick(RUN_DIR_WAIT_S)
    assert port3.resets == 1 and port3.said("no run folder came in 30 s", "warning")
    port4 = FakeAgentPort()                          # no trainer at all: the short grace only
    ctrl4 = _controller(tmp_path, port4, **settings)
    _observe_world(ctrl4, world, 0.0)
    ctrl4.on_tick(RUN_DIR_GRACE_S)
    assert port4.resets == 1 and not port4.said("resuming")


def test_the_trainer_replaces_the_records_a_restarted_agent_runs_again(tmp_path):
    def raw(episode, session, **extra):
        d = json.loads(_raw(episode))
        d.update(session=session, **extra)
        return json.dumps(d)

    port = FakeTrainerPort()
    t = _trainer(tmp_path, port, episodes=6)
    for ep in range(1, 6):
        t.on_result(raw(ep, "a"), float(ep))
    t.on_result(raw(4, "b", resumed_from=3), 6.0)   # the new agent resumed from a checkpoint at 3
    t.on_result(raw(4, "b", resumed_from=3), 6.1)   # a repeat of its own: dropped
    assert port.said("records 4..5 are replaced", "warning")
    t.on_result(raw(5, "b", resumed_from=3), 7.0)
    t.on_result(raw(6, "b", resumed_from=3), 8.0)
    lines = [json.loads(x) for x in (tmp_path / "run" / "episodes.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in lines] == [1, 2, 3, 4, 5, 6]
    assert [r.get("resumed_from") for r in lines] == [None, None, None, 3, 3, 3]
    t.write_summary()
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["episodes"] == 6 and summary["agent_restarts"] == [{"at_episode": 4, "records_before": 5}]


def test_drive_to_start_routes_around_an_obstacle_the_map_does_not_show(tmp_path):
    port = FakeAgentPort(reset_ready=False)
    ctrl = _controller(tmp_path, port, reset_service="", stepping="realtime", reset_mode="drive_to_start",
                       episodes=3, step_timeout=2.0, stuck_after=2)
    world = make_world("grid4")
    frame = _observe_world(ctrl, world, 0.0)
    robot = Holonomic(frame, world.grid.start)
    ctrl.on_pose(ObservedPose(robot.x, robot.y, 0.0, None, 0.0), 0.0)
    from gridnav_ros.core.worlds.mdp import shortest_route

    goal = world.state_of(world.grid.goal)       # the way back the agent's grid offers first ...
    route, s, cells = shortest_route(goal, [world.state_of((0, 0))], 4, ctrl.returns.route_step), goal, []
    for a in route:
        s = ctrl.returns.route_step(s, a)
        cells.append(world.cell_of(s))
    robot.hidden = {cells[-2]}                    # ... is blocked just before the start cell
    _drive(ctrl, port, robot, lambda: ctrl.phase is Phase.DONE)
    assert [r["episode"] for r in port.results] == [1, 2, 3]
    assert all(r["start"]["cell"] == [0, 0] for r in port.results)
    assert port.said("taken as blocked, finding another way", "warning")


def test_a_skid_steer_robot_turns_on_the_goal_to_leave_it(tmp_path):
    """The route back may start with spins on the goal cell (only entering the goal is avoided)."""
    from gridnav_ros.core.worlds.mdp import shortest_route

    port = FakeAgentPort(reset_ready=False)
    ctrl = _controller(tmp_path, port, reset_service="", stepping="realtime", reset_mode="drive_to_start",
                       robot="ssmr", world="ssmr_maze25")
    world = make_world("ssmr_maze25")
    frame = _observe_world(ctrl, world, 0.0)
    x, y = frame.centre(*world.grid.start)
    ctrl.on_pose(ObservedPose(x, y, 0.0, None, 0.0), 0.0)
    assert ctrl.phase is Phase.RUNNING
    for heading in range(world.heading_bins):        # from the goal, whatever the heading
        route = shortest_route(world.state_of(world.grid.goal, heading),
                               ctrl.returns.target_states(world.grid.start), world.n_actions, ctrl.returns.route_step)
        assert route, heading


def test_a_restarted_trainer_resumes_its_run_folder(tmp_path):
    port = FakeTrainerPort()
    t = _trainer(tmp_path, port, episodes=4)
    for ep in (1, 2):
        t.on_result(_raw(ep), float(ep))
    t.logger.close()                                    # killed: no summary
    with pytest.raises(ConfigError, match="already holds a run"):
        _trainer(tmp_path, FakeTrainerPort(), episodes=4)
    port2 = FakeTrainerPort()
    t2 = _trainer(tmp_path, port2, episodes=4, resume=True)
    assert port2.said("2 episodes recorded")
    for ep in (1, 2, 3, 4):                             # the agent's history again, then new results
        t2.on_result(_raw(ep), 10.0 + ep)
    lines = [json.loads(x) for x in (tmp_path / "run" / "episodes.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in lines] == [1, 2, 3, 4] and t2.stats.episodes == 4


def test_a_full_disk_ends_the_trainer_in_one_line_with_the_records_whole(tmp_path, monkeypatch):
    port = FakeTrainerPort()
    t = _trainer(tmp_path, port, episodes=4)
    t.on_result(_raw(1), 1.0)
    write, calls = os.write, []

    def full(fd, data):
        calls.append(fd)
        if len(calls) == 1:
            return write(fd, data[:len(data) // 2])     # half of the record fits...
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))      # ...then the disk is full

    monkeypatch.setattr(os, "write", full)
    assert t.on_result(_raw(2), 2.0) is None and t.done and t.exit_code == 1
    monkeypatch.undo()
    assert port.logs[-1][0] == "error" and "No space left on device (at the record of episode 2" in port.logs[-1][1]
    assert [json.loads(x)["episode"] for x in (tmp_path / "run" / "episodes.jsonl").read_text().splitlines()] == [1]
    assert t.on_result(_raw(3), 3.0) is None


def test_a_goal_off_the_map_is_refused_and_the_last_goal_stays(tmp_path):
    port = FakeAgentPort()
    ctrl = _controller(tmp_path, port)
    _observe_world(ctrl, make_world("grid4"), 0.0)
    goal = ctrl.goal_xy
    ctrl.on_goal(100.0, -100.0, 0.1)
    assert ctrl.goal_xy == goal and port.said("off the map; the last goal stays", "warning")


@pytest.mark.skipif(importlib.util.find_spec("torch") is None, reason="torch is not installed")
def test_the_arena_agent_resets_resends_and_saves_as_the_grid_agent(tmp_path):
    """The arena controller on the grid agent's reset client, lock-step resend and policy store."""
    from gridnav_ros.nodes.arena_agent import ArenaAgentController, arena_agent_config

    p = validate(agent_specs(), {"world": "arena", "algorithm": "dqn", "episodes": 1, "seed": 1})
    port = FakeAgentPort()
    ctrl = ArenaAgentController(p, arena_agent_config(p), port)
    ctrl.on_tick(0.0)
    assert ctrl.phase is Phase.RESETTING and port.resets == 1
    ctrl.on_reset_answer(False, "nothing subscribes to /odom yet", 0.1)
    ctrl.on_tick(0.1 + RESET_RETRY_S / 2)
    assert port.resets == 1 and port.said("reset refused", "info")
    ctrl.on_tick(0.1 + RESET_RETRY_S + 0.01)
    assert port.resets == 2
    ctrl.on_reset_answer(True, "robot at x=2.000 y=1.000", 0.4)
    ctrl.on_tick(0.4 + RESET_ANSWER_S + 0.05)                     # answered, but no state came
    assert port.resets == 3 and port.said("reset_world succeeded but no state followed", "warning")
    ctrl.on_reset_answer(True, "robot at x=2.000 y=1.000", 2.5)
    ctrl.on_odom(1_000, (2.0, 1.0), "stamp-1", 2.6)
    ctrl.on_scan(1_000, np.full(ctrl.config.beams, 1.0, dtype=np.float32), 2.6)
    ctrl.on_bumper(1_000, False, 2.6)
    assert ctrl.phase is Phase.RUNNING and len(port.sent) == 1     # the start state: the first command
    port.stamped = True
    ctrl.on_tick(2.6 + LOCKSTEP_RESEND_S + 0.01)
    assert port.sent == [port.sent[0]] * 2 and port.said("no state answered a command", "warning")
    run = tmp_path / "run"
    ctrl.on_run_dir(str(run))
    assert ctrl.finish() == (True, str(run / "policy.pt")) and port.saved == [(str((run / "policy.pt").resolve()), 0)]


@pytest.mark.skipif(importlib.util.find_spec("torch") is None, reason="torch is not installed")
def test_the_arena_agent_finds_a_restarted_simulator_as_the_grid_agent(tmp_path):
    """The simulator killed mid-episode: the episode is recorded as stopped (the grid agent's rule) and a
    reset starts the next on the new simulator, whose clock starts again (its stamps are older).
    """
    from gridnav_ros.nodes.arena_agent import ArenaAgentController, arena_agent_config

    p = validate(agent_specs(), {"world": "arena", "algorithm": "dqn", "episodes": 3, "seed": 1, "odom_timeout": 0.5})
    port = FakeAgentPort()
    ctrl = ArenaAgentController(p, arena_agent_config(p), port)
    scan = np.full(ctrl.config.beams, 1.0, dtype=np.float32)

    def state(ns, now):
        ctrl.on_odom(ns, (2.0, 1.0), f"stamp-{ns}", now)
        ctrl.on_scan(ns, scan, now)
        ctrl.on_bumper(ns, False, now)

    ctrl.on_tick(0.0)
    ctrl.on_reset_answer(True, "", 0.0)
    for k in range(1, 4):
        state(k * 50_000_000, 0.0)
    assert ctrl.phase is Phase.RUNNING and len(port.sent) == 3 and port.resets == 1
    port._reset_ready = False
    ctrl.on_tick(1.5)                               # the simulator is gone: keep waiting
    assert ctrl.phase is Phase.RUNNING and not port.results
    port._reset_ready = True                        # a new simulator offers /reset_world
    ctrl.on_tick(1.6)
    assert ctrl.phase is Phase.RESETTING and port.resets == 2 and port.said("was the simulator restarted?")
    assert [(r["episode"], r["end"], r["steps"]) for r in port.results] == [(1, "stopped", 2)]
    ctrl.on_reset_answer(True, "", 1.7)
    state(16_666_667, 1.7)                          # the new simulator's first state
    assert ctrl.phase is Phase.RUNNING and len(port.sent) == 4
    state(66_666_667, 1.8)
    assert len(port.sent) == 5 and ctrl.episode == 1    # the count goes on


def test_an_episode_whose_start_waited_on_the_learner_is_not_a_lost_simulator(tmp_path):
    """The first episode builds the learner (a DQN: seconds on a busy machine) inside the odometry callback
    that starts it; the node says so (on_busy), and the next tick does not take the wait for a silent
    simulator -- no resend, no zero Twist, no episode stopped as 'was the simulator restarted?'.
    """
    port = FakeAgentPort()
    port.stamped = True
    ctrl = _controller(tmp_path, port, odom_timeout=1.0)
    world = make_world("grid4")
    frame = _observe_world(ctrl, world, 0.0)
    ctrl.on_reset_answer(True, "", 0.0)
    ctrl.on_pose(ObservedPose(*frame.centre(*world.grid.start), 0.0, "stamp-1", 0.0), 0.0)
    assert ctrl.phase is Phase.RUNNING and len(port.sent) == 1
    ctrl.on_busy(4.3)                               # the callback returned 4.3 s after its odometry came
    ctrl.on_tick(4.3)
    assert ctrl.phase is Phase.RUNNING and len(port.sent) == 1 and not port.results
    ctrl.on_tick(4.3 + LOCKSTEP_RESEND_S + 0.01)    # from then on the link's clocks run as before
    assert len(port.sent) == 2 and port.said("sent again (1 so far)", "warning")
    ctrl.on_tick(4.3 + 2.1)
    assert [r["end"] for r in port.results] == ["stopped"] and port.said("was the simulator restarted?")
