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

"""The ROS layer's pure parts, without processes: parameters, robot models, worlds, the episode runner,
domains and the launcher's checks.  Most of this runs without rclpy.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from gridnav_ros.core.training.config import load_config
from gridnav_ros.core.base.errors import ConfigError
from gridnav_ros.core.training.factory import agent_rng, build_agent, build_world
from gridnav_ros.core.training.factory import build_world as headless_world
from gridnav_ros.core.worlds.grid import WALL, parse_map
from gridnav_ros.core.records.metrics import PolicyScorer
from gridnav_ros.core.worlds.rewards import Event
from gridnav_ros.core.robots.ssmr import SSMRAction, wrap_angle
from gridnav_ros.core.training.loop import train
from gridnav_ros.nodes.distro import default_stamped_cmd_vel
from gridnav_ros.nodes.domain import lease_domain
from gridnav_ros.nodes.episode import EpisodeEnd, ObservedEpisode
from gridnav_ros.nodes import params as params_mod
from gridnav_ros.nodes.params import agent_specs, sim_specs, train_config, validate
from gridnav_ros.nodes.agent_motion import MoveTracker
from gridnav_ros.nodes.robots import CommandKind, MapFrame, make_model
from gridnav_ros.nodes.worlds import (OutcomeTable, agent_map, map_frame, model_world, occupancy_values,
                                      values_from_occupancy)

# ------------------------------------------------------------------ params


def test_parameters_are_coerced_and_checked():
    p = validate(sim_specs(), {"control_period": 1, "seed": 3.0, "start": [1, 2]})
    assert p["control_period"] == 1.0 and isinstance(p["control_period"], float)
    assert p["seed"] == 3 and p["start"] == [1, 2] and p["goal"] is None
    for bad, text in [({"seed": 1.5}, "must be an integer"), ({"random_start": "maybe"}, "true or false"),
                      ({"random_start": 5}, "true or false"),
                      ({"control_period": 0.0}, "must be > 0"), ({"stepping": "fast"}, "not one of"),
                      ({"start": [1, -1]}, "two non-negative integers"),
                      ({"max_linear_speed": math.inf}, "must be finite")]:
        with pytest.raises(ConfigError, match=text):
            validate(sim_specs(), bad)
    with pytest.raises(ConfigError, match="unknown parameter 'alhpa'"):
        validate(agent_specs(), {"alhpa": 0.5}, "agent_node", unknown=True)


def test_agent_parameters_make_the_train_config():
    p = validate(agent_specs(), {"world": "grid4", "algorithm": "sarsa", "alpha": 0.5,
                                 "max_steps": 0, "reward": "", "dqn_options": "{double: true}"})
    cfg = train_config(p)
    assert (cfg.world, cfg.algo, cfg.alpha, cfg.max_steps, cfg.reward) == ("grid4", "sarsa", 0.5, None, None)
    assert cfg.dqn == {"double": True}
    with pytest.raises(ConfigError, match="dqn_options"):
        train_config(validate(agent_specs(), {"dqn_options": "[1, 2]"}))
    cfg = train_config(validate(agent_specs(), {"algorithm": "ppo", "pg_options": "{preset: grid, clip_range: 0.1}"}))
    assert (cfg.algo, cfg.pg) == ("ppo", {"preset": "grid", "clip_range": 0.1})
    with pytest.raises(ConfigError, match="pg_options"):
        train_config(validate(agent_specs(), {"pg_options": "not: [a mapping"}))
    with pytest.raises(ConfigError, match="clip_range=0"):        # checked when the node starts, not mid-run
        train_config(validate(agent_specs(), {"algorithm": "ppo", "pg_options": "{clip_range: 0}"}))


def test_parameters_set_apply_and_unset_ones_leave_the_agents_own():
    """The γ and ε parameters are unset unless given (each family's own then); given, they apply, at any value."""
    dqn = train_config(validate(agent_specs(), {"algorithm": "dqn"})).dqn_config
    assert (dqn.gamma, dqn.epsilon) == (0.95, 0.5)                  # the DQN family's, not the tabular 0.9, 0.7
    dqn = train_config(validate(agent_specs(), {"algorithm": "dqn", "gamma": 0.9, "epsilon": 0.7})).dqn_config
    assert (dqn.gamma, dqn.epsilon) == (0.9, 0.7)
    tabular = train_config(validate(agent_specs(), {"algo": "sarsa"}))          # algo: the CLI's spelling
    assert tabular.algo == "sarsa" and tabular.discount == 0.9 and tabular.epsilon_config.epsilon == 0.7
    with pytest.raises(ConfigError, match="name the same parameter"):
        validate(agent_specs(), {"algo": "sarsa", "algorithm": "dyna_q"})
    arena = validate(agent_specs(), {"world": "arena_random", "algorithm": "dqn", "arena_random_start": False,
                                     "arena_radius": 5.0})
    config = train_config(arena).arena_config
    assert config.random_start is False and config.random_phase is True      # set: applied; unset: the world's
    assert train_config(arena).arena == {"random_start": False, "radius": 5.0}


@pytest.mark.parametrize("distro, stamped", [("humble", False), ("jazzy", False), ("kilted", True),
                                             ("rolling", True)])
def test_stamped_cmd_vel_default_follows_nav2(distro, stamped):
    assert default_stamped_cmd_vel(distro) is stamped


# ---------------------------------------------------------- robot models

def _holonomic(world="grid4", res=0.16, period=1.0):
    w = headless_world(load_config(None, {"world": world}))
    return w, make_model(w, map_frame(w.grid), period)


@pytest.mark.parametrize("vx, vy, name", [
    (0.16, 0.0, "right"), (-0.16, 0.0, "left"), (0.0, 0.16, "up"), (0.0, -0.16, "down"),
    (0.1, 0.1, "right"),        # a tie goes to x
    (0.09, -0.1, "down"), (5.0, 0.0, "right"),
    (0.079, 0.0, None), (0.0, 0.0, None)])     # under half a cell per period: a stop
def test_holonomic_twist_mapping(vx, vy, name):
    w, m = _holonomic()
    cmd = m.decode(vx, vy, 0.3)
    if name is None:
        assert cmd.kind is CommandKind.STOP
    else:
        assert cmd.kind is CommandKind.MOVE and w.action_names[cmd.action] == name


def test_holonomic_commands_states_and_targets():
    w, m = _holonomic()
    assert m.decode(math.nan, 0, 0).kind is CommandKind.INVALID
    for a in range(w.n_actions):
        assert m.decode(*m.command(a)).action == a
    for s in range(w.n_states):
        assert m.state_at(*m.pose(s)) == s
    assert m.pose(w.state_of((0, 0)))[:2] == pytest.approx((0.08, 0.56))   # row 0 is the top row
    up = w.action_names.index("up")
    assert m.target(w.state_of((0, 0)), up) is None                          # off the map
    lw, lm = _holonomic("linear4")
    assert lm.decode(0.0, 0.16, 0.0).kind is CommandKind.UNAVAILABLE          # linear4 has no "up"


def test_skid_steer_twist_mapping_and_states():
    w = build_world(load_config(None, {"world": "ssmr_maze25", "robot": "ssmr"}))
    m = make_model(w, map_frame(w.grid), 1.0)
    v, om = m.v_nominal, m.w_nominal
    assert v == pytest.approx(0.16) and om == pytest.approx(math.pi / 4)
    expect = {(v, 0): SSMRAction.FORWARD, (-v, 0): SSMRAction.BACKWARD, (0, om): SSMRAction.SPIN_LEFT,
              (0, -om): SSMRAction.SPIN_RIGHT, (v, 0.9 * om): SSMRAction.FORWARD,
              (0.3 * v, -om): SSMRAction.SPIN_RIGHT}
    for (vx, wz), action in expect.items():
        assert m.decode(vx, 7.0, wz).action == int(action)        # linear.y is ignored
    assert m.decode(0.4 * v, 0, 0.4 * om).kind is CommandKind.STOP
    for s in range(0, w.n_states, 7):
        assert m.state_at(*m.pose(s)) == s


def test_map_frame_cells():
    f = MapFrame(3, 4, 0.5, -1.0, 2.0)
    assert f.centre(0, 0) == (-0.75, 3.25)
    assert f.cell(-0.75, 3.25) == (0, 0) and f.cell(0.99, 2.01) == (2, 3)
    assert f.cell(-1.01, 2.5) is None and f.cell(0.0, 3.51) is None


def test_occupancy_rows_bottom_first_and_unknown_is_occupied():
    grid = parse_map(["S.#", "...", "#.G"])
    data = occupancy_values(grid)
    assert list(data) == [100, 0, 0, 0, 0, 0, 0, 0, 100]
    frame = map_frame(grid)
    assert np.array_equal(agent_map(values_from_occupancy(data, 3, 3), frame)[0] == WALL, grid.cells == WALL)
    cells, _ = agent_map(values_from_occupancy([-1, 0, 0, 0, 0, 0, 0, 0, 49], 3, 3), frame)
    assert cells[2, 0] == WALL and cells[0, 2] != WALL


def test_message_conversions():
    pytest.importorskip("geometry_msgs")
    from gridnav_ros.nodes.convert import occupancy_from_message, occupancy_grid, quaternion_to_yaw, yaw_to_quaternion

    for yaw in (0.0, 1.0, -2.5, math.pi):
        assert wrap_angle(quaternion_to_yaw(*yaw_to_quaternion(yaw)) - yaw) == pytest.approx(0.0, abs=1e-12)
    grid = parse_map(["S.#.", "...G"])
    walls, frame = agent_map(*occupancy_from_message(occupancy_grid(grid, "map")))
    assert np.array_equal(walls == WALL, grid.cells == WALL)
    assert (frame.rows, frame.cols) == (2, 4) and frame.resolution == pytest.approx(0.16)


# ------------------------------------------------------------- the model

def test_agent_model_uses_the_named_world_only_when_it_matches():
    cfg = load_config(None, {"world": "frozenlake4"})
    ref = build_world(cfg)
    walls = np.where(ref.grid.cells == WALL, WALL, 0).astype(np.uint8)
    frame = map_frame(ref.grid)
    world, source = model_world(cfg, walls, frame, ref.grid.goal, ref.grid.start)
    assert source == "world frozenlake4" and world.slip > 0
    world, source = model_world(cfg, walls, frame, (0, 3), (0, 0))
    assert source.startswith("/map (not world frozenlake4: its goal") and world.slip == 0
    with pytest.raises(ConfigError, match="obstacle"):
        blocked = walls.copy()
        blocked[0, 0] = WALL
        model_world(cfg, blocked, frame, (3, 3), (0, 0), use_world=False)


def test_outcome_table_matches_the_world():
    w = headless_world(load_config(None, {"world": "frozenlake4", "seed": 2}))
    table = OutcomeTable(w)
    w.reset()
    for _ in range(300):
        s = w.state
        a = int(w.np_random.integers(w.n_actions))
        s2, r, term, trunc, info = w.step(a)
        assert table.lookup(s, a, s2) == (r, term, info["event"])
        if term or trunc:
            w.reset()


def test_outcome_table_scores_the_impossible_by_cell():
    w = headless_world(load_config(None, {"world": "cliff"}))
    table = OutcomeTable(w)
    start = w.start_state
    far = w.state_of((0, 11))
    assert table.lookup(start, 0, far)[2] is Event.MOVE                 # a teleport: scored as a move
    assert table.lookup(far, 0, far)[2] is Event.COLLISION
    r, term, event = table.lookup(far, 1, w.state_of(w.grid.goal))
    assert event is Event.GOAL and term


@pytest.mark.parametrize("settings", [
    {"world": "frozenlake4", "algo": "dyna_q", "random_start": True, "seed": 3},
    {"world": "cliff", "algo": "sarsa", "seed": 1},
    {"world": "windy5", "algo": "q_learning", "seed": 2}])
def test_an_observed_episode_reproduces_the_training_loop(settings):
    """The training loop's learner calls, driven by observed states only."""
    cfg = load_config(None, dict(settings, episodes=15))
    ref_world = headless_world(cfg)
    ref_agent = build_agent(cfg, ref_world.n_states, ref_world.n_actions, ref_world)
    ref = train(ref_world, ref_agent, cfg.episodes, scorer=PolicyScorer(ref_world, cfg.discount))

    sim = headless_world(cfg)                               # what sim_node steps
    model = build_world(cfg)           # what agent_node models
    agent = build_agent(cfg, model.n_states, model.n_actions, model)
    runner = ObservedEpisode(agent, OutcomeTable(model), model.max_steps)
    scorer = PolicyScorer(model, cfg.discount)
    got = []
    for ep in range(cfg.episodes):
        s, _ = sim.reset()
        a = runner.begin(ep, s)
        while a is not None:
            a = runner.step(sim.step(a)[0])
        res = runner.result()
        res.greedy_steps, res.greedy_optimal = scorer.score(agent.q_values())
        got.append(res)
    assert [(r.steps, r.return_, r.success, r.collisions, r.greedy_steps) for r in ref] == \
        [(r.steps, r.return_, r.success, r.collisions, r.greedy_steps) for r in got]
    assert {r.end for r in got} <= {EpisodeEnd.GOAL, EpisodeEnd.HOLE, EpisodeEnd.TRUNCATED}
    # the agent's generator is not the world's (same seed, independent streams)
    assert agent_rng(cfg.seed).random(4).tolist() != np.random.default_rng(cfg.seed).random(4).tolist()


# --------------------------------------------------------- realtime moves

def _drive(model, tracker, state, action, pose, dt=0.01, limit=2000):
    """Integrate the tracker's commands on a unicycle / holonomic point until the move is over."""
    assert tracker.begin(state, action, pose)
    x, y, yaw = pose
    for _ in range(limit):
        s = model.state_at(x, y, yaw)
        v = tracker.update((x, y, yaw), s)
        if v is None:
            return (x, y, yaw), s
        vx, vy, wz = v
        x += (vx * math.cos(yaw) - vy * math.sin(yaw)) * dt
        y += (vx * math.sin(yaw) + vy * math.cos(yaw)) * dt
        yaw = wrap_angle(yaw + wz * dt)
    raise AssertionError("the move never finished")


def test_move_tracker_reaches_each_target():
    w = build_world(load_config(None, {"world": "grid4", "robot": "ssmr"}))
    m = make_model(w, map_frame(w.grid), 0.5)
    tracker = MoveTracker(m)
    s = w.state_of((1, 1), 1)                   # facing north-east
    for action in SSMRAction:
        target = m.target(s, int(action))
        pose, reached = _drive(m, tracker, s, int(action), m.pose(s))
        assert reached == target
        assert math.dist(pose[:2], m.pose(target)[:2]) < 0.05 * 0.16
    hw, hm = _holonomic(period=0.5)
    ht = MoveTracker(hm)
    s = hw.state_of((1, 1))
    for a in range(hw.n_actions):
        pose, reached = _drive(hm, ht, s, a, (hm.pose(s)[0] + 0.02, hm.pose(s)[1] - 0.01, 0.0))
        assert reached == hm.target(s, a)
    assert not ht.begin(hw.state_of((0, 0)), hw.action_names.index("left"), hm.pose(0))


# ------------------------------------------------------ domains, launcher

def test_domain_leases_are_exclusive():
    with lease_domain() as a, lease_domain() as b:
        assert a.domain_id != b.domain_id
        env = a.env({"ROS_LOCALHOST_ONLY": "1"})
        assert env["ROS_DOMAIN_ID"] == str(a.domain_id) and "ROS_LOCALHOST_ONLY" not in env
        assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"


def test_a_process_left_running_keeps_its_domain_leased():
    """A node that outlives its lease's holder (a launcher killed, a test that failed) still holds the
    lock it was handed, so no later run is given its domain and talks to it.
    """
    import subprocess
    import sys

    from gridnav_ros.nodes.domain import _try_lock

    lease = lease_domain()
    child = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"], stdin=subprocess.PIPE,
                             pass_fds=lease.pass_fds)
    try:
        lease.release()
        assert _try_lock(lease.domain_id) is None           # the child still holds it
        with lease_domain() as other:
            assert other.domain_id != lease.domain_id
    finally:
        child.communicate(timeout=60)
    fd = _try_lock(lease.domain_id)                         # free once the child is gone
    assert fd is not None
    os.close(fd)


