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

"""Stable-Baselines3 2.9's PPO and DQN on gridnav/ Gymnasium ids, made by ``make_vec_env`` as rl-zoo makes them.

Not a test: it prints a table.  ``make_vec_env`` asks for ``render_mode="rgb_array"`` (which crashed the grid ids
before they drew images); for each id the bench shows the spec's ``max_episode_steps`` and a rendered frame's
shape, trains SB3's PPO (4 environments) and DQN (1) for ``--steps`` environment steps each, one torch thread,
then plays each greedily for ``--eval-episodes`` episodes (``evaluate_policy``) and prints the mean return and
episode length (beside the world's optimal path length, for a grid) and the wall seconds.

Install SB3 into the bench's environment only: ``pip install -r bench/requirements-bench.txt``.

    python bench/sb3_make_vec_env.py                                   # Grid4, Grid20, ArenaScan; 20000 steps
    python bench/sb3_make_vec_env.py --envs gridnav/Grid20-v0 --steps 5000
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))     # the checkout, without an install

import numpy as np  # noqa: E402
import torch  # noqa: E402

import gridnav_ros.gym as gg  # noqa: E402  (registers the ids)

ENVS = ("gridnav/Grid4-v0", "gridnav/Grid20-v0", "gridnav/ArenaScan-v0")


def optimum(env_id: str) -> int | None:
    """The grid world's optimal path length from its start (None: the arena)."""
    from gridnav_ros.core.worlds.registry import make_world

    world = next((w for w, i in gg.WORLD_IDS.items() if i == env_id), None)
    return None if world is None else make_world(world).optimal_steps()


def run(algo: str, env_id: str, steps: int, seed: int, episodes: int) -> dict:
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.evaluation import evaluate_policy

    vec = make_vec_env(env_id, n_envs=4 if algo == "ppo" else 1, seed=seed)
    vec.reset()
    frame = vec.render()                # rgb_array: the environments' frames tiled
    t0 = time.perf_counter()
    kwargs = {"n_steps": min(2048, max(8, steps // 4))} if algo == "ppo" else {}     # a short budget: one rollout
    model = (PPO if algo == "ppo" else DQN)("MlpPolicy", vec, seed=seed, device="cpu", verbose=0, **kwargs)
    model.learn(total_timesteps=steps)
    wall = time.perf_counter() - t0
    returns, lengths = evaluate_policy(model, make_vec_env(env_id, n_envs=1, seed=seed + 10_000),
                                       n_eval_episodes=episodes, deterministic=True, return_episode_rewards=True)
    vec.close()
    return {"frame": frame.shape, "wall": wall, "return": float(np.mean(returns)), "length": float(np.mean(lengths))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--envs", nargs="+", default=list(ENVS))
    ap.add_argument("--algos", nargs="+", default=["ppo", "dqn"], choices=["ppo", "dqn"])
    ap.add_argument("--steps", type=int, default=20_000, help="environment steps of training per run")
    ap.add_argument("--eval-episodes", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    try:
        import stable_baselines3
    except ImportError:
        print("sb3_make_vec_env: stable-baselines3 is not installed here (pip install -r bench/requirements-bench.txt)",
              file=sys.stderr)
        return 2
    import gymnasium

    torch.set_num_threads(1)
    print(f"stable-baselines3 {stable_baselines3.__version__}, gymnasium {gymnasium.__version__}, torch "
          f"{torch.__version__}; {args.steps} steps each, greedy evaluation over {args.eval_episodes} episodes")
    print(f"{'id':<22} {'limit':>5} {'optimal':>7} {'algo':<4} {'frame':>15} {'mean return':>11} {'mean length':>11} "
          f"{'wall s':>7}")
    for env_id in args.envs:
        limit, best = gymnasium.spec(env_id).max_episode_steps, optimum(env_id)
        for algo in args.algos:
            r = run(algo, env_id, args.steps, args.seed, args.eval_episodes)
            print(f"{env_id:<22} {limit:>5} {'-' if best is None else best:>7} {algo:<4} {str(r['frame']):>15} "
                  f"{r['return']:>11.2f} {r['length']:>11.1f} {r['wall']:>7.1f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
