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

"""What the three nodes share: parameter declaration, contained callbacks and the process entry point.

:func:`run_node` is each node's ``main``: it starts ROS on a fresh context, builds the node
(which declares and validates its parameters), spins until the node is finished or SIGINT/SIGTERM
arrives, lets the node stop cleanly (:meth:`GridnavNode.on_stop`) and returns the exit status; a
bad parameter is one line ``<node>: error: parameter ...`` and status 2.
:func:`declare_parameters` declares each parameter with its type, range, choices and
``read_only`` flag, checks values with gridnav's one coercer, lets ``-p name:=value`` beat a
parameters file (even the node's own section) and warns of undeclared keys: docs/ros.md,
Parameters.  :meth:`GridnavNode.guard` wraps callbacks: an exception inside one is logged (one
line, throttled) and the message dropped, never fatal -- under rclpy's EventsExecutor an escaping
exception would kill the process.
"""

from __future__ import annotations

import functools
import gc
import math
import sys
import time
from typing import Any, Callable, Sequence

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType,
                                SetParametersResult)
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from ..core.base.errors import ConfigError
from . import compat
from .distro import choose_stamped
from .params import (ALIASES, ROS_BUILTIN, ParamSpec, canonical_params, params_file_mapping, read_params_file,
                     validate)

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_CONFIG = 2
RECORDER_NODE = "recorder_node"     # recorder_node's name (what a recorder_wait waits for)

_ROS_TYPES = {"bool": ParameterType.PARAMETER_BOOL, "int": ParameterType.PARAMETER_INTEGER,
              "float": ParameterType.PARAMETER_DOUBLE, "str": ParameterType.PARAMETER_STRING}
INT64_MAX = 2 ** 63 - 1
LOG_TEXTS = 256         # throttled log texts kept; beyond, those whose throttle has expired are forgotten


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """The ROS parameter descriptor of ``spec``: type, range, choices, read-only."""
    d = ParameterDescriptor(description=spec.description, read_only=not spec.dynamic)
    if spec.kind in _ROS_TYPES and spec.default is not None:
        d.type = _ROS_TYPES[spec.kind]
    elif spec.kind in _ROS_TYPES:
        d.dynamic_typing = True         # unset by default (the algorithm's or the world's own), or a value
        d.additional_constraints = f"a {spec.kind}, or unset"
    else:
        d.dynamic_typing = True         # a cell: [row, col], or unset
        d.additional_constraints = "[row, col] of two non-negative integers, or unset ([] / null)"
    low = spec.minimum
    high = spec.maximum
    if spec.kind == "int" and (low is not None or high is not None):
        d.integer_range = [IntegerRange(from_value=int(low) if low is not None else -INT64_MAX,
                                        to_value=int(high) if high is not None else INT64_MAX, step=0)]
    elif spec.kind == "float" and (low is not None or high is not None):
        d.floating_point_range = [FloatingPointRange(
            from_value=float(low) if low is not None else -math.inf,
            to_value=float(high) if high is not None else math.inf, step=0.0)]
    constraints = []
    if spec.choices:
        constraints.append("one of: " + spec.allowed())
    elif spec.exclusive_minimum:
        constraints.append(spec.allowed())
    if constraints:
        d.additional_constraints = "; ".join(constraints)
    return d


def _ros_args(argv: Sequence[str], flags: tuple[str, ...]):
    """The values of the ``flags`` (``-p``, ``--params-file``, ...) in ``argv``'s ``--ros-args`` sections."""
    args, inside, i = list(argv), False, 0
    while i < len(args):
        arg = args[i]
        if arg == "--ros-args":
            inside = True
        elif arg == "--":
            inside = False
        elif inside and arg in flags and i + 1 < len(args):
            i += 1
            yield args[i]
        i += 1


def command_line_params(argv: Sequence[str], node_name: str) -> dict[str, Any]:
    """The ``-p [node:]name:=value`` rules of ``argv``'s ``--ros-args`` sections that apply to
    ``node_name``, values read as YAML (as rcl reads them).
    """
    import yaml

    out: dict[str, Any] = {}
    for rule in _ros_args(argv, ("-p", "--param")):
        name, sep, text = rule.partition(":=")
        node, colon, pname = name.rpartition(":")
        if sep and (not colon or node.lstrip("/") in (node_name, "*", "**")):
            try:
                value = yaml.safe_load(text) if text else ""
            except yaml.YAMLError:
                value = text
            out[pname if colon else name] = value
    return out


