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

"""Raw ROS 2 Twist -> Odometry round-trip benchmark.

Measures how many ``cmd_vel -> odom`` round trips per second two rclpy
processes on this machine can sustain, with no simulation work in the loop.
It is the transport ceiling that any ROS-driven control loop of ``gridnav_ros``
runs under (``bench/bench_ros_loop.py`` compares against it).

How it works:

* A child process (``sys.executable -c <echo script>``) subscribes to
  ``/cmd_vel`` (``geometry_msgs/Twist``) and republishes every message it gets
  as a ``nav_msgs/Odometry`` on ``/odom`` (the Twist is copied into
  ``odom.twist.twist``).
* This process publishes a Twist, waits for the matching Odometry, publishes
  the next one from the subscription callback, and so on.  Each Twist carries a
  sequence number in ``linear.x`` so a stale or duplicated reply is never
  counted.
* Both sides wait for their publisher *and* subscription to be matched
  (``get_subscription_count`` / ``get_publisher_count`` polling, bounded by a
  timeout) before anything is timed; the child reports ``ready`` on stdout
  once its side is matched.  A warm-up phase follows, then ``n`` round trips
  are timed.

Isolation: the child gets ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and the
given ``ROS_DOMAIN_ID`` in its environment; this process uses the same domain
(``rclpy.init(domain_id=...)`` on a private :class:`rclpy.context.Context`, so
an rclpy context the caller already has is left alone) and LOCALHOST range.

The child is always cleaned up: SIGTERM, then SIGKILL after a grace period, in
a ``finally`` block; the child also exits on its own if this process dies.

Works with the Jazzy (rclpy 7.1) and Kilted (rclpy 9.x) PyPI wheels.

Usage::

    python bench/ros_roundtrip.py --n 2000 --domain-id 47

or from Python::

    from ros_roundtrip import measure_raw_roundtrip
    rate = measure_raw_roundtrip(2000, domain_id=47)
"""

from __future__ import annotations

import argparse
import os
import select
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from typing import Iterator, Optional

__all__ = ["measure_raw_roundtrip", "ECHO_SCRIPT"]

#: Topic names used by the benchmark.
CMD_TOPIC = "/cmd_vel"
ODOM_TOPIC = "/odom"

#: Seconds allowed for discovery/matching of both endpoints on both sides.
MATCH_TIMEOUT_S = 20.0
#: Seconds without any reply after which the benchmark gives up.
STALL_TIMEOUT_S = 5.0
#: A request whose reply has not come after this long is sent again
#: (only ever needed with best-effort QoS or right after matching).
RESEND_AFTER_S = 0.25

# The echo side, run as ``python -c ECHO_SCRIPT DEPTH RELIABLE``.  It is kept
# self-contained (no import of this file) so it works from any working
# directory and whether or not ``bench`` is importable as a package.
EXECUTORS = ("single_threaded", "events")
"""The executors both processes can spin: rclpy's SingleThreadedExecutor and its EventsExecutor."""

ECHO_SCRIPT = r'''
import os, signal, sys
# A parent started in the background may hand us SIGINT ignored; undo that.
signal.signal(signal.SIGINT, signal.default_int_handler)
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry

depth, reliable, events = int(sys.argv[1]), sys.argv[2] == "1", sys.argv[3] == "events"
qos = QoSProfile(
    depth=depth, history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT)
parent = os.getppid()
rclpy.init()
node = Node("roundtrip_echo")
pub = node.create_publisher(Odometry, "%(odom)s", qos)
out = Odometry()
out.header.frame_id = "odom"
out.child_frame_id = "base_link"

def on_cmd(msg):
    out.twist.twist = msg
    pub.publish(out)

sub = node.create_subscription(Twist, "%(cmd)s", on_cmd, qos)
state = {"ready": False}

def watchdog():
    # Report readiness once both our endpoints are matched; leave if the
    # benchmark process has gone away.  The periodic wake-up also makes
    # spin() notice a shut-down context even if a signal wake-up was lost.
    if not state["ready"] and pub.get_subscription_count() > 0 and sub.get_publisher_count() > 0:
        state["ready"] = True
        print("ready", flush=True)
    if os.getppid() != parent:
        raise SystemExit(0)

node.create_timer(0.05, watchdog)
if events:
    from rclpy.experimental import EventsExecutor as Executor
else:
    from rclpy.executors import SingleThreadedExecutor as Executor
executor = Executor()
executor.add_node(node)
try:
    while rclpy.ok():           # spin_once, as the gridnav nodes spin (EventsExecutor.spin() never ran the timer here)
        executor.spin_once(timeout_sec=0.1)
except (KeyboardInterrupt, ExternalShutdownException, SystemExit):
    pass
finally:
    node.destroy_node()
    rclpy.try_shutdown()
''' % {"odom": ODOM_TOPIC, "cmd": CMD_TOPIC}


