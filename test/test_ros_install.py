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

"""A colcon build installs the ROS layout: lib/gridnav_ros/<node>, the ament index marker,
share/gridnav_ros/{package.xml, config, launch, maps, rviz}.  Skips where colcon is not installed
(``pip install colcon-core colcon-ros``).
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys

import pytest

from ros_harness import REPO

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("colcon_core") is None or importlib.util.find_spec("colcon_ros") is None,
    reason="colcon-core / colcon-ros are not installed")

NODES = ("sim_node", "agent_node", "trainer_node")


@pytest.fixture(scope="module")
def install(tmp_path_factory):
    base = tmp_path_factory.mktemp("colcon")
    cmd = [sys.executable, "-m", "colcon", "--log-base", str(base / "log"), "build",
           "--base-paths", str(REPO), "--build-base", str(base / "build"),
           "--install-base", str(base / "install")]
    res = subprocess.run(cmd, cwd=base, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return base / "install" / "gridnav_ros"


def test_colcon_layout(install):
    for node in NODES:
        exe = install / "lib" / "gridnav_ros" / node
        assert exe.is_file() and os.access(exe, os.X_OK), exe
    assert (install / "share" / "ament_index" / "resource_index" / "packages" / "gridnav_ros").is_file()
    share = install / "share" / "gridnav_ros"
    assert (share / "package.xml").is_file()
    assert (share / "config" / "train.yaml").is_file()
    assert all((share / "launch" / f"{name}.launch.py").is_file() for name in ("train", "robot", "nav"))
    assert all((share / "config" / f"{name}.yaml").is_file() for name in ("train", "arena", "robot", "nav"))
    assert (share / "maps" / "maze25.yaml").is_file() and (share / "maps" / "maze25.pgm").is_file()
    assert (share / "rviz" / "gridnav.rviz").is_file()
    exe = install / "lib" / "gridnav_ros" / "recorder_node"
    assert exe.is_file() and os.access(exe, os.X_OK), exe


def _installed_env(install):
    site = next((install / "lib").glob("python3*/site-packages"))
    env = dict(os.environ)
    env["PYTHONPATH"] = str(site)                 # the installed package, not the source tree
    env["AMENT_PREFIX_PATH"] = str(install) + os.pathsep + env.get("AMENT_PREFIX_PATH", "")
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env


def test_installed_executables_run(install, tmp_path):
    pytest.importorskip("rclpy")
    env = _installed_env(install)
    procs = [subprocess.Popen([str(install / "lib" / "gridnav_ros" / node), "--ros-args", "-p", "seed:=-1"],
                              cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for node in NODES]
    for node, proc in zip(NODES, procs):
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 2 and err.strip() == f"{node}: error: parameter seed=-1 must be >= 0", err


def test_installed_launcher_finds_the_share_config(install, tmp_path):
    res = subprocess.run([sys.executable, "-c", "import gridnav_ros, gridnav_ros.launcher as l; "
                          "print(gridnav_ros.__file__); print(l.default_config())"],
                         cwd=tmp_path, env=_installed_env(install), capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    module, config = res.stdout.split()
    assert module.startswith(str(install))
    assert config == str(install / "share" / "gridnav_ros" / "config" / "train.yaml")


@pytest.mark.skipif(shutil.which((os.environ.get("CC") or "cc").split()[0]) is None, reason="no C compiler")
def test_the_installed_package_builds_its_tabular_kernel(install, tmp_path):
    """The kernel's C source is installed with the package, and compiles and loads from there."""
    env = _installed_env(install)
    env["GRIDNAV_KERNEL_CACHE"] = str(tmp_path / "cache")
    env.pop("GRIDNAV_KERNEL", None)
    code = ("from gridnav_ros.core.agents import tabular_kernel as tk; "
            "print(tk.SOURCE); print(tk.available())")
    res = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, env=env,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    source, ok = res.stdout.split()
    assert source.startswith(str(install)) and ok == "True", res.stdout + res.stderr
    assert len(list((tmp_path / "cache").glob("tabular_kernel-*.so"))) == 1