def params_files(argv: Sequence[str]) -> list[str]:
    """The ``--params-file`` paths of ``argv``'s ``--ros-args`` sections."""
    return list(_ros_args(argv, ("--params-file",)))


def declare_parameters(node: Node, specs: Sequence[ParamSpec], argv: Sequence[str] = ()) -> dict[str, Any]:
    """Declare every parameter of ``specs`` on ``node``; the checked values (see the module docstring)."""
    overrides = canonical_params({name: p.value for name, p in getattr(node, "_parameter_overrides", {}).items()})
    cli = canonical_params(command_line_params(argv, node.get_name()))
    overrides.update(cli)
    values: dict[str, Any] = {}
    for s in specs:
        value = s.check(overrides.get(s.name, s.default))
        values[s.name] = value
        node.declare_parameter(s.name, value, descriptor(s), ignore_override=True)
    _report_unknown(node, {s.name for s in specs}, cli, argv)
    return values


def _report_unknown(node: Node, declared: set[str], cli: dict[str, Any], argv: Sequence[str]) -> None:
    name = node.get_name()
    logger = node.get_logger()
    given: dict[str, str] = {k: "-p" for k in cli}
    for path in params_files(argv):
        try:
            sections = read_params_file(path, nodes=None)
        except ConfigError as exc:
            logger.warning(f"--params-file {path}: {exc}")
            continue
        for key, section in sections.items():
            if key == name:
                given.update({k: f"--params-file {path} ({name})" for k in section})
    for key, where in given.items():
        if ALIASES.get(key, key) not in declared and not node.has_parameter(key):
            logger.warning(f"ignoring unknown parameter {key!r} from {where}: {name} does not declare it")


def preflight_params(specs: Sequence[ParamSpec], node_name: str, argv: Sequence[str]) -> dict[str, Any]:
    """The node's parameters as its command line gives them, checked -- before ROS starts.

    Reads the ``--params-file`` files (the /** section, then the node's own)
    and the ``-p`` rules of ``argv`` the way the node will see them, so that a
    bad value is reported (one line, exit 2) without ever creating a DDS
    participant: a participant torn down while discovery is still running can
    crash Fast DDS (seen as a rare SIGSEGV in ``destroy_node`` under load).
    """
    name = _remapped_name(argv) or node_name
    given: dict[str, Any] = {}
    for path in params_files(argv):
        params_file_mapping(path)       # not a mapping of sections: refused, as gridnav train refuses it
        try:
            sections = read_params_file(path, nodes=None)
        except ConfigError:
            continue            # a section rcl reads its own way (a namespace): the node warns of it
        given.update(sections.get("/**", {}))
        given.update(sections.get(name, {}))
    given.update(canonical_params(command_line_params(argv, name)))
    declared = {s.name for s in specs} | set(ROS_BUILTIN)
    return validate(specs, {k: v for k, v in given.items() if k in declared})


def _remapped_name(argv: Sequence[str]) -> str | None:
    name = None
    for rule in _ros_args(argv, ("-r", "--remap")):
        key, sep, value = rule.partition(":=")
        if sep and key.split(":")[-1] == "__node":
            name = value
    return name


