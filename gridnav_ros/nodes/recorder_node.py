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

"""``recorder_node``: record topics into a rosbag2 bag (MCAP storage) with the pure-Python ``rosbags``.

    ros2 run gridnav_ros recorder_node --ros-args -p bag:=runs/g4-bag
    gridnav_launch --world grid4 --episodes 20 --record runs/g4-bag      # starts it first

What ``ros2 bag record`` does, in a venv that has no rosbag2: types looked up from the graph, the
serialized messages recorded unchanged (``raw=True``), the publishers' QoS (latched topics replay
latched), message definitions from rosbags' typestore checked against the graph's type hashes, and on
SIGINT/SIGTERM a drain, then the bag closed and exit 0.  A ``bag`` folder that is not empty is refused
before ROS starts (one line, exit 2); ``recorder/ready`` (latched) tells an agent_node that waits for it
(``recorder_wait``) when every ``ready_topics`` topic is recorded.  The details: ``docs/recording.md``.
"""

from __future__ import annotations

import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

from rclpy.clock import Clock, ClockType
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)
from std_msgs.msg import String

from ..bag import BAG_VERSION, DEFAULT_TOPICS, check_record_dir, parse_topics, typestore_for
from ..core.base.errors import ConfigError
from . import qos
from .common import EXIT_FAILURE, RECORDER_NODE, GridnavNode, run_node
from .compat import optional_message
from .distro import ros_distro
from .params import ParamSpec

NODE_NAME = RECORDER_NODE
QUIET_S = 0.3           # on stop: the topics count as quiet after this long without a message


def recorder_specs() -> list[ParamSpec]:
    """Parameters of ``recorder_node``."""
    return [
        ParamSpec("bag", "", "str", "the bag folder to create (a new path, or an empty folder)"),
        ParamSpec("topics", ",".join(DEFAULT_TOPICS), "str",
                  "topics to record, comma-separated; each one once something publishes it"),
        ParamSpec("depth", 1000, "int", "history depth of each subscription (messages held while "
                  "writing lags behind)", minimum=1),
        ParamSpec("discovery_period", 0.1, "float", "seconds between looks at the ROS graph for "
                  "publishers of the topics", minimum=0.0, exclusive_minimum=True),
        ParamSpec("drain_timeout", 3.0, "float", "on stop: at most this many seconds writing what still "
                  "arrives before the bag is closed", minimum=0.0),
        ParamSpec("ready_topics", "", "str", "the topics (comma-separated) that must be recorded, matched to "
                  "their publishers, before recorder/ready (latched) says so: an agent_node with recorder_wait "
                  "starts then"),
        ParamSpec("executor", "events", "str", "events: rclpy's EventsExecutor, falls back to "
                  "single_threaded where missing", choices=("events", "single_threaded")),
    ]


# ------------------------------------------------------------------- QoS

_INFINITE_NS = 2 ** 63 - 1


def _duration(value) -> tuple[int, int]:
    ns = int(getattr(value, "nanoseconds", 0))
    return divmod(min(max(ns, 0), _INFINITE_NS), 1_000_000_000)


def rosbags_qos(profile: QoSProfile):
    """An rclpy QoS profile (a publisher's offered one) as rosbags' ``Qos``, for the bag's metadata."""
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                    QosTime)

    def conv(target, policy_cls, value):
        try:
            return target[policy_cls(int(value)).name]
        except (KeyError, ValueError):
            return target.UNKNOWN

    return Qos(conv(QosHistory, HistoryPolicy, profile.history), int(profile.depth),
               conv(QosReliability, ReliabilityPolicy, profile.reliability),
               conv(QosDurability, DurabilityPolicy, profile.durability),
               QosTime(*_duration(profile.deadline)), QosTime(*_duration(profile.lifespan)),
               conv(QosLiveliness, LivelinessPolicy, profile.liveliness),
               QosTime(*_duration(profile.liveliness_lease_duration)),
               bool(profile.avoid_ros_namespace_conventions))