@contextmanager
def _env_override(**values: str) -> Iterator[None]:
    """Temporarily set environment variables (rcl reads them at init)."""
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _child_env(domain_id: int) -> dict:
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy, would override the range
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _stop_child(proc: subprocess.Popen, grace_s: float = 3.0) -> None:
    """SIGTERM the echo process, SIGKILL it if it does not exit in time.

    SIGTERM rather than SIGINT: rclpy handles both the same way, but SIGINT
    may be ignored in a child that has not installed rclpy's handler yet.
    """
    if proc.poll() is not None:
        return
    try:
        proc.terminate()
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=grace_s)
    except ProcessLookupError:
        pass


def _read_tail(f, limit: int = 2000) -> str:
    try:
        f.flush()
        f.seek(0)
        return f.read()[-limit:].decode(errors="replace")
    except (OSError, ValueError):
        return ""


def measure_raw_roundtrip(
    n: int,
    domain_id: int,
    *,
    warmup: int = 200,
    depth: int = 10,
    reliable: bool = True,
    executor_kind: str = "single_threaded",
) -> float:
    """Return the sustained Twist->Odometry round-trip rate, in round trips/s.

    :param n: number of timed round trips (after warm-up); must be >= 1.
    :param domain_id: ROS domain id for both processes (0..232); use one that no
        other test on the machine uses at the same time.
    :param warmup: untimed round trips done first.
    :param depth: KEEP_LAST history depth of all four endpoints.
    :param reliable: RELIABLE (default) or BEST_EFFORT QoS.
    :param executor_kind: ``single_threaded`` (rclpy's SingleThreadedExecutor) or ``events``
        (rclpy.experimental.EventsExecutor, what the gridnav nodes spin by default), on both sides.
    :raises RuntimeError: if the echo process fails, the endpoints do not match
        within ``MATCH_TIMEOUT_S`` or replies stop for ``STALL_TIMEOUT_S``.
    """
    if n < 1:
        raise ValueError("n must be >= 1")
    if not 0 <= domain_id <= 232:
        raise ValueError("domain_id must be in 0..232")
    if executor_kind not in EXECUTORS:
        raise ValueError(f"executor_kind must be one of {EXECUTORS}, not {executor_kind!r}")

    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry

    qos = QoSProfile(
        depth=depth,
        history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
    )

    stderr_file = tempfile.TemporaryFile()
    child = subprocess.Popen(
        [sys.executable, "-c", ECHO_SCRIPT, str(depth), "1" if reliable else "0", executor_kind],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=stderr_file,
        env=_child_env(domain_id),
    )
    context = Context()
    node: Optional[Node] = None
    executor: Optional[SingleThreadedExecutor] = None
    try:
        # A non-default context: rclpy installs no signal handlers for it, so
        # Ctrl-C raises KeyboardInterrupt here and the finally block cleans up.
        with _env_override(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"):
            rclpy.init(args=[], context=context, domain_id=domain_id)
        node = Node("roundtrip_driver", context=context,
                    start_parameter_services=False, enable_rosout=False)
        if executor_kind == "events":
            from rclpy.experimental import EventsExecutor

            executor = EventsExecutor(context=context)
        else:
            executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)

        cmd = Twist()
        st = {"expect": -1, "done": 0, "target": 0, "sent_at": 0.0, "last_reply": 0.0}

        def send(seq: int) -> None:
            st["expect"] = seq
            cmd.linear.x = float(seq)
            st["sent_at"] = time.monotonic()
            pub.publish(cmd)

        def on_odom(msg: Odometry) -> None:
            if int(msg.twist.twist.linear.x) != st["expect"]:
                return  # stale or duplicate reply
            st["done"] += 1
            st["last_reply"] = time.monotonic()
            if st["done"] < st["target"]:
                send(st["expect"] + 1)  # chain the next request from the callback

        pub = node.create_publisher(Twist, CMD_TOPIC, qos)
        sub = node.create_subscription(Odometry, ODOM_TOPIC, on_odom, qos)

        def fail(why: str) -> RuntimeError:
            return RuntimeError(
                f"ros_roundtrip: {why} (echo rc={child.poll()}); echo stderr:\n"
                + _read_tail(stderr_file))

        # -- wait until both sides see each other -----------------------------
        deadline = time.monotonic() + MATCH_TIMEOUT_S
        child_ready = False
        while True:
            if child.poll() is not None:
                raise fail("echo process exited early")
            if not child_ready:
                r, _, _ = select.select([child.stdout], [], [], 0)
                if r:
                    line = child.stdout.readline()
                    child_ready = line.strip() == b"ready"
                    if not line:
                        raise fail("echo process closed its stdout")
            if (child_ready and pub.get_subscription_count() > 0
                    and sub.get_publisher_count() > 0):
                break
            if time.monotonic() > deadline:
                raise fail(f"endpoints not matched within {MATCH_TIMEOUT_S:.0f} s")
            executor.spin_once(timeout_sec=0.02)

        # -- run k chained round trips ----------------------------------------
        def run(k: int) -> None:
            st["done"], st["target"] = 0, k
            st["last_reply"] = time.monotonic()
            send(st["expect"] + 1)
            while st["done"] < k:
                executor.spin_once(timeout_sec=RESEND_AFTER_S)
                if st["done"] >= k:
                    break
                now = time.monotonic()
                if child.poll() is not None:
                    raise fail(f"echo process died ({st['done']}/{k} round trips done)")
                if now - st["last_reply"] > STALL_TIMEOUT_S:
                    raise fail(f"no reply for {STALL_TIMEOUT_S:.0f} s "
                               f"({st['done']}/{k} round trips done)")
                if now - st["sent_at"] > RESEND_AFTER_S:
                    send(st["expect"] + 1)  # request or reply lost: move on

        if warmup > 0:
            run(warmup)
        t0 = time.perf_counter()
        run(n)
        elapsed = time.perf_counter() - t0
        return n / elapsed
    finally:
        _stop_child(child)
        if child.stdout is not None:
            child.stdout.close()
        stderr_file.close()
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        context.try_shutdown()


def main(argv: Optional[list] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=2000, help="timed round trips (default 2000)")
    parser.add_argument("--domain-id", type=int,
                        default=int(os.environ.get("ROS_DOMAIN_ID", 47)),
                        help="ROS domain id (default: $ROS_DOMAIN_ID or 47)")
    parser.add_argument("--warmup", type=int, default=200,
                        help="untimed round trips (default 200)")
    parser.add_argument("--depth", type=int, default=10, help="QoS KEEP_LAST depth (default 10)")
    parser.add_argument("--best-effort", action="store_true", help="use BEST_EFFORT QoS")
    parser.add_argument("--executor", choices=EXECUTORS, default="single_threaded",
                        help="the executor both processes spin (default single_threaded)")
    args = parser.parse_args(argv)
    try:
        rate = measure_raw_roundtrip(args.n, args.domain_id, warmup=args.warmup, depth=args.depth,
                                     reliable=not args.best_effort, executor_kind=args.executor)
    except KeyboardInterrupt:
        return 130  # the echo process has already been stopped
    print(f"{rate:.1f} round trips/s ({1e6 / rate:.0f} us per round trip, n={args.n}, {args.executor})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