class GridnavNode(Node):
    """A gridnav node: checked parameters, contained callbacks, a clean stop.

    Subclasses set ``NAME`` and ``SPECS`` (a function giving the parameter
    specs), may override :meth:`configure` -- the pure part of start-up, run
    on the checked parameters before ROS starts -- and build their interfaces
    in ``__init__`` after calling this one, using ``self.setup``.  If that
    raises, :func:`run_node` still destroys the half-built node before ROS
    shuts down (see :meth:`build`).
    """

    NAME = "gridnav_node"
    SPECS: Callable[[], Sequence[ParamSpec]] = staticmethod(lambda: ())

    def __init__(self, context, argv: Sequence[str] = (), preflight: tuple[dict, Any] | None = None) -> None:
        super().__init__(self.NAME, context=context)
        specs = list(self.SPECS())
        self.specs = {s.name: s for s in specs}
        self.finished = False
        self.exit_code = EXIT_OK
        self._errors: dict[str, int] = {}
        self._log_until: dict[tuple[str, int, str], float] = {}    # a throttled text: silent until then
        self._stopped = False
        self.spin_executor = None       # set by run_node: the executor spinning this node
        self.params = declare_parameters(self, specs, argv)
        if preflight is not None and preflight[0] == self.params:
            self.setup = preflight[1]
        else:                   # rcl saw the files differently (namespaces, wildcards): configure again
            self.setup = self.configure(self.params)
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def log(self, level: str, text: str, throttle: float = 0.0) -> None:
        """Log ``text`` at ``level`` (debug | info | warning | error); the same text from the same
        call site at most every ``throttle`` s (a flood of one bad message is one line, two different
        bad messages are two).

        Throttled here, not by rclpy: rclpy refuses a call site whose severity
        or throttle changes between calls, and throttles a site whatever it says.
        """
        if throttle:
            caller = sys._getframe(1)
            key = (caller.f_code.co_filename, caller.f_lineno, text)
            now = time.monotonic()
            if now < self._log_until.get(key, -math.inf):
                return
            if len(self._log_until) >= LOG_TEXTS:     # distinct texts (bad values, poses) must not pile up
                self._log_until = {k: until for k, until in self._log_until.items() if until > now}
            self._log_until[key] = now + throttle
        logger = self.get_logger()      # one line per severity: rclpy ties a call site to one
        if level == "debug":
            logger.debug(text)
        elif level == "info":
            logger.info(text)
        elif level == "warning":
            logger.warning(text)
        else:
            logger.error(text)

    @classmethod
    def configure(cls, params: dict[str, Any]) -> Any:
        """The pure part of start-up (no rclpy): build what the node needs from its checked
        parameters; a ConfigError here is reported before ROS starts.
        """
        return None

    @classmethod
    def build(cls, context, argv: Sequence[str], holder: list, preflight=None) -> "GridnavNode":
        """``cls(context, argv, preflight)``, appended to ``holder`` as soon as the Node exists."""
        node = cls.__new__(cls)
        holder.append(node)
        node.__init__(context, argv, preflight)
        return node

    def _on_set_parameters(self, params) -> SetParametersResult:
        changes = {}
        for p in params:
            spec = self.specs.get(p.name)
            if spec is None:
                continue            # rclpy's own (use_sim_time): rclpy checks it
            if not spec.dynamic:
                return SetParametersResult(successful=False, reason=f"{p.name} is read at start-up: "
                                           "restart the node to change it")
            try:
                changes[p.name] = spec.check(p.value)
            except ConfigError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        self.params.update(changes)
        for key, value in changes.items():
            self.get_logger().info(f"parameter {key} set to {value!r}")
        return SetParametersResult(successful=True)

    def guard(self, callback: Callable) -> Callable:
        """``callback``, but an exception in it is logged (throttled) and contained."""
        where = getattr(callback, "__name__", "callback")

        @functools.wraps(callback)
        def contained(*args, **kwargs):
            try:
                return callback(*args, **kwargs)
            except Exception as exc:  # noqa: BLE001 - a bad message must never kill the node
                n = self._errors.get(where, 0) + 1
                self._errors[where] = n
                self.get_logger().error(f"{where}: dropped after {type(exc).__name__}: "
                                        f"{_one_line(exc)} (error {n} here)",
                                        throttle_duration_sec=5.0)
                return None
        return contained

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

    def stop_once(self, signal_name: str | None) -> None:
        """:meth:`on_stop`, the first time only."""
        if not self._stopped:
            self._stopped = True
            self.on_stop(signal_name)

    def spin_briefly(self, condition: Callable[[], bool], timeout: float) -> bool:
        """While stopping: handle callbacks until ``condition()`` or ``timeout`` s; whether it held."""
        end = time.monotonic() + timeout
        while not condition():
            if self.spin_executor is None or not self.context.ok() or time.monotonic() > end:
                return False
            self.spin_executor.spin_once(timeout_sec=0.05)
        return True


