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

"""What RViz is shown: the policy view of a known Q-table, its messages, and when the agent publishes them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gridnav_ros.core.worlds.grid import WALL
from gridnav_ros.core.worlds.mdp import value_iteration
from gridnav_ros.core.records.metrics import PolicyScorer
from gridnav_ros.core.worlds.registry import make_world
from gridnav_ros.nodes.policy_view import MOVE, STAY, TURN, PolicyViewer
from gridnav_ros.nodes.robots import make_model
from gridnav_ros.nodes.worlds import map_frame


def _viewer(name):
    world = make_world(name)
    frame = map_frame(world.grid)
    return world, frame, PolicyViewer(world, make_model(world, frame, 0.5), frame)


def _angle(a, b):
    return abs(math.remainder(a - b, math.tau))


def test_arrows_point_to_the_cell_the_greedy_move_enters_and_values_scale_like_a_costmap():
    world, frame, viewer = _viewer("dyna_maze")
    V, Q, _ = value_iteration(world.mdp(), 0.9)
    view = viewer.view(Q)
    grid = world.grid
    free = grid.free_cells()                             # (the goal is not among them)
    assert sorted((a.row, a.col) for a in view.arrows) == sorted(free)      # walls and the goal: none
    greedy = np.argmax(Q, axis=1)
    for a in view.arrows:
        s = world.state_of((a.row, a.col))
        dr, dc = world.moves[greedy[s]]
        x1, y1 = frame.centre(a.row + dr, a.col + dc)
        assert a.kind == MOVE and _angle(a.yaw, math.atan2(y1 - a.y, x1 - a.x)) < 1e-9
        assert (a.x, a.y) == frame.centre(a.row, a.col) and a.value == pytest.approx(V[s])
    values = [V[world.state_of(c)] for c in free]
    v_min, v_max = min(values), max(values)
    assert view.value_range == (pytest.approx(v_min), pytest.approx(v_max))
    for c in free:
        assert view.costs[c] == round(100 * (v_max - V[world.state_of(c)]) / (v_max - v_min))
    assert (view.costs[grid.cells == WALL] == -1).all() and view.costs[grid.goal] == 0
    assert view.costs.max() == 100 and view.costs.min() == -1
    assert "0 = value" in view.scale_line() and "100 = value" in view.scale_line()


def test_a_critic_gives_the_values_and_an_equal_table_draws_zero_cost():
    world, frame, viewer = _viewer("grid4")
    Q = np.zeros((world.n_states, world.n_actions))
    view = viewer.view(Q)
    assert (view.costs == 0).all() and view.value_range == (0.0, 0.0)
    V = np.arange(world.n_states, dtype=float)          # the critic's values win over max Q
    view = viewer.view(Q, V)
    top = max(world.state_of(c) for c in world.grid.free_cells())
    assert view.value_range == (0.0, float(top))


def test_skid_steer_arrows_follow_the_heading_of_the_best_state_and_spins_are_turns():
    world, frame, viewer = _viewer("ssmr_maze25")
    bins = world.heading_bins
    rng = np.random.default_rng(0)
    Q = rng.normal(size=(world.n_states, world.n_actions))
    view = viewer.view(Q)
    kinds = set()
    for a in view.arrows:
        states = [world.state_of((a.row, a.col), h) for h in range(bins)]
        best = max(states, key=lambda s: Q[s].max())
        heading = viewer.model.pose(best)[2]
        act = int(np.argmax(Q[best]))
        want = {0: (heading, MOVE), 1: (heading + math.pi, MOVE),
                2: (heading + math.tau / bins, TURN), 3: (heading - math.tau / bins, TURN)}[act]
        assert a.kind == want[1] and _angle(a.yaw, want[0]) < 1e-9, (a, act)
        kinds.add(a.kind)
    assert kinds == {MOVE, TURN}


def test_the_greedy_path_is_the_path_the_scorer_counts():
    world, frame, viewer = _viewer("dyna_maze")
    _, Q, _ = value_iteration(world.mdp(), 0.95)
    scorer = PolicyScorer(world, 0.95)
    states, reached = scorer.greedy_path(Q)
    view = viewer.view(Q, None, states, reached)
    assert reached and len(view.path) - 1 == scorer.greedy_steps(Q) == world.optimal_steps()
    assert view.path[0][:2] == frame.centre(*world.grid.start) and view.path[-1][:2] == frame.centre(*world.grid.goal)
    assert all(math.dist(p[:2], q[:2]) == pytest.approx(frame.resolution) for p, q in zip(view.path, view.path[1:]))
    looping = np.zeros_like(Q)
    looping[:, 0] = 1.0                                  # always "up": stuck at the top wall
    states, reached = scorer.greedy_path(looping)
    assert not reached and scorer.greedy_steps(looping) is None


def test_messages_carry_the_view_in_the_map_frame():
    pytest.importorskip("visualization_msgs")
    from builtin_interfaces.msg import Time
    from visualization_msgs.msg import Marker

    from gridnav_ros.nodes import viz

    world, frame, viewer = _viewer("dyna_maze")
    V, Q, _ = value_iteration(world.mdp(), 0.9)
    view = viewer.view(Q, None, [world.start_state], False)
    stamp = Time(sec=12, nanosec=5)
    markers = viz.policy_markers(view, frame, "map", stamp).markers
    assert markers[0].action == Marker.DELETEALL and markers[0].header.stamp == stamp
    assert len(markers) == 1 + len(view.arrows) and {m.header.frame_id for m in markers} == {"map"}
    by_id = {m.id: m for m in markers[1:]}
    for a in view.arrows:
        m = by_id[a.row * frame.cols + a.col]
        assert m.ns == viz.NS and m.type == Marker.ARROW
        yaw = 2.0 * math.atan2(m.pose.orientation.z, m.pose.orientation.w)
        assert _angle(yaw, a.yaw) < 1e-9
        # centred on the cell: the arrow's midpoint is the cell centre
        mid = (m.pose.position.x + 0.5 * m.scale.x * math.cos(yaw), m.pose.position.y + 0.5 * m.scale.x * math.sin(yaw))
        assert mid == pytest.approx((a.x, a.y))
    grid = viz.value_map(view, frame, "map", stamp)
    assert (grid.info.width, grid.info.height, grid.info.resolution) == (frame.cols, frame.rows, frame.resolution)
    assert grid.header.frame_id == "map" and len(grid.data) == frame.rows * frame.cols
    data = np.array(grid.data).reshape(frame.rows, frame.cols)
    assert (data[::-1] == view.costs).all()             # bottom row first, as /map
    path = viz.path_message(view.path, "map", stamp)
    assert [(p.pose.position.x, p.pose.position.y) for p in path.poses] == [frame.centre(*world.grid.start)]


def test_stay_actions_are_spheres():
    pytest.importorskip("visualization_msgs")
    from builtin_interfaces.msg import Time
    from visualization_msgs.msg import Marker

    from gridnav_ros.nodes import viz

    world, frame, viewer = _viewer("grid4")
    viewer.commands[0] = (0.0, 0.0, 0.0)               # a base whose action 0 is "stay"
    Q = np.zeros((world.n_states, world.n_actions))
    view = viewer.view(Q)
    assert {a.kind for a in view.arrows} == {STAY}
    markers = viz.policy_markers(view, frame, "map", Time()).markers
    assert {m.type for m in markers[1:]} == {Marker.SPHERE}


def test_the_agent_publishes_a_view_per_viz_period_and_the_last_episodes_always(tmp_path):
    from test_controllers import FakeAgentPort, _controller, _lockstep_episodes, _observe_world

    port = FakeAgentPort()
    ctrl = _controller(tmp_path, port, episodes=5, viz_period=1.0)
    world = make_world("grid4", seed=1)
    frame = _observe_world(ctrl, world, 0.0)
    ctrl.on_tick(0.1)
    _lockstep_episodes(ctrl, port, world, frame, 5, now=0.1)     # 5 quick episodes: within one viz_period
    assert len(port.views) == 2                         # the first episode's and the last one's
    assert len(port.trajectories) == 2
    path = port.trajectories[-1]                         # one point per move (a bump into the edge: none)
    assert 2 <= len(path) <= port.results[-1]["steps"] + 1 and path[0][:2] == frame.centre(*world.grid.start)
    assert all(math.dist(p[:2], q[:2]) == pytest.approx(frame.resolution) for p, q in zip(path, path[1:]))
    assert path[-1][:2] == frame.centre(*world.grid.goal)        # grid4: every episode ends at the goal
    view = port.views[-1]
    assert len(view.path) - 1 == port.results[-1]["greedy_steps"]
    assert port.said("/value_map: 0 = value")
    port = FakeAgentPort()                               # visualize off: nothing
    ctrl = _controller(tmp_path, port, episodes=2, visualize=False)
    frame = _observe_world(ctrl, world, 0.0)
    ctrl.on_tick(0.1)
    _lockstep_episodes(ctrl, port, world, frame, 2, now=0.1)
    assert port.views == [] and port.trajectories == [] and len(port.results) == 2


def test_the_rviz_layout_reads_the_topics_the_nodes_publish_with_their_qos():
    import yaml
    from pathlib import Path

    layout = yaml.safe_load((Path(__file__).resolve().parents[1] / "rviz" / "gridnav.rviz").read_text())
    manager = layout["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == "map"
    topics = {d["Topic"]["Value"]: d for d in manager["Displays"] if "Topic" in d}
    latched = {"/map", "/goal_pose", "/value_map", "/policy_markers", "/greedy_path", "/trajectory"}
    assert latched | {"/odom", "/scan", "/obstacles"} == set(topics)
    for name, d in topics.items():
        assert d["Topic"]["Durability Policy"] == ("Transient Local" if name in latched else "Volatile"), name
        assert d["Topic"]["Reliability Policy"] == "Reliable"
    assert topics["/value_map"]["Color Scheme"] == "costmap" and topics["/map"]["Color Scheme"] == "map"


def test_unwatched_views_are_rarer_and_the_live_trajectory_waits_for_a_viewer(tmp_path):
    from test_controllers import FakeAgentPort, _controller, _lockstep_episodes, _observe_world

    port = FakeAgentPort()
    port.watched = (False, False)
    ctrl = _controller(tmp_path, port, episodes=30, viz_period=0.1)
    world = make_world("grid4", seed=1)
    frame = _observe_world(ctrl, world, 0.0)
    ctrl.on_tick(0.1)
    now = 0.1
    for _ in range(30):                                  # one episode per 0.1 s of steady clock
        now = _lockstep_episodes(ctrl, port, world, frame, 1, now=now) + 0.1
        ctrl.on_tick(now)
    # unwatched: a view every UNWATCHED_VIEW_FACTOR (10) viz_periods, and the last one
    assert 3 <= len(port.views) <= 5 and len(port.trajectories) == len(port.views)


def test_the_trajectory_path_converts_each_pose_once_and_keeps_the_last_ones():
    pytest.importorskip("nav_msgs")
    from builtin_interfaces.msg import Time

    from gridnav_ros.nodes import viz

    poses = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0)]
    tp = viz.TrajectoryPath()
    first = tp.update(poses, "map", Time(sec=1))
    kept = first.poses[0]
    poses += [(float(i), 1.0, 0.5) for i in range(2, viz.TRAJECTORY_POSES + 10)]
    msg = tp.update(poses, "map", Time(sec=2))
    assert len(msg.poses) == viz.TRAJECTORY_POSES and msg.header.stamp.sec == 2 and msg.header.frame_id == "map"
    assert [p.pose.position.x for p in msg.poses] == [x for x, _, _ in poses[-viz.TRAJECTORY_POSES:]]
    assert kept not in msg.poses                        # the oldest fell off the front
    again = tp.update(poses, "map", Time(sec=3))
    assert again.poses == msg.poses
    fresh = tp.update([(5.0, 5.0, 0.0)], "map", Time(sec=4))    # a new episode: a new path
    assert [(p.pose.position.x, p.pose.position.y) for p in fresh.poses] == [(5.0, 5.0)]
