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

"""Laser goal navigation (issue 27): geometry, kinematics, episode ends, seeding, bounds, TB3's stages, Gymnasium."""

import math

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.utils.passive_env_checker import env_render_passive_checker

import gridnav_ros.gym  # noqa: F401  (registers the ids)
from gridnav_ros.core.base.errors import ConfigError
from gridnav_ros.core.nav.config import NavConfig, make_nav_config, tb3_shaping
from gridnav_ros.core.nav.geometry import cast, grid_segments
from gridnav_ros.core.nav.stages import make_stage
from gridnav_ros.core.nav.vec import VecNav
from gridnav_ros.core.worlds.gym_env import make_gym_world
from gridnav_ros.core.worlds.render import COLORS
from gridnav_ros.core.worlds.rewards import Event
from gridnav_ros.gym.nav_env import NAV_IDS

STRAIGHT = np.array([2])            # TB3's middle action: yaw rate 0


def world(**options) -> VecNav:
    v = VecNav(make_nav_config(options), 1, seed=0)
    v.reset()
    return v


def still(v: VecNav) -> np.ndarray:
    """A continuous world's command (0, 0): v = min_speed = 0, no turn."""
    return np.zeros((v.num_envs, 2))


# ------------------------------------------------------------------------------------------ geometry
def test_a_beam_meets_a_wall_or_a_cylinder_at_its_distance_and_nothing_at_the_range_limit():
    wall = np.array([[2.0, -1.0, 2.0, 1.0]])                         # x = 2, y in [-1, 1]
    a = 0.3
    dirs = np.array([[[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [math.cos(a), math.sin(a)]]])
    origin = np.array([[0.5, 0.0]])
    r = cast(origin, dirs, wall, None, 3.5)
    assert r[0, 0] == 1.5 and r[0, 3] == 1.5 / math.cos(a)
    assert r[0, 1] == 3.5 and r[0, 2] == 3.5                          # nothing there: the range limit
    assert cast(origin, dirs, wall, None, 1.0)[0, 0] == 1.0
    cylinder = np.array([[[0.5, 1.0, 0.25]]])                         # 1 m ahead on the y beam, radius 0.25
    r = cast(origin, dirs, wall, cylinder, 3.5)
    assert r[0, 1] == 0.75 and r[0, 0] == 1.5 and r[0, 2] == 3.5
    assert cast(np.array([[0.5, 0.9]]), dirs, wall, cylinder, 3.5)[0].tolist()[:3] == [0.0, 0.0, 0.0]   # inside


def test_a_map_becomes_the_segments_between_its_free_and_blocked_cells():
    blocked = np.array([[1, 1, 1, 1, 1], [1, 0, 0, 0, 1], [1, 0, 0, 0, 1], [1, 1, 1, 1, 1]], dtype=bool)
    seg = grid_segments(blocked, 0.5, (1.0, 2.0))
    expected = {(1.5, 3.5, 3.0, 3.5), (1.5, 2.5, 3.0, 2.5), (1.5, 2.5, 1.5, 3.5), (3.0, 2.5, 3.0, 3.5)}
    assert {tuple(s) for s in seg.tolist()} == expected               # one segment per straight run


def test_a_text_map_is_a_stage_with_its_walls_and_goals_on_the_free_cells(tmp_path):
    path = tmp_path / "room.txt"
    path.write_text("#####\n#S.G#\n#...#\n#####\n")                 # 0.16 m cells (G: a grid map's; not used)
    v = world(stage=str(path), robot_radius=0.05, goal_radius=0.05, beams=4)
    assert v.pose[0].tolist() == pytest.approx([0.24, 0.40, 0.0])
    assert v.ranges[0].tolist() == pytest.approx([0.40, 0.08, 0.08, 0.24], abs=1e-12)    # east, north, west, south
    free = {(round(0.16 * (c + 0.5), 6), round(0.16 * (4 - r - 0.5), 6)) for r in (1, 2) for c in (1, 2, 3)}
    assert {tuple(np.round(g, 6)) for g in v.stage.goals.tolist()} == free
    with pytest.raises(ConfigError, match="no goal 0.4 m or more from its start"):
        world(stage=str(path), robot_radius=0.05)


def test_any_map_yaml_the_grid_worlds_load_gives_a_stage():
    v = world(stage="maps/maze25.yaml", robot_radius=0.05)
    assert v.extent() == (0.0, 0.0, 4.0, 4.0) and len(v.stage.goals) > 100
    with pytest.raises(ConfigError, match="is not 0.13 m clear of its walls"):
        world(stage="maps/maze25.yaml")                               # a TB3-sized disc does not fit a 0.16 m corridor


# ---------------------------------------------------------------------------------------- kinematics
def test_the_middle_action_drives_straight_and_a_pure_turn_stays_in_place():
    v = world()
    for _ in range(10):
        v.step(STRAIGHT)
    assert v.pose[0, 0] == pytest.approx(10 * 0.15 * 0.2, abs=1e-12) and v.pose[0, 1:].tolist() == [0.0, 0.0]
    assert v.command[0].tolist() == [0.15, 0.0]
    v = world(actions="continuous")
    v.step(np.array([[0.0, 1.42]]))
    assert v.pose[0].tolist() == [0.0, 0.0, pytest.approx(1.42 * 0.2, abs=1e-15)]


def test_the_skid_steer_robot_slips_sideways_when_it_turns():
    v = world(actions="continuous", robot="ssmr")
    v.step(np.array([[0.0, 1.42]]))
    x, y, theta = v.pose[0]
    assert theta == pytest.approx(0.284) and y < 0 < x                # the ICR ahead: the centre swings right
    assert math.hypot(x, y) == pytest.approx(0.055 * 1.42 * 0.2, rel=0.01)


# --------------------------------------------------------------------------------------- episode ends
def test_a_collision_and_the_goal_end_the_episode_and_freeze_the_world():
    v = world()
    v.goal[0] = (-1.2, 1.2)                                           # far behind: it hits the wall at x = 1.85
    for n in range(1, 100):
        _, r, term, trunc = v.step(STRAIGHT)
        if term[0]:
            break
    assert v.collided[0] and not v.success[0] and r[0] == -200.0 and n == 58     # 1.85 - 0.13 = 1.72 m
    pose = v.pose.copy()
    _, r, term, trunc = v.step(STRAIGHT)
    assert r[0] == 0.0 and not term[0] and not trunc[0] and np.array_equal(v.pose, pose)
    v = world()
    v.goal[0] = (0.6, 0.0)
    for n in range(1, 100):
        _, r, term, _ = v.step(STRAIGHT)
        if term[0]:
            break
    assert v.success[0] and not v.collided[0] and r[0] == 200.0 and n == 14         # 0.6 - 14 x 0.03 < 0.2
    v = world(max_steps=3, actions="continuous")
    assert [bool(v.step(still(v))[3][0]) for _ in range(3)] == [False, False, True]


def test_tb3_reward_is_the_triangle_wave_of_its_source():
    def source(heading, action):                 # environment_stage_1.py's setReward, as written there
        angle = -math.pi / 4 + heading + (math.pi / 8 * action) + math.pi / 2
        return 1 - 4 * math.fabs(0.5 - math.modf(0.25 + 0.5 * angle % (2 * math.pi) / math.pi)[0])

    c = NavConfig()
    stage = make_stage("nav_stage1", c.robot_radius)
    headings = np.linspace(-3.1, 3.1, 63)
    for a, w in enumerate(c.yaw_rates()):
        got = tb3_shaping(c, stage, headings, np.full(63, w), np.full(63, 0.5), np.full(63, 1.0), np.full(63, 3.5))
        assert got == pytest.approx([5 * source(h, a) * 2 ** 0.5 for h in headings], abs=1e-12)


# ------------------------------------------------------------------------------------------- seeding
def _play(worlds, steps=120, seed=4):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(steps):
        actions = rng.integers(5, size=3)
        obs = []
        for k, w in enumerate(worlds):
            part = actions[k:k + 1] if len(worlds) == 3 else actions
            o, r, term, trunc = w.step(part)
            w.reset_worlds(term | trunc)
            obs.append(np.concatenate([w.observe(), r[:, None]], axis=1))
        out.append(np.concatenate(obs))
    return np.stack(out)


def test_a_seed_replays_and_k_worlds_together_equal_k_single_worlds():
    c = make_nav_config({"stage": "nav_stage3", "laser_noise": 0.01, "random_start": True, "random_phase": True})
    together = VecNav(c, 3, seed=5)
    together.reset()
    again = VecNav(c, 3, seed=5)
    again.reset()
    singles = [VecNav(c, 1) for _ in range(3)]
    for k, w in enumerate(singles):
        w.reset([[5, k]])
    a, b, s = _play([together]), _play([again]), _play(singles)
    assert np.array_equal(a, b) and np.array_equal(a, s)
    assert len(np.unique(a[0, :, -5])) == 3                           # three worlds, three goals


def test_goals_follow_tb3s_rules():
    v = VecNav(NavConfig(), 1, seed=2)
    last = (0.6, 0.0)
    for _ in range(60):
        v.reset_worlds([True])
        g = tuple(v.goal[0])
        assert not (abs(g[0] - last[0]) < 1 and abs(g[1] - last[1]) < 1)          # respawnGoal.py's check
        for p in ((0.6, 0.6), (0.6, -0.6), (-0.6, 0.6), (-0.6, -0.6), (0.0, 0.0)):
            assert not (abs(g[0] - p[0]) <= 0.4 and abs(g[1] - p[1]) <= 0.4)
        assert all(round(x * 10) == x * 10 and abs(x) <= 1.2 for x in g)
        last = g
    v = VecNav(NavConfig(stage="nav_stage4"), 1, seed=2)
    goals = []
    for _ in range(40):
        v.reset_worlds([True])
        goals.append(tuple(v.goal[0]))
    assert all(a != b for a, b in zip(goals, goals[1:])) and len(set(goals)) == 12        # 13, never twice running
    assert (0.6, 0.0) not in goals[:1]                               # the index before the first is 0


# -------------------------------------------------------------------------------------------- bounds
@pytest.mark.parametrize("options, words", [
    ({"beams": 0}, "nav beams=0 must be a whole number in 1..3,600"),
    ({"dt": -1}, "nav dt=-1"),
    ({"forward_speed": 0.5}, "nav forward_speed=0.5 is outside"),
    ({"turn_rate": 3.0}, "nav turn_rate=3.0 is outside"),
    ({"robot": "tank"}, "unknown nav robot 'tank'"),
    ({"laser_noise": 5}, "nav laser_noise=5"),
    ({"yaw_actions": 1}, "nav yaw_actions=1"),
    ({"max_steps": 0}, "nav max_steps=0"),
    ({"beamz": 3}, "unknown nav option 'beamz' \\(did you mean 'beams'\\?\\)"),
    ({"goal_reward": "lots"}, "nav goal_reward='lots' must be a number"),
])
def test_a_bad_option_is_one_line_naming_it(options, words):
    with pytest.raises(ConfigError, match=words) as err:
        make_nav_config(options)
    assert "\n" not in str(err.value)


def test_a_bad_stage_or_too_many_worlds_is_one_line():
    with pytest.raises(ConfigError, match="nav stage 'nav_stage9' is neither a TB3 stage") as err:
        VecNav(make_nav_config({"stage": "nav_stage9"}))
    assert "\n" not in str(err.value)
    with pytest.raises(ConfigError, match="nav world.* GiB, more than the .* GiB of memory this machine has"):
        VecNav(NavConfig(beams=3600), 10 ** 9)
    with pytest.raises(ConfigError, match="nav actions \\[5\\] must be whole numbers in 0..4"):
        world().step(np.array([5]))


# ------------------------------------------------------------------------------- TB3's stages (docs/nav.md)
#: stage: (the room's inner half-width, static cylinders, orbiting, on routes, start, goals, goal / collision)
STAGE_TABLE = {
    "nav_stage1": (1.85, 0, 0, 0, (0.0, 0.0), 256, 200.0, -200.0),
    "nav_stage2": (1.85, 4, 0, 0, (0.0, 0.0), 256, 200.0, -200.0),
    "nav_stage3": (1.85, 0, 4, 0, (0.0, 0.0), 256, 200.0, -200.0),
    "nav_stage4": (2.35, 0, 0, 2, (-0.7, 0.0), 13, 1000.0, -500.0),
}


@pytest.mark.parametrize("name", list(STAGE_TABLE))
def test_the_stages_are_tb3s(name):
    half, static, orbits, routes, start, goals, win, lose = STAGE_TABLE[name]
    v = world(stage=name, beams=4)
    s = v.stage
    assert (len(s.cylinders), len(s.orbits), len(s.routes), len(s.goals)) == (static, orbits, routes, goals)
    assert s.start[:2] == start and v.config.rewards(s) == (win, lose)
    if name != "nav_stage4":                                 # the laser from the centre of the empty room
        empty = world(stage="nav_stage1", beams=4)
        assert empty.ranges[0] == pytest.approx([half] * 4, abs=1e-9)


def test_stage_2s_cylinders_stand_where_the_world_file_puts_them():
    v = world(stage="nav_stage2", beams=8)                          # beam 1: 45 degrees, towards (0.6, 0.6)
    assert v.ranges[0, 1] == pytest.approx(0.6 * math.sqrt(2) - 0.15, abs=1e-12)
    assert v.circles[0, :, 2].tolist() == [0.15] * 4


def test_stage_3s_cylinders_turn_about_the_origin_at_half_a_radian_a_second():
    v = world(stage="nav_stage3", actions="continuous")
    for _ in range(10):                                              # 2 s: a turn of 1 rad
        v.step(still(v))
    c, s = math.cos(1.0), math.sin(1.0)
    expected = [(x * c - y * s, x * s + y * c) for x, y in ((-0.6, -0.6), (-0.6, 0.6), (0.6, -0.6), (0.6, 0.6))]
    assert v.circles[0, :, :2].tolist() == [pytest.approx(p, abs=1e-12) for p in expected]


@pytest.mark.parametrize("seconds, first, second", [(0.0, (2.0, 2.0), (-2.0, -2.0)), (5.0, (1.75, 1.4), (-1.65, -2.05)),
                                                    (10.0, (1.5, 0.8), (-1.3, -2.1)), (90.0, (-0.6, -0.3), (-0.8, 1.9)),
                                                    (160.0, (2.0, 2.0), (-1.3, -2.1))])      # loops of 160 s and 150 s
def test_stage_4s_cylinders_follow_the_routes_of_combination_obstacle(seconds, first, second):
    v = VecNav(NavConfig(stage="nav_stage4"), 1, seed=0)
    v.phase[:] = seconds
    v.reset()
    assert v.circles[0, :, :2].tolist() == [pytest.approx(first, abs=1e-12), pytest.approx(second, abs=1e-12)]


# ----------------------------------------------------------------------------------------- Gymnasium
@pytest.mark.parametrize("env_id", list(NAV_IDS))
def test_each_nav_id_passes_check_env_and_renders(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=True)              # it would make every mode: human needs a display
    env_render_passive_checker(env.unwrapped)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs) and env.spec.max_episode_steps == 500
    frame = env.render()
    x, y = env.unwrapped.nav.pose[0, :2]
    x0, y0, x1, y1 = env.unwrapped.nav.extent()
    col, row = int((x - x0) / (x1 - x0) * 400) - 5, int((y1 - y) / (y1 - y0) * 400)      # behind the heading line
    assert frame.shape == (400, 400, 3) and frame[row, col].tolist() == list(COLORS["robot"])


def test_a_nav_id_is_a_world_of_the_training_loop_with_its_own_events():
    w = make_gym_world("gridnav/NavStage1-v0", seed=1)
    assert (w.obs_dim, w.n_actions, w.max_steps) == (28, 5, 500)
    w.reset()
    w.env.unwrapped.nav.goal[0] = (0.6, 0.0)
    events = [w.step(2)[4]["event"] for _ in range(14)]
    assert events[-1] == Event.GOAL and set(events[:-1]) == {Event.MOVE}
    c = make_gym_world("gridnav/NavStage1Continuous-v0", seed=1)
    assert c.continuous and (c.action_low, c.action_high) == ((-1.0, -1.0), (1.0, 1.0))
