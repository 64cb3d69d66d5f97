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

"""Benchmark of the navigation world (issue 27): env steps per second per core, VecNav against a plain Python loop.

Not a test: it prints a table.  Cases, each on ``--stages`` (2 and 4):

* ``reference``: the task written the straightforward way, in this file: one robot, a Python loop over the
  beams and, per beam, over the wall segments and the cylinders; the same kinematics (the exact arc), laser
  (24 beams, 3.5 m), collision test, TB3 reward and moving cylinders.  It shares no code with VecNav; it
  reads the stage's walls, cylinders, routes and goals from ``make_stage`` (data);
* ``VecNav numpy`` and ``VecNav C`` (``core/nav/vec.py``, ``nav_kernel.c``) at each K of ``--ks`` (1, 64).

Every case drives uniformly random TB3 actions and restarts the episodes as they end (timed too).  Cases run
interleaved, ``--seconds`` of CPU time each, ``--repeats`` rounds (every other round reversed); steps/s are env
steps (K per call) over the process's CPU time (numpy held to one thread: one process, one core), min / median
/ max over the rounds; ``x ref`` is the median over the reference's median, ``x real time`` the median times
TB3's control period (0.2 s).

    .venv/bin/python bench/nav_fps.py                       # 1 s per case, 5 rounds (~50 s)
    .venv/bin/python bench/nav_fps.py --seconds 0.3 --repeats 3 --stages 2
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import random  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from gridnav_ros.core.nav.config import make_nav_config  # noqa: E402
from gridnav_ros.core.nav.stages import make_stage  # noqa: E402
from gridnav_ros.core.nav.vec import VecNav, kernel_available  # noqa: E402

ACTION_ROWS = 4096          # pre-drawn random actions per case, cycled
BEAMS, MAX_RANGE, RADIUS, GOAL_RADIUS, DT, SPEED, TURN, STEPS = 24, 3.5, 0.13, 0.2, 0.2, 0.15, 1.5, 500


class Reference:
    """One TB3 robot in a stage, every step computed with plain Python loops."""

    def __init__(self, stage: str, seed: int) -> None:
        s = make_stage(stage, RADIUS)
        self.walls = [tuple(float(v) for v in w) for w in s.segments]
        self.fixed = [(float(x), float(y), float(r)) for x, y, r in s.cylinders]
        self.orbits = [tuple(float(v) for v in o) for o in s.orbits]
        self.routes = [(list(p.waypoints), list(p.durations), p.radius) for p in s.routes]
        self.goals = [(float(x), float(y)) for x, y in s.goals]
        self.start, self.rewards = s.start, (s.goal_reward, s.collision_reward, s.near_distance, s.near_penalty)
        self.rng = random.Random(seed)

    def cylinders(self) -> list[tuple[float, float, float]]:
        now, out = self.t * DT, list(self.fixed)
        for cx, cy, r, phase, rate, radius in self.orbits:
            out.append((cx + r * math.cos(phase + rate * now), cy + r * math.sin(phase + rate * now), radius))
        for points, durations, radius in self.routes:
            tau = now % sum(durations)
            for i, d in enumerate(durations):
                if tau < d or i == len(durations) - 1:
                    (x0, y0), (x1, y1) = points[i], points[(i + 1) % len(points)]
                    f = tau / d
                    out.append((x0 + f * (x1 - x0), y0 + f * (y1 - y0), radius))
                    break
                tau -= d
        return out

    def reset(self) -> list[float]:
        self.x, self.y, self.theta = self.start
        self.t, self.v, self.w = 0, 0.0, 0.0
        while True:
            self.goal = self.rng.choice(self.goals)
            if math.dist(self.goal, (self.x, self.y)) >= 2 * GOAL_RADIUS:
                break
        self.start_distance = math.dist(self.goal, (self.x, self.y))
        self.circles = self.cylinders()
        return self.observe()

    def scan(self) -> list[float]:
        ranges = []
        for j in range(BEAMS):
            a = self.theta + 2 * math.pi * j / BEAMS
            dx, dy = math.cos(a), math.sin(a)
            best = MAX_RANGE
            for x1, y1, x2, y2 in self.walls:
                ex, ey, wx, wy = x2 - x1, y2 - y1, x1 - self.x, y1 - self.y
                den = dx * ey - dy * ex
                if den != 0:
                    t, u = (wx * ey - wy * ex) / den, (wx * dy - wy * dx) / den
                    if t >= 0 and 0 <= u <= 1 and t < best:
                        best = t
            for cx, cy, r in self.circles:
                b = (cx - self.x) * dx + (cy - self.y) * dy
                perp2 = (cx - self.x) ** 2 + (cy - self.y) ** 2 - b * b
                if perp2 <= r * r and b + math.sqrt(r * r - perp2) > 0:
                    best = min(best, max(b - math.sqrt(r * r - perp2), 0.0))
            ranges.append(best)
        return ranges

    def heading(self) -> float:
        a = math.atan2(self.goal[1] - self.y, self.goal[0] - self.x) - self.theta
        return (a + math.pi) % (2 * math.pi) - math.pi

    def observe(self) -> list[float]:
        self.ranges = self.scan()
        distance = math.dist(self.goal, (self.x, self.y))
        return [r / MAX_RANGE for r in self.ranges] + [distance / MAX_RANGE, self.heading() / math.pi,
                                                       self.v / 0.22, self.w / 2.84]

    def step(self, action: int) -> tuple[list[float], float, bool, bool]:
        self.v, self.w = SPEED, TURN * (1 - action / 2)
        half = self.w * DT / 2
        chord = DT if half == 0 else DT * math.sin(half) / half
        self.x += chord * self.v * math.cos(self.theta + half)
        self.y += chord * self.v * math.sin(self.theta + half)
        self.theta = math.remainder(self.theta + self.w * DT, 2 * math.pi)
        self.t += 1
        self.circles = self.cylinders()
        obs = self.observe()
        hit = any(math.hypot(self.x - cx, self.y - cy) < r + RADIUS for cx, cy, r in self.circles)
        for x1, y1, x2, y2 in self.walls:
            ex, ey = x2 - x1, y2 - y1
            f = min(max(((self.x - x1) * ex + (self.y - y1) * ey) / (ex * ex + ey * ey), 0.0), 1.0)
            hit = hit or math.hypot(self.x - x1 - f * ex, self.y - y1 - f * ey) < RADIUS
        distance = math.dist(self.goal, (self.x, self.y))
        win, lose, near_distance, near_penalty = self.rewards
        yaw = 1 - 2 * abs((self.heading() - math.pi / 8 * self.w / 0.75 + math.pi) % (2 * math.pi) - math.pi) / math.pi
        reward = 5 * yaw * 2 ** (distance / self.start_distance)
        if min(self.ranges) < near_distance:
            reward += near_penalty
        goal = distance < GOAL_RADIUS
        reward = win if goal else lose if hit else reward
        return obs, reward, goal or hit, not (goal or hit) and self.t >= STEPS


class Case:
    """One measured case: ``name``, stage, K; ``run(seconds)`` returns env steps per CPU second."""

    def __init__(self, name: str, stage: int, k: int, seed: int) -> None:
        self.name, self.stage, self.k, self.i = name, stage, k, 0
        self.actions = np.random.default_rng(seed).integers(0, 5, size=(ACTION_ROWS, k))
        if name == "reference":
            self.env, self.action_list = Reference(f"nav_stage{stage}", seed), [int(a) for a in self.actions[:, 0]]
        else:
            self.env = VecNav(make_nav_config({"stage": f"nav_stage{stage}"}), k, seed=seed, kernel=name == "VecNav C")
        self.env.reset()
        self.run(0.0)

    def run(self, seconds: float) -> float:
        env, steps, t0 = self.env, 0, time.process_time()
        while True:
            if self.name == "reference":
                _, _, terminated, truncated = env.step(self.action_list[self.i % ACTION_ROWS])
                if terminated or truncated:
                    env.reset()
            else:
                _, _, terminated, truncated = env.step(self.actions[self.i % ACTION_ROWS])
                ended = terminated | truncated
                if ended.any():
                    env.reset_worlds(ended)
            self.i += 1
            steps += self.k
            dt = time.process_time() - t0
            if dt >= seconds:
                return steps / dt


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=1.0, help="CPU seconds per measurement")
    p.add_argument("--repeats", type=int, default=5, help="rounds of measurements (interleaved)")
    p.add_argument("--ks", type=lambda s: [int(x) for x in s.split(",")], default=[1, 64])
    p.add_argument("--stages", type=lambda s: [int(x) for x in s.split(",")], default=[2, 4])
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    names = ["VecNav numpy"] + (["VecNav C"] if kernel_available() else [])
    if len(names) == 1:
        print("(the compiled nav kernel is not available: no 'VecNav C' rows)")
    print(f"python {platform.python_version()}, numpy {np.__version__}, {os.cpu_count()} CPUs, threads 1; "
          f"{args.repeats} rounds x {args.seconds:g} CPU s per case, interleaved")
    cases = [Case("reference", s, 1, args.seed) for s in args.stages]
    cases += [Case(n, s, k, args.seed) for s in args.stages for n in names for k in args.ks]
    rates: dict[int, list[float]] = {id(c): [] for c in cases}
    for r in range(args.repeats):
        for c in cases if r % 2 == 0 else cases[::-1]:
            rates[id(c)].append(c.run(args.seconds))
    ref = {c.stage: statistics.median(rates[id(c)]) for c in cases if c.name == "reference"}
    print("\n| stage | case | K | steps/s min | median | max | x ref | x real time |\n" + "|---" * 8 + "|")
    for c in sorted(cases, key=lambda c: (c.stage, c.name != "reference", c.name, c.k)):
        v = rates[id(c)]
        med = statistics.median(v)
        print(f"| {c.stage} | {c.name} | {c.k} | {min(v):,.0f} | {med:,.0f} | {max(v):,.0f} | {med / ref[c.stage]:.1f} "
              f"| {med * DT:,.0f} |")


if __name__ == "__main__":
    main()
