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

"""What differs between the rclpy releases gridnav runs on (Jazzy's 7.x, Kilted's 9.x, Rolling).

* ``rclpy.init()`` returns a context manager only from Kilted on: :func:`init_context`
  always returns a fresh :class:`rclpy.context.Context`, shut down by :func:`shutdown`.
* Both have ``rclpy.try_shutdown`` and ``rclpy.executors.ExternalShutdownException``
  (imported here once, with a fallback for older releases).
* The distribution is ``$ROS_DISTRO`` on a sourced install; PyPI wheels do not
  set it, so :func:`ros_distro` falls back to rclpy's version (7 → jazzy,
  9 → kilted, ≥ 10 → rolling).
* ``tf2_msgs`` has no PyPI wheel (nor has ``visualization_msgs`` everywhere): :func:`optional_message`
  returns None without it.

Signals: the nodes install their own SIGINT/SIGTERM handlers
(:class:`StopRequest`) and tell rclpy not to, so that a node can still publish
(a zero Twist, a last odometry) after Ctrl-C and before its context is shut down.
"""

from __future__ import annotations

import importlib
import signal
import time
from typing import Callable, Sequence

import rclpy
from rclpy.context import Context

from .distro import DISTROS, default_stamped_cmd_vel, rclpy_version, ros_distro

__all__ = ["DISTROS", "ExternalShutdownException", "SignalHandlerOptions", "StopRequest",
           "default_stamped_cmd_vel", "init_context", "make_executor", "optional_message", "rclpy_version",
           "ros_distro", "shutdown", "spin_until", "tf_message_type"]

try:  # rclpy >= 3 (Humble); defined here for anything older
    from rclpy.executors import ExternalShutdownException
except ImportError:  # pragma: no cover
    class ExternalShutdownException(Exception):  # type: ignore[no-redef]
        """Raised by an executor whose context was shut down elsewhere."""

try:
    from rclpy.signals import SignalHandlerOptions
except ImportError:  # pragma: no cover - rclpy < 3
    SignalHandlerOptions = None  # type: ignore[assignment]


def init_context(args: Sequence[str] | None) -> Context:
    """``rclpy.init`` on a new context, without rclpy's signal handlers."""
    ctx = Context()
    kwargs = {}
    if SignalHandlerOptions is not None:
        kwargs["signal_handler_options"] = SignalHandlerOptions.NO
    rclpy.init(args=list(args) if args is not None else None, context=ctx, **kwargs)
    return ctx


def shutdown(ctx: Context | None) -> None:
    """Shut ``ctx`` down if it is still up (never raises)."""
    if ctx is None:
        return
    try:
        rclpy.try_shutdown(context=ctx)
    except Exception:  # noqa: BLE001 - shutting down must not fail
        pass


def optional_message(package: str, name: str):
    """The message type ``package.msg.name``, or None where its package is not installed (or does not
    import): the node leaves out what needs it and says so, once.
    """
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError, ValueError):
        return None


def tf_message_type():
    """``tf2_msgs.msg.TFMessage``, or None where tf2_msgs is not installed."""
    return optional_message("tf2_msgs", "TFMessage")


class StopRequest:
    """SIGINT/SIGTERM handlers that only record the request (restored by :meth:`restore`).

    A Ctrl-C in a terminal reaches every process of the foreground group, and
    ``ros2 launch`` then forwards its own SIGINT to each node: a node sees two
    SIGINTs for one request.  So a further signal within ``REPEAT_S`` of the
    first is the same request; only a second Ctrl-C later than that (a user
    who does not want to wait) raises KeyboardInterrupt, and never once
    :meth:`closing` says the node is already tearing down.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)
    REPEAT_S = 1.0

    def __init__(self) -> None:
        self.signal: int | None = None
        self._first_at = 0.0
        self._closing = False
        self._old = {}
        for sig in self.SIGNALS:
            try:
                self._old[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread (e.g. inside a test): no handlers
                break

    def _handle(self, signum, _frame) -> None:
        now = time.monotonic()
        if self.signal is None:
            self.signal, self._first_at = signum, now
            return
        if signum == signal.SIGINT and not self._closing and now - self._first_at > self.REPEAT_S:
            raise KeyboardInterrupt     # a second, later Ctrl-C: stop now

    @property
    def requested(self) -> bool:
        return self.signal is not None

    def closing(self) -> None:
        """From now on (teardown) every further signal is ignored."""
        self._closing = True

    def restore(self, ignore: bool = False) -> None:
        """Put the previous handlers back -- or, with ``ignore``, ignore further SIGINT/SIGTERM:
        a node process that has stopped is about to exit, and a forwarded signal arriving now
        must not turn its clean exit into a death by signal.
        """
        for sig, old in self._old.items():
            signal.signal(sig, signal.SIG_IGN if ignore else old)
        self._old = {}


def make_executor(ctx: Context, kind: str = "events"):
    """An executor for ``ctx``: ``events`` (rclpy.experimental.EventsExecutor, C++ dispatch,
    about half the CPU per message of the Python one) where rclpy has it, else a
    ``SingleThreadedExecutor``.
    """
    from rclpy.executors import SingleThreadedExecutor

    if kind == "events":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:
            EventsExecutor = None
        if EventsExecutor is not None:
            return EventsExecutor(context=ctx)
    return SingleThreadedExecutor(context=ctx)


def spin_until(executor, ctx: Context, done: Callable[[], bool], poll: float = 0.1) -> None:
    """Run callbacks until ``done()`` or the context shuts down.

    Waits at most ``poll`` seconds at a time, so a stop request is seen within
    ``poll``; spin_once reuses its wait set between calls, so this is as fast
    as ``executor.spin()``.
    """
    try:
        while ctx.ok() and not done():
            executor.spin_once(timeout_sec=poll)
    except ExternalShutdownException:
        pass