def adapted_qos(offered: Sequence[QoSProfile], depth: int) -> QoSProfile:
    """The subscription that matches every offered profile and keeps the most (rosbag2's rule)."""
    reliable = all(int(p.reliability) == ReliabilityPolicy.RELIABLE for p in offered)
    latched = bool(offered) and all(int(p.durability) == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def matches(sub: QoSProfile, offered: Sequence[QoSProfile]) -> bool:
    """Whether a subscription with ``sub`` is connected to every publisher offering ``offered``."""
    for p in offered:
        if sub.reliability == ReliabilityPolicy.RELIABLE and int(p.reliability) != ReliabilityPolicy.RELIABLE:
            return False
        if sub.durability == DurabilityPolicy.TRANSIENT_LOCAL and \
                int(p.durability) != DurabilityPolicy.TRANSIENT_LOCAL:
            return False
    return True


def message_class(type_name: str):
    """The rclpy message class of ``pkg/msg/Name``; None if it is not installed."""
    pkg, _, name = type_name.partition("/msg/")
    return optional_message(pkg, name)


# ------------------------------------------------------------------ node

@dataclass
class Recording:
    """One (topic, type) being recorded."""

    topic: str
    type_name: str
    msg_cls: Any
    qos: QoSProfile
    subscription: Any = None
    offered: list = field(default_factory=list)       # rosbags Qos of the publishers, as last seen
    connection: Any = None                              # the bag's connection, from the first message
    count: int = 0
    from_publishers: bool = True


class RecorderNode(GridnavNode):
    """Subscribes to the topics as they appear and writes every message into the bag."""

    NAME = NODE_NAME
    SPECS = staticmethod(recorder_specs)

    @classmethod
    def configure(cls, params: dict[str, Any]) -> dict[str, Any]:
        """The bag folder (new or empty) and the topic lists, checked before ROS starts."""
        if not params["bag"].strip():
            raise ConfigError("parameter bag must name the bag folder to write (-p bag:=DIR)")
        path = check_record_dir(params["bag"])
        topics = parse_topics(params["topics"])
        if not topics:
            raise ConfigError("parameter topics names no topic")
        ready = parse_topics(params["ready_topics"])
        unknown = [t for t in ready if t not in topics]
        if unknown:
            raise ConfigError(f"parameter ready_topics: {', '.join(unknown)} not in topics")
        return {"bag": path, "topics": topics, "ready": ready}

    def __init__(self, context, argv: Sequence[str] = (), preflight=None) -> None:
        super().__init__(context, argv, preflight)
        self.writer = None
        self.path: Path = self.setup["bag"]
        self.topics: tuple[str, ...] = self.setup["topics"]
        self.ready_topics: tuple[str, ...] = self.setup["ready"]
        self.recordings: dict[tuple[str, str], Recording] = {}
        self.skipped: set[tuple[str, str]] = set()
        self.messages = 0
        self.last_message = time.monotonic()
        self.ready_sent = False
        self.ready_pub = self.create_publisher(String, "recorder/ready", qos.LATCHED)
        self.distro = ros_distro()
        self.typestore = typestore_for(self.distro)
        self._open_bag()
        self.create_timer(self.params["discovery_period"], self.guard(self._discover),
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"recording to {self.path} (MCAP, {self.distro} message definitions): "
                               f"{', '.join(self.topics)}")
        self._discover()

    # ----------------------------------------------------------------- bag
    def _open_bag(self) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer

        if self.path.is_dir():
            self.path.rmdir()           # an empty folder (checked): rosbags creates the bag folder itself
        writer = Writer(self.path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        writer.set_custom_data("gridnav_ros.recorder", NODE_NAME)
        writer.set_custom_data("gridnav_ros.ros_distro", self.distro)
        writer.open()
        self.writer = writer

    def close_bag(self) -> bool:
        """Close the bag (its MCAP summary and metadata.yaml); whether it closed cleanly.  Idempotent."""
        writer, self.writer = getattr(self, "writer", None), None
        if writer is None:
            return True
        try:
            writer.close()
        except Exception as exc:  # noqa: BLE001 - report it, release the file
            print(f"{NODE_NAME}: error: could not close the bag {self.path}: {exc}", file=sys.stderr, flush=True)
            try:
                writer.abort()
            except Exception:  # noqa: BLE001
                pass
            return False
        per_topic = {}
        for rec in self.recordings.values():
            if rec.count:
                per_topic[rec.topic] = per_topic.get(rec.topic, 0) + rec.count
        shown = ", ".join(f"{t} {n}" for t, n in sorted(per_topic.items()))
        shown = f" ({shown})" if shown else ""
        try:
            self.get_logger().info(f"bag {self.path} closed: {self.messages} messages{shown}")
        except Exception:  # noqa: BLE001 - logging after the context is gone
            pass
        return True

    def _on_message(self, rec: Recording, data: bytes) -> None:
        if self.writer is None:
            return
        stamp = self.get_clock().now().nanoseconds
        if rec.connection is None:
            offered = rec.offered or [rosbags_qos(rec.qos)]
            rec.connection = self.writer.add_connection(rec.topic, rec.type_name, typestore=self.typestore,
                                                        offered_qos_profiles=offered)
        try:
            self.writer.write(rec.connection, stamp, bytes(data))
        except OSError as exc:
            self.fail(f"cannot write to the bag {self.path}: {exc}", EXIT_FAILURE)
            return
        rec.count += 1
        self.messages += 1
        self.last_message = time.monotonic()

    # ----------------------------------------------------------- discovery
    def _peers(self, infos) -> list:
        own = (self.get_name(), self.get_namespace())
        return [i for i in infos if (i.node_name, i.node_namespace) != own]

    def _discover(self) -> None:
        if self.writer is None:
            return
        for topic in self.topics:
            publishers = self._peers(self.get_publishers_info_by_topic(topic))
            if publishers:
                by_type: dict[str, list] = {}
                for info in publishers:
                    by_type.setdefault(info.topic_type, []).append(info)
                for type_name, infos in by_type.items():
                    self._follow(topic, type_name, infos)
            elif not any(key[0] == topic for key in self.recordings):
                readers = self._peers(self.get_subscriptions_info_by_topic(topic))
                types = {i.topic_type for i in readers}
                if len(types) == 1 and all(int(i.qos_profile.durability) == DurabilityPolicy.VOLATILE
                                           for i in readers):
                    profile = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=self.params["depth"],
                                         reliability=ReliabilityPolicy.RELIABLE,
                                         durability=DurabilityPolicy.VOLATILE)
                    self._subscribe(topic, types.pop(), profile, [], from_publishers=False)
        self._check_ready()

    def _follow(self, topic: str, type_name: str, infos: list) -> None:
        offered = [i.qos_profile for i in infos]
        rec = self.recordings.get((topic, type_name))
        if rec is None:
            self._subscribe(topic, type_name, adapted_qos(offered, self.params["depth"]), infos)
            return
        rec.from_publishers = True
        if rec.connection is None:
            rec.offered = [rosbags_qos(p) for p in offered]
        if not matches(rec.qos, offered):
            new = adapted_qos(offered, self.params["depth"])
            self.get_logger().warning(f"{topic}: a publisher offers {_words(offered)}: subscribing again "
                                      f"({_words([new])})")
            self.destroy_subscription(rec.subscription)
            rec.qos = new
            rec.subscription = self.create_subscription(rec.msg_cls, topic, self._callback(rec), new, raw=True)

    def _subscribe(self, topic: str, type_name: str, profile: QoSProfile, infos: list,
                   from_publishers: bool = True) -> None:
        key = (topic, type_name)
        if key in self.skipped:
            return
        why = None
        msg_cls = message_class(type_name)
        if msg_cls is None:
            why = "its Python message package is not installed"
        elif type_name not in self.typestore.fielddefs:
            why = f"rosbags' {self.distro} typestore has no definition of it"
        if why:
            self.skipped.add(key)
            self.get_logger().warning(f"not recording {topic} ({type_name}): {why}")
            return
        hashes = {str(getattr(i, "topic_type_hash", "")) for i in infos} - {"", "None"}
        ours = self.typestore.hash_rihs01(type_name)
        if hashes and ours not in hashes:
            self.get_logger().warning(f"{topic}: the publishers' {type_name} ({', '.join(sorted(hashes))}) is "
                                      f"not rosbags' {self.distro} one ({ours}): the bag's definition may not "
                                      "fit its messages")
        rec = Recording(topic, type_name, msg_cls, profile, offered=[rosbags_qos(i.qos_profile) for i in infos],
                        from_publishers=from_publishers)
        rec.subscription = self.create_subscription(msg_cls, topic, self._callback(rec), profile, raw=True)
        self.recordings[key] = rec
        self.get_logger().info(f"recording {topic} ({type_name}, {_words([profile])})")

    def _callback(self, rec: Recording):
        def on_message(data: bytes) -> None:
            self._on_message(rec, data)
        on_message.__name__ = f"on_message[{rec.topic}]"
        return self.guard(on_message)

    def _check_ready(self) -> None:
        """recorder/ready (latched), once every ready topic is recorded from its publishers, matched to them."""
        if self.ready_sent:
            return
        for topic in self.ready_topics:
            recs = [r for (t, _), r in self.recordings.items() if t == topic and r.from_publishers]
            if not recs or any(r.subscription.get_publisher_count() == 0 for r in recs):
                return
        self.ready_pub.publish(String(data="\n".join(f"{r.topic} {r.type_name}" for r in self.recordings.values())))
        self.ready_sent = True

    # ------------------------------------------------------------- stopping
    def on_stop(self, signal_name: str | None) -> None:
        """Write what is still arriving until the topics are quiet, then close the bag.

        SIGINT and SIGTERM are ignored from here on: a second Ctrl-C (which would raise
        KeyboardInterrupt in the middle of a write) cannot cut the bag short; the process
        exits once the bag is closed (at most ``drain_timeout`` s and the close).
        """
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                signal.signal(sig, signal.SIG_IGN)
            except ValueError:      # not the main thread: no handlers to replace
                break
        start = time.monotonic()
        self.spin_briefly(lambda: time.monotonic() - max(self.last_message, start) > QUIET_S,
                          self.params["drain_timeout"])
        if not self.close_bag():
            self.finish(EXIT_FAILURE)

    def destroy_node(self):
        """Close the bag first, whatever stopped the node (an error in start-up included)."""
        self.close_bag()
        return super().destroy_node()


def _words(profiles: Sequence[QoSProfile]) -> str:
    out = set()
    for p in profiles:
        rel = "reliable" if int(p.reliability) == ReliabilityPolicy.RELIABLE else "best effort"
        dur = "transient local" if int(p.durability) == DurabilityPolicy.TRANSIENT_LOCAL else "volatile"
        out.add(f"{rel}, {dur}")
    return " / ".join(sorted(out))


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``recorder_node``."""
    return run_node(RecorderNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())


__all__ = ["RecorderNode", "adapted_qos", "main", "matches", "recorder_specs", "rosbags_qos"]
