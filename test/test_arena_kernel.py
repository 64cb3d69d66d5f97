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

"""The compiled arena kernel = VecArena's numpy path, bit for bit: rewards, ends, positions, observations."""

import pickle

import numpy as np
import pytest

from gridnav_ros.core.arena import vec as arena_mod
from gridnav_ros.core.arena.config import ARENA_WORLDS, N_ACTIONS, ArenaConfig
from gridnav_ros.core.arena.vec import VecArena, kernel_available

if not kernel_available():
    pytest.skip("no C compiler (or GRIDNAV_KERNEL=python): the numpy path alone runs", allow_module_level=True)

STATE = ("t", "done", "collided", "alive", "agent", "_pos", "_vel")
VARIETY = {"frame_skip": 5, "spawn_every": 2, "image_size": 64, "radius": 8.0, "beams": 7, "max_range": 300.0,
           "nearest": 3, "stack": 3, "max_frames": 240}


def pair(K: int, seed: int = 11, **options) -> tuple[VecArena, VecArena]:
    """The same arenas twice: in the kernel and in numpy."""
    config = ArenaConfig(**options)
    c, n = VecArena(config, K, seed=seed, kernel=True), VecArena(config, K, seed=seed, kernel=False)
    assert c.uses_kernel and not n.uses_kernel
    return c, n


def same(x, y, what) -> None:
    """Equal arrays of one dtype, bit for bit (floats compared as their bytes: -0.0 is not 0.0)."""
    x, y = np.asarray(x), np.asarray(y)
    assert x.dtype == y.dtype and x.shape == y.shape, (what, x.dtype, y.dtype, x.shape, y.shape)
    if x.tobytes() != y.tobytes():
        bad = np.argwhere(x != y) if x.ndim else ()
        raise AssertionError(f"{what} differs at {len(bad)} places, first {bad[:3].tolist()}")


def same_state(c: VecArena, n: VecArena, when) -> None:
    for name in STATE:
        same(getattr(c, name), getattr(n, name), (name, when))


def run_pair(c: VecArena, n: VecArena, steps: int, rng: np.random.Generator, velocity: bool = False,
             reset_every: int = 1, probe_every: int = 0) -> int:
    """Step both with the same random actions; restart ended arenas every ``reset_every`` steps; returns the ends."""
    K = c.num_envs
    same(c.reset(), n.reset(), "reset obs")
    same_state(c, n, "reset")
    ends = 0
    for i in range(steps):
        if velocity:
            cmd = rng.uniform(-1.5, 1.5, size=(K, 2))
            out_c, out_n = c.step_velocity(cmd), n.step_velocity(cmd)
        else:
            a = rng.integers(0, N_ACTIONS, size=K)
            out_c, out_n = c.step(a), n.step(a)
        for x, y, what in zip(out_c, out_n, ("obs", "rewards", "terminated", "truncated")):
            same(x, y, (what, i))
        same_state(c, n, i)
        if probe_every and i % probe_every == 0:
            same(c.observe(), n.observe(), ("observe", i))
            same(c.state(), n.state(), ("state()", i))
            same(c.scan(), n.scan(), ("scan()", i))
            idx = np.flatnonzero(np.arange(K) % 2 == 0)
            same(c.scan(idx), n.scan(idx), ("scan(idx)", i))
            same(c.render(idx, size=48), n.render(idx, size=48), ("render", i))
        ended = out_c[2] | out_c[3]
        ends += int(ended.sum())
        if i % reset_every == 0 and c.done.any():
            c.reset_arenas(c.done)
            n.reset_arenas(n.done)
            same_state(c, n, ("reset_arenas", i))
            same(c.observe(), n.observe(), ("observe after reset_arenas", i))
    return ends


@pytest.mark.parametrize("K", [1, 5, 64])
@pytest.mark.parametrize("world", sorted(ARENA_WORLDS))
@pytest.mark.parametrize("obs", ["scan", "state", "pixels"])
def test_random_actions_give_the_numpy_results(obs, world, K):
    c, n = pair(K, obs=obs, **ARENA_WORLDS[world])
    steps = 300 if K < 64 else 100 if obs == "pixels" else 150
    ends = run_pair(c, n, steps, np.random.default_rng(K), reset_every=1 if K == 1 else 3, probe_every=50)
    assert ends >= 1


