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

"""VecArena against seed 004's own per-object loop (bench/seed004_loop.py), frame by frame.

The same actions go to both: the live obstacles (count and positions), the
agent, the rewards and the step and frame of the collision must agree, and the
seed's rendered 160 x 160 frames (drawn at 400 x 400, resized) and VecArena's
(drawn at 160) must show the agent in the same place and the obstacles mostly
on the same pixels.  Positions are compared on the steps before an episode's
last: after a collision the seed's ``_update`` still moves everything in the
remaining frames of the step, VecArena freezes the arena (see seed004_loop).
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from gridnav_ros.core.arena.config import ACTION_DIRECTIONS, ArenaConfig
from gridnav_ros.core.arena.vec import VecArena

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import seed004_loop as seed  # noqa: E402


def _obstacles(env):
    return np.array([[o.x, o.y] for o in env.obstacles], dtype=np.float64).reshape(-1, 2)


def _sorted(p):
    return p[np.lexsort((p[:, 1].round(4), p[:, 0].round(4)))]


def _random_policy(rng):
    return lambda env: int(rng.integers(0, 9))


def _dodger(env):
    """Greedy: the action whose position 3 and 6 frames on stays farthest from the obstacles then."""
    if not env.obstacles:
        return 0
    a = np.array([env.agent.x, env.agent.y])
    p = _obstacles(env)
    v = np.array([[o.vx, o.vy] for o in env.obstacles])
    best, choice = -np.inf, 0
    for action in range(9):
        score = np.inf
        for f in (3, 6):
            q = np.clip(a + ACTION_DIRECTIONS[action] * seed.AGENT_SPEED * seed.dt * f, seed.R, seed.SIZE - seed.R)
            score = min(score, np.min(np.hypot(*(p + v * f * seed.dt - q).T)) + f)
        if score > best:
            best, choice = score, action
    return choice


def _episode(policy, arena, env, max_steps=1200):
    """One episode in both, compared step by step; returns (steps, terminated, frames)."""
    env.reset()
    arena.reset()
    assert np.array_equal(arena.agent[0], [env.agent.x, env.agent.y])
    for step in range(1, max_steps + 1):
        action = policy(env)
        _, reward, done = env.step(action)
        _, rewards, terminated, truncated = arena.step(np.array([action]))
        assert np.isclose(reward, rewards[0]), (step, reward, rewards[0])
        assert done == bool(terminated[0] or truncated[0]), step
        if done:
            if terminated[0]:
                assert env.collision_frame is not None and arena.t[0] == env.collision_frame + 1
            return step, bool(terminated[0]), int(arena.t[0])
        assert arena.t[0] == env.time
        pos, _ = arena.obstacles(0)
        ref = _obstacles(env)
        assert len(pos) == len(ref) == arena.alive[0].sum(), (step, len(pos), len(ref))
        assert np.allclose(_sorted(pos), _sorted(ref), rtol=0, atol=1e-9), step
        assert np.allclose(arena.agent[0], [env.agent.x, env.agent.y], rtol=0, atol=1e-9), step
    raise AssertionError(f"no end within {max_steps} steps")


def test_state_agrees_with_the_seed_loop_under_random_actions():
    rng = np.random.default_rng(2026)
    arena = VecArena(ArenaConfig(obs="state"), 1)
    env = seed.Environment(render=False)
    frames, collisions = 0, 0
    while frames < 600:
        steps, terminated, t = _episode(_random_policy(rng), arena, env)
        frames += t
        collisions += terminated
    assert collisions >= 2


def test_state_agrees_over_a_long_dodging_episode(monkeypatch):
    monkeypatch.setattr(seed, "R", 8)          # the dodger lasts longest with 8 px objects
    arena = VecArena(ArenaConfig(obs="state", radius=8.0), 1)
    env = seed.Environment(render=False)
    steps, terminated, t = _episode(_dodger, arena, env)
    # long enough that VecArena's slot ring wrapped (a wave reused the slots of one that left)
    assert t > arena.waves * arena.config.spawn_every, (t, arena.waves)


def _centroid(mask):
    i, j = np.nonzero(mask)
    return np.array([j.mean(), i.mean()])


def _compare_frames(ref, ours, ious, agent=None):
    """Seed frame (resized, blurred edges) against VecArena's (three exact values) of one frame."""
    bright, white = _centroid(ref >= 192), _centroid(ours == seed.AGENT)
    assert np.abs(bright - white).max() <= 1.0, (bright, white)
    if agent is not None:
        true = np.array(agent) * (seed.IMAGE / seed.SIZE) - 0.5      # the agent's centre in pixel indices
        assert np.abs(white - true).max() <= 1.0 and np.abs(bright - true).max() <= 1.0, (bright, white, true)
    dark, black = ref < 64, ours == seed.OBSTACLE
    if dark.any() or black.any():
        ious.append((dark & black).sum() / (dark | black).sum())


