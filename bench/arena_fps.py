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

"""Benchmark of seed 004's arena: env frames per second, VecArena against the seed's own loop.

Not a test: it prints a table.  Frames are environment frames (a step is
``frame_skip`` = 3 of them, in each of K arenas).  Cases:

* ``VecArena`` (:mod:`gridnav_ros.core.arena.vec`) for every K of ``--ks`` (1, 16,
  256) and observation of ``--obs`` (scan, state, pixels), in the compiled kernel
  (``VecArena C``, ``arena_kernel.c``) and in numpy (``VecArena numpy``), side by
  side (``--kernel``: both, c or numpy; without a C compiler only numpy);
* the seed's per-object loop (``bench/seed004_loop.py``: a Python list of
  obstacle objects, a loop over them per frame), one arena, with its frames
  drawn at 400 x 400 and resized to 160 x 160 as the seed does (``seed render``),
  and with no frames at all (``seed no-render``: the dynamics alone); where
  cv2 is importable, also rendering with cv2 itself (``render cv2``; the numpy
  drawing gives the same bytes, but its resize is several times slower than
  cv2's, so ``render`` understates the seed's speed).  ``x seed render`` is
  over ``render cv2`` where that row exists, else over ``render``.

Every case runs uniformly random actions and restarts its arenas as they end
(the restarts are timed too), so all cases see the same mix of episode lengths
and obstacle counts.  The cases are measured interleaved, ``--seconds`` each,
``--repeats`` rounds (every other round in reverse order); the table gives the
best and the median frames/s over the rounds, and the ratios use the best.
numpy is held to one thread (OMP/OPENBLAS/MKL_NUM_THREADS=1, set before it is
imported), so one process is one core and frames/s is frames/s per core.
``x seed render`` / ``x seed no-render``: the case's frames/s over the seed
loop's (like for like: pixels against render, scan and state against no-render).

    .venv/bin/python bench/arena_fps.py                    # 1 s per case, 3 rounds (~60 s)
    .venv/bin/python bench/arena_fps.py --seconds 0.3 --repeats 2 --ks 1,16 --kernel c
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

from gridnav_ros.core.arena.config import N_ACTIONS, ArenaConfig  # noqa: E402
from gridnav_ros.core.arena.vec import VecArena, kernel_available  # noqa: E402
import seed004_loop  # noqa: E402

ACTION_ROWS = 4096          # pre-drawn random actions per case, cycled


class VecCase:
    """VecArena with ``obs`` and K arenas (in the kernel or numpy), random actions, ended arenas restarted."""

    def __init__(self, obs: str, k: int, seed: int, kernel: bool) -> None:
        self.name, self.obs, self.k = "VecArena C" if kernel else "VecArena numpy", obs, k
        self.arena = VecArena(ArenaConfig(obs=obs), k, seed=seed, kernel=kernel)
        self.arena.reset()
        self.actions = np.random.default_rng(seed).integers(0, N_ACTIONS, size=(ACTION_ROWS, k))
        self.frames_per_step = self.arena.config.frame_skip * k
        self.i = 0
        self.run(0.0)                     # warm-up: one step

    def run(self, seconds: float) -> float:
        arena, actions = self.arena, self.actions
        steps = 0
        t0 = time.perf_counter()
        while True:
            _, _, terminated, truncated = arena.step(actions[self.i % ACTION_ROWS])
            self.i += 1
            ended = terminated | truncated
            if ended.any():
                arena.reset_arenas(ended)
            steps += 1
            dt = time.perf_counter() - t0
            if dt >= seconds:
                return steps * self.frames_per_step / dt


class SeedCase:
    """The seed's loop (one arena), rendering its frames (with numpy, or cv2 itself) or not."""

    def __init__(self, render: bool, seed: int, use_cv2: bool = False) -> None:
        self.name, self.k = "seed loop", 1
        self.obs = ("render cv2" if use_cv2 else "render") if render else "no-render"
        self.env = seed004_loop.Environment(render=render, use_cv2=use_cv2)
        self.env.reset()
        self.actions = [int(a) for a in np.random.default_rng(seed).integers(0, N_ACTIONS, size=ACTION_ROWS)]
        self.i = 0
        self.run(0.0)

    def run(self, seconds: float) -> float:
        env, actions = self.env, self.actions
        steps = 0
        t0 = time.perf_counter()
        while True:
            _, _, done = env.step(actions[self.i % ACTION_ROWS])
            self.i += 1
            if done:
                env.reset()
            steps += 1
            dt = time.perf_counter() - t0
            if dt >= seconds:
                return steps * seed004_loop.FRAME_SKIP / dt


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=1.0, help="seconds per measurement")
    p.add_argument("--repeats", type=int, default=3, help="rounds of measurements (interleaved)")
    p.add_argument("--ks", type=lambda s: [int(x) for x in s.split(",")], default=[1, 16, 256])
    p.add_argument("--obs", type=lambda s: s.split(","), default=["scan", "state", "pixels"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--cv2", choices=("auto", "yes", "no"), default="auto",
                   help="also time the seed loop rendering with cv2 itself (auto: when importable)")
    p.add_argument("--kernel", choices=("both", "c", "numpy"), default="both",
                   help="VecArena in the compiled kernel, in numpy, or both side by side")
    args = p.parse_args(argv)
    kernels = {"both": [True, False], "c": [True], "numpy": [False]}[args.kernel]
    if True in kernels and not kernel_available():
        print("(the compiled arena kernel is not available: no 'VecArena C' rows)")
        kernels = [False]

    print(f"python {platform.python_version()}, numpy {np.__version__}, {os.cpu_count()} CPUs, "
          f"OMP/OPENBLAS/MKL threads 1; {args.repeats} rounds x {args.seconds:g} s per case, interleaved")
    seeds = [SeedCase(True, args.seed), SeedCase(False, args.seed)]
    if args.cv2 != "no":
        try:
            seeds.append(SeedCase(True, args.seed, use_cv2=True))
        except ImportError:
            if args.cv2 == "yes":
                raise
            print("(cv2 is not importable: no 'render cv2' case)")
    cases = seeds + [VecCase(obs, k, args.seed, kernel) for obs in args.obs for k in args.ks for kernel in kernels]
    fps: dict[int, list[float]] = {id(c): [] for c in cases}
    for r in range(args.repeats):
        for case in (cases if r % 2 == 0 else cases[::-1]):
            fps[id(case)].append(case.run(args.seconds))

    best = {id(c): max(fps[id(c)]) for c in cases}
    render, plain = best[id(seeds[-1] if len(seeds) == 3 else seeds[0])], best[id(seeds[1])]
    print(f"\n## arena frames per second (one core); best and median of {args.repeats} rounds; ratios use the best, "
          f"'x seed render' over the seed loop's '{(seeds[-1] if len(seeds) == 3 else seeds[0]).obs}' row")
    print(f"{'loop':14} {'obs':10} {'K':>4} {'best fr/s':>11} {'median fr/s':>12} {'x seed render':>14} "
          f"{'x seed no-render':>17}")
    for c in cases:
        b, m = best[id(c)], statistics.median(fps[id(c)])
        print(f"{c.name:14} {c.obs:10} {c.k:4d} {b:11.0f} {m:12.0f} {b / render:14.1f} {b / plain:17.1f}")


if __name__ == "__main__":
    main()
