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

"""The nav swap (issue 27): a DQN trained headless on gridnav/NavStage1-v0 drives, realtime, a stand-in burger
that is not sim_node (test/ros_nav_standin.py: its own kinematics, rates, odometry frame, laser from -pi,
one /cmd_vel type, TB3's environment respawning goals) to the goals it sets.  bench/nav_robot.py: 20 goals.
"""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

pytest.importorskip("rclpy")

from gridnav_ros.nodes.distro import default_stamped_cmd_vel  # noqa: E402
from gridnav_ros.nodes.domain import lease_domain  # noqa: E402
from gridnav_ros.nodes.nav import beam_indices  # noqa: E402
from ros_nav_campaign import drive, train_policy  # noqa: E402

HAS_TORCH = importlib.util.find_spec("torch") is not None
GOALS = 3


def test_beam_indices_take_the_policys_angles_from_any_full_scan():
    inc = 2 * math.pi / 24
    np.testing.assert_array_equal(beam_indices(0.0, inc, 24, 24), np.arange(24))          # sim_node's
    np.testing.assert_array_equal(beam_indices(-math.pi, inc, 24, 24), np.roll(np.arange(24), 12))
    np.testing.assert_array_equal(beam_indices(-math.pi, math.pi / 180, 360, 24), (np.arange(24) * 15 + 180) % 360)
    assert beam_indices(0.0, 0.0, 5, 24) is None                     # no angles
    assert beam_indices(-1.0, 0.01, 200, 24) is None                 # 2 rad of 6.28: beams missing
    np.testing.assert_array_equal(beam_indices(0.0, 2 * math.pi / 16, 16, 24),     # coarser: the nearest
                                  np.rint(np.arange(24) * 16 / 24).astype(int) % 16)


@pytest.mark.skipif(not HAS_TORCH, reason="torch is not installed")
def test_a_headless_dqn_drives_a_standin_burger_to_its_goals(tmp_path):
    run = train_policy(tmp_path / "run", episodes=150)
    stamped = default_stamped_cmd_vel()         # the stand-in takes one type; the agent must match it
    with lease_domain() as lease:
        out = drive(lease, run, GOALS, seed=3, stamped=stamped, timeout=300)
    assert not out.error and out.codes == (0, 0), (out.error, out.agent_log[-3000:])
    recs = out.results
    assert [r["episode"] for r in recs] == list(range(1, GOALS + 1))
    assert all(r["stepping"] == "realtime" and r["end"] in ("goal", "collision", "truncated") for r in recs)
    assert out.successes >= GOALS - 1, [(r["end"], r["steps"]) for r in recs]
    # the robot's own account: the goals it saw reached are the agent's successes, its collisions its collisions
    assert (out.robot["reached"], out.robot["collisions"]) == \
        (out.successes, sum(r["end"] == "collision" for r in recs)), (out.robot, recs)
    first = recs[0]["start"]
    assert (first["x"], first["y"]) == (0.0, 0.0)                    # the stand-in's odometry starts at 0, 0
    assert all(round(v * 10) == pytest.approx(v * 10, abs=1e-9) for r in recs for v in r["start"]["goal"])
    assert f"/cmd_vel: {'TwistStamped' if stamped else 'Twist'}, the type its subscribers use" in out.agent_log