def test_pixels_agree_with_the_seed_render():
    rng = np.random.default_rng(7)
    arena = VecArena(ArenaConfig(obs="pixels"), 1)
    env = seed.Environment(render=True)
    ious, compared = [], 0
    for _ in range(2):
        ref, ours = env.reset(), arena.reset()
        assert ref.shape == (1, seed.IMAGE, seed.IMAGE, 3) and ours.shape == (1, 3, seed.IMAGE, seed.IMAGE)
        for f in range(3):
            _compare_frames(ref[0, :, :, f], ours[0, f], ious, (env.agent.x, env.agent.y))
        done = False
        while not done:
            action = int(rng.integers(0, 9))
            ref, _, done = env.step(action)
            ours, *_ = arena.step(np.array([action]))
            if done:
                break
            for f in range(3):           # the last frame is the agent's position now
                _compare_frames(ref[0, :, :, f], ours[0, f], ious, (env.agent.x, env.agent.y) if f == 2 else None)
                compared += 1
    assert compared >= 30
    assert min(ious) > 0.7 and np.mean(ious) > 0.85, (min(ious), np.mean(ious))   # 2 px discs: edges weigh


def test_circle_and_resize_helpers():
    disc = seed._disc(8)
    assert disc.shape == (17, 17) and disc.sum() == 197
    assert np.array_equal(disc, disc[::-1]) and np.array_equal(disc, disc.T)
    img = np.full((40, 40), 128, dtype=np.uint8)
    seed.circle(img, (2, 37), 8, 0)                       # clipped at the corner
    full = np.full((60, 60), 128, dtype=np.uint8)
    seed.circle(full, (12, 47), 8, 0)
    assert np.array_equal(img, full[10:50, 10:50])
    assert np.all(seed.resize(np.full((400, 400), 128, dtype=np.uint8)) == 128)
    half = np.zeros((400, 400), dtype=np.uint8)
    half[:, 200:] = 255                                   # a vertical edge at x = 200 (= 80 at 160)
    out = seed.resize(half)
    assert out.shape == (160, 160) and np.all(out[:, :80] == 0) and np.all(out[:, 80:] == 255)


def test_helpers_give_the_bytes_cv2_gives():
    cv2 = pytest.importorskip("cv2")
    rng = np.random.default_rng(11)
    for radius in range(0, 20):
        for _ in range(5):
            c = (int(rng.integers(-25, 425)), int(rng.integers(-25, 425)))
            a = np.full((400, 400), 128, dtype=np.uint8)
            b = a.copy()
            cv2.circle(a, c, radius, 0, -1)
            seed.circle(b, c, radius, 0, -1)
            assert np.array_equal(a, b), (radius, c)
    for _ in range(5):
        img = rng.integers(0, 256, size=(400, 400)).astype(np.uint8)
        assert np.array_equal(cv2.resize(img, (160, 160)), seed.resize(img, (160, 160)))
    ours, theirs = seed.Environment(render=True), seed.Environment(render=True, use_cv2=True)
    assert np.array_equal(ours.reset(), theirs.reset())
    for _ in range(40):
        action = int(rng.integers(0, 9))
        (a, _, done), (b, _, _) = ours.step(action), theirs.step(action)
        assert np.array_equal(a, b)
        if done:
            ours.reset(), theirs.reset()