HOLDER = ("import sys; from gridnav_ros.nodes.domain import lease_domain; lease = lease_domain(); "
          "print(lease.domain_id, flush=True); sys.stdin.read()")


def test_an_exported_domain_id_is_used_unless_another_run_holds_it(monkeypatch, capsys):
    """As ros2 launch would: the exported ROS_DOMAIN_ID, refused in one line while another gridnav run holds it;
    --domain-id wins over it; a lease an ancestor holds (a test harness's) is held for its child.
    """
    import subprocess
    import sys

    from gridnav_ros import launcher
    from gridnav_ros.nodes.domain import _try_lock

    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    with lease_domain() as mine:
        free = mine.domain_id
    with lease_domain(exported=str(free)) as lease:
        assert lease.domain_id == free and _try_lock(free) is None         # held by this process now
        child = subprocess.run([sys.executable, "-c", "from gridnav_ros.nodes.domain import lease_domain; "
                                "print(lease_domain(exported='%d').domain_id)" % free], capture_output=True,
                               text=True, timeout=60, env=env)
        assert child.returncode == 0 and child.stdout.split() == [str(free)]      # its parent's lease
        assert lease_domain(7, exported=str(free)).domain_id == 7
    other = subprocess.Popen([sys.executable, "-c", HOLDER], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                             env=env)
    try:
        busy = int(other.stdout.readline())
        with pytest.raises(ConfigError, match=f"exported ROS_DOMAIN_ID={busy} is in use by another gridnav run"):
            lease_domain(exported=str(busy))
        monkeypatch.setenv("ROS_DOMAIN_ID", str(busy))
        assert launcher.main(["--world", "grid4"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == [f"gridnav_launch: error: the exported ROS_DOMAIN_ID={busy} is in use by another gridnav run "
                       "(unset it for a free one, or give --domain-id)"]
    finally:
        other.communicate(timeout=60)
    for text, message in (("x", "ROS_DOMAIN_ID='x' is not a number"), ("300", "ROS_DOMAIN_ID=300 is outside 0..232")):
        with pytest.raises(ConfigError, match=re.escape(message)):
            lease_domain(exported=text)


@pytest.mark.parametrize("text, argv, message", [
    ("sim_node: {ros__parameters: {world: grid4}}\n", ["--episodes", "0"], "episodes=0 must be >= 1"),
    ("agent_node: {ros__parameters: {alhpa: 0.5}}\n", [],
     "agent_node: unknown parameter 'alhpa' (did you mean 'alpha'?)"),
    ("robot_node: {ros__parameters: {}}\n", [], "unknown node 'robot_node'"),
    ("sim_node: [1, 2\n", [], "is not valid YAML"),
    ("/**: {ros__parameters: {world: grid4}}\n", ["--set", "trainer_node.window=-1"], "window=-1"),
    ("/**: {ros__parameters: {}}\n", ["--world", "nowhere"], "unknown world 'nowhere'")])
def test_launcher_bad_config_is_one_line_exit_2(tmp_path, capsys, text, argv, message):
    from gridnav_ros import launcher

    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    assert launcher.main(["--config", str(cfg)] + argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("gridnav_launch: error: ") and message in err[0]


def test_launcher_overrides_and_shared_parameters(tmp_path):
    from gridnav_ros import launcher

    params = launcher.read_params_file(launcher.default_config())
    args = launcher.build_parser().parse_args(["--world", "grid4", "--algo", "sarsa", "--out", "r",
                                               "--set", "agent_node.alpha=0.5", "--set", "seed=9"])
    launcher.apply_overrides(params, args)
    checked = launcher.check_params(params)
    assert checked["sim_node"]["world"] == checked["trainer_node"]["world"] == "grid4"
    assert checked["agent_node"]["algorithm"] == "sarsa" and checked["agent_node"]["alpha"] == 0.5
    assert {checked[n]["seed"] for n in launcher.NODES} == {9}
    assert checked["trainer_node"]["run_dir"] == "r"
    assert "alpha" not in params_mod.effective(params, "sim_node")


@pytest.mark.parametrize("field, value, message", [
    ("resolution", 0.0, "resolution 0.0"), ("resolution", -0.05, "resolution -0.05"),
    ("resolution", float("nan"), "resolution nan"), ("origin", float("inf"), "origin"),
    ("width", 0, "2x0 cells"),
])
def test_a_bad_map_message_is_refused_by_name(field, value, message):
    from nav_msgs.msg import OccupancyGrid

    from gridnav_ros.nodes.convert import occupancy_from_message

    msg = OccupancyGrid()
    msg.info.resolution, msg.info.width, msg.info.height = 0.1, 2, 2
    msg.info.origin.orientation.w = 1.0
    msg.data = [0, 0, 0, 0]
    if field == "origin":
        msg.info.origin.position.x = value
    elif field == "width":
        msg.info.width, msg.data = 0, []
    else:
        setattr(msg.info, field, value)
    with pytest.raises(ConfigError, match=re.escape(message)):
        occupancy_from_message(msg)


def _unicycle(tracker, model, state, action, pose, dt=0.01, limit=5000):
    """Integrate the tracker's commands on a unicycle that ignores linear.y."""
    assert tracker.begin(state, action, pose)
    x, y, yaw = pose
    commands = []
    for _ in range(limit):
        s = model.state_at(x, y, yaw)
        v = tracker.update((x, y, yaw), s)
        if v is None:
            return (x, y, yaw), s, commands
        commands.append(v)
        vx, _, wz = v
        x += vx * math.cos(yaw) * dt
        y += vx * math.sin(yaw) * dt
        yaw = wrap_angle(yaw + wz * dt)
    raise AssertionError("the move never finished")


def test_diff_drive_executes_holonomic_grid_moves_with_linear_x_and_angular_z():
    w = build_world(load_config(None, {"world": "grid4"}))
    m = make_model(w, map_frame(w.grid), 1.0)
    tracker = MoveTracker(m, diff_drive=True, dt=0.01, max_linear=0.1, max_linear_accel=0.5)
    s = w.state_of((1, 1))
    for name, cell in (("up", (0, 1)), ("down", (2, 1)), ("left", (1, 0)), ("right", (1, 2))):
        a = w.action_names.index(name)
        pose, s2, commands = _unicycle(tracker, m, s, a, (*m.pose(s)[:2], 0.3))
        assert s2 == w.state_of(cell), name
        assert math.dist(pose[:2], m.pose(s2)[:2]) < tracker.tol_xy
        assert all(v[1] == 0.0 for v in commands)                   # never sideways
        assert max(abs(v[0]) for v in commands) <= 0.1 + 1e-12      # the speed limit
        assert all(abs(b[0] - a_[0]) <= 0.5 * 0.01 + 1e-12 for a_, b in zip(commands, commands[1:]))


def test_poses_compose_and_pose_types_are_chosen_from_the_graph():
    import math

    from gridnav_ros.nodes.pose_source import choose_pose_type, compose

    # the odom frame at (1, 2), turned a quarter left in the map: odom's (1, 0) is the map's (1, 3)
    x, y, yaw = compose((1.0, 2.0, math.pi / 2), (1.0, 0.0, 0.5))
    assert (x, y) == pytest.approx((1.0, 3.0)) and yaw == pytest.approx(math.pi / 2 + 0.5)
    assert compose((0.0, 0.0, 3.0), (0.0, 0.0, 3.0))[2] == pytest.approx(6.0 - 2 * math.pi)
    assert choose_pose_type({"geometry_msgs/msg/PoseWithCovarianceStamped"}) == ("pose_with_covariance", False)
    assert choose_pose_type({"nav_msgs/msg/Odometry", "geometry_msgs/msg/PoseStamped"}) == ("odometry", True)
    assert choose_pose_type({"std_msgs/msg/String"}) == (None, False)


def test_throttled_log_texts_are_forgotten_once_their_throttle_expired(monkeypatch):
    """A stream of distinct bad messages (a line each, throttled per text) keeps a bounded memory of them:
    over a long run the texts once piled up in the node for good.
    """
    rclpy = pytest.importorskip("rclpy")
    from rclpy.context import Context

    from gridnav_ros.nodes import common

    clock = iter(range(10 ** 6))
    monkeypatch.setattr(common.time, "monotonic", lambda: float(next(clock)))
    with lease_domain() as lease:
        ctx = Context()
        rclpy.init(args=[], context=ctx, domain_id=lease.domain_id)
        node = common.GridnavNode(ctx)

        def bad_goal(i):
            node.log("debug", f"ignoring a /goal_pose at ({i}, 0.0): off the map", throttle=5.0)

        try:
            for i in range(3 * common.LOG_TEXTS):
                bad_goal(i)
            assert len(node._log_until) <= common.LOG_TEXTS
            kept = dict(node._log_until)
            bad_goal(3 * common.LOG_TEXTS - 1)
            assert node._log_until == kept                   # a repeat within its throttle: still silent
        finally:
            node.destroy_node()
            ctx.try_shutdown()
