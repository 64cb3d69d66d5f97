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

"""Side by side: gridnav's default DQN against Stable-Baselines3 2.9's DQN on maze25, seed by seed.

Not a test: it prints a table, one line per seed with both sides and the ratio of their env steps.
Per seed, interleaved (ours, then SB3's; ``--sides`` runs one), one torch thread each,
both on maze25 (SB3 on ``gymnasium.make("gridnav/Maze25-v0")``: its Discrete observation is one-hot
encoded by SB3, as ours is): after every episode the greedy policy of the Q-network over every state
is scored against the BFS optimum (:class:`~gridnav_ros.core.records.metrics.PolicyScorer`), and
each side reports the episode and the environment steps of its first optimal greedy path, whether
its last 20 episodes all were, and its wall seconds (scoring excluded on both sides).

SB3's settings are ours where SB3 has the option (lr, γ, batch, buffer, warm-up, one update per
step, hard target copy every 100 steps, Huber loss, gradient clip 10, one hidden layer of 64 ReLU);
SB3 has no Double DQN (ours: on by default) and no count-based optimism (ours: on by default).  Its ε
runs from 1 (SB3's default; ours starts at 0.5, the optimism exploring the rest; ``--sb3-epsilon``) to
our ``epsilon_min`` over our ``epsilon_decay_steps`` transitions, as a fraction of the run's step budget
(``--sb3-exploration-fraction`` sets that fraction instead).  Then min / median /
max over the seeds, the seeds whose first optimum came within ``--within`` episodes and held to the end,
and the ratios ours / SB3 of the median env steps to the first optimum and of the median wall.
``--dqn KEY=VALUE`` sets our options (SB3's plain targets: ``--dqn double=false``; the default before
issue 24: ``--dqn preset=optimistic``).

``--env ID`` runs a discrete Gymnasium task in place of maze25, built for both sides as ``gridnav train
--env`` builds it (its time limit: the env's own, else 1000 steps), e.g. ``CliffWalking-v1`` or the
slippery ``FrozenLake-v1``; a stochastic task's greedy policy is optimal when its discounted value from
the start is within 0.1 % of the optimum's (value iteration on ``unwrapped.P``).

Install SB3 into the bench's environment only: ``pip install -r bench/requirements-bench.txt``.

    python bench/sb3_dqn_maze25.py --episodes 100          # seeds 1-10
    python bench/sb3_dqn_maze25.py --episodes 100 --env CliffWalking-v1
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gridnav_ros.cli import _key_values  # noqa: E402
from gridnav_ros.core.agents.dqn import DQNAgent, make_config  # noqa: E402
from gridnav_ros.core.records.metrics import PolicyScorer  # noqa: E402
from gridnav_ros.core.training.loop import train  # noqa: E402
from gridnav_ros.core.worlds.gym_env import make_gym_world  # noqa: E402
from gridnav_ros.core.worlds.registry import make_world  # noqa: E402


def task_world(env_id: str | None, seed: int):
    """maze25 (``env_id`` None) or the Gymnasium id's world, as ``gridnav train --env`` builds it."""
    return make_world("maze25", seed=seed) if env_id is None else make_gym_world(env_id, seed=seed)


def ours(seed: int, episodes: int, options: dict, env_id: str | None = None) -> dict:
    cfg = make_config(options)
    world = task_world(env_id, seed)
    agent = DQNAgent(world.n_states, world.n_actions, cfg, world=world, seed=seed)
    scorer = PolicyScorer(world, agent.gamma)
    optimal, steps, wall = [], [], []

    def after(rec) -> None:
        optimal.append(scorer.score(agent.q_values())[1])
        steps.append(rec.steps)
        wall.append(rec.wall_time_s)

    train(world, agent, episodes, callback=after, keep=False)
    return _figures(optimal, steps, sum(wall))


def sb3(seed: int, episodes: int, fraction: float | None, cfg, env_id: str | None = None,
        epsilon: float = 1.0) -> dict:
    import gymnasium
    from stable_baselines3 import DQN
    from stable_baselines3.common.callbacks import BaseCallback

    import gridnav_ros.gym  # noqa: F401  (registers gridnav/*)

    world = task_world(env_id, seed)
    scorer = PolicyScorer(world, 0.95)
    states = torch.arange(world.n_states)           # SB3 one-hot encodes Discrete observations itself
    optimal, steps, scoring = [], [], [0.0]

    class Score(BaseCallback):
        def _on_step(self) -> bool:
            for done, info in zip(self.locals["dones"], self.locals["infos"]):
                if done:
                    t0 = time.perf_counter()
                    with torch.no_grad():
                        q = self.model.q_net(states).numpy()
                    optimal.append(scorer.score(q)[1])
                    steps.append(info["episode"]["l"])
                    scoring[0] += time.perf_counter() - t0
            return len(optimal) < episodes

    env = gymnasium.make("gridnav/Maze25-v0") if env_id is None else \
        gymnasium.make(env_id, max_episode_steps=world.max_steps)       # ours's time limit
    env = gymnasium.wrappers.RecordEpisodeStatistics(env)
    budget = episodes * (world.max_steps or 500)
    fraction = min(1.0, cfg.epsilon_decay_steps / budget) if fraction is None else fraction
    model = DQN("MlpPolicy", env, learning_rate=3e-3, gamma=0.95, batch_size=64, buffer_size=50_000,
                learning_starts=500, train_freq=1, gradient_steps=1, target_update_interval=100, tau=1.0,
                exploration_initial_eps=epsilon, exploration_final_eps=cfg.epsilon_min,
                exploration_fraction=fraction,
                max_grad_norm=10.0, policy_kwargs={"net_arch": [64]}, seed=seed, device="cpu")
    t0 = time.perf_counter()
    model.learn(total_timesteps=budget, callback=Score())
    return _figures(optimal, steps, time.perf_counter() - t0 - scoring[0])


