#!/usr/bin/env python3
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

"""A run cut by an exception after one of its episodes and resumed from its last checkpoint: the resume
tests' one harness (records compared without their clock readings, torch checkpoints value by value).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gridnav_ros.core.records.runlog import read_records
from gridnav_ros.core.training.config import make_config
from gridnav_ros.core.training.session import run_training

CLOCK = ("wall_time_s", "time")


class Killed(Exception):
    """What cuts the run (raised from its episode callback, as a kill would stop it there)."""


def cut_and_resume(cfg: dict, folder: Path, at: int, every: int, between=None):
    """Train ``cfg`` into ``folder``, cut after episode ``at`` is logged, call ``between(folder)`` and resume:
    ``run_training``'s (summary, agent, world) of the resumed run.
    """
    def kill(rec):
        if rec["episode"] == at:
            raise Killed

    with pytest.raises(Killed):
        run_training(make_config(cfg, {"run_dir": str(folder)}), on_episode=kill, checkpoint_every=every)
    if between is not None:
        between(folder)
    return run_training(make_config(cfg, {"run_dir": str(folder)}), resume=True, checkpoint_every=every)


def records(folder: Path) -> list[dict]:
    """The run's episode records without their clock readings."""
    return [{k: v for k, v in r.items() if k not in CLOCK} for r in read_records(folder / "episodes.jsonl")]


def tensors(path):
    """A torch checkpoint's values by path (``online/input.weight``, ``replay/states``, ...)."""
    import torch

    def walk(value, prefix):
        if isinstance(value, dict):
            for k, v in value.items():
                yield from walk(v, f"{prefix}/{k}")
        elif isinstance(value, (list, tuple)):
            for i, v in enumerate(value):
                yield from walk(v, f"{prefix}/{i}")
        else:
            yield prefix, value.numpy() if isinstance(value, torch.Tensor) else value

    return dict(walk(torch.load(path, weights_only=True), ""))


def differences(a, b) -> list[str]:
    """The values two torch checkpoints differ in (NaN equal to NaN)."""
    x, y = tensors(a), tensors(b)

    def same(u, v) -> bool:
        u, v = np.asarray(u), np.asarray(v)
        return u.shape == v.shape and np.array_equal(u, v, equal_nan=u.dtype.kind == v.dtype.kind == "f")

    return [k for k in sorted(set(x) | set(y)) if k not in x or k not in y or not same(x[k], y[k])]
