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

"""``s000_transfer``: the lecture's agent trained in one 5x5 grid, then moved to the other (static ↔ wrapping)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.records.metrics import PolicyScorer
from ...core.records.report import Report, fmt, mean_or_none
from ...core.worlds.registry import make_world
from ..common import convergence_episodes, optimum, stack, train_run, window_mean
from ..study import StudyContext
from .lecture import GAMMA, lecture_agent, static5


@dataclass(frozen=True)
class TransferFigures:
    moved_early: float | None            # mean return, first episodes in the target grid
    fresh_early: float | None
    moved_mean: float | None             # mean return over all episodes in the target
    fresh_mean: float | None
    moved_convergence: float | None      # episodes in the target until the greedy path stayed optimal
    fresh_convergence: float | None
    optimal_steps: int | None            # in the target grid
    optimal_return: float | None


@dataclass(frozen=True)
class TransferHeadline:
    static_to_wrap: TransferFigures
    wrap_to_static: TransferFigures


@dataclass
class TransferResult:
    headline: TransferHeadline
    ctx: StudyContext
    pre: int                             # episodes in the source grid
    post: int                            # episodes in the target grid
    early: int
    rows: list[list]
    curves: dict[tuple[str, str], dict[str, np.ndarray]]    # (source, target) -> agent -> returns


def compute_transfer(ctx: StudyContext) -> TransferResult:
    """A trained agent moved between the static and the wrapping 5x5 grid (same state indices)."""
    pre, post = ctx.pick(100, 10), ctx.pick(100, 10)
    early = max(1, min(10, post // 2))
    worlds = {"static": static5, "wrap": lambda s=None: make_world("wrap5", seed=s)}
    rows, curves, figures = [], {}, {}
    for src, dst in (("static", "wrap"), ("wrap", "static")):
        target = worlds[dst](0)
        opt = optimum(target, GAMMA)
        scorer = PolicyScorer(target, GAMMA)
        moved, fresh = [], []
        for seed in ctx.seeds:
            agent = lecture_agent(worlds[src](seed), seed)
            train_run(worlds[src](seed), agent, pre)
            moved.append(train_run(worlds[dst](seed), agent, post, scorer=scorer, start_episode=pre))
            fresh.append(train_run(worlds[dst](seed), lecture_agent(worlds[dst](seed), seed), post,
                                   scorer=scorer))
        moved_ret, fresh_ret = stack(moved, "return", post), stack(fresh, "return", post)
        curves[src, dst] = {f"trained in {src}": moved_ret, "fresh": fresh_ret}
        moved_conv = [None if c is None else c - pre for c in convergence_episodes(moved)]
        fresh_conv = convergence_episodes(fresh)
        moved_early, fresh_early = window_mean(moved_ret, 0, early), window_mean(fresh_ret, 0, early)
        moved_mean, fresh_mean = window_mean(moved_ret, 0), window_mean(fresh_ret, 0)
        rows += [[f"{src} → {dst}", f"trained in {src}", moved_early, moved_mean, moved_conv, opt.steps, opt.return_],
                 [f"{src} → {dst}", "fresh", fresh_early, fresh_mean, fresh_conv, opt.steps, opt.return_]]
        figures[f"{src}_to_{dst}"] = TransferFigures(
            mean_or_none(moved_early), mean_or_none(fresh_early), mean_or_none(moved_mean), mean_or_none(fresh_mean),
            mean_or_none(moved_conv), mean_or_none(fresh_conv), opt.steps, opt.return_)
    return TransferResult(TransferHeadline(**figures), ctx, pre, post, early, rows, curves)


def render_transfer(res: TransferResult, rep: Report) -> None:
    """The transfer curves and table, and the seed's claims (the optimum: the target grid's)."""
    rep.text(f"The lecture's agent trains {res.pre} episodes in one 5x5 grid, then continues (same "
             f"Q-table) {res.post} episodes in the other; 'fresh' is a new agent trained only in the "
             f"target grid.  Both grids number cells the same way, so the Q-table carries over.  "
             f"{len(res.ctx.seeds)} seeds; 'early' = the first {res.early} episodes in the target.")
    for (src, dst), curves in res.curves.items():
        optimal = getattr(res.headline, f"{src}_to_{dst}").optimal_return
        rep.plot_curves(f"return_{src}_to_{dst}.png", curves, ylabel="return", window=res.ctx.pick(3, 1),
                        title=f"{src} → {dst}: return in the {dst} grid", hlines={"optimal": optimal})
    rep.table(["transfer", "agent", "early return", "mean return", "episodes to converge in target",
               "optimal steps", "optimal return"], res.rows)
    to_wrap, to_static = res.headline.static_to_wrap, res.headline.wrap_to_static
    rep.claim([("static → wrap: does fine at once", "yes",
                f"early return {fmt(to_wrap.moved_early)} vs fresh {fmt(to_wrap.fresh_early)}",
                fmt(to_wrap.optimal_return)),
               ("wrap → static: struggles at first, then adjusts", "yes",
                f"early return {fmt(to_static.moved_early)} vs fresh {fmt(to_static.fresh_early)}",
                fmt(to_static.optimal_return))])
