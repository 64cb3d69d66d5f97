"""What the three nodes share: parameter declaration and the process entry point.

:func:`run_node` is each node's ``main``: it starts ROS on a fresh context,
builds the node (which declares and validates its parameters), spins until
the node is finished or SIGINT/SIGTERM arrives, lets the node stop cleanly
(:meth:`GridnavNode.on_stop`: the agent publishes a zero Twist, the trainer
writes its summary) and returns the exit status.  A bad parameter prints one
line ``<node>: error: parameter ...`` on stderr and returns 2.
"""

from __future__ import annotations

import sys
from typing import Any, Callable, Sequence

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from ..core.errors import ConfigError
from . import compat
from .params import DISTRO_DEFAULT, ParamSpec, validate

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_CONFIG = 2


def declare_parameters(node: Node, specs: Sequence[ParamSpec]) -> dict[str, Any]:
    """Declare every parameter of ``specs`` on ``node`` and return the checked values."""
    for s in specs:
        default = compat.default_stamped_cmd_vel() if s.default is DISTRO_DEFAULT else s.default
        node.declare_parameter(s.name, default,
                               ParameterDescriptor(description=s.description, dynamic_typing=True))
    values = {s.name: node.get_parameter(s.name).value for s in specs}
    return validate(specs, values, node.get_name())


class GridnavNode(Node):
    """A node whose parameters are read once, at start-up."""

    def __init__(self, name: str, specs: Sequence[ParamSpec], context) -> None:
        super().__init__(name, context=context)
        self.params = declare_parameters(self, specs)
        self.add_on_set_parameters_callback(self._refuse_changes)
        self.finished = False
        self.exit_code = EXIT_OK

    @staticmethod
    def _refuse_changes(_params) -> SetParametersResult:
        return SetParametersResult(successful=False,
                                   reason="gridnav parameters are read at start-up: restart the node")

    def finish(self, code: int = EXIT_OK) -> None:
        """Ask :func:`run_node` to stop spinning and exit with ``code``."""
        self.finished = True
        self.exit_code = code

    def fail(self, message: str, code: int = EXIT_CONFIG) -> None:
        """Print ``<node>: error: message`` on stderr and exit with ``code``."""
        print(f"{self.get_name()}: error: {message}", file=sys.stderr, flush=True)
        self.finish(code)

    def on_stop(self, signal_name: str | None) -> None:
        """Called once, before the context shuts down (publishing still works)."""


def run_node(factory: Callable[[Any], GridnavNode], name: str,
             argv: Sequence[str] | None = None) -> int:
    """Start ROS, build the node with ``factory(context)``, spin, stop; the exit status."""
    args = list(sys.argv if argv is None else argv)
    stop = compat.StopRequest()
    ctx = node = None
    try:
        try:
            ctx = compat.init_context(args)
        except Exception as exc:  # noqa: BLE001 - rcl reports bad --ros-args as RCLError
            print(f"{name}: error: cannot start ROS: {_one_line(exc)}", file=sys.stderr)
            return EXIT_CONFIG
        node = factory(ctx)
        executor = compat.make_executor(ctx, node.params.get("executor", "single_threaded"))
        if node.params.get("executor") == "events" and isinstance(executor, SingleThreadedExecutor):
            node.get_logger().info("rclpy has no EventsExecutor here: using SingleThreadedExecutor")
        executor.add_node(node)
        compat.spin_until(executor, ctx, lambda: node.finished or stop.requested)
        sig = None if stop.signal is None else ("SIGINT" if stop.signal == 2 else "SIGTERM")
        node.on_stop(sig)
        if stop.requested and not node.finished:
            return EXIT_OK
        return node.exit_code
    except ConfigError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return EXIT_CONFIG
    except KeyboardInterrupt:
        if node is not None:
            try:
                node.on_stop("SIGINT")
            except Exception:  # noqa: BLE001 - already stopping
                pass
        return 130
    finally:
        if node is not None:
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001
                pass
        compat.shutdown(ctx)
        stop.restore()


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text[:300] or type(exc).__name__