def _figures(optimal: list[bool], steps: list[int], wall: float, hold: int = 20) -> dict:
    first = next((i for i, ok in enumerate(optimal) if ok), None)
    return {"first": None if first is None else first + 1,
            "first_steps": None if first is None else int(np.sum(steps[:first + 1])),
            "held": bool(optimal[-hold:]) and all(optimal[-hold:]), "episodes": len(optimal), "wall": wall}


def _spread(values) -> str:
    got = [v for v in values if v is not None]
    if not got:
        return "-"
    missing = f" ({len(got)}/{len(values)})" if len(got) < len(values) else ""
    return f"{min(got)} / {statistics.median(got):g} / {max(got)}{missing}"


def _median_wall(rs) -> float:
    return statistics.median(r["wall"] for r in rs)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=int, nargs="+", default=list(range(1, 11)))
    p.add_argument("--episodes", type=int, default=300)
    p.add_argument("--env", default=None, metavar="ID",
                   help="a discrete Gymnasium id (CliffWalking-v1, FrozenLake-v1) in place of maze25, "
                        "as gridnav train --env builds it; a stochastic one is scored by the greedy policy's value")
    p.add_argument("--sb3-exploration-fraction", type=float, default=None,
                   help="SB3's ε decay, a fraction of its step budget (default: our epsilon_decay_steps)")
    p.add_argument("--sb3-epsilon", type=float, default=1.0, help="SB3's initial ε (default: its own, 1)")
    p.add_argument("--within", type=int, default=50, help="episodes the first optimum must come in")
    p.add_argument("--dqn", action="append", metavar="KEY=VALUE", help="one of our DQN options")
    p.add_argument("--sides", nargs="+", choices=("gridnav", "sb3"), default=["gridnav", "sb3"],
                   help="run only these sides (one side: no ratios)")
    args = p.parse_args(argv)
    options = _key_values(args.dqn or [], "--dqn")
    torch.set_num_threads(1)
    cfg = make_config(options)
    rows = {side: [] for side in args.sides}
    print(f"{'seed':>4}" + "".join(f"  {side + ': first ep':>17}{'env steps':>10}{'held':>6}{'wall s':>7}"
                                   for side in rows) + ("  steps ratio" if len(rows) == 2 else ""))
    for seed in args.seeds:
        line = f"{seed:>4}"
        for side, fn in (("gridnav", lambda: ours(seed, args.episodes, options, args.env)),
                         ("sb3", lambda: sb3(seed, args.episodes, args.sb3_exploration_fraction, cfg, args.env,
                                             args.sb3_epsilon))):
            if side not in rows:
                continue
            r = fn()
            rows[side].append(r)
            line += f"  {r['first'] or '-':>17}{r['first_steps'] or '-':>10}{str(r['held']):>6}{r['wall']:>7.1f}"
        if len(rows) == 2 and rows["gridnav"][-1]["first_steps"] and rows["sb3"][-1]["first_steps"]:
            line += f"  {rows['gridnav'][-1]['first_steps'] / rows['sb3'][-1]['first_steps']:11.2f}"
        print(line, flush=True)
    print(f"\nmin / median / max over seeds {args.seeds} ({args.env or 'maze25'}, {args.episodes} episodes each; "
          f"ours {options or 'default'})")
    # the median over every seed, one never optimal counted as never
    every = {side: statistics.median([math.inf if r["first_steps"] is None else r["first_steps"] for r in rs])
             for side, rs in rows.items() if rs}
    for side, rs in rows.items():
        print(f"  {side:8} first optimal episode {_spread([r['first'] for r in rs])};  env steps "
              f"{_spread([r['first_steps'] for r in rs])};  held to the end {sum(r['held'] for r in rs)}/{len(rs)};"
              f"  within {args.within} and held {sum(r['held'] and (r['first'] or 1e9) <= args.within for r in rs)};"
              f"  wall {_spread([round(r['wall'], 1) for r in rs])} s")
        if rs:
            print(f"  {'':8} median env steps over every seed, one never optimal counted as never: {every[side]:g}")
    med = {side: [r["first_steps"] for r in rs if r["first_steps"] is not None] for side, rs in rows.items()}
    if len(med) == 2 and med["gridnav"] and med["sb3"]:
        print(f"  ratio gridnav / SB3, median env steps to the first optimum: "
              f"{statistics.median(med['gridnav']) / statistics.median(med['sb3']):.2f} (of the seeds that got "
              f"there), {every['gridnav'] / every['sb3']:.2f} (of every seed);  median wall: "
              f"{_median_wall(rows['gridnav']) / _median_wall(rows['sb3']):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
