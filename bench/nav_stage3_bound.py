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

"""Benchmark: how many of stage 3's goals any policy can reach from the start, at a given top speed.

    python bench/nav_stage3_bound.py [--speeds 0.15 0.22] [--phases 64]

Stage 3's four cylinders (radius ``rc``) turn about the origin on a circle of radius ``R`` at ``ω``
rad/s, and every episode starts at the origin.  A robot of radius ``rr`` touches a cylinder
wherever its distance from the origin lies strictly inside the *band* ``(R - rc - rr, R + rc + rr)``
and a cylinder stands at its own bearing.  Crossing the band at speed at most ``v``, with
``v_t`` of it along the turning direction, the cylinders' bearings move past the robot's by
``(ω - v_t / r) dt`` while its distance grows by ``sqrt(v² - v_t²) dt``; so the least angle they
sweep past it while it crosses is ``∫ min over v_t of (ω - v_t / r) / sqrt(v² - v_t²) dr`` over
the band.  Where that exceeds the cylinders' spacing ``2π / n``, some cylinder passes the robot's
bearing while the robot is inside the band -- a collision, whatever the path.  A goal farther
from the origin than the band's outer edge plus the goal radius needs the whole band crossed,
so no policy reaches it.  (Continuous time; the simulator tests collisions at the end of each
0.2 s step.)

The second part checks the bound in the simulator itself (:class:`~gridnav_ros.core.nav.vec.VecNav`,
the compiled kernel where it builds): from the start, the robot first waits for a chosen number
of steps (circling on the spot at the fastest yaw rate, discrete; standing still, continuous),
turns to a chosen bearing and then drives straight out at full speed; over every pair of waiting
time and bearing on a grid, it counts how many leave the band without a collision.

Prints figures; asserts nothing.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gridnav_ros.core.nav.config import make_nav_config  # noqa: E402
from gridnav_ros.core.nav.stages import make_stage  # noqa: E402
from gridnav_ros.core.nav.vec import VecNav  # noqa: E402


def least_sweep(inner: float, outer: float, rate: float, speed: float, points: int = 2001) -> float:
    """The least angle (rad) the turning cylinders sweep past a robot that crosses the band at speed at most
    ``speed``: the integral over the band of the pointwise least ``(ω - v_t / r) / sqrt(v² - v_t²)``.
    """
    r = np.linspace(inner, outer, points)[:, None]
    vt = np.linspace(-speed, speed, 4001)[None, 1:-1]          # the tangential part; the rest is radial
    g = (rate - vt / r) / np.sqrt(speed ** 2 - vt ** 2)
    g = np.where(rate - vt / r > 0, g, 0.0).min(axis=1)       # where it can keep pace with them: no sweep
    return float(np.trapezoid(g, r[:, 0]))


def drive_out(discrete: bool, phases: int, bearings: int, speed: float, seed: int = 1) -> tuple[int, int, int]:
    """Straight drives out of the band from the start after each waiting time and turn: ``(crossed, collided,
    runs)``.
    """
    opts = {"stage": "nav_stage3", "actions": "discrete" if discrete else "continuous", "max_steps": 500,
            "goal_radius": 0.01}          # a goal met on the way would end the drive: make that all but impossible
    if not discrete:
        opts["max_speed"] = speed
    config = make_nav_config(opts)
    stage = make_stage("nav_stage3", config.robot_radius)
    R, rc = stage.orbits[0][2], stage.orbits[0][5]
    outer = R + rc + config.robot_radius
    waits = np.repeat(np.arange(phases), bearings)
    target = np.tile(np.linspace(-math.pi, math.pi, bearings, endpoint=False), phases)
    K = len(waits)
    worlds = VecNav(config, num_envs=K, seed=seed)
    worlds.reset()
    crossed = np.zeros(K, dtype=bool)
    collided = np.zeros(K, dtype=bool)
    yaw = (np.linspace(config.turn_rate, -config.turn_rate, config.yaw_actions) if discrete else None)
    for t in range(config.max_steps):
        live = ~(crossed | collided | worlds.done)
        if not live.any():
            break
        heading_error = (target - worlds.pose[:, 2] + math.pi) % (2 * math.pi) - math.pi
        waiting = t < waits
        if discrete:
            steer = np.clip(heading_error / config.dt, -config.turn_rate, config.turn_rate)
            want = np.where(waiting, config.turn_rate, steer)
            actions = np.abs(yaw[None, :] - want[:, None]).argmin(axis=1)
        else:
            turn = np.clip(heading_error / config.dt, -config.max_yaw_rate, config.max_yaw_rate)
            aligned = np.abs(heading_error) < 0.05
            v = np.where(waiting | ~aligned, 0.0, speed)
            actions = np.stack([v, np.where(waiting, 0.0, turn)], axis=1)
        worlds.step(actions)
        collided |= live & worlds.collided
        crossed |= live & ~collided & (np.hypot(worlds.pose[:, 0], worlds.pose[:, 1]) >= outer)
    return int(crossed.sum()), int(collided.sum()), K


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.15, 0.22],
                    help="top speeds (m/s): TB3's discrete forward speed, the burger's top speed")
    ap.add_argument("--phases", type=int, default=32, help="waiting times tried (steps of 0.2 s)")
    ap.add_argument("--bearings", type=int, default=72, help="bearings tried")
    args = ap.parse_args(argv)
    config = make_nav_config({"stage": "nav_stage3"})
    stage = make_stage("nav_stage3", config.robot_radius)
    R, rate, rc = stage.orbits[0][2], stage.orbits[0][4], stage.orbits[0][5]
    n = len(stage.orbits)
    inner, outer = R - rc - config.robot_radius, R + rc + config.robot_radius
    goals = np.asarray(stage.goals)
    dist = np.hypot(goals[:, 0] - stage.start[0], goals[:, 1] - stage.start[1])
    beyond = float((dist > outer + config.goal_radius).mean())
    print(f"nav_stage3: {n} cylinders of radius {rc} m on a circle of {R:.3f} m turning at {rate} rad/s "
          f"(their spacing {2 * math.pi / n:.3f} rad); robot radius {config.robot_radius} m; the band "
          f"{inner:.3f}-{outer:.3f} m from the start")
    print(f"goals beyond the band's outer edge plus the goal radius ({outer + config.goal_radius:.3f} m): "
          f"{beyond:.1%} of {len(goals)}")
    for v in args.speeds:
        sweep = least_sweep(inner, outer, rate, v)
        verdict = "every crossing collides" if sweep > 2 * math.pi / n else "a crossing may pass"
        print(f"top speed {v} m/s: least sweep while crossing {sweep:.3f} rad vs spacing {2 * math.pi / n:.3f}: "
              f"{verdict}; so at most {1 - beyond if sweep > 2 * math.pi / n else 1.0:.1%} of the goals")
    print(f"\nin the simulator: wait 0..{args.phases - 1} steps, turn to one of {args.bearings} bearings, drive "
          "straight out")
    crossed, collided, runs = drive_out(True, args.phases, args.bearings, config.forward_speed)
    print(f"  discrete (TB3's {config.forward_speed} m/s): {crossed} of {runs} crossed the band, {collided} collided")
    for v in args.speeds:
        crossed, collided, runs = drive_out(False, args.phases, args.bearings, v)
        print(f"  continuous, {v} m/s: {crossed} of {runs} crossed the band, {collided} collided")
    return 0


if __name__ == "__main__":
    sys.exit(main())
