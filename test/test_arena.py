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

"""Seed 004's arena: spawn pattern, motion, collisions, rewards, sensors, the Gymnasium faces."""

import math

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.utils.passive_env_checker import env_render_passive_checker

import gridnav_ros.gym  # noqa: F401  (registers the ids)
from gridnav_ros.core.arena.config import ArenaConfig, make_arena_config, step_outcome
from gridnav_ros.core.arena.vec import VecArena
from gridnav_ros.core.base.errors import ConfigError
from gridnav_ros.core.worlds.render import COLORS

DT = 1.0 / 60.0


def empty_arena(**options) -> VecArena:
    """One running arena with no obstacles, between two spawn frames; radius 8 px unless given."""
    options.setdefault("radius", 8.0)
    a = VecArena(ArenaConfig(**options), 1, seed=0)
    a.reset()
    a.t[:] = 1
    return a


def place(a: VecArena, slot: int, x: float, y: float, vx: float = 0.0, vy: float = 0.0) -> None:
    a.px[0, slot], a.py[0, slot], a.vx[0, slot], a.vy[0, slot] = x, y, vx, vy
    a.alive[0, slot] = True


def live_sorted(a: VecArena):
    pos, vel = a.obstacles(0)
    order = np.lexsort((pos[:, 1], pos[:, 0]))
    return pos[order], vel[order]


def test_first_wave_matches_the_seed_formula():
    a = VecArena(ArenaConfig(obs="state"), 1, seed=0)
    a.reset()
    a.step(np.array([0]))                      # frames 0, 1, 2: one wave, spawned at frame 0
    pos, vel = a.obstacles(0)
    assert len(pos) == 16
    expected = []
    for i in range(8):                         # offset = sin(0) * 2π = 0
        angle = 2 * math.pi * i / 8
        for speed in (90.0, 60.0):
            v = (math.cos(angle) * speed, math.sin(angle) * speed)
            expected.append((200 + 3 * DT * v[0], 200 + 3 * DT * v[1], *v))
    expected = np.array(sorted(expected))
    got = np.array(sorted(np.hstack([pos, vel]).tolist()))
    np.testing.assert_allclose(got, expected, atol=1e-9)


def test_positions_after_n_frames_and_the_offset_of_a_later_wave():
    a = VecArena(ArenaConfig(obs="state", start=(8.0, 392.0)), 1, seed=0)
    a.reset()
    for _ in range(5):                         # 15 frames: waves at frames 0 and 12
        a.step(np.array([0]))
    pos, vel = a.obstacles(0)
    assert len(pos) == 32
    offset = math.sin(12 / 1440 * 2 * math.pi) * 2 * math.pi
    rows = []
    for t0, off in ((0, 0.0), (12, offset)):
        for i in range(8):
            for sign, speed in ((1, 90.0), (-1, 60.0)):
                angle = 2 * math.pi * i / 8 + sign * off
                age = 15 - t0                  # moved in every frame from its spawn frame on
                rows.append((200 + math.cos(angle) * speed * DT * age, 200 + math.sin(angle) * speed * DT * age))
    np.testing.assert_allclose(np.array(sorted(map(tuple, pos.tolist()))), np.array(sorted(rows)), atol=1e-9)


def test_obstacles_are_deleted_once_their_centre_leaves_the_area():
    a = empty_arena(obs="state")
    place(a, 0, 399.0, 100.0, vx=90.0)         # 1.5 px a frame: outside after one frame
    place(a, 1, 398.0, 100.0, vx=60.0)         # 1 px a frame: on the edge (400) after two, still inside
    a._frame(np.zeros((1, 2)))
    assert a.alive[0].tolist()[:2] == [False, True]
    a._frame(np.zeros((1, 2)))
    assert a.alive[0, 1] and a.px[0, 1] == pytest.approx(400.0)


def test_collision_at_exactly_the_sum_of_the_radii():
    touching = empty_arena(obs="state", start=(100.0, 100.0))
    place(touching, 0, 116.0, 100.0)            # centre distance 16 = 8 + 8
    _, r, term, trunc = touching.step(np.array([0]))
    assert term[0] and not trunc[0]
    assert r[0] == pytest.approx(-1.0)          # collided in the first frame: nothing survived
    apart = empty_arena(obs="state", start=(100.0, 100.0))
    place(apart, 0, 116.001, 100.0)
    _, r, term, _ = apart.step(np.array([0]))
    assert not term[0] and r[0] == pytest.approx(0.3)


