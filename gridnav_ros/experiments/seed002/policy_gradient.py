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

"""``s002_policy_gradient``: REINFORCE and PPO on CartPole-v1 beside the seed's hard-coded policy and its
replay-buffer DQN (the ``s002_cartpole`` recipe), episodes cut at 200 steps as there.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ...core.records.report import Report, fmt, mean_or_none
from ...core.training.config import make_config
from ..common import report_run, window_mean
from ..study import StudyContext, part
from .cartpole import SEED_DQN, basic_policy_returns, dqn_returns


@dataclass(frozen=True)
class PgFigures:
    agent: str
    episodes: int
    runs: int
    max_return: float | None
    final: float | None                  # mean return of the last episodes
    at_limit: float | None               # share of episodes at the step limit
    env_steps: float | None
    wall_s: float | None


@dataclass(frozen=True)
class PolicyGradientHeadline:
    max_steps: int
    basic_mean: float
    reinforce: PgFigures
    ppo: PgFigures
    dqn: PgFigures


@dataclass
class PolicyGradientResult:
    headline: PolicyGradientHeadline
    ctx: StudyContext
    tail: int
    rows: list[list]
    curves: dict[str, np.ndarray]


def _pg_cartpole(algo: str, options: dict, episodes: int, seed: int, max_steps: int):
    from ...core.training.factory import make_pg_agent
    from ...core.training.learners import make_learner
    from ...core.training.loop import run
    from ...core.worlds.gym_env import gym_pool

    cfg = make_config({"env": "CartPole-v1", "algo": algo, "seed": seed, "max_steps": max_steps, "pg": options})
    t0 = time.perf_counter()
    pool = gym_pool("CartPole-v1", int(options.get("envs", 1)), seed=seed, max_steps=max_steps)
    agent = make_pg_agent(cfg, pool.n_states, pool.n_actions, pool.worlds[0], num_envs=pool.num_envs)
    returns: list[float] = []
    run(pool, make_learner(agent, pool.num_envs), episodes=episodes, callback=lambda r: returns.append(r.return_))
    pool.close()
    elapsed = time.perf_counter() - t0
    report_run(f"{algo} on CartPole-v1, seed {seed}", len(returns), elapsed, f"mean return {np.mean(returns):.1f}")
    return np.array(returns), agent.steps, elapsed


MAX_STEPS = 200
RECIPES = (("reinforce", "REINFORCE + baseline (1 env)", "reinforce", {"lr": 1e-3, "gamma": 0.99}),
           ("ppo", "PPO (rl-zoo CartPole settings, 8 envs)", "ppo", {"preset": "cartpole"}))


def policy_gradient_parts(ctx: StudyContext) -> list:
    """Each recipe's run per seed, then the seed's DQN per seed: each seeded by its own arguments."""
    episodes = ctx.pick(600, 12)
    pg = [part(f"{key} seed {s}", _pg_cartpole, algo=algo, options=options, episodes=episodes, seed=s,
               max_steps=MAX_STEPS) for key, _, algo, options in RECIPES for s in ctx.seeds]
    return pg + [part(f"dqn seed {s}", dqn_returns, options=SEED_DQN, episodes=episodes, seed=s,
                      max_steps=MAX_STEPS) for s in ctx.seeds]


def compute_policy_gradient(ctx: StudyContext) -> PolicyGradientResult:
    """REINFORCE and PPO on CartPole-v1 beside the hard-coded policy and the seed's DQN."""
    max_steps = MAX_STEPS
    episodes = ctx.pick(600, 12)
    tail = max(1, min(100, episodes // 4))
    basic = np.concatenate([basic_policy_returns(ctx.pick(100, 10), s, max_steps) for s in ctx.seeds])
    values = iter(ctx.run(policy_gradient_parts(ctx)))
    rows, curves, figs = [], {}, {}
    for key, label, algo, options in RECIPES:
        results = [next(values) for _ in ctx.seeds]
        figs[key], row, curves[label] = _pg_row(label, episodes, results, max_steps, tail)
        rows.append(row)
    dqn = []
    for _ in ctx.seeds:
        ret, wall = next(values)
        dqn.append((ret, int(ret.sum()), wall))
    figs["dqn"], row, curves["seed 002's DQN"] = _pg_row("seed 002's DQN (s002_cartpole)", episodes, dqn,
                                                         max_steps, tail)
    rows.append(row)
    rows.append(["hard-coded policy (pole angle)", len(basic), float(basic.max()), float(basic.mean()),
                 float((basic >= max_steps).mean()), "—", "—"])
    return PolicyGradientResult(PolicyGradientHeadline(max_steps, float(basic.mean()), **figs), ctx, tail, rows,
                                curves)


def _pg_row(label, episodes, results, max_steps, tail):
    ret = np.vstack([r for r, _, _ in results])
    final = window_mean(ret, -tail)
    f = PgFigures(label, episodes, len(results), float(ret.max()), mean_or_none(final),
                  float((ret >= max_steps).mean()), float(np.mean([n for _, n, _ in results])),
                  float(np.mean([w for _, _, w in results])))
    return f, [label, episodes, ret.max(axis=1).tolist(), final, f.at_limit, f.env_steps, f.wall_s], ret


def render_policy_gradient(res: PolicyGradientResult, rep: Report) -> None:
    """The CartPole table and curves, and the seed's claim that policy gradients learn it."""
    h = res.headline
    rep.text(f"CartPole-v1, episodes cut at {h.max_steps} steps as in `s002_cartpole`; {len(res.ctx.seeds)} seeds. "
             f"REINFORCE updates after every episode with a learned baseline (A = G − V); PPO is the "
             f"rl-baselines3-zoo recipe (8 environments, 32 steps each, 20 epochs, GAE 0.8).")
    rep.table(["agent", "episodes", "max return per seed", f"mean return, last {res.tail}",
               f"episodes at the {h.max_steps} limit", "env steps", "wall time (s)"], res.rows)
    rep.plot_curves("cartpole_policy_gradient.png", res.curves, ylabel="return", window=res.ctx.pick(10, 1),
                    title="CartPole-v1: policy gradients vs DQN",
                    hlines={"hard-coded policy": h.basic_mean, f"limit {h.max_steps}": h.max_steps})
    rep.claim([("policy gradient learns CartPole", "yes",
                f"REINFORCE final {fmt(h.reinforce.final)}, PPO final {fmt(h.ppo.final)}, DQN final "
                f"{fmt(h.dqn.final)}; hard-coded {fmt(h.basic_mean)}", f"{h.max_steps}")])
