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

"""Seed 004's parallel actors: the K arenas split over worker processes.

The seed collects experience in 16 worker processes that send observations to
the main process, which answers with Q-values (its Figure 3-19).
:class:`WorkerArenas` is that design with our pieces: ``workers`` processes each
step a :class:`~gridnav_ros.core.arena.vec.VecArena` of their share of the K arenas;
the main process acts for all K in one forward pass and learns.  It offers the
part of VecArena's interface the training loop uses (``reset``, ``step``,
``reset_arenas``, ``observe``, ``t``, ``num_envs``) and seeds arena ``k`` as
VecArena does (``[seed, k]``), so :func:`~gridnav_ros.core.training.arena.train_arena`
gives the same curve with or without workers.

Which is faster here is measured by ``bench/arena_fps.py --workers`` (the
numbers are in the README); in-process arenas are the default.
"""

from __future__ import annotations

import multiprocessing as mp

import numpy as np

from .config import ArenaConfig, arena_seeds
from .vec import VecArena, check_arena_memory
from ..base.errors import ConfigError


def _serve(conn, config: ArenaConfig, seeds: list) -> None:
    arenas = VecArena(config, len(seeds))
    arenas.seed(seeds)
    try:
        while True:
            cmd, arg = conn.recv()
            if cmd == "reset":
                conn.send(arenas.reset())
            elif cmd == "step":
                obs, r, term, trunc = arenas.step(arg)
                conn.send((obs, r, term, trunc, arenas.t.copy()))
            elif cmd == "reset_arenas":
                arenas.reset_arenas(arg)
                conn.send((arenas.observe(), arenas.t.copy()))
            else:
                break
    except (EOFError, KeyboardInterrupt):
        pass
    finally:
        conn.close()


class WorkerArenas:
    """``num_envs`` arenas stepped by ``workers`` processes (see the module docstring)."""

    def __init__(self, config: ArenaConfig, num_envs: int, workers: int, seed: int = 0) -> None:
        if not isinstance(workers, int) or workers < 1:
            raise ConfigError(f"workers={workers!r} must be a whole number of at least 1")
        if num_envs < workers:
            raise ConfigError(f"workers={workers} is more than the {num_envs} arenas to share out")
        check_arena_memory(config, int(num_envs))          # before any worker starts
        self.config, self.num_envs = config, int(num_envs)
        self.t = np.zeros(self.num_envs, dtype=np.int64)
        shares = np.array_split(np.arange(self.num_envs), workers)
        self._slices = [slice(int(s[0]), int(s[-1]) + 1) for s in shares]
        ctx = mp.get_context("spawn")
        self._conns, self._procs = [], []
        for share in shares:
            parent, child = ctx.Pipe()
            seeds = arena_seeds(seed, num_envs)
            proc = ctx.Process(target=_serve, args=(child, config, [seeds[int(k)] for k in share]), daemon=True)
            proc.start()
            child.close()
            self._conns.append(parent)
            self._procs.append(proc)
        self._obs: np.ndarray | None = None

    def _ask(self, cmd: str, args) -> list:
        for conn, arg in zip(self._conns, args):
            conn.send((cmd, arg))
        return [conn.recv() for conn in self._conns]

    def reset(self) -> np.ndarray:
        self._obs = np.concatenate(self._ask("reset", [None] * len(self._conns)))
        self.t[:] = 0
        return self._obs.copy()

    def step(self, actions):
        actions = np.asarray(actions)
        parts = self._ask("step", [actions[sl] for sl in self._slices])
        self._obs = np.concatenate([p[0] for p in parts])
        self.t = np.concatenate([p[4] for p in parts])
        return (self._obs.copy(), np.concatenate([p[1] for p in parts]), np.concatenate([p[2] for p in parts]),
                np.concatenate([p[3] for p in parts]))

    def reset_arenas(self, mask) -> None:
        mask = np.asarray(mask, dtype=bool)
        parts = self._ask("reset_arenas", [mask[sl] for sl in self._slices])
        self._obs = np.concatenate([p[0] for p in parts])
        self.t = np.concatenate([p[1] for p in parts])

    def observe(self) -> np.ndarray:
        return self._obs.copy()

    def close(self) -> None:
        for conn in self._conns:
            try:
                conn.send(("close", None))
                conn.close()
            except (OSError, BrokenPipeError):
                pass
        for proc in self._procs:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.terminate()

    def __enter__(self) -> "WorkerArenas":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["WorkerArenas"]