def test_collision_in_the_second_frame_keeps_one_frame_of_reward():
    a = empty_arena(obs="state", start=(100.0, 100.0))
    place(a, 0, 119.0, 100.0, vx=-90.0)         # 19 -> 17.5 (frame 1) -> 16 (frame 2): hit
    _, r, term, _ = a.step(np.array([0]))
    assert term[0] and r[0] == pytest.approx(0.1 - 1.0)
    assert a.t[0] == 3                         # frozen after the collision frame


@pytest.mark.parametrize("action, start, moved", [
    (7, (8.0, 200.0), False),                  # left at the left wall
    (8, (8.0, 200.0), False),                  # up-left: the whole move is refused
    (1, (8.0, 200.0), True),                   # up along the wall is fine
    (4, (392.0, 392.0), False),                # down-right in the corner
    (3, (391.0, 200.0), False),                # 2 px a frame would leave: refused in every frame
])
def test_moves_that_would_leave_the_area_are_refused(action, start, moved):
    a = empty_arena(obs="state", start=start)
    a.step(np.array([action]))
    assert (not np.allclose(a.agent[0], start)) == moved


def test_speeds_and_diagonals():
    a = empty_arena(obs="state", start=(200.0, 300.0))
    a.step(np.array([2]))                      # up-right: √2/2 of 2 px per frame on each axis
    d = 3 * 2.0 * math.sqrt(2) / 2
    np.testing.assert_allclose(a.agent[0], (200 + d, 300 - d))


def test_rewards_add_up_over_an_episode_that_reaches_the_cap():
    a = VecArena(ArenaConfig(obs="state", max_frames=9, start=(8.0, 392.0)), 1, seed=0)
    a.reset()
    total, steps = 0.0, 0
    while True:
        _, r, term, trunc = a.step(np.array([0]))
        total += r[0]
        steps += 1
        if term[0] or trunc[0]:
            break
    assert trunc[0] and not term[0] and steps == 3
    assert total == pytest.approx(0.1 * 9)


def test_step_outcome_is_vecarena_reward():
    """The reward, terminated, truncated an agent computes from frame counts equal VecArena.step's."""
    rng = np.random.default_rng(0)
    ends = set()
    for i in range(20):
        config = ArenaConfig(max_frames=40 if i % 2 else 200)    # 40: not a multiple of frame_skip, reached
        arena = VecArena(config, 1, seed=i)
        arena.reset()
        steps = 0
        while True:
            start = int(arena.t[0])
            _, r, term, trunc = arena.step(rng.integers(0, 3, size=1))      # mostly stay: some reach the cap
            steps += 1
            contact = int(arena.t[0]) if term[0] else None
            end = steps * config.frame_skip
            assert step_outcome(config, start, end, contact) == (r[0], bool(term[0]), bool(trunc[0]))
            if term[0] or trunc[0]:
                ends.add("collision" if term[0] else "cap")
                break
    assert ends == {"collision", "cap"}


def test_scan_ranges_match_geometry():
    a = empty_arena(obs="scan", beams=32, max_range=200.0, start=(200.0, 300.0))
    place(a, 0, 230.0, 300.0)                   # 30 px along +x (beam 0)
    place(a, 1, 200.0, 250.0)                   # 50 px up: +y in REP 103, beam 8 (90°)
    ranges = a.scan()[0] * 200.0
    assert ranges[0] == pytest.approx(22.0)     # 30 - radius 8
    assert ranges[8] == pytest.approx(42.0)
    assert ranges[24] == pytest.approx(100.0)   # down: the wall at y = 400
    assert ranges[16] == pytest.approx(200.0)   # left: wall at 200 px = max range
    # beam 1 at 11.25° grazes obstacle 0: the ray meets the circle where geometry says
    th = 2 * math.pi / 32
    b, perp = 30 * math.cos(th), 30 * math.sin(th)
    assert ranges[1] == pytest.approx(b - math.sqrt(64 - perp ** 2))
    assert ranges[4] == pytest.approx(200.0)    # 45°: both obstacles pass 21 and 35 px off the ray
    assert ranges[3] == pytest.approx(200.0)


