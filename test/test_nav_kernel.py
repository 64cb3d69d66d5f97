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

"""The compiled nav kernel = VecNav's numpy path, bit for bit: observations, rewards, ends, poses, ranges."""

import pickle
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import gridnav_ros.gym  # noqa: F401  (registers the ids)
from gridnav_ros.core.nav.config import make_nav_config
from gridnav_ros.core.nav.vec import VecNav, kernel_available
from test_arena_kernel import same

if not kernel_available():
    pytest.skip("no C compiler (or GRIDNAV_KERNEL=python): the numpy path alone runs", allow_module_level=True)

STATE = ("pose", "command", "goal", "distance", "start_distance", "ranges", "circles", "t", "done", "success",
         "collided")
MAZE = str(Path(__file__).resolve().parents[1] / "maps" / "maze25.yaml")
WORLDS = {
    "stage1": {"stage": "nav_stage1", "random_start": True},
    "stage2 ssmr": {"stage": "nav_stage2", "robot": "ssmr"},
    "stage3 noisy": {"stage": "nav_stage3", "laser_noise": 0.01, "random_start": True, "random_phase": True},
    "stage4": {"stage": "nav_stage4", "random_phase": True},
    "stage4 continuous": {"stage": "nav_stage4", "actions": "continuous", "reward": "progress", "min_speed": -0.1,
                          "random_start": True},
    "stage2 continuous ssmr": {"stage": "nav_stage2", "actions": "continuous", "robot": "ssmr",
                               "random_start": True},
    "maze25 yaml": {"stage": MAZE, "robot_radius": 0.05, "max_range": 1.0, "beams": 36},
}


def run_pair(c: VecNav, n: VecNav, steps: int, rng: np.random.Generator) -> tuple[int, int]:
    """Step both with the same random actions, restarting ended worlds; returns (collisions, other ends)."""
    K, config = c.num_envs, c.config
    same(c.reset(), n.reset(), "reset obs")
    collisions = others = 0
    for i in range(steps):
        if config.continuous:       # beyond the limits too: clipped alike
            a = rng.uniform(-1.5, 1.5, size=(K, 2)) * [config.max_speed, config.max_yaw_rate]
        else:
            a = rng.integers(0, config.yaw_actions, size=K)
        for x, y, what in zip(c.step(a), n.step(a), ("obs", "rewards", "terminated", "truncated")):
            same(x, y, (what, i))
        for name in STATE:
            same(getattr(c, name), getattr(n, name), (name, i))
        collisions += int(c.collided.sum())
        others += int((c.done & ~c.collided).sum())
        c.reset_worlds(c.done)
        n.reset_worlds(n.done)
        same(c.observe(), n.observe(), ("observe after reset_worlds", i))
    return collisions, others


@pytest.mark.parametrize("K", [1, 16])
@pytest.mark.parametrize("world", sorted(WORLDS))
def test_random_actions_give_the_numpy_results(world, K):
    config = make_nav_config({**WORLDS[world], "max_steps": 100})
    c, n = VecNav(config, K, seed=K, kernel=True), VecNav(config, K, seed=K, kernel=False)
    assert c.uses_kernel and not n.uses_kernel
    collisions, others = run_pair(c, n, 400 if K == 1 else 150, np.random.default_rng(K))
    assert collisions >= 1 and (others >= 1 or K == 1 or world == "maze25 yaml")   # goals or truncations too


def test_the_switch_pickling_and_the_gymnasium_envs_use_the_kernel(monkeypatch):
    v = VecNav(make_nav_config({"stage": "nav_stage2"}), 2, seed=1)
    assert v.uses_kernel
    v.reset()
    copy = pickle.loads(pickle.dumps(v))
    assert copy.uses_kernel
    for x, y in zip(v.step(np.array([0, 4])), copy.step(np.array([0, 4]))):
        same(x, y, "after pickling")
    for env_id in ("gridnav/NavStage2-v0", "gridnav/NavStage4Continuous-v0"):
        assert gymnasium.make(env_id).unwrapped.nav.uses_kernel
    monkeypatch.setenv("GRIDNAV_KERNEL", "python")
    assert not VecNav(make_nav_config({}), 1).uses_kernel
    with pytest.raises(RuntimeError, match="not available"):
        VecNav(make_nav_config({}), 1, kernel=True)
