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
# limitations under the License.

"""Golden records: every seeded result of the public commands, to keep bit for bit through a refactor.

::

    .venv/bin/python test/golden.py record /tmp/golden-before.json [--ros] [--studies] [--only SUBSTR]
    .venv/bin/python test/golden.py check /tmp/golden-before.json   # record again, list what differs

A *case* is one ``gridnav train`` command (world x algorithm at smoke size, a checkpoint and a
resume, a few variants), one lock-step ``gridnav_launch`` run (``--ros``) or one study at smoke
size (``--studies``).  Each is run in its own process and reduced to what a seed fixes: the exit
status, the error line, every episode record and the summary without their clock readings, and a
digest of the policy file (the Q-table's or the network's numbers).  ``test/test_golden.py`` checks
the tabular cases against ``test/golden_tabular.json`` in CI; the torch cases depend on the
machine's floating point, so they are checked here, on one machine, before and after a change.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent

ALGOS = ("random", "q_learning", "sarsa", "dyna_q", "dqn", "reinforce", "actor_critic", "a2c", "ppo")
TABULAR = ("random", "q_learning", "sarsa", "dyna_q")
WORLDS = {
    "grid": ["--world", "maze25", "--episodes", "6"],
    "ssmr": ["--world", "ssmr_maze25", "--episodes", "3", "--max-steps", "200"],
    "gym_discrete": ["--env", "FrozenLake-v1", "--episodes", "30", "--gamma", "0.95"],
    "gym_box": ["--env", "CartPole-v1", "--episodes", "8"],
    "arena": ["--world", "arena", "--episodes", "8", "--envs", "4", "--max-steps", "40", "--eval-episodes", "4"],
}
# keys whose values are clock readings (or derived from them), and paths that name the temporary folder
CLOCK = {"wall_time_s", "elapsed_s", "time_to_converge_s", "time", "sim_time_s", "fps", "training_time_s",
         "wall_s", "seconds", "time_s", "run_dir", "policy", "out", "created", "started", "tensorboard"}


def cases(ros: bool, studies: bool) -> dict[str, dict]:
    out: dict[str, dict] = {}
    for world, args in WORLDS.items():
        for algo in ALGOS:
            out[f"train/{world}/{algo}"] = {"kind": "train", "args": [*args, "--algo", algo, "--seed", "3"],
                                            "tabular": world in ("grid", "ssmr") and algo in TABULAR}
    extra = {
        "grid/dyna_q/sequential": ["--world", "maze25", "--algo", "dyna_q", "--planning", "sequential",
                                   "--episodes", "6", "--seed", "2"],
        "grid/q_learning/random_start": ["--world", "maze25", "--algo", "q_learning", "--random-start",
                                         "--episodes", "20", "--seed", "4"],
        "grid4/sarsa/linear": ["--world", "grid4", "--algo", "sarsa", "--epsilon-schedule", "linear",
                               "--epsilon-decay-episodes", "10", "--episodes", "30", "--seed", "5"],
        "windy5/q_learning": ["--world", "windy5", "--algo", "q_learning", "--episodes", "30", "--seed", "6"],
        "grid/dqn/double_dueling": ["--world", "maze25", "--algo", "dqn", "--dqn", "double=true", "--dqn",
                                    "dueling=true", "--episodes", "4", "--seed", "7"],
        "grid4/ppo/tabular": ["--world", "grid4", "--algo", "actor_critic", "--pg", "network=tabular",
                              "--episodes", "30", "--seed", "8"],
        "arena/dqn/state": ["--world", "arena", "--obs", "state", "--algo", "dqn", "--episodes", "6", "--envs", "3",
                            "--max-steps", "40", "--eval-episodes", "3", "--seed", "9"],
        "arena/ppo/gaussian": ["--world", "arena", "--algo", "ppo", "--pg", "action=gaussian", "--episodes", "6",
                               "--envs", "3", "--max-steps", "40", "--eval-episodes", "3", "--seed", "9"],
    }
    for name, args in extra.items():
        out[f"train/{name}"] = {"kind": "train", "args": args,
                                "tabular": any(a in args for a in TABULAR) and "--env" not in args
                                and "arena" not in args and "network=tabular" not in args}
    resume = {
        "grid/q_learning": ["--world", "maze25", "--algo", "q_learning", "--seed", "1"],
        "grid/dyna_q": ["--world", "maze25", "--algo", "dyna_q", "--seed", "1"],
        "grid/ppo": ["--world", "grid4", "--algo", "ppo", "--seed", "1"],
        "gym_box/ppo": ["--env", "CartPole-v1", "--algo", "ppo", "--seed", "1"],
        "arena/dqn": ["--world", "arena", "--algo", "dqn", "--envs", "3", "--max-steps", "40",
                      "--eval-episodes", "3", "--seed", "1"],
        "arena/ppo": ["--world", "arena", "--algo", "ppo", "--envs", "3", "--max-steps", "40",
                      "--eval-episodes", "3", "--seed", "1"],
    }
    for name, args in resume.items():
        out[f"resume/{name}"] = {"kind": "resume", "args": args,
                                 "tabular": "q_learning" in args or "dyna_q" in args}
    if ros:
        ros_cases = {
            "grid4/q_learning": ["--world", "grid4", "--algo", "q_learning", "--episodes", "15"],
            "maze25/dyna_q": ["--world", "maze25", "--algo", "dyna_q", "--episodes", "4"],
            "grid4/sarsa": ["--world", "grid4", "--algo", "sarsa", "--episodes", "15"],
            "grid4/dqn": ["--world", "grid4", "--algo", "dqn", "--episodes", "6"],
            "grid4/ppo": ["--world", "grid4", "--algo", "ppo", "--episodes", "6"],
            "ssmr/q_learning": ["--world", "grid4", "--robot", "ssmr", "--algo", "q_learning", "--episodes", "5"],
            "arena/dqn": ["--world", "arena", "--algo", "dqn", "--episodes", "3", "--set", "arena_max_frames=120"],
        }
        for name, args in ros_cases.items():
            out[f"ros/{name}"] = {"kind": "ros", "args": [*args, "--seed", "2"], "tabular": False}
    if studies:
        from gridnav_ros.experiments.registry import STUDIES

        for name in (s.name for s in STUDIES):
            out[f"study/{name}"] = {"kind": "study", "args": [name], "tabular": False}
    return out


def _strip(value):
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in CLOCK and not str(k).endswith("time_s")}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


def _digest(path: Path) -> str | None:
    """The numbers of a policy file, not its container's bytes (zip and torch write times and names)."""
    if not path.is_file():
        return None
    h = hashlib.sha256()
    if path.suffix == ".npz":
        import numpy as np

        with np.load(path, allow_pickle=False) as data:
            for key in sorted(data.files):
                h.update(key.encode())
                h.update(np.ascontiguousarray(data[key]).tobytes())
        return h.hexdigest()
    import torch

    state = torch.load(path, weights_only=True, map_location="cpu")

    def feed(prefix, v):
        if isinstance(v, dict):
            for k in sorted(v, key=str):
                feed(f"{prefix}/{k}", v[k])
        elif isinstance(v, (list, tuple)):
            for i, x in enumerate(v):
                feed(f"{prefix}/{i}", x)
        elif isinstance(v, torch.Tensor):
            h.update(prefix.encode())
            h.update(v.detach().contiguous().numpy().tobytes())
        elif prefix.split("/")[-1] not in CLOCK:
            h.update(f"{prefix}={v!r}".encode())

    feed("", state)
    return h.hexdigest()