def test_scan_observation_stacks_the_last_two_scans_and_the_position():
    a = VecArena(ArenaConfig(obs="scan"), 1, seed=0)
    obs0 = a.reset()[0]
    assert obs0.shape == (66,) and obs0.dtype == np.float32
    np.testing.assert_array_equal(obs0[:32], obs0[32:64])      # at reset both are the start scan
    np.testing.assert_allclose(obs0[64:], [200 / 400, 300 / 400])
    obs1 = a.step(np.array([3]))[0][0]
    np.testing.assert_array_equal(obs1[32:64], obs0[:32])      # the older scan moved back
    np.testing.assert_allclose(obs1[64:], [(200 + 6) / 400, 300 / 400])


@pytest.mark.parametrize("obs", ["scan", "state"])
def test_time_feature_ends_the_observation_with_the_remaining_time(obs):
    plain = VecArena(ArenaConfig(obs=obs, max_frames=30), 2, seed=0)
    timed = VecArena(ArenaConfig(obs=obs, max_frames=30, time_feature=True), 2, seed=0)
    assert timed.config.obs_shape == (plain.config.obs_shape[0] + 1,)
    a, b = plain.reset(), timed.reset()
    np.testing.assert_array_equal(b[:, :-1], a)
    np.testing.assert_array_equal(b[:, -1], [1.0, 1.0])
    for step in range(1, 11):
        a, _, _, trunc_a = plain.step(np.array([0, 3]))
        b, _, _, trunc_b = timed.step(np.array([0, 3]))
        np.testing.assert_array_equal(b[:, :-1], a)
        np.testing.assert_array_equal(b[:, -1], np.float32(1.0 - 3 * step / 30))
    assert trunc_b.all() and b[:, -1].tolist() == [0.0, 0.0]


def test_action_noise_replaces_the_actions_by_the_arenas_own_seeded_draws():
    def run(noise, actions, K=3, seed=4):
        a = VecArena(ArenaConfig(obs="state", action_noise=noise, max_frames=60), K, seed=seed)
        a.reset()
        path = [a.agent.copy()]
        for _ in range(20):
            a.step(np.full(K, actions, dtype=np.int64))
            path.append(a.agent.copy())
        return np.array(path)

    # all replaced: what the agent asked for no longer matters; the draws repeat for a seed
    np.testing.assert_array_equal(run(1.0, 3), run(1.0, 7))
    assert not np.array_equal(run(1.0, 3, seed=5), run(1.0, 3))
    # none replaced: the plain arena; some: a few steps differ from the asked-for action
    np.testing.assert_array_equal(run(0.0, 3), run(0.0, 3))
    noisy, plain = run(0.3, 3), run(0.0, 3)
    moved = np.diff(noisy, axis=0)[:, :, 0]
    assert 0 < (moved != np.diff(plain, axis=0)[:, :, 0]).sum() < moved.size
    # arena k of K draws as a single arena seeded [seed, k] (the vector env = K single envs)
    single = VecArena(ArenaConfig(obs="state", action_noise=0.3, max_frames=60), 1)
    single.reset(seeds=[[4, 2]])
    for step in range(20):
        single.step(np.array([3]))
        np.testing.assert_array_equal(single.agent[0], noisy[step + 1, 2])


def test_pixel_frames_hold_the_three_values_where_the_objects_are():
    a = VecArena(ArenaConfig(obs="pixels", radius=8.0), 1, seed=0)
    obs = a.reset()[0]
    assert obs.shape == (3, 160, 160) and obs.dtype == np.uint8
    assert set(np.unique(obs)) <= {0, 128, 255}
    # the agent at (200, 300) px is at (80, 120) in the 160 x 160 frame, radius 3.2
    assert obs[0, 120, 80] == 255 and obs[0, 120, 84] == 128
    assert (obs[0] == 255).sum() == pytest.approx(math.pi * 3.2 ** 2, rel=0.25)
    obs = a.step(np.array([0]))[0][0]
    assert obs[0, 80, 80] == 0                 # the first wave, at the centre
    assert not np.array_equal(obs[0], obs[2])  # three different frames


