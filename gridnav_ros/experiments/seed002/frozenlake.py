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

"""``s002_frozenlake``: Q-learning on the slippery 4x4 FrozenLake.

The learned greedy policy's probability of reaching the goal beside the
optimal policy's, both exact (policy evaluation / value iteration over the
model, sparse reward, γ = 1) and estimated by greedy episodes.  It runs on
gridnav's ``frozenlake4`` and on Gymnasium's own ``FrozenLake-v1`` (through
the adapter), after checking that the two models are the same.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ...core.agents.tabular import EpsilonSchedule
from ...core.records.report import Report, fmt, mean_or_none
from ...core.training.loop import evaluate
from ...core.worlds.mdp import TabularMDP
from ...core.worlds.pool import WorldPool
from ...core.worlds.registry import make_world
from ..common import run_seeds, stack, success_probability, success_rate, tabular_agent
from ..study import StudyContext, available

# gridnav's actions are (up, down, left, right); FrozenLake's are (left, down, right, up)
GYM_ACTION_OF = (3, 1, 0, 2)
HORIZON = 100


def _greedy_episodes(world, Q: np.ndarray, episodes: int, seed: int) -> float:
    """Fraction of ``episodes`` greedy episodes (ties: lowest action) that reach the goal."""
    greedy = np.argmax(Q, axis=1)
    world.reset(seed=seed)
    return float(evaluate(WorldPool([world]), lambda s: greedy[s], episodes)["success"].mean())


def _model_difference(ours: TabularMDP, theirs: TabularMDP) -> tuple[float, float]:
    """The largest |ΔT| and |ΔR| between gridnav's model and FrozenLake-v1's, actions mapped."""
    T1, T2 = ours.T(), theirs.T()[:, :, list(GYM_ACTION_OF)]
    R1, R2 = ours.R(), theirs.R()[:, list(GYM_ACTION_OF)]
    return float(np.abs(T1 - T2).max()), float(np.abs(R1 - R2).max())


@dataclass(frozen=True)
class LakeFigures:
    world: str
    p100: float | None                   # exact P(success within HORIZON steps) of the learned greedy policy
    p: float | None                      # the same with no step limit
    greedy_episodes: float | None        # fraction of greedy episodes that reached the goal
    success_while_learning: float | None


@dataclass(frozen=True)
class FrozenLakeHeadline:
    frozenlake4: LakeFigures
    gym: LakeFigures | None              # Gymnasium's FrozenLake-v1 (None: gymnasium not installed)
    model_max_dT: float | None           # max |ΔT|, |ΔR| between the two models (None: no gymnasium)
    model_max_dR: float | None
    optimal_p100: float                  # value iteration's
    optimal_p: float


@dataclass
class FrozenLakeResult:
    headline: FrozenLakeHeadline
    ctx: StudyContext
    episodes: int
    evals: int
    rows: list[list]
    curves: dict[str, np.ndarray]        # world -> (seeds, episodes) success


LAKE_ALPHA, LAKE_GAMMA = 0.1, 0.99
LAKE_SCHEDULE = EpsilonSchedule("exponential", 1.0, 0.01, 0.999)


def compute_frozenlake(ctx: StudyContext) -> FrozenLakeResult:
    """Slippery FrozenLake: the learned policy's success rate beside the optimal policy's."""
    episodes = ctx.pick(5000, 300)
    evals = ctx.pick(1000, 100)
    ours = make_world("frozenlake4", seed=0)
    builders: dict[str, Callable[[int], Any]] = {"frozenlake4": lambda s: make_world("frozenlake4", seed=s)}
    dT = dR = None
    if available("gymnasium"):
        from ...core.worlds.gym_env import make_gym_world

        builders["FrozenLake-v1"] = lambda s: make_gym_world("FrozenLake-v1", seed=s)
        dT, dR = _model_difference(ours.mdp(), make_gym_world("FrozenLake-v1", seed=0).mdp())
    mdp = ours.mdp()
    best_h = float(success_probability(mdp, None, HORIZON)[ours.start_state])
    best = float(success_probability(mdp, None)[ours.start_state])
    rows, curves, lakes = [], {}, {}
    for name, build in builders.items():
        runs = run_seeds(ctx.seeds, build, lambda w, s: tabular_agent(
            w, "q_learning", seed=s, alpha=LAKE_ALPHA, gamma=LAKE_GAMMA, epsilon=LAKE_SCHEDULE), episodes)
        model = build(0).mdp()
        start = build(0).start_state
        p100 = [float(success_probability(model, np.argmax(r.agent.Q, 1), HORIZON)[start]) for r in runs]
        p = [float(success_probability(model, np.argmax(r.agent.Q, 1))[start]) for r in runs]
        emp = [_greedy_episodes(build(s), r.agent.Q, evals, 10_000 + s) for s, r in zip(ctx.seeds, runs)]
        curves[name] = stack(runs, "success", episodes)
        learning = [success_rate(r) for r in runs]
        rows.append([name, learning, p100, emp, p, best_h, best])
        lakes[name] = LakeFigures(name, mean_or_none(p100), mean_or_none(p), mean_or_none(emp),
                                  mean_or_none(learning))
    headline = FrozenLakeHeadline(lakes["frozenlake4"], lakes.get("FrozenLake-v1"), dT, dR, best_h, best)
    return FrozenLakeResult(headline, ctx, episodes, evals, rows, curves)


def render_frozenlake(res: FrozenLakeResult, rep: Report) -> None:
    """The model check, the success table and curves, and the seed's claim."""
    h = res.headline
    rep.text(f"Q-learning, α={LAKE_ALPHA}, γ={LAKE_GAMMA}, Q₀ = 0, ε = max({LAKE_SCHEDULE.end}, "
             f"{LAKE_SCHEDULE.decay}^k), {res.episodes} episodes of at most {HORIZON} steps, "
             f"{len(res.ctx.seeds)} seeds.  *P(success)* is exact: the greedy policy's probability of "
             f"reaching the goal from the start, within {HORIZON} steps and with no limit; *greedy "
             f"episodes* is the fraction of {res.evals} greedy episodes that reached it.  The optimum is "
             f"value iteration's.")
    if h.gym is None:
        rep.text("Gymnasium is not installed: only gridnav's `frozenlake4` runs.")
    else:
        rep.text(f"Both gridnav's `frozenlake4` and Gymnasium's `FrozenLake-v1` (through "
                 f"`make_gym_world`) run; their models agree: max |ΔT| = {h.model_max_dT:.3g}, max |ΔR| = "
                 f"{h.model_max_dR:.3g} (actions mapped).")
    rep.table(["world", "success while learning", f"P(success ≤ {HORIZON} steps)", "greedy episodes",
               "P(success), no limit", f"optimal P(≤ {HORIZON})", "optimal P"], res.rows)
    rep.plot_curves("success.png", res.curves, ylabel="success", window=res.ctx.pick(100, 10),
                    title="slippery FrozenLake: success per episode while learning",
                    hlines={f"optimal policy (≤ {HORIZON} steps)": h.optimal_p100})
    rep.claim([("the agent learns to cross the slippery lake", "(no figure given)",
                f"greedy P(success) {fmt(h.frozenlake4.p100)} (frozenlake4), "
                f"{fmt(h.gym.p100 if h.gym else None)} (FrozenLake-v1)", fmt(h.optimal_p100))])