def _env(domain: int) -> dict[str, str]:
    env = dict(os.environ)
    env.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", MPLBACKEND="Agg", PYTHONHASHSEED="0",
               ROS_DOMAIN_ID=str(domain))
    return env


def _folder(run: Path) -> dict:
    out: dict = {}
    jsonl = run / "episodes.jsonl"
    if jsonl.is_file():
        out["records"] = [_strip(json.loads(line)) for line in jsonl.read_text().splitlines() if line.strip()]
    summary = run / "summary.json"
    if summary.is_file():
        out["summary"] = _strip(json.loads(summary.read_text()))
    for name in ("q_table.npz", "policy.pt", "actor_critic.npz", "checkpoint.npz", "checkpoint.pt"):
        d = _digest(run / name)
        if d:
            out[name] = d
    return out


def run_case(name: str, case: dict, domain: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        env = _env(domain)
        kind = case["kind"]
        if kind == "study":
            cmd = [str(BIN / "gridnav"), "experiment", "run", *case["args"], "--smoke", "--out", str(tmp)]
        elif kind == "ros":
            cmd = [str(BIN / "gridnav_launch"), *case["args"], "--out", str(run), "--stepping", "lockstep",
                   "--quiet", "--timeout", "300", "--set", "trainer_node.plot=false"]
        else:
            cmd = [str(BIN / "gridnav"), "train", *case["args"], "--out", str(run), "--no-plot", "--no-progress"]
            if kind == "resume":
                cmd += ["--episodes", "6", "--checkpoint-every", "3"]
        p = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
        result: dict = {"rc": p.returncode}
        if p.returncode:
            result["error"] = (p.stderr.strip().splitlines() or [""])[-1][:300]
        if kind == "resume" and p.returncode == 0:
            result["first"] = _folder(run)
            # cut the run back to its checkpoint's episodes, as a kill after episode 4 would leave it
            cmd2 = [str(BIN / "gridnav"), "train", "--resume", str(run), "--episodes", "9", "--no-progress"]
            p2 = subprocess.run(cmd2, cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
            result["resume_rc"] = p2.returncode
            if p2.returncode:
                result["resume_error"] = (p2.stderr.strip().splitlines() or [""])[-1][:300]
        if kind == "study":
            for path in sorted(Path(tmp).rglob("results.json")):
                result[str(path.relative_to(tmp))] = _strip(json.loads(path.read_text()))
        else:
            result.update(_folder(run))
        return result


def record(only: str | None, ros: bool, studies: bool, jobs: int) -> dict:
    todo = {k: v for k, v in cases(ros, studies).items() if only is None or only in k}
    base = 40 + (os.getpid() % 50) * 3
    with ThreadPoolExecutor(jobs) as pool:
        futures = {name: pool.submit(run_case, name, case, base + i % jobs)
                   for i, (name, case) in enumerate(todo.items())}
        out = {}
        for name, fut in futures.items():
            out[name] = {"tabular": todo[name]["tabular"], "result": fut.result()}
            res = out[name]["result"]
            print(f"{name:<40} rc {res['rc']}" + (f"  {res.get('error', '')[:90]}" if res["rc"] else ""),
                  file=sys.stderr, flush=True)
    return out


def diff(a, b, path: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b), key=str):
            if k not in a or k not in b:
                out.append(f"{path}/{k}: {'missing before' if k not in a else 'missing after'}")
            else:
                out += diff(a[k], b[k], f"{path}/{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} items before, {len(b)} after"]
        out = []
        for i, (x, y) in enumerate(zip(a, b)):
            out += diff(x, y, f"{path}[{i}]")
            if len(out) > 5:
                break
        return out
    return [] if a == b else [f"{path}: {a!r:.80} -> {b!r:.80}"]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("action", choices=("record", "check"))
    p.add_argument("file")
    p.add_argument("--only", help="cases whose name contains this")
    p.add_argument("--ros", action="store_true", help="also the lock-step ROS runs")
    p.add_argument("--studies", action="store_true", help="also every study at smoke size")
    p.add_argument("--jobs", type=int, default=2)
    args = p.parse_args()
    if args.action == "record":
        data = record(args.only, args.ros, args.studies, args.jobs)
        Path(args.file).write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
        return 0
    before = json.loads(Path(args.file).read_text())
    names = [k for k in before if args.only is None or args.only in k]
    wanted_ros = any(k.startswith("ros/") for k in names)
    wanted_studies = any(k.startswith("study/") for k in names)
    now = record(args.only, wanted_ros, wanted_studies, args.jobs)
    bad = 0
    for name in names:
        if name not in now:
            print(f"{name}: not run now")
            bad += 1
            continue
        d = diff(_strip(before[name]["result"]), now[name]["result"])
        if d:
            bad += 1
            print(f"{name}: differs")
            for line in d[:6]:
                print(f"    {line}")
    print(f"{len(names) - bad} of {len(names)} cases the same")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