def test_state_lists_the_nearest_obstacles_first():
    a = empty_arena(obs="state", start=(100.0, 100.0), nearest=2)
    place(a, 0, 200.0, 100.0, vx=90.0)
    place(a, 1, 130.0, 100.0, vy=-45.0)
    place(a, 2, 300.0, 300.0)
    s = a.state()[0]
    np.testing.assert_allclose(s[:2], [0.25, 0.25])
    np.testing.assert_allclose(s[2:7], [30 / 400, 0, 0, -0.5, 1])
    np.testing.assert_allclose(s[7:12], [100 / 400, 0, 1, 0, 1])


def test_seeded_variants_vary_by_seed_and_repeat_for_the_same_seed():
    cfg = ArenaConfig(obs="state", random_start=True, random_phase=True, speed_jitter=0.2)
    a, b, c = (VecArena(cfg, 4, seed=s) for s in (5, 5, 6))
    for env in (a, b, c):
        env.reset()
        for _ in range(10):
            env.step(np.arange(4) % 9)
    np.testing.assert_array_equal(a.agent, b.agent)
    np.testing.assert_array_equal(a.px, b.px)
    assert not np.array_equal(a.agent, c.agent)
    assert len(np.unique(a.agent[:, 0])) == 4               # each arena its own start
    cx, cy = cfg.centre
    assert (np.hypot(a.agent[:, 0] - cx, a.agent[:, 1] - cy) > 0).all()
    speeds = np.hypot(a.vx[a.alive], a.vy[a.alive])
    assert speeds.min() >= 60 * 0.8 - 1e-9 and speeds.max() <= 90 * 1.2 + 1e-9
    assert not np.allclose(speeds, np.round(speeds / 30) * 30)  # jittered off 60 and 90


def test_the_slot_ring_never_overwrites_a_live_obstacle():
    cfg = ArenaConfig(obs="state", speed_jitter=0.5, start=(8.0, 392.0))
    a = VecArena(cfg, 2, seed=1)
    a.reset()
    seen = 0
    for _ in range(200):                       # 600 frames: more waves than slots hold
        before = a.alive.sum(axis=1)
        a.step(np.zeros(2, dtype=np.int64))
        a.reset_arenas(a.done)
        seen = max(seen, int(before.max()))
    assert seen < a.n_slots


@pytest.mark.parametrize("options, word", [
    ({"obs": "lidar"}, "lidar"), ({"radius": 0}, "radius"), ({"agent_speed": -1}, "agent_speed"),
    ({"beams": 0}, "beams"), ({"start": [500, 10]}, "start"), ({"speed_jitter": 1.5}, "speed_jitter"),
    ({"action_noise": -0.1}, "action_noise"),
    ({"colour": 3}, "colour"), ({"radius": "big"}, "radius"),
    # sizes: the options paid every step have a maximum; lengths, speeds, times and rewards a magnitude
    ({"max_frames": 1e12}, "max_frames=1000000000000 must be at most 1e.09"),
    ({"image_size": 100_000}, "image_size=100000 must be at most 1024"),
    ({"beams": 10 ** 8}, "beams=100000000 must be at most 3600"),
    ({"stack": 10 ** 8}, "stack=100000000 must be at most 64"),
    ({"nearest": 10 ** 8}, "nearest=100000000 must be at most 1024"),
    ({"frame_skip": 10 ** 9}, "frame_skip=1000000000 must be at most 1000"),
    ({"max_range": 1e300}, "max_range=1e.300 must be a positive number, at most 1e.09"),
    ({"survive_reward": 1e300}, "survive_reward=1e.300 must be at most 1e.09 in size"),
])
def test_bad_arena_parameters_name_the_value(options, word):
    with pytest.raises(ConfigError, match=word):
        make_arena_config(options)


