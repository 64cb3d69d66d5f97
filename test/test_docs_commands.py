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

r"""Every command README.md and docs/*.md show runs at smoke size: exit 0, or the documented one-line error.

The commands are read from the docs (:func:`documented`):

- each line of a ```bash / ```sh block (``\`` continuations joined, ``# comments`` dropped);
- each ```python block (a snippet) and each ```yaml block (a file the docs show);
- each inline code span that starts with a program (:data:`PROGRAMS`, or ``.venv/bin/...``, after
  ``VAR=value`` words), unless its words only begin another documented command (`gridnav train`,
  `ros2 launch`, `gridnav bag summary runs/g4-bag` beside `.venv/bin/gridnav bag summary runs/g4-bag`):
  those name a command, they are not one.

:data:`CHECKS` says, for each command keyed by its exact text, how it is checked:

- :class:`Run` runs it in a folder of its own that looks like the repository (a link to each of its
  top-level entries, and ``.venv``: the running virtual environment), with sizes made small (``sub``
  replaces text, ``add`` appends words), after ``prep`` (the inputs it assumes: a killed run to resume,
  a map, a smaller copy of a sweep file); the commands of one ``group`` share a folder and run in table
  order.  It must exit 0 with no traceback, or with exactly the expected one-line error.
  :class:`Launch` runs a ``ros2 launch gridnav_ros train.launch.py ARG:=VALUE`` line as the venv's
  ``gridnav_launch`` with the same arguments (the ``launch`` CLI has no PyPI wheel), :class:`Node` a
  ``ros2 run gridnav_ros NODE ...`` line as the venv's console script ``NODE``: started, seen to come up,
  stopped with SIGINT, exit 0.  :class:`Snippet` runs a python block as a file.
- :class:`Covered` names the test that checks what cannot run here (the ros2 CLI, rosbag2, rviz2, a Ray
  cluster, the whole test suite) and why; the test must exist.  :class:`Same` points a command to one
  that runs it (its placeholder ``DIR`` filled in, or a run of the same code that another command
  makes); :class:`Synopsis` checks that the options of a synopsis are in the command's ``--help``.

A documented command without an entry, and an entry for a command the docs no longer show, both fail
(:func:`test_every_documented_command_has_one_entry`), so the docs and the table cannot drift apart.

The commands run two at a time (this is a 2-core machine), each with a timeout, a leased
ROS_DOMAIN_ID and localhost-only discovery.  Where torch or gymnasium are missing (the Jazzy venv)
exactly the commands that need them are skipped.
"""

from __future__ import annotations

import ast
import glob
import hashlib
import importlib.util
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import traceback
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Union

import pytest
import yaml

from gridnav_ros.nodes.domain import lease_domain

REPO = Path(__file__).resolve().parents[1]
THIS = Path(__file__).resolve()
DOC_FILES = ("README.md", *sorted(str(p.relative_to(REPO)) for p in (REPO / "docs").glob("*.md")))
PROGRAMS = ("gridnav", "gridnav_launch", "bash", "python", "python3", "pip", "ros2", "tensorboard", "rviz2",
            "colcon", "pytest")
WORKERS = 2                     # commands at a time: this is a 2-core machine
TAIL = 2500                     # characters of each output in a failure message
TRACEBACK = "Traceback (most recent call last)"
NOT_LINKED = (".git", "runs", "build", "install", "log", "__pycache__")     # the checkout's own state


# --------------------------------------------------------------------------- extraction

def _strip_comment(line: str) -> str:
    """``line`` without a shell comment (a ``#`` after whitespace, outside quotes)."""
    quote = None
    for i, ch in enumerate(line):
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or line[i - 1].isspace()):
            return line[:i].rstrip()
    return line.rstrip()


def _is_command(words: list[str]) -> bool:
    while words and re.fullmatch(r"[A-Z_][A-Z0-9_]*=\S*", words[0]):
        words = words[1:]
    return bool(words) and (words[0].startswith(".venv/bin/") or words[0] in PROGRAMS)


def _extract(text: str) -> tuple[list[tuple[str, int]], list[tuple[str, int]]]:
    """The (command, line) pairs of ``text``'s code blocks, and of its inline spans."""
    lines = text.splitlines()
    blocks, prose, i = [], [], 0
    while i < len(lines):
        m = re.match(r"^```(\w*)\s*$", lines[i])
        if not m:
            prose.append(lines[i])
            i += 1
            continue
        end = next(j for j in range(i + 1, len(lines)) if lines[j].startswith("```"))
        body = lines[i + 1:end]
        prose += [""] * (end - i + 1)
        if m.group(1) in ("bash", "sh"):
            command = ""
            for k, line in enumerate(body):
                part = _strip_comment(line)
                part = part.strip() if command else part
                if part.endswith("\\"):
                    command += part[:-1].rstrip() + " "
                    continue
                command += part
                if command.strip():
                    blocks.append((command.strip(), i + 2 + k))
                command = ""
        elif m.group(1) in ("python", "yaml"):
            blocks.append(("\n".join(body) + "\n", i + 2))
        i = end + 1
    text = "\n".join(prose)
    spans = [(" ".join(m.group(1).split()), text[:m.start()].count("\n") + 1)
             for m in re.finditer(r"(?<!`)`([^`\n]+(?:\n[^`\n]+)*)`(?!`)", text)]
    return blocks, [(s, n) for s, n in spans if _is_command(s.split())]


def _words(command: str) -> list[str]:
    words = command.split()
    if words and words[0].startswith(".venv/bin/"):
        words[0] = words[0][len(".venv/bin/"):]
    return words


def documented() -> dict[str, list[str]]:
    """Every command the docs show -> where ("README.md:82")."""
    blocks, spans = [], []
    for name in DOC_FILES:
        b, s = _extract((REPO / name).read_text())
        blocks += [(c, f"{name}:{n}") for c, n in b]
        spans += [(c, f"{name}:{n}") for c, n in s]
    commands = [c for c, _ in blocks] + [c for c, _ in spans]
    found: dict[str, list[str]] = {}
    for command, where in blocks:
        found.setdefault(command, []).append(where)
    for command, where in spans:
        words = _words(command)
        if any(other != command and _words(other)[:len(words)] == words for other in commands):
            continue        # it names another documented command
        found.setdefault(command, []).append(where)
    return found


DOCUMENTED = documented()
SWEEP_FILE = next(c for c in DOCUMENTED if c.startswith("base:"))      # docs/sweeps.md's sweep file


# --------------------------------------------------------------------------- what a check is

Expect = Union[int, tuple[int, str]]


@dataclass(frozen=True)
class Killed:
    """Prep: start ``command`` and SIGKILL it once ``file`` exists (a run killed after a checkpoint)."""

    command: str
    file: str
    env: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class SmokeSweep:
    """Prep: ``smoke/NAME.yaml``, config/sweeps/NAME.yaml with ``episodes`` per trial (and at most
    ``samples`` draws per grid point).
    """

    name: str
    episodes: int = 3
    samples: int = 2

    def __call__(self, folder: Path) -> None:
        data = yaml.safe_load((REPO / "config" / "sweeps" / f"{self.name}.yaml").read_text())
        data["base"]["episodes"] = self.episodes
        if "samples" in data:
            data["samples"] = min(data["samples"], self.samples)
        (folder / "smoke").mkdir(exist_ok=True)
        (folder / "smoke" / f"{self.name}.yaml").write_text(yaml.safe_dump(data, sort_keys=False))


@dataclass(frozen=True)
class Write:
    """Prep: a file of the given text."""

    path: str
    text: str

    def __call__(self, folder: Path) -> None:
        (folder / self.path).write_text(self.text)


