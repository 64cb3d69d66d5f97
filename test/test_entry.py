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

"""Every console script of setup.py exits quietly, status 130, on a Ctrl-C while it is still importing.

Each is run as pip writes it (``from MODULE import FUNC; sys.exit(FUNC())``), with a
``sitecustomize`` on its path that holds the first import of numpy (every command's heavy
import) until the test's SIGINT arrives: the interrupt lands inside the import, at a moment
the test knows without sleeping.
"""

from __future__ import annotations

import ast
import os
import signal
import sys
import time

import pytest

from ros_harness import REPO, TIMEOUT, NodeProcess

SHIM = '''
import os, signal, sys

class HoldImport:
    def find_spec(self, name, path=None, target=None):
        if name == os.environ["GRIDNAV_TEST_HOLD"]:
            sys.meta_path.remove(self)
            signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})      # so that none is lost
            open(os.path.join(os.environ["GRIDNAV_TEST_HELD"], str(os.getpid())), "w").close()
            signal.sigwait({signal.SIGINT})     # the test's SIGINT, however soon it comes (pause() could miss it)
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
            signal.raise_signal(signal.SIGINT)  # Python's own handler: KeyboardInterrupt, inside this import
        return None

sys.meta_path.insert(0, HoldImport())
'''
ARGS = {"gridnav": ["worlds"]}


def console_scripts() -> dict[str, str]:
    """setup.py's console scripts: name -> ``module:function``."""
    tree = ast.parse((REPO / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == "entry_points":
            lines = ast.literal_eval(node.value)["console_scripts"]
            return dict(tuple(part.strip() for part in line.split("=")) for line in lines)
    raise AssertionError("setup.py has no console_scripts")


def held(tmp_path, module: str) -> tuple[dict[str, str], object]:
    """An environment whose processes hold the import of ``module`` until SIGINT; the folder in which
    each writes its pid once it holds.
    """
    (tmp_path / "shim").mkdir()
    (tmp_path / "shim" / "sitecustomize.py").write_text(SHIM)
    folder = tmp_path / "held"
    folder.mkdir()
    env = dict(os.environ, GRIDNAV_TEST_HOLD=module, GRIDNAV_TEST_HELD=str(folder),
               PYTHONPATH=os.pathsep.join([str(tmp_path / "shim"), str(REPO)]))
    return env, folder


def wait_held(proc: NodeProcess, folder, count: int) -> None:
    end = time.monotonic() + TIMEOUT
    while len(list(folder.iterdir())) < count:
        assert proc.running() and time.monotonic() < end, proc.stderr[-3000:]
        time.sleep(0.05)            # polling for the files the processes write


@pytest.mark.parametrize("name", sorted(console_scripts()))
def test_ctrl_c_while_importing_exits_quietly_with_130(tmp_path, name):
    module, func = console_scripts()[name].split(":")
    script = tmp_path / name
    script.write_text(f"import re\nimport sys\nfrom {module} import {func}\nif __name__ == '__main__':\n"
                      f"    sys.argv[0] = re.sub(r'(-script\\.pyw|\\.exe)?$', '', sys.argv[0])\n"
                      f"    sys.exit({func}())\n")
    env, folder = held(tmp_path, "numpy")
    proc = NodeProcess([sys.executable, str(script), *ARGS.get(name, [])], env, cwd=tmp_path)
    try:
        wait_held(proc, folder, 1)
        proc.proc.send_signal(signal.SIGINT)
        code = proc.wait(TIMEOUT)
    finally:
        proc.stop()
    assert code == 130 and "Traceback" not in proc.stderr and "KeyboardInterrupt" not in proc.stderr, \
        (code, proc.stderr[-3000:])


def test_ctrl_c_of_gridnav_launch_while_its_nodes_import_is_quiet(tmp_path):
    """The terminal's Ctrl-C reaches the launcher and its three nodes, which are still importing rclpy."""
    env, folder = held(tmp_path, "rclpy")
    argv = [sys.executable, "-m", "gridnav_ros.launcher", "--world", "grid4", "--out", str(tmp_path / "run")]
    proc = NodeProcess(argv, env, cwd=tmp_path, new_session=True)
    try:
        wait_held(proc, folder, 3)
        os.killpg(proc.proc.pid, signal.SIGINT)
        code = proc.wait(TIMEOUT)
    finally:
        proc.stop()
    assert code == 130 and "Traceback" not in proc.stderr and "KeyboardInterrupt" not in proc.stderr, \
        (code, proc.stderr[-3000:])