@pytest.mark.parametrize("options, num_envs, word", [
    ({"slow_speed": 1e-9}, 1, r"1 arena\(s\) \(mostly obstacle slots \(size, dt, slow_speed"),
    ({"dt": 1e-300}, 1, "mostly obstacle slots"),
    ({"max_frames": 10 ** 9, "spawn_every": 1}, 10 ** 6, "mostly max_frames=1000000000 / spawn_every=1 waves"),
    ({"obs": "pixels", "image_size": 1024, "frame_skip": 1000}, 10 ** 6, "mostly frame_skip=1000 frames of image_size"),
    ({}, 10 ** 12, "1000000000000 arena"),
])
def test_arenas_that_cannot_fit_in_memory_are_refused_before_allocating(options, num_envs, word):
    with pytest.raises(ConfigError, match=word + ".* GiB, more than the .* GiB of memory this machine has"):
        VecArena(make_arena_config(options), num_envs)


def test_bad_arena_count_and_actions():
    with pytest.raises(ConfigError, match="num_envs"):
        VecArena(ArenaConfig(), 0)
    a = VecArena(ArenaConfig(), 2, seed=0)
    a.reset()
    with pytest.raises(ConfigError, match="0..8"):
        a.step(np.array([0, 9]))


@pytest.mark.parametrize("env_id", ["gridnav/Arena-v0", "gridnav/ArenaScan-v0", "gridnav/ArenaState-v0"])
def test_registered_envs_pass_check_env_and_render(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=True)     # it would make every mode: human needs a display
    env_render_passive_checker(env.unwrapped)
    env.reset(seed=3)
    frame = env.render()
    assert frame.shape == (400, 400, 3) and frame.dtype == np.uint8
    assert frame[300, 200].tolist() == [255, 255, 255]     # the agent at (200, 300)
    assert env.spec.max_episode_steps == ArenaConfig().max_steps
    for _ in range(10):
        env.step(1)                                        # up: the trail runs from (200, 300) upwards
    frame = env.render()
    assert frame[295, 200].tolist() == list(COLORS["path"]) and frame[305, 200].tolist() == [128, 128, 128]


def test_max_episode_steps_truncates_the_single_and_the_vector_env_alike():
    single = gymnasium.make("gridnav/ArenaState-v0", max_episode_steps=5)
    vec = gymnasium.make_vec("gridnav/ArenaState-v0", num_envs=2, vectorization_mode="vector_entry_point",
                             max_episode_steps=5)
    single.reset(seed=0)
    vec.reset(seed=0)
    for t in range(1, 6):
        *_, term, trunc, _ = single.step(0)
        _, _, vterm, vtrunc, _ = vec.step(np.zeros(2, dtype=np.int64))
        assert not term and not vterm.any() and trunc == (t == 5) and vtrunc.tolist() == [t == 5] * 2
    _, _, _, vtrunc, info = vec.step(np.zeros(2, dtype=np.int64))      # next-step autoreset: a new episode
    assert not vtrunc.any() and info["frame"].tolist() == [0, 0]


def test_vector_env_equals_single_envs_with_the_same_seeds():
    kwargs = dict(random_start=True, random_phase=True, speed_jitter=0.2)
    vec = gymnasium.make_vec("gridnav/ArenaScan-v0", num_envs=3, vectorization_mode="vector_entry_point", **kwargs)
    singles = [gymnasium.make("gridnav/ArenaScan-v0", **kwargs) for _ in range(3)]
    obs, _ = vec.reset(seed=11)
    single_obs = [s.reset(seed=11 + k)[0] for k, s in enumerate(singles)]
    np.testing.assert_array_equal(obs, np.stack(single_obs))
    rng = np.random.default_rng(0)
    needs_reset = [False] * 3
    resets = 0
    for _ in range(120):
        actions = rng.integers(9, size=3)
        obs, rewards, term, trunc, _ = vec.step(actions)
        for k, s in enumerate(singles):
            if needs_reset[k]:                 # next-step autoreset: this step only resets
                o, r, te, tr = s.reset()[0], 0.0, False, False
            else:
                o, r, te, tr, _ = s.step(int(actions[k]))
            needs_reset[k] = te or tr
            resets += needs_reset[k]
            np.testing.assert_array_equal(obs[k], o)
            assert rewards[k] == pytest.approx(r) and term[k] == te and trunc[k] == tr
    assert resets >= 3                         # random play ends episodes every ~22 steps
