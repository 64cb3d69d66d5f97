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

"""``s002_cartpole``: CartPole-v1 with the seed's hard-coded policy (push towards the side the pole
leans to) and its replay-buffer DQN, on Box observations through the observation DQN
(:mod:`gridnav_ros.core.agents.dqn.observations`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ...core.records.report import Report, fmt, mean_or_none
from ..common import report_run, window_mean
from ..study import StudyContext

SEED_DQN = dict(hidden=[32, 32], activation="elu", lr=1e-3, gamma=0.95, loss="mse", grad_clip=0.0,
                double=False, n_step=1, buffer_size=2000, batch_size=32, warmup=1000, train_freq=0,
                gradient_steps=1, target_update=1, epsilon=1.0, epsilon_min=0.01,
                epsilon_schedule="linear", epsilon_decay_episodes=500, deterministic=True, init="glorot")
"""Seed 002's DQN: 32-32 ELU MLP, Adam 1e-3, MSE, γ 0.95, a 2000-step deque, batches of 32,
ε = max(1 − episode/500, 0.01), one gradient step per episode once ~50 episodes (≈ 1000 steps)
are stored, targets from the same network (target copied every update)."""

PER_STEP_DQN = dict(hidden=[64, 64], activation="relu", lr=1e-3, gamma=0.99, loss="huber",
                    grad_clip=10.0, double=True, n_step=3, buffer_size=50_000, batch_size=64,
                    warmup=500, train_freq=1, gradient_steps=1, target_update=100, epsilon=1.0,
                    epsilon_min=0.01, epsilon_schedule="linear", epsilon_decay_episodes=150, init="glorot")
"""A per-step DQN recipe for CartPole (one update per step, Double DQN, 3-step returns, a target network
copied every 100 updates) on the same network input."""


def basic_policy(obs) -> int:
    """The seed's hard-coded policy: push left when the pole leans left, else right."""
    return 0 if obs[2] < 0 else 1


def basic_policy_returns(episodes: int, seed: int, max_steps: int) -> np.ndarray:
    from ...core.training.loop import evaluate
    from ...core.worlds.gym_env import gym_pool

    pool = gym_pool("CartPole-v1", 1, seed=seed, max_steps=max_steps)
    return evaluate(pool, lambda obs: [basic_policy(obs[0])], episodes)["returns"]


def dqn_returns(options: dict, episodes: int, seed: int, max_steps: int):
    from ...core.agents.dqn import make_config
    from ...core.training.factory import vector_dqn_agent
    from ...core.training.loop import train
    from ...core.worlds.gym_env import make_gym_world

    world = make_gym_world("CartPole-v1", seed=seed, max_steps=max_steps)
    agent = vector_dqn_agent(make_config(options), world, seed=seed)
    t0 = time.perf_counter()
    returns = [rec.return_ for rec in train(world, agent, episodes)]
    elapsed = time.perf_counter() - t0
    report_run(f"DQN on CartPole-v1, seed {seed}", len(returns), elapsed, f"mean return {np.mean(returns):.1f}")
    return np.array(returns), elapsed


SEED_BASIC = dict(mean=41.718, std=8.858, min=24, max=68, episodes=500)
"""Seed 002's figures for its hard-coded policy (the one source of the "seed" column)."""


@dataclass(frozen=True)
class DqnFigures:
    recipe: str
    episodes: int
    seeds: int
    max_return: float | None             # mean over seeds of the best episode
    best_window: float | None            # mean over seeds of the best moving mean
    final: float | None                  # moving mean at the end
    at_limit: float | None               # fraction of episodes that reached the step limit
    time_s: float | None


@dataclass(frozen=True)
class CartPoleHeadline:
    max_steps: int                       # the episode limit: the best return (one point per step)
    basic_episodes: int                  # episodes of the hard-coded policy, all seeds together
    basic_mean: float
    basic_std: float
    basic_min: float
    basic_max: float
    seed_dqn: DqnFigures
    step_dqn: DqnFigures


@dataclass
class CartPoleResult:
    headline: CartPoleHeadline
    ctx: StudyContext
    basic_per_seed: int
    rows: list[list]                     # per recipe: per-seed values
    curves: dict[str, np.ndarray]        # recipe -> (seeds, episodes) returns


