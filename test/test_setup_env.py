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

"""scripts/setup_env.sh (scripts/run.sh's and scripts/test.sh's set-up): one line per step, pip's errors only.

The venv's interpreter is a stand-in that logs how pip is called, so nothing is installed.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
STUB = """#!/usr/bin/env bash
echo "PIP_ROOT_USER_ACTION=$PIP_ROOT_USER_ACTION $*" >> "$(dirname "$0")/../pip.log"
if [ -n "${STUB_FAIL:-}" ]; then echo "ERROR: No matching distribution found for $STUB_FAIL" >&2; exit 1; fi
"""


def _checkout(tmp_path: Path) -> Path:
    for name in ("scripts", "setup.py", "requirements.txt", "requirements-ros-kilted.txt", "requirements-ray.txt"):
        (shutil.copytree if (REPO / name).is_dir() else shutil.copy)(REPO / name, tmp_path / name)
    python = tmp_path / ".venv" / "bin" / "python"
    python.parent.mkdir(parents=True)
    python.write_text(STUB)
    python.chmod(0o755)
    return tmp_path


def _setup(folder: Path, *args: str, **env: str) -> subprocess.CompletedProcess:
    environ = {k: v for k, v in os.environ.items() if k != "ROS_DISTRO"}
    return subprocess.run(["bash", "scripts/setup_env.sh", *args], cwd=folder, capture_output=True, text=True,
                          timeout=60, env={**environ, **env})


def test_each_step_says_what_it_installs_and_pip_says_only_its_errors(tmp_path):
    folder = _checkout(tmp_path)
    first = _setup(folder, "kilted", "ray")
    assert first.returncode == 0, first.stderr
    assert first.stdout == ".venv\n"                 # what run.sh and test.sh read
    steps = first.stderr.splitlines()
    assert [s.split(" (")[0] for s in steps] == [
        "setup_env.sh: upgrading pip in .venv", "setup_env.sh: installing requirements.txt into .venv",
        "setup_env.sh: installing requirements-ros-kilted.txt into .venv",
        "setup_env.sh: installing gridnav_ros itself into .venv",
        "setup_env.sh: installing requirements-ray.txt into .venv"]
    calls = (folder / ".venv" / "pip.log").read_text().splitlines()
    assert len(calls) == 5 and all(c.startswith("PIP_ROOT_USER_ACTION=ignore -m pip install -qq "
                                                "--disable-pip-version-check ") for c in calls)
    again = _setup(folder, "kilted", "ray")             # up to date: nothing to say, pip not run
    assert (again.returncode, again.stdout, again.stderr) == (0, ".venv\n", "")
    assert len((folder / ".venv" / "pip.log").read_text().splitlines()) == 5


def test_a_failing_install_shows_pips_error_and_is_tried_again(tmp_path):
    folder = _checkout(tmp_path)
    failed = _setup(folder, STUB_FAIL="numpy==0")
    assert failed.returncode == 1 and failed.stdout == ""
    assert failed.stderr.splitlines()[-1] == "ERROR: No matching distribution found for numpy==0"
    assert not (folder / ".venv" / ".gridnav-stamp").exists()
    assert _setup(folder).returncode == 0 and (folder / ".venv" / ".gridnav-stamp").is_file()