@pytest.mark.parametrize("K", [5, 64])
@pytest.mark.parametrize("world", sorted(ARENA_WORLDS))
def test_velocity_commands_give_the_numpy_results(world, K):
    c, n = pair(K, seed=4, obs="scan", **ARENA_WORLDS[world])
    run_pair(c, n, 200, np.random.default_rng(9), velocity=True, reset_every=2, probe_every=40)


@pytest.mark.parametrize("obs", ["scan", "state", "pixels"])
def test_other_parameters_several_waves_a_step(obs):
    c, n = pair(6, seed=2, obs=obs, random_start=True, speed_jitter=0.3, **VARIETY)
    assert c.config.frame_skip > c.config.spawn_every
    run_pair(c, n, 150, np.random.default_rng(3), reset_every=2, probe_every=30)


@pytest.mark.parametrize("obs", ["state", "pixels"])
def test_long_episodes_wrap_the_slot_ring_and_truncate(obs):
    """A corner start and mostly 'stay': episodes outlive the slot ring and reach max_frames."""
    K = 8
    c, n = pair(K, seed=6, obs=obs, start=(5.0, 395.0), random_phase=True, max_frames=451)
    c.reset(), n.reset()
    rng = np.random.default_rng(2)
    longest, truncated = 0, 0
    for i in range(220):
        a = np.where(rng.random(K) < 0.95, 0, rng.integers(0, N_ACTIONS, size=K))
        out_c, out_n = c.step(a), n.step(a)
        for x, y, what in zip(out_c, out_n, ("obs", "rewards", "terminated", "truncated")):
            same(x, y, (what, i))
        same_state(c, n, i)
        longest, truncated = max(longest, int(c.t.max())), truncated + int(out_c[3].sum())
        c.reset_arenas(c.done), n.reset_arenas(n.done)
    assert longest > c.waves * c.config.spawn_every and truncated >= 1, (longest, truncated)


@pytest.mark.parametrize("obs", ["scan", "pixels"])
def test_obstacles_written_between_steps(obs):
    """Callers may write px, py, vx, vy and alive: the kernel reads them each step."""
    K = 16                                        # K x slots > 4096: numpy picks candidates
    c, n = pair(K, seed=5, obs=obs, start=(200.0, 350.0))
    c.reset(), n.reset()
    rng = np.random.default_rng(1)
    for i in range(60):
        if i % 5 == 0:
            slots = rng.choice(c.n_slots, size=6, replace=False)
            x = rng.uniform(-2.0, 402.0, size=(K, 6))
            y = rng.uniform(-2.0, 402.0, size=(K, 6))
            vx = rng.uniform(-90.0, 90.0, size=(K, 6))
            vy = rng.uniform(-90.0, 90.0, size=(K, 6))
            x[:, 0], y[:, 0] = c.agent[:, 0] + 10.5, c.agent[:, 1]      # a near miss or a hit
            live = rng.random((K, 6)) < 0.8
            for a in (c, n):
                a.px[:, slots], a.py[:, slots], a.vx[:, slots], a.vy[:, slots] = x, y, vx, vy
                a.alive[:, slots] = live
            same(c.scan(), n.scan(), ("scan of written obstacles", i))
            same(c.state(), n.state(), ("state of written obstacles", i))
        a = rng.integers(0, N_ACTIONS, size=K)
        for x_, y_, what in zip(c.step(a), n.step(a), ("obs", "rewards", "terminated", "truncated")):
            same(x_, y_, (what, i))
        same_state(c, n, i)
        c.reset_arenas(c.done), n.reset_arenas(n.done)