def compute_cartpole(ctx: StudyContext) -> CartPoleResult:
    """CartPole-v1: the seed's hard-coded policy and its replay-buffer DQN (Box observations)."""
    max_steps = 200
    basic_eps = ctx.pick(SEED_BASIC["episodes"], 20)
    seed_eps = ctx.pick(600, 15)
    step_eps = ctx.pick(150, 8)
    step_seeds = ctx.seeds[:ctx.pick(2, 1)]
    allb = np.concatenate([basic_policy_returns(basic_eps, s, max_steps) for s in ctx.seeds])
    rows, curves, recipes = [], {}, {}
    for key, label, options, episodes, seeds in (
            ("seed_dqn", "seed 002's DQN", SEED_DQN, seed_eps, ctx.seeds),
            ("step_dqn", "per-step DQN (Double, 3-step)", PER_STEP_DQN, step_eps, step_seeds)):
        results = [dqn_returns(options, episodes, s, max_steps) for s in seeds]
        ret = np.vstack([r for r, _ in results])
        curves[label] = ret
        tail = max(1, min(100, episodes // 4))
        best = [float(r.max()) for r in ret]
        best_window = [float(np.max(np.convolve(r, np.ones(tail) / tail, mode="valid"))) for r in ret]
        final, times = window_mean(ret, -tail), [t for _, t in results]
        at_limit = [float((r >= max_steps).mean()) for r in ret]
        rows.append([label, episodes, len(seeds), best, best_window, final, at_limit, times])
        recipes[key] = DqnFigures(label, episodes, len(seeds), mean_or_none(best), mean_or_none(best_window),
                                  mean_or_none(final), mean_or_none(at_limit), mean_or_none(times))
    headline = CartPoleHeadline(max_steps, len(allb), float(allb.mean()), float(allb.std()), float(allb.min()),
                                float(allb.max()), **recipes)
    return CartPoleResult(headline, ctx, basic_eps, rows, curves)


def render_cartpole(res: CartPoleResult, rep: Report) -> None:
    """The hard-coded policy's returns, the DQN table and curves, and the seed's claims."""
    h = res.headline
    rep.text(f"CartPole-v1 with episodes cut at {h.max_steps} steps, as in the seed's loops (so the "
             f"best return is {h.max_steps}).  The DQN input is the 4-float observation (cart "
             f"position and velocity, pole angle and angular velocity), through the core's "
             f"`DQNAgent` with an observation ring (`gridnav_ros.core.agents.dqn.observations`, as in the arena).")
    sb = SEED_BASIC
    rep.table(["policy", "return mean", "std", "min", "max"],
              [[f"hard-coded (pole angle), {res.basic_per_seed} episodes × {len(res.ctx.seeds)} seeds",
                h.basic_mean, h.basic_std, h.basic_min, h.basic_max]],
              caption=f"seed 002: mean {sb['mean']}, std {sb['std']}, min {sb['min']}, max {sb['max']} "
                      f"over {sb['episodes']} episodes")
    rep.table(["DQN", "episodes", "seeds", "max return", "best moving mean (window = ¼ of the run, ≤ 100)",
               "final moving mean", f"episodes at the {h.max_steps} limit", "wall time (s)"], res.rows)
    rep.plot_curves("cartpole_dqn.png", res.curves, ylabel="return", window=res.ctx.pick(10, 1),
                    title="CartPole-v1: DQN return per episode",
                    hlines={"hard-coded policy": h.basic_mean, f"limit {h.max_steps}": h.max_steps})
    rep.claim([("hard-coded policy", f"mean {sb['mean']:.1f}, std {sb['std']:.1f}, min {sb['min']}, max {sb['max']}",
                f"mean {fmt(h.basic_mean)}, std {fmt(h.basic_std)}, min {fmt(h.basic_min)}, "
                f"max {fmt(h.basic_max)}", f"{h.max_steps}"),
               ("replay-buffer DQN learns, then forgets (catastrophic forgetting)", "yes (learning curve)",
                f"seed recipe: max {fmt(h.seed_dqn.max_return)}, best moving mean "
                f"{fmt(h.seed_dqn.best_window)}, final {fmt(h.seed_dqn.final)}; per-step DQN: "
                f"max {fmt(h.step_dqn.max_return)}, final {fmt(h.step_dqn.final)}", f"{h.max_steps}")])