def slam_map(folder: Path) -> None:
    """Prep: ``my_slam_map.yaml``, a map_server map of 0.05 m pixels (2 m x 2 m, a wall across half of it)."""
    side = 40
    pixels = bytearray([254] * side * side)
    for col in range(side // 2):
        pixels[(side // 2) * side + col] = 0
    (folder / "my_slam_map.pgm").write_bytes(f"P5\n{side} {side}\n255\n".encode() + bytes(pixels))
    (folder / "my_slam_map.yaml").write_text(
        "image: my_slam_map.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        f"occupied_thresh: 0.65\nfree_thresh: 0.196\nstart: [{side - 3}, 2]\ngoal: [2, 2]\n")


Prep = Union[str, Killed, Callable[[Path], None]]


@dataclass(frozen=True)
class Run:
    """Run the command at smoke size (see the module docstring).

    ``expect``: 0, or (status, the whole of stderr: one line).  ``needs``: modules without which it
    cannot run (skipped where missing).  ``missing``: {module: (status, line)}, the documented outcome
    where an optional module is not installed.  ``shows``: text its output must contain.
    ``creates``: paths (globs, in its folder) that must exist afterwards.  ``env``: more variables
    (``{folder}`` is its folder, ``{ray}`` a short temporary folder).  ``no_program``: skipped where this
    program is on PATH (the expected outcome is its absence's).
    """

    sub: Mapping[str, str] = field(default_factory=dict)
    add: str = ""
    prep: tuple[Prep, ...] = ()
    group: str = ""
    expect: Expect = 0
    needs: tuple[str, ...] = ()
    missing: Mapping[str, tuple[int, str]] = field(default_factory=dict)
    shows: str = ""
    creates: tuple[str, ...] = ()
    env: Mapping[str, str] = field(default_factory=dict)
    no_program: str = ""
    timeout: float = 120.0

    def smoke(self, text: str) -> str:
        for old, new in self.sub.items():
            assert old in text, f"the substitution {old!r} is not in the command {text!r}"
            text = text.replace(old, new)
        return f"{text} {self.add}" if self.add else text

    def shell(self, text: str, folder: Path) -> str:
        """The command line to run (in ``folder``)."""
        return self.smoke(text)


#: train.launch.py's arguments and the gridnav_launch flag each one is (use_rviz:=true is --rviz)
TRAIN_LAUNCH_FLAGS = {"config": "--config", "run_dir": "--out", "use_sim_time": "--use-sim-time",
                      "record": "--record", "use_rviz": "--rviz", "world": "--world", "episodes": "--episodes",
                      "algorithm": "--algo", "seed": "--seed", "robot": "--robot", "stepping": "--stepping"}
#: robot.launch.py's arguments: a gridnav_launch flag, or an agent_node parameter (--set agent_node.NAME=...)
ROBOT_LAUNCH_FLAGS = {"config": "--config", "episodes": "--episodes", "robot": "--robot", "record": "--record",
                      "use_rviz": "--rviz", "use_sim_time": "--use-sim-time", "policy": "agent_node.policy",
                      "mode": "agent_node.mode", "pose_topic": "agent_node.pose_topic",
                      "reset_mode": "agent_node.reset_mode"}
#: nav.launch.py's arguments (stage:=N is --world nav_stageN)
NAV_LAUNCH_FLAGS = {"config": "--config", "stage": "--world", "policy": "agent_node.policy", "mode": "agent_node.mode",
                    "episodes": "--episodes", "seed": "--seed", "run_dir": "--out", "use_sim_time": "--use-sim-time",
                    "record": "--record", "use_rviz": "--rviz", "stepping": "--stepping"}


def launcher_words(command: str) -> list[str]:
    """``ros2 launch gridnav_ros train.launch.py ARG:=VALUE ...`` as gridnav_launch's arguments."""
    words = shlex.split(command)
    assert words[:4] == ["ros2", "launch", "gridnav_ros", "train.launch.py"], command
    out = []
    for word in words[4:]:
        name, sep, value = word.partition(":=")
        assert sep and name in TRAIN_LAUNCH_FLAGS, f"{word!r} is not an argument of train.launch.py"
        flag = TRAIN_LAUNCH_FLAGS[name]
        if flag == "--rviz":
            out += [flag] if yaml.safe_load(value) else []
        else:
            out += [flag, value]
    return out


@dataclass(frozen=True)
class Launch(Run):
    """A ``ros2 launch gridnav_ros train.launch.py`` line, run as ``.venv/bin/gridnav_launch`` with the same
    arguments (``sub``/``add`` apply to the ros2 line).
    """

    needs: tuple[str, ...] = ("rclpy",)

    def shell(self, text: str, folder: Path) -> str:
        return shlex.join([".venv/bin/gridnav_launch", *launcher_words(self.smoke(text))])


@dataclass(frozen=True)
class Node(Run):
    """A ``ros2 run gridnav_ros NODE ARGS`` line, run as ``.venv/bin/NODE ARGS``: it must log a line that
    matches ``ready`` (it is up), then stop with exit 0 on SIGINT.
    """

    ready: str = ""
    needs: tuple[str, ...] = ("rclpy",)

    def shell(self, text: str, folder: Path) -> str:
        words = self.smoke(text).split(maxsplit=3)
        assert words[:2] == ["ros2", "run"] and words[2] == "gridnav_ros", text
        return f".venv/bin/{words[3]}"


@dataclass(frozen=True)
class Snippet(Run):
    """A python block, written to ``snippet.py`` (``sub`` applied) and run with the venv's python."""

    def shell(self, text: str, folder: Path) -> str:
        (folder / "snippet.py").write_text(self.smoke(text))
        return ".venv/bin/python snippet.py"


@dataclass(frozen=True)
class Covered:
    """Cannot run here; ``by`` (``test/FILE.py::test_name``) checks it instead, for the reason ``why``."""

    by: str
    why: str


@dataclass(frozen=True)
class Same:
    """Run by the documented command ``key``: ``why`` says how (what fills a placeholder, or what runs the same)."""

    key: str
    why: str


@dataclass(frozen=True)
class Synopsis:
    """A synopsis, not a command line: every ``--option`` in it is in the output of ``help`` (exit 0)."""

    help: str


Check = Union[Run, Covered, Same, Synopsis]


# --------------------------------------------------------------------------- the table

E2 = "--episodes 2"              # over ROS 2, and in the arena
E10 = "--episodes 10"            # a grid run to its first checkpoint (--checkpoint-every 10, the default)
EVAL = "--eval-episodes 1"       # arena and --env runs: one greedy evaluation episode, not 100
TORCH, GYM, RCLPY, RAY = ("torch",), ("gymnasium",), ("rclpy",), ("ray",)
TORCH_GYM = ("torch", "gymnasium")
STUDY = dict(add="--smoke", timeout=300.0)     # a study without torch leaves its torch parts out
BENCH_TMP = {"TMPDIR": "{folder}/tmp"}         # a bench's temporary folder, in its own folder
#: the bench's "all" is three studies here: `gridnav experiment run all --workers 2` runs every study (smoke size)
BENCH_FEW = {"--studies all": "--studies s000_cliff s001_grid4 s003_maps"}
RAY_TMP = {"RAY_TMPDIR": "{ray}"}              # Ray's session files: a short path (for its sockets), removed after
MAKE_TMP = "mkdir -p tmp"
RVIZ_ERROR = ("gridnav_launch: error: --rviz: rviz2 is not on PATH (source a ROS 2 install that has RViz, "
              "or run ros2 launch gridnav_ros train.launch.py use_rviz:=true)")
PLAY_HEADLESS = ("gridnav: error: render_mode 'human' (gridnav play --render) opens a window and this machine has no "
                 "display (DISPLAY is not set): use rgb_array frames (gridnav play --video FILE.gif)")
RESUME_DYNA = "runs/maze25-dyna_q-s1-20261217-120000"
RESUME_PPO = "runs/grid4-ppo-s1-20261217-120000"
ROS_CLI = "the ros2 CLI has no PyPI wheel"
PARAM_TOOLS = "test/test_ros_tools.py::test_descriptors_changes_and_a_dump_that_round_trips"
RAY_CLUSTER = "test/test_ray.py::test_a_sweep_on_a_two_node_cluster_gives_the_local_results"
NAV_ROBOT = "test/test_ros_nav_robot.py::test_a_headless_dqn_drives_a_standin_burger_to_its_goals"
NAV_SIM_REALTIME = "test/test_ros_nav.py::test_a_realtime_sim_node_is_a_robot_the_realtime_agent_drives"
ROBOT_SWAP = "test/test_ros_robot_swap.py::test_the_documented_command_drives_maze25_policies_on_a_noisy_unicycle"
BAG_READ = "test/test_ros_bag.py::test_launcher_records_the_run"
COLCON = "test/test_ros_install.py::test_colcon_layout"
LAUNCH_ARGS = "test/test_docs_commands.py::test_launch_files_take_the_launchers_arguments"
SUITE = "test/test_docs_commands.py::test_ci_runs_the_documented_test_commands"
PARAMS_NAMED = "test/test_docs_commands.py::test_ros2_param_commands_name_real_parameters"
RAY_PINS = "test/test_runmany.py::test_the_ray_extra_pins_what_requirements_ray_pins"

CHECKS: dict[str, Check] = {
    # ---------------------------------------------------------------- README.md
    "bash scripts/run.sh": Run(add=E2, needs=RCLPY, timeout=180.0),
    "bash scripts/test.sh": Covered(SUITE, "the whole suite, this file included; CI runs exactly it (.ci/run)"),
    "ros2 launch gridnav_ros train.launch.py": Launch(add="episodes:=2"),
    "ros2 launch gridnav_ros train.launch.py world:=grid4 episodes:=50 run_dir:=runs/g4":
        Launch(sub={"episodes:=50": "episodes:=2"}, creates=("runs/g4/summary.json",)),
    "ros2 run gridnav_ros sim_node --ros-args --params-file config/train.yaml":
        Node(ready=r"\[sim_node\]: world maze25 "),
    "ros2 topic echo /episode_stats": Covered(
        "test/test_ros_train.py::test_stats_topic_and_trainer_files",
        f"{ROS_CLI}; a probe subscribes to /episode_stats as ros2 topic echo does"),
    ".venv/bin/gridnav_launch --config config/train.yaml --world grid4 --episodes 50":
        Run(sub={"--episodes 50": E2}, needs=RCLPY),
    ".venv/bin/gridnav train --world maze25 --algo dyna_q --planning-steps 100 --episodes 1000 --seed 1":
        Run(sub={"--episodes 1000": E10}),
    ".venv/bin/gridnav train --world cliff --algo sarsa --alpha 0.5 --epsilon 0.1 --epsilon-schedule constant":
        Run(add=E10),
    ".venv/bin/gridnav train --world frozenlake4 --algo q_learning --gamma 0.99 --json":
        Run(add=E10, shows='"world":"frozenlake4"'),
    ".venv/bin/gridnav train --config config/train.yaml --episodes 200": Run(sub={"--episodes 200": E10}),
    ".venv/bin/gridnav train --world my_slam_map.yaml --cell-size 0.25 --robot-radius 0.1":
        Run(add=E10, prep=(slam_map,)),
    f".venv/bin/gridnav train --resume {RESUME_DYNA}": Run(
        prep=(Killed(".venv/bin/gridnav train --world maze25 --algo dyna_q --planning-steps 100 --episodes 1000 "
                     f"--seed 1 --checkpoint-every 1 --no-plot --out {RESUME_DYNA}",
                     f"{RESUME_DYNA}/checkpoint.npz", {"GRIDNAV_KERNEL": "python"}),),
        creates=(f"{RESUME_DYNA}/summary.json",)),
    ".venv/bin/gridnav train --world grid4 --algo ppo --pg-preset grid --episodes 60":
        Run(sub={"--episodes 60": E10}, needs=TORCH),
    ".venv/bin/gridnav train --env CartPole-v1 --algo ppo --pg-preset cartpole --episodes 100000":
        Run(sub={"--episodes 100000": E10}, add=EVAL, needs=TORCH_GYM),
    ".venv/bin/gridnav worlds": Run(shows="ssmr_maze25"),
    ".venv/bin/gridnav train --world maze25 --algo dyna_q --episodes 100 --seed 1 --out runs/maze25-dyna":
        Run(group="play", creates=("runs/maze25-dyna/q_table.npz",)),
    ".venv/bin/gridnav play runs/maze25-dyna --video maze25.gif": Run(
        group="play", creates=("maze25.gif",), needs=("imageio",), shows="maze25 / dyna_q: 3 greedy episodes"),
    ".venv/bin/gridnav play runs/maze25-dyna --episodes 10 --seed 5 --json": Run(group="play", shows='"seed":5'),
    ".venv/bin/gridnav play runs/maze25-dyna/q_table.npz --world maze25 --algo dyna_q --random-start --video "
    "maze25.mp4": Run(group="play", creates=("maze25.mp4",), needs=("imageio_ffmpeg",)),
    ".venv/bin/gridnav play runs/maze25-dyna --render": Run(group="play", env={"DISPLAY": "", "WAYLAND_DISPLAY": ""},
                                                            expect=(2, PLAY_HEADLESS)),
    ".venv/bin/gridnav train --world arena --obs scan --algo dqn --episodes 6000":
        Run(sub={"--episodes 6000": E2}, add=EVAL, needs=TORCH),
    ".venv/bin/gridnav train --world arena_random --obs state --algo dqn --envs 16":
        Run(sub={"--envs 16": "--envs 2"}, add=f"{E2} {EVAL}", needs=TORCH),
    ".venv/bin/gridnav train --world arena --obs pixels --algo dqn --dqn-preset seed004 --dqn buffer_size=200000":
        Run(sub={"buffer_size=200000": "buffer_size=1000"}, add=f"--episodes 1 {EVAL}", needs=TORCH),
    ".venv/bin/gridnav train --world arena --obs scan --algo ppo --envs 32 --episodes 20000 --arena time_feature=true "
    "--arena beams=64 --arena stack=3 --arena max_range=100 --arena action_noise=0.05":
        Run(sub={"--envs 32 --episodes 20000": "--envs 2 --episodes 2"}, add=EVAL, needs=TORCH),
    ".venv/bin/gridnav experiment run s004_avoidance": Run(**STUDY),
    ".venv/bin/gridnav_launch --config config/arena.yaml": Run(add=E2, needs=TORCH + RCLPY),
    ".venv/bin/gridnav train --world grid4 --algo reinforce --pg-preset grid": Run(add=E10, needs=TORCH),
    ".venv/bin/gridnav train --world grid20 --algo actor_critic --pg network=tabular --pg lr=0.1": Run(add=E10),
    ".venv/bin/gridnav train --env CartPole-v1 --algo a2c --pg-preset cartpole --pg total_steps=200000":
        Run(sub={"total_steps=200000": "total_steps=500"}, add=f"{E10} {EVAL}", needs=TORCH_GYM),
    ".venv/bin/gridnav train --env Pendulum-v1 --algo ppo --pg-preset pendulum --pg total_steps=200000":
        Run(sub={"total_steps=200000": "total_steps=400"}, add=f"{E10} {EVAL}", needs=TORCH_GYM),
    ".venv/bin/gridnav train --env Pendulum-v1 --algo td3 --pg-preset pendulum --pg total_steps=20000":
        Run(sub={"total_steps=20000": "total_steps=400 --pg learning_starts=100 --pg hidden=[16]"},
            add=f"{E10} {EVAL}", needs=TORCH_GYM),
    ".venv/bin/gridnav train --env gridnav/NavStage1Continuous-v0 --algo sac --pg total_steps=50000":
        Run(sub={"total_steps=50000": "total_steps=300 --pg learning_starts=100 --pg hidden=[16]"},
            add=f"{E10} {EVAL}", needs=TORCH_GYM),
    ".venv/bin/gridnav train --world arena_random --obs scan --algo ppo --envs 16 --episodes 3000":
        Run(sub={"--envs 16 --episodes 3000": "--envs 2 --episodes 2"}, add=EVAL, needs=TORCH),
    ".venv/bin/gridnav train --world arena --obs state --algo ppo --pg action=gaussian":
        Run(add=f"{E2} {EVAL}", needs=TORCH),
    next(c for c in DOCUMENTED if c.startswith("import gymnasium as gym")): Snippet(needs=GYM),
    next(c for c in DOCUMENTED if c.startswith("from gridnav_ros.core.worlds.gym_env import")): Snippet(needs=GYM),
    ".venv/bin/gridnav experiment list": Run(shows="s003_table43"),
    ".venv/bin/gridnav experiment run s003_table43": Run(**STUDY),
    ".venv/bin/gridnav experiment run all --workers 2": Run(**STUDY),
    ".venv/bin/python bench/bench_tabular.py --seeds 5": Run(sub={"--seeds 5": "--seeds 1"}, add="--episodes 3"),
    ".venv/bin/python bench/tabular_seeds.py --peer q_init=0": Run(add="--seeds 1 --set episodes=2 --peer episodes=2"),
    ".venv/bin/python bench/tabular_seeds.py --set planning=sequential --peer planning=sequential --peer q_init=0":
        Run(add="--seeds 1 --set episodes=2 --peer episodes=2 --worlds maze25"),
    ".venv/bin/python bench/tabular_seeds.py --algo sarsa --peer alpha=0.8 --peer epsilon_min=0.01 --peer q_init=0":
        Run(add="--seeds 1 --set episodes=2 --peer episodes=2 --worlds maze25"),
    ".venv/bin/python bench/bench_ros_loop.py": Run(add="--episodes 2 --dyna-episodes 2 --raw-n 100", needs=RCLPY,
                                                    timeout=240.0),
    ".venv/bin/python bench/bench_dqn.py --quick": Run(   # the smallest world: 2 episodes per preset
        add="--world grid4 --episodes-default 2 --episodes-thesis 2 --actors 1 --actor-episodes 1", needs=TORCH),
    ".venv/bin/python bench/arena_fps.py": Run(add="--seconds 0.01 --repeats 1 --ks 1"),
    ".venv/bin/python bench/nav_stage3_bound.py": Run(add="--phases 2 --bearings 4"),
    ".venv/bin/python bench/nav_fps.py --ks 1,64,1024": Run(
        sub={"1,64,1024": "1,2"}, add="--seconds 0.01 --repeats 1 --stages 2"),
    ".venv/bin/python bench/arena_learning.py --minutes 30": Run(
        sub={"--minutes 30": "--minutes 0.02"}, add="--eval-every 0.01 --eval-episodes 1 --envs 2", needs=TORCH),
    ".venv/bin/python bench/arena_actors.py": Run(add="--envs 1 --workers 1 --episodes 2 --repeats 1", needs=TORCH),
    ".venv/bin/pip install -r bench/requirements-bench.txt": Covered(
        "test/test_docs_commands.py::test_the_bench_requirements_pin_sb3_and_numba",
        "installs into the venv; the file it names exists and pins what the line says (SB3 and numba)"),
    ".venv/bin/python bench/bench_kernel.py": Run(
        add="--episodes 3 --python-episodes 1 --repeat 1 --rounds 1 --processes 1",
        missing={"numba": (1, "numba is not installed (pip install -r bench/requirements-bench.txt): "
                              "no textbook row")}),
    ".venv/bin/python bench/bench_pg.py": Run(
        add="--tasks cartpole-ppo --seeds 1 --cap 500", needs=TORCH,
        missing={"stable_baselines3": (2, "bench_pg: stable-baselines3 is not installed here "
                                          "(pip install -r bench/requirements-bench.txt)")}),
    ".venv/bin/python bench/sb3_make_vec_env.py": Run(
        add="--steps 64 --eval-episodes 1 --envs gridnav/Grid4-v0 gridnav/ArenaScan-v0", needs=TORCH_GYM,
        missing={"stable_baselines3": (2, "sb3_make_vec_env: stable-baselines3 is not installed here "
                                          "(pip install -r bench/requirements-bench.txt)")}),
    ".venv/bin/python bench/bench_actor_critic.py": Run(add="--seeds 1 --episodes 3"),
    ".venv/bin/python bench/bench_viz.py": Run(add="--episodes 2 --rounds 1", needs=RCLPY, timeout=180.0),
    "bash scripts/run.sh --episodes 50 --algo q_learning --world grid4":
        Run(sub={"--episodes 50": E2}, needs=RCLPY, timeout=180.0),
    "gridnav train --env FrozenLake-v1 --algo q_learning --gamma 0.99": Run(add=f"{E10} {EVAL}", needs=GYM),
    "gridnav train --env CliffWalking-v1 --algo q_learning": Run(add=f"{E10} {EVAL}", needs=GYM),
    "gridnav train --env Taxi-v4 --algo q_learning": Run(add=f"{E10} {EVAL}", needs=GYM),
    "gridnav train --env CartPole-v1 --algo dqn": Run(add=f"{E10} {EVAL}", needs=TORCH_GYM),
    "pip install -r requirements-ray.txt": Covered(RAY_PINS, "installs into the venv; the file pins ray[tune]==2.60.*"),
    "gridnav_launch --rviz": Run(add=E2, expect=(2, RVIZ_ERROR), no_program="rviz2", needs=RCLPY),
    "gridnav_launch --record runs/g4-bag": Run(add=E2, needs=RCLPY, creates=("runs/g4-bag/metadata.yaml",)),
    "ros2 bag info": Covered(BAG_READ, "rosbag2 has no PyPI wheel; the bag's metadata.yaml (version 9, mcap, "
                                       "offered QoS) is read back as rosbag2 reads it"),
    "gridnav train --tensorboard DIR": Same(".venv/bin/gridnav train --world grid4 --algo q_learning --episodes 200 "
                                            "--tensorboard runs/tb", "DIR: runs/tb"),
    "tensorboard --logdir DIR": Same("tensorboard --logdir runs/tb", "DIR: runs/tb"),
    "gridnav compare RUN_DIR... [--by algo|seed|world|KEY] [--metric return|steps|success|...]":
        Synopsis("gridnav compare --help"),
    'python -c "import numpy"': Run(),
    "gridnav train --no-plot": Run(add=E10),
    # ---------------------------------------------------------------- docs/compare.md
    "gridnav train --world grid4 --algo sarsa --episodes 200 --seed 1 --out runs/g4/sarsa-s1":
        Run(sub={"--episodes 200": E10}, group="compare"),
    "gridnav train --world grid4 --algo q_learning --episodes 200 --seed 1 --out runs/g4/q-s1":
        Run(sub={"--episodes 200": E10}, group="compare"),
    "gridnav compare runs/g4": Run(group="compare", creates=("compare.md", "compare.png")),
    "gridnav compare runs/g4 > table.md": Run(group="compare", creates=("table.md",)),
    "gridnav compare runs/g4/sarsa-s* --by seed --metric steps --window 1 --out runs/g4/cmp":
        Run(group="compare", creates=("runs/g4/cmp/compare.csv",)),
    "gridnav compare runs/sweeps/alpha --by alpha": Run(
        group="compare", prep=(SmokeSweep("learning_rate"),
                               "gridnav sweep smoke/learning_rate.yaml --out runs/sweeps/alpha --no-progress")),
    "gridnav compare runs/ --by algo,planning_steps --no-plot": Run(group="compare"),
    # ---------------------------------------------------------------- docs/nav.md
    ".venv/bin/gridnav train --env gridnav/NavStage1-v0 --algo dqn --episodes 400 --out runs/nav1": Run(
        group="nav", sub={"--episodes 400": E2}, add=EVAL, needs=TORCH_GYM, creates=("runs/nav1/policy.pt",)),
    ".venv/bin/gridnav train --env gridnav/NavStage2-v0 --algo ppo --episodes 1000000 --total-timesteps 1000000 "
    "--pg envs=16 --pg batch_size=256 --pg lr_schedule=linear --pg total_steps=1000000 --out runs/nav2": Run(
        sub={"--total-timesteps 1000000": "--total-timesteps 4096"}, add=EVAL, needs=TORCH_GYM,
        creates=("runs/nav2/policy.pt",)),
    ".venv/bin/gridnav play runs/nav1 --episodes 100 --json": Run(
        group="nav", sub={"--episodes 100": "--episodes 2"}, needs=TORCH_GYM, shows='"success_rate"'),
    next(c for c in DOCUMENTED if c.startswith("from gridnav_ros.core.nav.config import")): Snippet(needs=GYM),
    # ---------------------------------------------------------------- docs/policy_gradient.md
    ".venv/bin/gridnav train --world maze25 --algo actor_critic --pg network=tabular --pg lr=0.1": Run(add=E10),
    f".venv/bin/gridnav train --resume {RESUME_PPO}": Run(
        prep=(Killed(".venv/bin/gridnav train --world grid4 --algo ppo --pg-preset grid --episodes 60 --seed 1 "
                     f"--checkpoint-every 1 --no-plot --out {RESUME_PPO}", f"{RESUME_PPO}/checkpoint.pt"),),
        creates=(f"{RESUME_PPO}/summary.json",), needs=TORCH),
    # ---------------------------------------------------------------- docs/recording.md
    ".venv/bin/gridnav_launch --world grid4 --episodes 20 --algo q_learning --record runs/g4-bag":
        Run(sub={"--episodes 20": E2}, group="bag", needs=RCLPY),
    ".venv/bin/gridnav bag summary runs/g4-bag":
        Run(group="bag", needs=RCLPY, shows="episodes on /episode_stats: 2", creates=("runs/g4-bag/curves.png",)),
    "ros2 launch gridnav_ros train.launch.py world:=grid4 episodes:=20 record:=runs/g4-bag":
        Launch(sub={"episodes:=20": "episodes:=2"}, creates=("runs/g4-bag/metadata.yaml",)),
    "ros2 launch gridnav_ros robot.launch.py policy:=q.npz record:=runs/robot-bag": Covered(
        ROBOT_SWAP, "it drives a real robot: agent_node from config/robot.yaml with a policy drives a stand-in "
                    "robot there; test_launch_files_take_the_launchers_arguments checks the launch arguments, "
                    "test_ros_bag.py the recorder"),
    "ros2 run gridnav_ros recorder_node --ros-args -p bag:=runs/my-bag":
        Node(ready=r"\[recorder_node\]: recording to ", creates=("runs/my-bag/metadata.yaml",)),
    "ros2 bag record -s mcap -o runs/g4-bag /episode_stats /odom /cmd_vel /map /goal_pose /policy_markers "
    "/value_map /greedy_path /trajectory": Covered(
        "test/test_docs_commands.py::test_ros2_bag_record_records_the_recorders_topics",
        "rosbag2 has no PyPI wheel; the topics are recorder_node's (test_ros_bag.py records and reads them)"),
    "ros2 bag play": Covered(BAG_READ, "rosbag2 has no PyPI wheel; the latched topics' offered QoS that play "
                                       "replays them with is checked in the bag's metadata"),
    "ros2 bag record --use-sim-time": Covered(
        PARAM_TOOLS, "rosbag2's flag, named to compare: the recorder's equivalent is rclpy's use_sim_time, "
                     "set like any node's (ros2 param set use_sim_time is checked there)"),
    "gridnav train --help": Run(),
    "gridnav_launch --record DIR": Same("gridnav_launch --record runs/g4-bag", "DIR: runs/g4-bag"),
    "gridnav bag summary DIR": Same(".venv/bin/gridnav bag summary runs/g4-bag", "DIR: runs/g4-bag"),
    # ---------------------------------------------------------------- docs/ros.md
    "python -m gridnav_ros.launcher --config config/train.yaml": Run(add=E2, needs=RCLPY),
    "python -m gridnav_ros.launcher --world grid4 --episodes 50 --algo q_learning --seed 3 --out runs/q3":
        Run(sub={"--episodes 50": E2}, needs=RCLPY, creates=("runs/q3/q_table.npz",)),
    "python -m gridnav_ros.launcher --robot ssmr --world ssmr_maze25 --set agent_node.alpha=0.5":
        Run(add=E2, needs=RCLPY),
    "ros2 launch gridnav_ros train.launch.py world:=grid4 episodes:=50 algorithm:=q_learning run_dir:=runs/q":
        Launch(sub={"episodes:=50": "episodes:=2"}, creates=("runs/q/q_table.npz",)),
    "ros2 launch gridnav_ros train.launch.py config:=my.yaml use_sim_time:=false":   # my.yaml: config/train.yaml
        Launch(add="episodes:=2", prep=("cp config/train.yaml my.yaml",)),
    "ros2 param describe /sim_node control_period": Covered(PARAM_TOOLS, f"{ROS_CLI}; the node's "
                                                                         "describe_parameters service is called"),
    "ros2 param set /sim_node max_linear_speed 0.3": Covered(PARAM_TOOLS, f"{ROS_CLI}; set_parameters is called "
                                                                          "(max_linear_speed 0.5 there)"),
    "ros2 param get": Covered(PARAM_TOOLS, f"{ROS_CLI}; get_parameters is called (the dump of unset arena_* "
                                           "parameters is fed back too)"),
    "ros2 param dump /sim_node > sim.yaml": Covered(PARAM_TOOLS, f"{ROS_CLI}; the dump is written as ros2 param "
                                                                 "dump writes it and fed back with --params-file"),
    'ros2 topic pub --once /cmd_vel geometry_msgs/msg/TwistStamped "{twist: {linear: {x: -0.16}}}"': Covered(
        "test/test_ros_sim.py::test_realtime_held_command_then_timeout",
        f"{ROS_CLI}; a TwistStamped with a zero stamp, as ros2 topic pub sends it, moves the sim"),
    'ros2 topic pub --once /cmd_vel geometry_msgs/msg/Twist "{linear: {y: 0.16}}"': Covered(
        "test/test_ros_tools.py::test_sim_takes_the_cmd_vel_type_its_publishers_use_and_an_agent_says_what_it_"
        "waits_for", f"{ROS_CLI}; on maze25 (sim_node's default world) a Twist of linear.y 0.16 moves the robot "
                     "one cell up and one of linear.x -0.16 one cell left"),
    "ros2 run gridnav_ros sim_node --ros-args -p world:=arena": Node(ready=r"\[sim_node\]: world arena "),
    "ros2 run gridnav_ros sim_node --ros-args -p world:=nav_stage1 -p seed:=10001":
        Node(ready=r"\[sim_node\]: world nav_stage1 "),
    "ros2 run gridnav_ros agent_node --ros-args -p world:=nav_stage1 -p mode:=eval -p policy:=runs/nav1 -p "
    "episodes:=100": Covered("test/test_ros_nav.py::test_lockstep_nav_eval_is_the_headless_evaluation",
                             "it needs a trained run folder: a smoke-size one is trained there and driven over ROS"),
    "ros2 run gridnav_ros agent_node --ros-args -p world:=nav_stage1 -p mode:=eval -p policy:=runs/nav1 -p "
    "stepping:=realtime -p reset_service:=\"''\" -p map_frame:=wheel_odom -p episodes:=20": Covered(
        NAV_ROBOT, "it drives a robot: test/ros_nav_campaign.py starts agent_node with these parameters (a smoke-size "
        "run folder, 3 goals) on the stand-in burger"),
    "ros2 run gridnav_ros sim_node --ros-args -p world:=nav_stage1 -p stepping:=realtime -p seed:=3":
        Node(ready=r"\[sim_node\]: world nav_stage1 .*, realtime, "),
    "ros2 run gridnav_ros agent_node --ros-args -p world:=nav_stage1 -p mode:=eval -p policy:=runs/nav1 -p "
    "stepping:=realtime -p reset_service:=\"''\" -p episodes:=20": Covered(
        NAV_SIM_REALTIME, "it needs a trained run folder: a smoke-size one is trained there and drives the realtime "
        "sim_node above with these parameters (3 goals)"),
    "ros2 launch gridnav_ros nav.launch.py stage:=1 policy:=runs/nav1 stepping:=realtime episodes:=20": Covered(
        NAV_SIM_REALTIME, f"{ROS_CLI}: the launch file starts these two nodes with these parameters (its stepping "
        "argument: realtime for both, mode eval and reset_service '' for the agent)"),
    "ros2 launch gridnav_ros nav.launch.py stage:=4": Covered(
        "test/test_ros_nav.py::test_lockstep_nav_training_is_the_headless_training",
        f"{ROS_CLI}: gridnav_launch --config config/nav.yaml runs the same nodes and parameter merge there (smoke "
        "size); test_launch_files_take_the_launchers_arguments checks the launch arguments"),
    "ros2 launch gridnav_ros nav.launch.py stage:=1 policy:=runs/nav1 episodes:=100 seed:=10001": Covered(
        "test/test_ros_nav.py::test_lockstep_nav_eval_is_the_headless_evaluation",
        f"{ROS_CLI}: the same nodes evaluate a smoke-size run folder there"),
    ".venv/bin/gridnav_launch --config config/nav.yaml --world nav_stage1 --episodes 400 --out runs/nav1-ros": Run(
        group="navros", sub={"--episodes 400": E2}, add="--set agent_node.max_steps=20", needs=TORCH_GYM + RCLPY,
        creates=("runs/nav1-ros/policy.pt",)),
    ".venv/bin/gridnav play runs/nav1-ros --episodes 100 --json": Run(
        group="navros", sub={"--episodes 100": "--episodes 2"}, needs=TORCH_GYM, shows='"success_rate"'),
    ".venv/bin/python bench/nav_robot.py --goals 20": Covered(
        NAV_ROBOT, "20 goals in real time (minutes): the test drives 3 with its code (test/ros_nav_campaign.py)"),
    "python -m gridnav_ros.launcher --config config/arena.yaml --episodes 50":
        Run(sub={"--episodes 50": E2}, needs=TORCH + RCLPY),
    "gridnav train --config config/robot.yaml --episodes 300 --out runs/robot":
        Run(sub={"--episodes 300": E10}, group="robot"),
    "ros2 run gridnav_ros agent_node --ros-args --params-file config/robot.yaml -p policy:=runs/robot/q_table.npz":
        Node(group="robot", ready=r"\[agent_node\]: dyna_q \(eval\)"),
    "ros2 launch gridnav_ros robot.launch.py policy:=runs/robot/q_table.npz": Covered(
        ROBOT_SWAP, "it drives a real robot: agent_node from config/robot.yaml with a policy drives a stand-in "
                    "robot there; test_launch_files_take_the_launchers_arguments checks the launch arguments"),
    "colcon build": Covered(COLCON, "a ROS 2 workspace build (colcon-core and colcon-ros from PyPI)"),
    "rviz2 -d FILE": Covered(COLCON, "rviz2 has no PyPI wheel; the layout is installed to "
                                     "share/gridnav_ros/rviz/gridnav.rviz (test_ros_bag.py starts a stand-in rviz2 "
                                     "with it)"),
    "ros2 launch gridnav_ros train.launch.py --show-args": Covered(LAUNCH_ARGS, f"{ROS_CLI}; the launch file's "
                                                                                "arguments are the ones listed"),
    "gridnav train --world arena --obs scan --algo dqn --envs 1": Run(add=f"{E2} {EVAL}", needs=TORCH),
    "gridnav train --resume RUN_DIR": Same(f".venv/bin/gridnav train --resume {RESUME_DYNA}",
                                           f"RUN_DIR: {RESUME_DYNA}"),
    "gridnav train --robot ssmr": Run(add=E10),
    "gridnav train --world MAP.yaml --cell-size 0.25 --robot-radius 0.1": Same(
        ".venv/bin/gridnav train --world my_slam_map.yaml --cell-size 0.25 --robot-radius 0.1",
        "MAP.yaml: my_slam_map.yaml"),
    "gridnav train --config params.yaml": Run(add=E10, prep=("cp config/train.yaml params.yaml",)),
    "python -m gridnav_ros.nodes.params": Run(shows="### agent_node"),
    "PYTHONPATH=. python bench/bench_ros_loop.py": Same(".venv/bin/python bench/bench_ros_loop.py",
                                                        "the same bench, which puts the checkout on sys.path "
                                                        "itself"),
    "pytest test/test_ros_*.py": Covered(SUITE, "scripts/test.sh runs the ROS tests so, on Jazzy"),
    # ---------------------------------------------------------------- docs/rviz.md
    "rviz2 -d $(ros2 pkg prefix gridnav_ros)/share/gridnav_ros/rviz/gridnav.rviz": Covered(
        COLCON, "rviz2 and ros2 have no PyPI wheel; the colcon install has share/gridnav_ros/rviz/gridnav.rviz"),
    "ros2 launch gridnav_ros train.launch.py use_rviz:=true":
        Launch(add="episodes:=2", expect=(2, RVIZ_ERROR), no_program="rviz2"),
    "ros2 param set /agent_node visualize false": Covered(PARAMS_NAMED, f"{ROS_CLI}; visualize is a settable "
                                                                        "agent_node parameter (test_ros_tools.py "
                                                                        "sets one as ros2 param set does)"),
    # ---------------------------------------------------------------- docs/sweeps.md
    "gridnav sweep config/sweeps/learning_rate.yaml": Run(
        sub={"config/sweeps/": "smoke/"}, prep=(SmokeSweep("learning_rate"),), creates=("runs/sweeps/*/results.md",)),
    "gridnav sweep config/sweeps/planning_steps.yaml --workers 2 --out runs/sweeps/planning":
        Run(sub={"config/sweeps/": "smoke/"}, prep=(SmokeSweep("planning_steps", episodes=15),), group="planning",
            creates=("runs/sweeps/planning/best.yaml",)),
    "gridnav train --config SWEEP/best.yaml": Run(sub={"SWEEP": "runs/sweeps/planning"}, group="planning"),
    "gridnav sweep config/sweeps/random_search.yaml --samples 32 --seed 3":
        Run(sub={"config/sweeps/": "smoke/", "--samples 32": "--samples 2"}, prep=(SmokeSweep("random_search"),)),
    "gridnav sweep config/sweeps/random_search.yaml --engine ray --asha --grace-period 20":
        Run(sub={"config/sweeps/": "smoke/", "--grace-period 20": "--grace-period 1"},
            prep=(SmokeSweep("random_search"),), env=RAY_TMP, needs=RAY, timeout=300.0),
    "gridnav sweep space.yaml --engine ray --address auto": Covered(
        RAY_CLUSTER, "needs a Ray cluster; a sweep runs there on a two-node cluster by its --address"),
    "gridnav sweep space.yaml --dry-run": Run(prep=(Write("space.yaml", SWEEP_FILE),), shows="trial"),
    SWEEP_FILE: Same("gridnav sweep space.yaml --dry-run", "this file is its space.yaml"),
    "gridnav experiment run all": Same(".venv/bin/gridnav experiment run all --workers 2",
                                       "the same local pool, at its default --workers (the core count)"),
    "gridnav experiment run all --workers 1": Same(
        ".venv/bin/python bench/bench_sweep.py --studies all --exclude s004_avoidance --workers 2",
        "its serial phase is this run's (run_all in this process, checked here on three studies: every study "
        "runs in `gridnav experiment run all --workers 2`, s004_avoidance also in `... run s004_avoidance`)"),
    "gridnav experiment run all --exclude s004_avoidance --workers 2": Same(
        ".venv/bin/python bench/bench_sweep.py --studies all --exclude s004_avoidance --workers 2",
        "its pooled phase is this run's: run_all on a local pool of 2 workers (checked here on three studies)"),
    "gridnav experiment run s000_cliff s003_maps --workers 2": Run(add="--smoke", timeout=300.0),
    "gridnav experiment run all --engine ray --address auto": Covered(
        RAY_CLUSTER, "needs a Ray cluster; the engine runs tasks there by its --address (a sweep's trials)"),
    ".venv/bin/python bench/bench_sweep.py --studies all --exclude s004_avoidance --workers 2":
        Run(sub=BENCH_FEW, add="--smoke", group="bench-sweep", prep=(MAKE_TMP,), env=BENCH_TMP, timeout=300.0),
    ".venv/bin/python bench/bench_sweep.py --studies all --exclude s004_avoidance --workers 2 "
    "--serial-from /tmp/bench-sweep-XXXX --longest-first":       # the folder the command before printed
        Run(sub={**BENCH_FEW, "/tmp/bench-sweep-XXXX": "$(ls -d tmp/bench-sweep-*)"}, add="--smoke",
            group="bench-sweep",
            env=BENCH_TMP, timeout=300.0),
    ".venv/bin/python bench/bench_sweep.py --studies s000_learning_rate s000_discount s000_random_vs_q s003_planning "
    "s003_random_start s000_cliff --workers 2": Run(add="--smoke", prep=(MAKE_TMP,), env=BENCH_TMP, timeout=300.0),
    ".venv/bin/python bench/bench_sweep.py --sweep config/sweeps/planning_steps.yaml --workers 2 --ray":
        Run(sub={"config/sweeps/": "smoke/"}, prep=(SmokeSweep("planning_steps", episodes=15), MAKE_TMP),
            env={**BENCH_TMP, **RAY_TMP},
            needs=RAY, timeout=300.0),
    ".venv/bin/python -m pytest -q test/test_ray.py --durations=3": Covered(
        SUITE, "the Ray tests: scripts/test.sh runs them after the suite"),
    "gridnav experiment --engine local|ray": Synopsis("gridnav experiment --help"),
    "pip install -e .[ray]": Covered(RAY_PINS, "installs into the venv; setup.py's ray extra pins what "
                                               "requirements-ray.txt pins"),
    "gridnav experiment run ... --engine local|ray": Synopsis("gridnav experiment --help"),
    "pytest -q test/test_ray.py": Covered(SUITE, "scripts/test.sh runs it after the suite"),
    "gridnav sweep ... --engine ray --asha --grace-period 5 --reduction-factor 2 --workers 2":
        Synopsis("gridnav sweep --help"),
    # ---------------------------------------------------------------- docs/tensorboard.md
    ".venv/bin/gridnav train --world grid4 --algo q_learning --episodes 200 --tensorboard runs/tb":
        Run(sub={"--episodes 200": E10}, group="tensorboard"),
    ".venv/bin/gridnav train --world grid4 --algo ppo --pg-preset grid --episodes 200 --tensorboard runs/tb":
        Run(sub={"--episodes 200": E10}, group="tensorboard", needs=TORCH),
    ".venv/bin/gridnav_launch --config config/train.yaml --set trainer_node.tensorboard=runs/tb":
        Run(add=E2, group="tensorboard", needs=RCLPY),
    "tensorboard --logdir runs/tb":     # the server is not started: --inspect reads the folder as it would
        Run(add="--inspect", group="tensorboard", shows="rollout/ep_rew_mean"),
}


# --------------------------------------------------------------------------- running them

@dataclass
class Outcome:
    command: str = ""
    status: int | None = None
    stdout: str = ""
    stderr: str = ""
    problem: str = ""
    skipped: str = ""
    seconds: float = 0.0


def _missing(modules) -> list[str]:
    return [m for m in modules if importlib.util.find_spec(m) is None]


def _stamp() -> str:
    """What scripts/setup_env.sh would write into the venv's stamp for this checkout (nothing to install)."""
    reqs = ["requirements.txt"] + ([] if os.environ.get("ROS_DISTRO") else ["requirements-ros-kilted.txt"])
    return hashlib.sha256(b"".join((REPO / r).read_bytes() for r in reqs + ["setup.py"])).hexdigest()


def make_checkout(folder: Path) -> None:
    """``folder``: a link to each of the repository's top-level entries, and ``.venv``, this venv.

    The venv's entries are linked one by one, with a stamp saying it is up to date, so that
    scripts/setup_env.sh (run by scripts/run.sh) finds nothing to install.
    """
    folder.mkdir(parents=True, exist_ok=True)
    for entry in REPO.iterdir():
        if entry.name not in NOT_LINKED and not entry.name.startswith(".venv"):
            (folder / entry.name).symlink_to(entry)
    venv = folder / ".venv"
    venv.mkdir()
    for entry in Path(sys.prefix).iterdir():
        if not entry.name.startswith(".gridnav"):
            (venv / entry.name).symlink_to(entry)
    (venv / ".gridnav-stamp").write_text(_stamp() + "\n")


def _env(folder: Path, domain_id: int | None = None, extra: Mapping[str, str] | None = None,
         ray: str = "") -> dict[str, str]:
    """The environment of a command run in ``folder`` (the venv first on PATH, this checkout on PYTHONPATH)."""
    env = dict(os.environ)
    env.pop("ROS_LOCALHOST_ONLY", None)
    path = [str(folder / ".venv" / "bin"), str(Path(sys.prefix) / "bin"), env.get("PATH", "")]
    env.update(PATH=os.pathsep.join(path),
               PYTHONPATH=str(REPO) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else ""),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", MPLBACKEND="Agg", PYTHONUNBUFFERED="1")
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(domain_id)
    env.update({k: v.format(folder=folder, ray=ray) for k, v in (extra or {}).items()})
    return env


def _stop(proc: subprocess.Popen) -> None:
    """Kill ``proc`` and everything it started (its own process group)."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait()


def _spawn(command: str, folder: Path, env: dict, log: Path) -> subprocess.Popen:
    return subprocess.Popen(["bash", "-c", command], cwd=folder, env=env, stdin=subprocess.DEVNULL,
                            stdout=open(f"{log}.out", "w"), stderr=open(f"{log}.err", "w"),
                            start_new_session=True)


def _read(log: Path) -> tuple[str, str]:
    return Path(f"{log}.out").read_text(errors="replace"), Path(f"{log}.err").read_text(errors="replace")


def _run(command: str, folder: Path, env: dict, log: Path, timeout: float) -> tuple[int | None, str, str]:
    """Run ``command`` to its end; (status or None after ``timeout``, stdout, stderr)."""
    proc = _spawn(command, folder, env, log)
    try:
        status = proc.wait(timeout)
    except subprocess.TimeoutExpired:
        _stop(proc)
        status = None
    return (status, *_read(log))


def _run_node(command: str, ready: str, folder: Path, env: dict, log: Path, timeout: float):
    """Start a node, wait for its ``ready`` log line, SIGINT it; (status, stdout, stderr), or a problem."""
    proc = _spawn(f"exec {command}", folder, env, log)
    end = time.monotonic() + timeout
    try:
        while not re.search(ready, _read(log)[1]):
            if time.monotonic() > end:
                _stop(proc)
                return None, *_read(log)
            try:
                proc.wait(0.05)
                return proc.returncode, *_read(log)        # it exited before it was up
            except subprocess.TimeoutExpired:
                pass
        proc.send_signal(signal.SIGINT)
        status = proc.wait(max(1.0, end - time.monotonic()))
    except subprocess.TimeoutExpired:
        _stop(proc)
        status = None
    return (status, *_read(log))


def _prepare(step: Prep, folder: Path, env: dict, log: Path, timeout: float) -> str:
    """Run one prep step; '' or what went wrong."""
    if isinstance(step, str):
        status, out, err = _run(step, folder, env, log, timeout)
        return "" if status == 0 else f"prep {step!r} exited {status}:\n{out[-TAIL:]}\n{err[-TAIL:]}"
    if isinstance(step, Killed):
        proc = _spawn(step.command, folder, {**env, **step.env}, log)
        end = time.monotonic() + timeout
        while not (folder / step.file).exists():
            try:
                proc.wait(0.01)
                return f"prep {step.command!r} ended (status {proc.returncode}) before {step.file} existed"
            except subprocess.TimeoutExpired:
                if time.monotonic() > end:
                    _stop(proc)
                    return f"prep {step.command!r}: no {step.file} within {timeout} s"
        _stop(proc)
        return ""
    step(folder)
    return ""


def _verdict(check: Run, expect: Expect, o: Outcome, folder: Path) -> str:
    if o.status is None:
        return f"it ran past its {check.timeout:.0f} s"
    if expect == 0:
        if o.status != 0:
            return f"it exited {o.status}, not 0"
        if TRACEBACK in o.stdout + o.stderr:
            return "it exited 0, but printed a traceback"
        if check.shows and check.shows not in o.stdout + o.stderr:
            return f"its output does not show {check.shows!r}"
        absent = [p for p in check.creates if not glob.glob(str(folder / p))]
        return f"it did not create {', '.join(absent)}" if absent else ""
    code, line = expect
    if (o.status, o.stderr.strip()) != (code, line):
        return f"expected exit {code} and the one line {line!r} on stderr; it exited {o.status}"
    return ""


def run_one(key: str, check: Run, folder: Path, n: int) -> Outcome:
    missing = _missing(check.needs)
    if missing:
        return Outcome(skipped=f"needs {', '.join(missing)} (not installed here)")
    if check.no_program and shutil.which(check.no_program):
        return Outcome(skipped=f"{check.no_program} is on PATH (the expected outcome is that it is not)")
    expect = next((out for module, out in check.missing.items() if _missing([module])), check.expect)
    logs = folder / ".logs"
    logs.mkdir(exist_ok=True)
    t0 = time.monotonic()
    ray = tempfile.mkdtemp(prefix="gridnav-ray-") if any("{ray}" in v for v in check.env.values()) else ""
    try:
        with lease_domain() as lease:
            env = _env(folder, lease.domain_id, check.env, ray)
            for i, step in enumerate(check.prep):
                problem = _prepare(step, folder, env, logs / f"{n}-prep{i}", check.timeout)
                if problem:
                    return Outcome(problem=problem)
            command = check.shell(key, folder)
            if isinstance(check, Node):
                result = _run_node(command, check.ready, folder, env, logs / str(n), check.timeout)
            else:
                result = _run(command, folder, env, logs / str(n), check.timeout)
    finally:
        if ray:
            shutil.rmtree(ray, ignore_errors=True)
    o = Outcome(command, *result, seconds=time.monotonic() - t0)
    o.problem = _verdict(check, expect, o, folder)
    return o


def run_group(folder: Path, keys: list[str]) -> dict[str, Outcome]:
    make_checkout(folder)
    out = {}
    for n, key in enumerate(keys):
        try:
            out[key] = run_one(key, CHECKS[key], folder, n)
        except Exception:  # noqa: BLE001 - a broken entry fails its own test, not the others'
            out[key] = Outcome(problem=traceback.format_exc())
    return out


def _group(key: str) -> str:
    return CHECKS[key].group or key


RUN_KEYS = [k for k, c in CHECKS.items() if isinstance(c, Run)]
OTHER_KEYS = [k for k, c in CHECKS.items() if not isinstance(c, Run)]


def _id(key: str) -> str:
    where = DOCUMENTED.get(key, ["not in the docs"])[0]
    return f"{where} {key.splitlines()[0][:60]}"


@pytest.fixture(scope="module")
def outcomes(request, tmp_path_factory) -> dict[str, Outcome]:
    """Run the selected commands (and the rest of their groups) two at a time."""
    selected = {item.callspec.params["key"] for item in request.session.items
                if Path(str(item.fspath)) == THIS and item.originalname == "test_documented_command"}
    groups: dict[str, list[str]] = {}
    for key in RUN_KEYS:
        if any(_group(k) == _group(key) for k in selected):
            groups.setdefault(_group(key), []).append(key)
    order = sorted(groups, key=lambda g: -sum(CHECKS[k].timeout for k in groups[g]))    # the long ones first
    root = tmp_path_factory.mktemp("docs")
    with ThreadPoolExecutor(WORKERS) as pool:
        done = pool.map(lambda g: run_group(root / f"{list(groups).index(g):03d}", groups[g]), order)
        return {key: o for result in done for key, o in result.items()}


# --------------------------------------------------------------------------- the tests

def test_every_documented_command_has_one_entry():
    unchecked = [k for k in DOCUMENTED if k not in CHECKS]
    stale = [k for k in CHECKS if k not in DOCUMENTED]
    assert not unchecked and not stale, (
        "docs and CHECKS differ:\n" + "".join(f"  no entry: {k!r} ({', '.join(DOCUMENTED[k])})\n" for k in unchecked)
        + "".join(f"  not in the docs any more: {k!r}\n" for k in stale))


def test_every_substitution_is_in_its_command():
    for key in RUN_KEYS:
        CHECKS[key].smoke(key)


@pytest.mark.slow
@pytest.mark.timeout(sum(CHECKS[k].timeout for k in RUN_KEYS) / WORKERS + 300)    # the fixture: each its own
@pytest.mark.parametrize("key", RUN_KEYS, ids=_id)
def test_documented_command(key, outcomes):
    o = outcomes[key]
    if o.skipped:
        pytest.skip(o.skipped)
    assert not o.problem, (f"{', '.join(DOCUMENTED.get(key, []))}: {key}\nran: {o.command}\n{o.problem}\n"
                           f"--- stdout (end)\n{o.stdout[-TAIL:]}\n--- stderr (end)\n{o.stderr[-TAIL:]}")


def _test_exists(ref: str) -> bool:
    path, _, name = ref.partition("::")
    file = REPO / path
    return file.is_file() and any(isinstance(n, ast.FunctionDef) and n.name == name
                                  for n in ast.parse(file.read_text()).body)


@pytest.mark.parametrize("key", OTHER_KEYS, ids=_id)
def test_checked_another_way(key):
    check = CHECKS[key]
    if isinstance(check, Covered):
        assert _test_exists(check.by), f"{key!r}: the test that checks it, {check.by}, does not exist"
    elif isinstance(check, Same):
        assert isinstance(CHECKS.get(check.key), Run) and check.key in DOCUMENTED, \
            f"{key!r}: {check.key!r} is not a documented command that runs"
    else:
        res = subprocess.run(check.help, shell=True, cwd=REPO, capture_output=True, text=True, timeout=60,
                             env=_env(REPO))
        assert res.returncode == 0, res.stderr
        options = set(re.findall(r"--[a-z][a-z-]*", key))
        assert options and all(o in res.stdout for o in options), \
            f"{key!r}: {sorted(o for o in options if o not in res.stdout)} not in {check.help!r}"


# ------------------------------------------------- the checks the table's Covered entries name, made here

def _declared_arguments(launch_file: Path) -> set[str]:
    """The DeclareLaunchArgument names of a launch file (literal names, and those of SHARED_ARGS)."""
    tree = ast.parse(launch_file.read_text())
    names = {n.args[0].value for n in ast.walk(tree) if isinstance(n, ast.Call)
             and getattr(n.func, "id", "") == "DeclareLaunchArgument" and isinstance(n.args[0], ast.Constant)}
    for n in tree.body:
        if isinstance(n, ast.Assign) and [getattr(t, "id", "") for t in n.targets] == ["SHARED_ARGS"]:
            names |= {name for name, _ in ast.literal_eval(n.value)}
    return names


def test_launch_files_take_the_launchers_arguments():
    """Each launch argument is a gridnav_launch flag (or an agent_node parameter), and ros.md lists them."""
    from gridnav_ros.launcher import build_parser
    from gridnav_ros.nodes.params import agent_specs

    flags = {opt for action in build_parser()._actions for opt in action.option_strings}
    agent = {s.name for s in agent_specs()}
    for name, table in (("train.launch.py", TRAIN_LAUNCH_FLAGS), ("robot.launch.py", ROBOT_LAUNCH_FLAGS),
                        ("nav.launch.py", NAV_LAUNCH_FLAGS)):
        assert _declared_arguments(REPO / "launch" / name) == set(table), name
        for arg, flag in table.items():
            assert flag in flags or flag.partition(".")[2] in agent, (name, arg, flag)
    text = (REPO / "docs" / "ros.md").read_text()
    listed = text[text.index("Launch arguments (`ros2 launch"):text.index("The launch file merges")]
    assert {w.partition(":=")[0] for w in re.findall(r"`([a-z_]+(?::=[^`]*)?)`", listed)} >= set(TRAIN_LAUNCH_FLAGS)


def test_ros2_bag_record_records_the_recorders_topics():
    from gridnav_ros.bag import DEFAULT_TOPICS

    command = next(k for k in DOCUMENTED if k.startswith("ros2 bag record -s mcap"))
    assert tuple(w for w in command.split() if w.startswith("/")) == DEFAULT_TOPICS


def test_ros2_param_commands_name_real_parameters():
    """``ros2 param describe|set /NODE NAME [VALUE]``: NAME is NODE's, settable for set, VALUE one it takes."""
    from gridnav_ros.nodes.params import NODE_SPECS

    commands = [k.split() for k in DOCUMENTED if re.match(r"ros2 param (describe|set) /\w+ \w+", k)]
    assert commands
    for words in commands:
        specs = {s.name: s for s in NODE_SPECS[words[3].lstrip("/")]()}
        spec = specs[words[4]]
        if words[2] == "set":
            assert spec.dynamic, f"{' '.join(words)}: {spec.name} is read-only"
            spec.check(yaml.safe_load(words[5]))


def test_ci_runs_the_documented_test_commands():
    """.ci/run is `bash scripts/test.sh`, which runs this suite on Kilted, test_ray.py after it, and the ROS
    tests (`pytest test/test_ros_*.py`) on Jazzy.
    """
    lines = [line.strip() for line in (REPO / ".ci" / "run").read_text().splitlines()
             if line.strip() and not line.startswith("#")]
    assert lines[-1] == "bash scripts/test.sh"
    script = (REPO / "scripts" / "test.sh").read_text()
    assert '"$venv/bin/python" -m pytest -q --durations=25 --ignore=test/test_ray.py\n' in script
    assert '"$venv/bin/python" -m pytest -q test/test_ray.py\n' in script
    assert '"$venvj/bin/python" -m pytest -q test/test_ros_*.py "$@"\n' in script


def test_the_bench_requirements_pin_sb3_and_numba():
    lines = [line.strip() for line in (REPO / "bench" / "requirements-bench.txt").read_text().splitlines()
             if line.strip() and not line.startswith("#")]
    assert all("==" in line for line in lines), lines
    assert sorted(line.partition("==")[0] for line in lines) == ["numba", "stable-baselines3"]