def test_scan_of_random_placements_equals_every_beam(monkeypatch):
    """The kernel tries only the beams near an obstacle's bearing: the same ranges as every beam on every obstacle."""
    K = 64
    c, n = pair(K, seed=8, obs="scan", beams=48)
    c.reset(), n.reset()
    rng = np.random.default_rng(0)
    for trial in range(20):
        for a in (c, n):
            a.alive[:] = False
        m = 40
        agent = rng.uniform(5.0, 395.0, size=(K, 2))
        d = rng.uniform(0.0, 30.0 if trial % 2 else 220.0, size=(K, m))
        ang = rng.uniform(-np.pi, np.pi, size=(K, m))
        x, y = agent[:, :1] + d * np.cos(ang), agent[:, 1:] - d * np.sin(ang)
        if trial % 4 == 0:                        # grazing: the centre one radius off a beam's line
            beam = rng.integers(0, 48, size=(K, m))
            u = c.beam_dirs[beam]                 # (K, m, 2), pixel frame
            side = rng.choice([-1.0, 1.0], size=(K, m)) * c.config.radius
            x = agent[:, :1] + d * u[..., 0] - side * u[..., 1]
            y = agent[:, 1:] + d * u[..., 1] + side * u[..., 0]
        for a in (c, n):
            a.agent[:] = agent
            a.px[:, :m], a.py[:, :m] = x, y
            a.alive[:, :m] = True
        monkeypatch.setattr(arena_mod, "_DENSE_SCAN", 10 ** 9)   # numpy: every beam on every obstacle
        same(c.scan(), n.scan(), ("dense", trial))
        monkeypatch.setattr(arena_mod, "_DENSE_SCAN", 0)         # numpy: the beams near the bearing
        same(c.scan(), n.scan(), ("culled", trial))
        same(c.state(), n.state(), ("state", trial))


def test_frames_drawn_one_by_one_and_large_discs():
    """``_render_frame`` (the numpy step's drawing, also compiled) and discs many pixels wide."""
    for options in ({"obs": "pixels"}, {"obs": "pixels", "radius": 60.0, "image_size": 200}):
        c, n = pair(5, seed=3, **options)
        c.reset(), n.reset()
        for i in range(8):
            a = np.full(5, i % N_ACTIONS)
            for x, y in zip(c.step(a), n.step(a)):
                same(x, y, ("step", options, i))
        running = np.array([True, False, True, True, False])
        agent = np.ascontiguousarray(c.agent.T[:, ::-1])            # (2, K), any positions
        for a in (c, n):
            a._render_frame(1, running, agent)
        same(c._frames, n._frames, ("_render_frame", options))
        same(c.render(size=37), n.render(size=37), ("render 37", options))


def test_state_ties_go_to_the_lowest_slot():
    for K in (2, 7):                              # numpy sorts (K <= 4) or takes argmins (K > 4)
        c, n = pair(K, obs="state", nearest=4)
        c.reset(), n.reset()
        for a in (c, n):
            a.agent[:] = (100.0, 100.0)
            for slot, (x, y) in zip((9, 3, 20, 5, 30, 1), ((110, 100), (100, 110), (90, 100), (100, 90),
                                                           (130, 100), (100, 150))):
                a.px[:, slot], a.py[:, slot], a.vx[:, slot] = x, y, slot
                a.alive[:, slot] = True
        same(c.state(), n.state(), ("ties", K))
        assert c.state()[0, 2 + 5 * np.arange(4) + 2].tolist() == pytest.approx([3 / 90, 5 / 90, 9 / 90, 20 / 90])


def test_the_switch_and_pickling(monkeypatch):
    c = VecArena(ArenaConfig(obs="pixels"), 3, seed=1)
    assert c.uses_kernel
    c.reset()
    c.step(np.array([1, 2, 3]))
    copy = pickle.loads(pickle.dumps(c))
    assert copy.uses_kernel
    a = np.array([4, 5, 6])
    for x, y in zip(c.step(a), copy.step(a)):
        same(x, y, "after pickling")
    assert not VecArena(ArenaConfig(), 1, kernel=False).uses_kernel
    monkeypatch.setenv("GRIDNAV_KERNEL", "python")
    assert not VecArena(ArenaConfig(), 1).uses_kernel
    with pytest.raises(RuntimeError, match="not available"):
        VecArena(ArenaConfig(), 1, kernel=True)
