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

"""Side by side: gridnav's PPO / A2C / TD3 / SAC against Stable-Baselines3 2.9 on CartPole-v1 and Pendulum-v1.

Not a test: it prints tables.  Each task runs ours and SB3's interleaved (seed 1 ours,
seed 1 SB3, seed 2 ours, ...), one torch thread each, both on ``gymnasium.make``
environments (SB3: ``make_vec_env`` → DummyVecEnv of Monitor-wrapped envs; ours:
:func:`gridnav_ros.core.worlds.gym_env.gym_pool`), with the rl-baselines3-zoo settings on both
sides (gridnav's presets ``cartpole`` / ``pendulum`` hold the same numbers, the Pendulum
setting's gSDE included: ``use_sde``, ``sde_sample_freq`` 4).

* ``cartpole-ppo`` / ``cartpole-a2c``: environment steps and wall seconds until the mean
  return of the last 20 finished episodes is >= 475 (capped at ``--cap`` steps);
* ``pendulum-ppo``: the mean return of the last 20 episodes after ``--pendulum-steps``
  (200k) steps, and the wall seconds;
* ``pendulum-td3`` / ``pendulum-sac``: the same after the zoo's 20k steps (``--offpolicy-steps``).

Install SB3 into the bench's environment only: ``pip install -r bench/requirements-bench.txt``.

    python bench/bench_pg.py                         # all three tasks, seeds 1 2 3 (~30 min on 2 cores)
    python bench/bench_pg.py --tasks cartpole-ppo --seeds 1
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections import deque

import numpy as np
import torch

ZOO = {   # rl-baselines3-zoo hyperparams (ppo.yml, a2c.yml)
    "cartpole-ppo": dict(n_envs=8, n_steps=32, batch_size=256, gae_lambda=0.8, gamma=0.98, n_epochs=20,
                         ent_coef=0.0, learning_rate="lin_0.001", clip_range="lin_0.2", total=100_000),
    "cartpole-a2c": dict(n_envs=8, ent_coef=0.0, total=500_000),
    "pendulum-ppo": dict(n_envs=4, n_steps=1024, gae_lambda=0.95, gamma=0.9, n_epochs=10, ent_coef=0.0,
                         learning_rate=1e-3, clip_range=0.2, use_sde=True, sde_sample_freq=4, total=100_000),
    # td3.yml, sac.yml (TD3: NormalActionNoise σ 0.1; SB3's TD3 default net_arch is [400, 300])
    "pendulum-td3": dict(n_envs=1, gamma=0.98, buffer_size=200_000, learning_starts=10_000, action_noise=0.1,
                         gradient_steps=1, train_freq=1, learning_rate=1e-3, total=20_000),
    "pendulum-sac": dict(n_envs=1, learning_rate=1e-3, total=20_000),
}
ENV = {"cartpole-ppo": "CartPole-v1", "cartpole-a2c": "CartPole-v1", "pendulum-ppo": "Pendulum-v1",
       "pendulum-td3": "Pendulum-v1", "pendulum-sac": "Pendulum-v1"}
OURS = {"cartpole-ppo": ("ppo", "cartpole"), "cartpole-a2c": ("a2c", "cartpole"), "pendulum-ppo": ("ppo", "pendulum"),
        "pendulum-td3": ("td3", "pendulum"), "pendulum-sac": ("sac", "pendulum")}


class Window:
    """The mean return of the last ``n`` finished episodes, and when it first reached a target."""

    def __init__(self, n: int = 20, target: float | None = None) -> None:
        self.returns: deque[float] = deque(maxlen=n)
        self.target = target
        self.hit_steps: int | None = None

    def add(self, ret: float, steps: int) -> None:
        self.returns.append(ret)
        if (self.target is not None and self.hit_steps is None and len(self.returns) == self.returns.maxlen
                and statistics.fmean(self.returns) >= self.target):
            self.hit_steps = steps

    @property
    def mean(self) -> float:
        return statistics.fmean(self.returns) if self.returns else float("nan")


def run_ours(task: str, seed: int, steps: int, target: float | None) -> tuple[int | None, float, float]:
    from gridnav_ros.core.agents.pg import make_pg_config
    from gridnav_ros.core.training.config import make_config
    from gridnav_ros.core.training.factory import make_pg_agent
    from gridnav_ros.core.training.learners import make_learner
    from gridnav_ros.core.training.loop import run
    from gridnav_ros.core.worlds.gym_env import gym_pool

    algo, preset = OURS[task]
    pg = {"preset": preset, "total_steps": steps}     # the schedules run over the same budget as SB3's
    cfg = make_config({"env": ENV[task], "algo": algo, "seed": seed, "pg": pg})
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    pool = gym_pool(ENV[task], make_pg_config(algo, pg).envs, seed=seed)
    agent = make_pg_agent(cfg, pool.n_states, pool.n_actions, pool.worlds[0], num_envs=pool.num_envs)
    win = Window(20, target)
    run(pool, make_learner(agent, pool.num_envs), steps=steps, callback=lambda r: win.add(r.return_, agent.steps),
        stop=lambda: win.hit_steps is not None)
    return win.hit_steps, time.perf_counter() - t0, win.mean


def _sb3_schedule(value):
    if isinstance(value, str) and value.startswith("lin_"):
        v0 = float(value[4:])
        return lambda progress_remaining: progress_remaining * v0
    return value


def run_sb3(task: str, seed: int, steps: int, target: float | None) -> tuple[int | None, float, float]:
    from stable_baselines3 import A2C, PPO, SAC, TD3
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env

    z = dict(ZOO[task])
    z.pop("total")
    n_envs = z.pop("n_envs")
    torch.set_num_threads(1)
    win = Window(20, target)

    class Stop(BaseCallback):
        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:
                    win.add(float(info["episode"]["r"]), self.num_timesteps)
            return win.hit_steps is None

    t0 = time.perf_counter()
    env = make_vec_env(ENV[task], n_envs=n_envs, seed=seed)
    kwargs = {k: _sb3_schedule(v) for k, v in z.items()}
    if "action_noise" in kwargs:
        kwargs["action_noise"] = NormalActionNoise(np.zeros(1), kwargs["action_noise"] * np.ones(1))
    algo = {"ppo": PPO, "a2c": A2C, "td3": TD3, "sac": SAC}[task.rsplit("-", 1)[1]]
    model = algo("MlpPolicy", env, seed=seed, device="cpu", verbose=0, **kwargs)
    model.learn(total_timesteps=steps, callback=Stop())
    return win.hit_steps, time.perf_counter() - t0, win.mean


def _spread(values) -> str:
    """``min / median / max`` of ``values`` ('-' when there are none)."""
    if not values:
        return "-"
    spread = (min(values), statistics.median(values), max(values))
    return " / ".join(f"{v:.0f}" if v >= 100 else f"{v:.1f}" for v in spread)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[2])
    ap.add_argument("--tasks", nargs="+", default=list(ZOO), choices=list(ZOO))
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    ap.add_argument("--cap", type=int, default=None, help="CartPole step cap (default: the zoo budget)")
    ap.add_argument("--pendulum-steps", type=int, default=200_000)
    ap.add_argument("--offpolicy-steps", type=int, default=20_000, help="pendulum-td3/sac steps (the zoo's)")
    args = ap.parse_args(argv)
    try:
        import stable_baselines3
    except ImportError:
        print("bench_pg: stable-baselines3 is not installed here (pip install -r bench/requirements-bench.txt)",
              file=sys.stderr)
        return 2
    print(f"torch {torch.__version__}, stable-baselines3 {stable_baselines3.__version__}, 1 thread each")
    for task in args.tasks:
        cartpole = task.startswith("cartpole")
        steps = (args.cap or ZOO[task]["total"]) if cartpole else args.pendulum_steps if task == "pendulum-ppo" \
            else args.offpolicy_steps
        target = 475.0 if cartpole else None
        rows = {"gridnav": [], "sb3": []}
        for seed in args.seeds:
            for who, fn in (("gridnav", run_ours), ("sb3", run_sb3)):
                hit, wall, mean = fn(task, seed, steps, target)
                rows[who].append((hit, wall, mean))
                print(f"  {task} seed {seed} {who:<8} steps-to-475 {hit if hit else '-':>7}  wall {wall:7.1f} s  "
                      f"last-20 mean {mean:8.1f}", flush=True)
        print(f"\n{task}: {'steps to 475' if cartpole else f'last-20 mean after {steps} steps'} and wall s "
              f"(seeds {args.seeds})")
        for who in rows:
            hits = [h for h, _, _ in rows[who]]
            walls = [w for _, w, _ in rows[who]]
            means = [m for _, _, m in rows[who]]
            hit_txt = ", ".join(str(h) if h else "-" for h in hits)
            print(f"  {who:<8} steps {hit_txt:<28} wall {', '.join(f'{w:.1f}' for w in walls):<24} "
                  f"mean {np.mean(means):8.1f}")
        print(f"  {'min / median / max':<38}{'gridnav':>30}{'sb3':>30}{'ratio of medians':>18}")
        columns = (("steps to 475", 0), ("wall s", 1)) if cartpole else (("last-20 mean", 2), ("wall s", 1))
        for label, i in columns:
            got = {who: [r[i] for r in rows[who] if r[i] is not None] for who in rows}
            reached = {who: f"{len(got[who])}/{len(rows[who])} " if i == 0 else "" for who in rows}
            ratio = statistics.median(got["gridnav"]) / statistics.median(got["sb3"]) \
                if got["gridnav"] and got["sb3"] else float("nan")
            print(f"  {label:<38}" + "".join(f"{reached[who] + _spread(got[who]):>30}" for who in rows)
                  + f"{ratio:>18.2f}", flush=True)
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
