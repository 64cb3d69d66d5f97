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

"""The skid-steer kinematic grid world."""

import numpy as np

from gridnav_ros.core.agents.tabular import EpsilonSchedule, TabularAgent
from gridnav_ros.core.worlds.grid import parse_map
from gridnav_ros.core.worlds.kinematic import KinematicGridWorld
from gridnav_ros.core.records.metrics import PolicyScorer
from gridnav_ros.core.worlds.rewards import Event
from gridnav_ros.core.robots.ssmr import SSMRAction
from gridnav_ros.core.training.loop import train
from gridnav_ros.core.worlds.registry import make_world


def test_state_is_cell_and_heading_and_every_action_changes_it():
    w = make_world("ssmr_maze25")
    assert w.n_states == 625 * 8 and w.n_actions == 4
    assert w.cell_of(w.start_state) == w.grid.start and w.heading_of(w.start_state) == 0
    for s in w.start_states()[:400]:
        for a in range(4):
            (o,) = w.outcomes(s, a)
            assert o.state != s or o.event in (Event.COLLISION, Event.GOAL)


def test_forward_moves_one_cell_along_the_heading_and_spins_turn_one_bin():
    g = parse_map(["....", ".S..", "...G"])
    w = KinematicGridWorld(g, "thesis", heading_bins=8)
    s = w.state_of((1, 1), 0)                      # facing east
    (o,) = w.outcomes(s, SSMRAction.FORWARD)
    assert w.cell_of(o.state) == (1, 2) and w.heading_of(o.state) == 0
    (o,) = w.outcomes(s, SSMRAction.BACKWARD)
    assert w.cell_of(o.state) == (1, 0)
    (o,) = w.outcomes(s, SSMRAction.SPIN_LEFT)
    assert w.cell_of(o.state) == (1, 1) and w.heading_of(o.state) == 1
    (o,) = w.outcomes(s, SSMRAction.SPIN_RIGHT)
    assert w.heading_of(o.state) == 7
    north = w.state_of((1, 1), 2)                  # 90 degrees: up on the printed map
    (o,) = w.outcomes(north, SSMRAction.FORWARD)
    assert w.cell_of(o.state) == (0, 1)


def test_obstacles_block_the_robot():
    g = parse_map(["S#G", "..."])
    w = KinematicGridWorld(g, "thesis")
    (o,) = w.outcomes(w.state_of((0, 0), 0), SSMRAction.FORWARD)
    assert o.event == Event.COLLISION and o.state == w.state_of((0, 0), 0) and o.reward == -10.0
    (o,) = w.outcomes(w.state_of((0, 0), 4), SSMRAction.FORWARD)   # facing west: off the map
    assert o.event == Event.COLLISION


def test_dyna_q_drives_the_robot_to_the_goal():
    g = parse_map(["S...#", ".##.#", "...#G", "#...."])
    w = KinematicGridWorld(g, "thesis", seed=0, max_steps=200)
    # slow epsilon decay, as the thesis does for its robot (table 3.3: x0.99 per episode)
    agent = TabularAgent(w.n_states, w.n_actions, algorithm="dyna_q", n_planning=30,
                         epsilon=EpsilonSchedule("exponential", 0.7, 0.01, 0.995),
                         rng=np.random.default_rng(0))
    scorer = PolicyScorer(w, agent.gamma)
    recs = train(w, agent, 300, scorer=scorer)
    assert sum(r.success for r in recs[-20:]) >= 18
    # 15, not the 5 of a diagonal squeeze between (1, 4) and (2, 3): down the left column, east
    # along row 2 and row 3 (no grazing (2, 3)), then up into the goal, with the turns between
    assert scorer.optimal_steps == 15
    assert scorer.score(agent.Q) == (15, True)


def test_a_diagonal_move_past_a_corner_is_blocked():
    """Seed: a robot cannot pass between two obstacles that touch at a corner, nor graze one."""
    from gridnav_ros.core.robots.ssmr import SSMRAction

    w = KinematicGridWorld(parse_map(["S...#", ".##.#", "...#G", "#...."]), "thesis")
    fwd = SSMRAction.FORWARD
    blocked = {h for h in range(8) if w.target(w.state_of((1, 3), h), fwd) is None}
    assert blocked == {0, 1, 3, 4, 5, 6, 7}        # only north (to (0, 3)) is open from (1, 3)
    open_map = KinematicGridWorld(parse_map(["S..", "...", "..G"]), "thesis")
    assert open_map.target(open_map.state_of((1, 1), 7), fwd) == open_map.state_of((2, 2), 7)
    grazing = KinematicGridWorld(parse_map(["S#.", "...", "..G"]), "thesis")
    assert grazing.target(grazing.state_of((1, 1), 1), fwd) is None        # (0, 2) free, (0, 1) a wall
    w.reset(options={"state": w.state_of((1, 3), 7)})
    s2, _, _, _, info = w.step(int(fwd))                       # the simulator applies the same rule
    assert s2 == w.state_of((1, 3), 7) and info["event"].name == "COLLISION"
