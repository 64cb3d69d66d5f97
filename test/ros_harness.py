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

"""Helpers for the ROS integration tests: node processes, a probe node, waiting on conditions.

Every test leases its own ROS_DOMAIN_ID (:func:`gridnav_ros.nodes.domain.lease_domain`,
lock files, so parallel test runs never share one) and discovery stays on
localhost.  Nothing here sleeps to synchronise: :meth:`Probe.wait_for` spins
the probe's executor until a condition holds or a generous timeout expires.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable

import yaml

REPO = Path(__file__).resolve().parents[1]
TIMEOUT = 60.0      # generous: a loaded 2-core machine starts a node in ~1-3 s


LEASE_FD = "GRIDNAV_TEST_LEASE_FD"     # node_env's note to NodeProcess: the lease's lock, passed to each node


def node_env(lease) -> dict[str, str]:
    env = lease.env()
    if lease.pass_fds:          # a node left running keeps its domain leased: no later test can talk to it
        env[LEASE_FD] = str(lease.pass_fds[0])
    env["PYTHONPATH"] = str(REPO) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["PYTHONUNBUFFERED"] = "1"
    env["PYTHONFAULTHANDLER"] = "1"      # a crash in a node prints its Python stack
    return env


def write_params(path: Path, params: dict[str, dict[str, Any]]) -> Path:
    """A ROS parameters file: ``{"/**" or node: {name: value}}``."""
    path.write_text(yaml.safe_dump({k: {"ros__parameters": v} for k, v in params.items()}))
    return path


class NodeProcess:
    """A gridnav node (``python -m gridnav_ros.nodes.<name>``) or a script, in its own process.

    Its stdout and stderr are read as they come (:meth:`wait_for_stderr` waits on a line); after
    :meth:`stop` or :meth:`wait`, ``stdout`` and ``stderr`` hold all of them.
    """

    live: list["NodeProcess"] = []      # every process started (conftest kills those a test left running)

    def __init__(self, argv: list[str], env: dict[str, str], cwd: Path | None = None, new_session=False) -> None:
        self.argv = argv
        env = dict(env)
        fds = (int(env.pop(LEASE_FD)),) if LEASE_FD in env else ()
        self.proc = subprocess.Popen(argv, env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, pass_fds=fds, start_new_session=new_session)    # (a terminal's group)
        self._out: list[str] = []
        self._err: list[str] = []
        self._readers = [threading.Thread(target=self._read, args=(stream, into), daemon=True)
                         for stream, into in ((self.proc.stdout, self._out), (self.proc.stderr, self._err))]
        for t in self._readers:
            t.start()
        NodeProcess.live.append(self)

    @staticmethod
    def _read(stream, into: list[str]) -> None:
        for line in stream:
            into.append(line)

    @property
    def stdout(self) -> str:
        return "".join(self._out)

    @property
    def stderr(self) -> str:
        return "".join(self._err)

    @classmethod
    def node(cls, name: str, env, params_file: Path | None = None, extra: list[str] = (), cwd=None):
        argv = [sys.executable, "-m", f"gridnav_ros.nodes.{name}", "--ros-args"]
        if params_file is not None:
            argv += ["--params-file", str(params_file)]
        return cls(argv + list(extra), env, cwd)

    def running(self) -> bool:
        return self.proc.poll() is None

    def wait_for_stderr(self, text: str, timeout: float = TIMEOUT) -> None:
        """Wait until ``text`` appears on the process's stderr (AssertionError, with its stderr, if not)."""
        end = time.monotonic() + timeout
        while text not in self.stderr:
            if time.monotonic() > end or not self.running():
                raise AssertionError(f"{self.argv[2:4]} never wrote {text!r} on stderr:\n{self.stderr[-3000:]}")
            time.sleep(0.05)

    def _finish(self) -> None:
        for t in self._readers:
            t.join(timeout=10)

    def stop(self, timeout: float = 20.0) -> int:
        """SIGINT and wait (SIGKILL after ``timeout``); the exit status."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._finish()
        return self.proc.returncode

    def wait(self, timeout: float = TIMEOUT) -> int:
        """Wait for the process to exit by itself; the exit status."""
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            self._finish()
            raise AssertionError(f"{self.argv[2:4]} did not exit within {timeout} s:\n{self.stderr[-3000:]}")
        self._finish()
        return self.proc.returncode


class Probe:
    """An rclpy node in the test process, on a private context in the test's domain."""

    def __init__(self, domain_id: int, name: str = "gridnav_test_probe") -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        self.ctx = Context()
        rclpy.init(args=[], context=self.ctx, domain_id=domain_id)
        self.node = Node(name, context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.watch: list[NodeProcess] = []

    def subscribe(self, msg_type, topic: str, qos) -> list:
        """Collect every message on ``topic`` into the returned list."""
        received: list = []
        self.node.create_subscription(msg_type, topic, received.append, qos)
        return received

    def wait_for(self, condition: Callable[[], bool], what: str, timeout: float = TIMEOUT) -> None:
        """Spin until ``condition()``; fail naming ``what`` after ``timeout`` or if a watched node dies."""
        end = time.monotonic() + timeout
        while not condition():
            for p in self.watch:
                if not p.running():
                    p.wait(5.0)
                    raise AssertionError(f"{what}: {p.argv[2:4]} exited with {p.proc.returncode}:\n"
                                         f"{p.stderr[-3000:]}")
            if time.monotonic() > end:
                raise AssertionError(f"timed out after {timeout} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.05)

    def call(self, srv_type, name: str, timeout: float = TIMEOUT):
        """Call a service (waiting for it to appear); the response."""
        client = self.node.create_client(srv_type, name)
        self.wait_for(client.service_is_ready, f"service {name}", timeout)
        future = client.call_async(srv_type.Request())
        self.wait_for(future.done, f"response of {name}", timeout)
        return future.result()

    def close(self) -> None:
        self.node.destroy_node()
        self.ctx.try_shutdown()


def json_lines(text: str) -> list[dict]:
    return [json.loads(line) for line in text.splitlines() if line.startswith("{")]