class CmdVelMatcher:
    """Finds the /cmd_vel type of the peers from the ROS graph, instead of guessing.

    DDS never connects a Twist publisher to a TwistStamped subscriber: both
    sides would just wait.  :meth:`check` (on a timer) looks at the peers on
    the topic -- its publishers for sim_node, its subscribers for agent_node --
    and calls ``switch(stamped)`` when they take the other kind than ``stamped``
    (:func:`choose_stamped`; both kinds: the parameter wins, with a warning).
    """

    PARAMETER = "enable_stamped_cmd_vel"

    def __init__(self, node: Node, topic: str, preferred: bool, publishers: bool, switch) -> None:
        self.node, self.topic, self.publishers, self.switch = node, topic, publishers, switch
        self.preferred = preferred
        self.stamped: bool | None = None
        self._warned_both = False

    def peer_types(self) -> set[str]:
        infos = (self.node.get_publishers_info_by_topic(self.topic) if self.publishers
                 else self.node.get_subscriptions_info_by_topic(self.topic))
        own = (self.node.get_name(), self.node.get_namespace())
        return {i.topic_type for i in infos if (i.node_name, i.node_namespace) != own}

    def check(self) -> bool | None:
        """Look at the graph; the type in use (None while no peer has shown one)."""
        choice, ambiguous = choose_stamped(self.peer_types(), self.preferred)
        if ambiguous and not self._warned_both:
            self._warned_both = True
            self.node.get_logger().warning(
                f"both Twist and TwistStamped peers on {self.topic}: using "
                f"{'TwistStamped' if choice else 'Twist'} ({self.PARAMETER}:={str(choice).lower()})")
        if choice is not None and choice != self.stamped:
            role = "publishers" if self.publishers else "subscribers"
            self.node.get_logger().info(
                f"{self.topic}: {'TwistStamped' if choice else 'Twist'}, the type its {role} use"
                + ("" if choice == self.preferred else
                   f" (not {self.PARAMETER}:={str(self.preferred).lower()})"))
            self.stamped = choice
            self.switch(choice)
        return self.stamped


def argv_world_family(argv: Sequence[str] | None, cls) -> str:
    """``arena``, ``nav`` or ``grid``: the family of the world the parameters of ``argv`` name for node ``cls``
    (``main`` then runs that family's node).  A parameter that does not check: ``grid``, whose start-up reports it.
    """
    from .params import world_family

    try:
        params = preflight_params(cls.SPECS(), cls.NAME, list(sys.argv if argv is None else argv))
    except ConfigError:
        return "grid"
    return world_family(params["world"])


def run_node(cls, argv: Sequence[str] | None = None) -> int:
    """Check the parameters, start ROS, build ``cls``, spin, stop; the exit status.

    Teardown always runs in the same order, whatever happened: executor,
    node, context (a node left to the garbage collector after its context is
    gone can crash the process).
    """
    name = cls.NAME
    args = list(sys.argv if argv is None else argv)
    stop = compat.StopRequest()
    ctx = executor = None
    holder: list[GridnavNode] = []
    try:
        values = preflight_params(cls.SPECS(), name, args)
        setup = cls.configure(values)
        try:
            ctx = compat.init_context(args)
        except Exception as exc:  # noqa: BLE001 - rcl reports bad --ros-args as RCLError
            print(f"{name}: error: cannot start ROS: {_one_line(exc)}", file=sys.stderr)
            return EXIT_CONFIG
        node = cls.build(ctx, args, holder, (values, setup))
        if node.finished:
            return node.exit_code
        executor = compat.make_executor(ctx, node.params.get("executor", "single_threaded"))
        if node.params.get("executor") == "events" and isinstance(executor, SingleThreadedExecutor):
            node.get_logger().info("rclpy has no EventsExecutor here: using SingleThreadedExecutor")
        executor.add_node(node)
        node.spin_executor = executor
        compat.spin_until(executor, ctx, lambda: node.finished or stop.requested)
        sig = None if stop.signal is None else ("SIGINT" if stop.signal == 2 else "SIGTERM")
        node.stop_once(sig)
        if stop.requested and not node.finished:
            return EXIT_OK
        return node.exit_code
    except ConfigError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        return EXIT_CONFIG
    except KeyboardInterrupt:        # a second, later Ctrl-C: stop now, saving what can be saved
        stop.closing()
        code = EXIT_OK
        for node in holder:
            try:
                node.stop_once("SIGINT")
            except BaseException:  # noqa: BLE001 - already stopping
                code = 130
        return code
    finally:
        stop.closing()
        if executor is not None:
            try:
                executor.shutdown(timeout_sec=1.0)
            except Exception:  # noqa: BLE001
                pass
        for node in holder:
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001
                pass
        compat.shutdown(ctx)
        stop.restore(ignore=True)     # the process exits next: a late forwarded signal is moot
        gc.freeze()     # ... and frees its objects: collecting them (torch's, the learner's) took seconds


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text[:300] or type(exc).__name__
