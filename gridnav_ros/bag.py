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

"""rosbag2 bags of a run: the record folder rules, the typestore, and ``gridnav bag summary``.

Bags are written by ``recorder_node`` (``gridnav_launch --record DIR``,
``record:=DIR`` in the launch files) with the pure-Python ``rosbags`` library:
rosbag2 format version 9, MCAP storage, one file per bag, so ``ros2 bag info``,
``ros2 bag play`` and Foxglove read them.  Nothing here imports rclpy::

    gridnav bag summary runs/g4-bag                 # topics, types, counts, duration; curves.png
    gridnav bag summary runs/g4-bag --out g4.png    # the learning curve elsewhere

The learning curve is drawn from the bag's ``/episode_stats`` messages alone
(the JSON objects the trainer publishes) with the run folder's own plot
(:func:`gridnav_ros.core.records.runlog.plot_curves`).
"""

from __future__ import annotations

import argparse
import json
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .core.base.errors import ConfigError

#: What ``--record`` records: the training loop, the map and goal, the stats, and
#: agent_node's visualisation topics (each one only if something publishes it).
DEFAULT_TOPICS = ("/episode_stats", "/odom", "/cmd_vel", "/map", "/goal_pose",
                  "/policy_markers", "/value_map", "/greedy_path", "/trajectory")
STATS_TOPIC = "/episode_stats"
BAG_VERSION = 9         # rosbag2's format of Jazzy and Kilted (QoS profiles as YAML lists)
CURVE_FILE = "curves.png"
#: The --help epilog (test/test_cli.py runs or parses each).
EXAMPLES = ("gridnav_launch --world grid4 --episodes 20 --algo q_learning --record runs/g4-bag",
            "gridnav bag summary runs/g4-bag",
            "gridnav bag summary runs/g4-bag --out g4.png")


def parse_topics(text: str) -> tuple[str, ...]:
    """Topic names from a comma- or space-separated list, absolute (``odom`` -> ``/odom``), in order."""
    names: list[str] = []
    for item in text.replace(",", " ").split():
        name = item if item.startswith("/") else "/" + item
        if name not in names:
            names.append(name)
    return tuple(names)


def is_bag(path: Path) -> bool:
    """Whether ``path`` is a rosbag2 folder (it holds ``metadata.yaml``)."""
    return path.is_dir() and (path / "metadata.yaml").is_file()


def check_record_dir(path: str | Path) -> Path:
    """The absolute bag folder to record into; ConfigError unless it is new or an empty folder.

    A bag is never appended to or overwritten (neither does ``ros2 bag record``).
    """
    p = Path(path).expanduser().absolute()
    if not str(path).strip():
        raise ConfigError("the record folder is empty: name a new folder for the bag")
    if p.exists() or p.is_symlink():
        if is_bag(p):
            raise ConfigError(f"record folder {str(p)!r} already holds a bag: not overwriting it "
                              "(name a new folder)")
        if not p.is_dir():
            raise ConfigError(f"record folder {str(p)!r} exists and is not a folder (nor a bag)")
        if any(p.iterdir()):
            raise ConfigError(f"record folder {str(p)!r} exists, is not a bag and is not empty "
                              "(name a new folder)")
    elif p.parent.exists() and not p.parent.is_dir():
        raise ConfigError(f"record folder {str(p)!r}: {str(p.parent)!r} is not a folder")
    return p


def typestore_for(distro: str):
    """The typestore of rosbags for the ROS 2 distribution ``distro`` (jazzy, kilted, ...; else the latest)."""
    from rosbags.typesys import Stores, get_typestore

    store = getattr(Stores, f"ROS2_{distro.upper()}", None)
    return get_typestore(store if store is not None else Stores.LATEST)


# ---------------------------------------------------------------- reading

@dataclass
class TopicSummary:
    """One topic of a bag: its type(s), message count and offered QoS."""

    name: str
    types: list[str]
    count: int
    qos: str


@dataclass
class BagSummary:
    """What :func:`read_bag` found in a bag."""

    path: Path
    storage: str
    version: int | None
    ros_distro: str | None
    start_ns: int
    duration_ns: int
    message_count: int
    custom: dict[str, str] = field(default_factory=dict)
    topics: list[TopicSummary] = field(default_factory=list)
    stats: list[dict[str, Any]] = field(default_factory=list)
    bad_stats: int = 0

    @property
    def duration_s(self) -> float:
        return self.duration_ns / 1e9 if self.message_count else 0.0


def _qos_words(profiles) -> str:
    """``reliable, transient_local`` for a topic's offered profiles (``mixed`` when they differ)."""
    if not profiles:
        return "-"
    words = set()
    for q in profiles:
        words.add(f"{q.reliability.name.lower()}, {q.durability.name.lower()}")
    return words.pop() if len(words) == 1 else "mixed: " + " / ".join(sorted(words))


def _metadata(path: Path) -> dict[str, Any]:
    import yaml

    try:
        data = yaml.safe_load((path / "metadata.yaml").read_text())
        info = data["rosbag2_bagfile_information"]
    except (OSError, ValueError, yaml.YAMLError, TypeError, KeyError) as exc:      # ValueError: not UTF-8
        raise ConfigError(f"bag {str(path)!r}: unreadable metadata.yaml ({type(exc).__name__})") from None
    if not isinstance(info, dict):
        raise ConfigError(f"bag {str(path)!r}: metadata.yaml holds no rosbag2_bagfile_information")
    return info


def read_bag(path: str | Path) -> BagSummary:
    """Topics, counts, duration and the ``/episode_stats`` records of the bag at ``path``.

    ConfigError (one line naming the folder) if it is missing, not a bag or unreadable.
    """
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.rosbag2 import ReaderError

    p = Path(path).expanduser()
    if not p.exists():
        raise ConfigError(f"bag {str(p)!r} does not exist")
    if p.is_dir() and not is_bag(p):
        raise ConfigError(f"bag {str(p)!r} is not a rosbag2 bag (no metadata.yaml)")
    info = _metadata(p) if p.is_dir() else {"storage_identifier": p.suffix.lstrip(".")}
    try:
        with AnyReader([p]) as reader:
            out = BagSummary(p, str(info.get("storage_identifier") or "?"), info.get("version"),
                             info.get("ros_distro"), reader.start_time, reader.duration, reader.message_count,
                             dict(info.get("custom_data") or {}))
            by_topic: dict[str, list] = {}
            for conn in reader.connections:
                by_topic.setdefault(conn.topic, []).append(conn)
            for name in sorted(by_topic):
                conns = by_topic[name]
                profiles = [q for c in conns for q in getattr(c.ext, "offered_qos_profiles", [])]
                out.topics.append(TopicSummary(name, sorted({c.msgtype for c in conns}),
                                               sum(c.msgcount for c in conns), _qos_words(profiles)))
            stats_conns = [c for c in by_topic.get(STATS_TOPIC, []) if c.msgtype == "std_msgs/msg/String"]
            if stats_conns:
                for conn, _t, raw in reader.messages(connections=stats_conns):
                    try:
                        record = json.loads(reader.deserialize(raw, conn.msgtype).data)
                    except ValueError:
                        out.bad_stats += 1
                        continue
                    if isinstance(record, dict) and "episode" in record:
                        out.stats.append(record)
                    else:
                        out.bad_stats += 1
    except (AnyReaderError, ReaderError, OSError, ValueError, KeyError, IndexError, EOFError, AssertionError,
            struct.error) as exc:         # a damaged or truncated file
        text = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise ConfigError(f"bag {str(p)!r} cannot be read: {text}") from None
    return out


def learning_records(stats: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The records of the curve: one per episode (the last one sent wins), in episode order."""
    by_episode: dict[int, dict[str, Any]] = {}
    for r in stats:
        by_episode[int(r["episode"])] = r
    return [by_episode[k] for k in sorted(by_episode)]


def format_summary(s: BagSummary) -> str:
    """The summary as text: the bag, then one row per topic, then the episodes."""
    writer = s.ros_distro or "?"
    if s.custom.get("gridnav_ros.recorder"):
        writer += f" in {s.custom['gridnav_ros.recorder']} on {s.custom.get('gridnav_ros.ros_distro', '?')}"
    lines = [f"bag: {s.path} (rosbag2 v{s.version or '?'}, {s.storage}, written by {writer})",
             f"messages: {s.message_count} over {s.duration_s:.3f} s"]
    if s.message_count:
        import datetime

        start = datetime.datetime.fromtimestamp(s.start_ns / 1e9, tz=datetime.timezone.utc)
        lines[-1] += f", from {start.isoformat(timespec='milliseconds')}"
    width = max([len("topic")] + [len(t.name) for t in s.topics])
    twidth = max([len("type")] + [len(", ".join(t.types)) for t in s.topics])
    lines.append(f"{'topic':<{width}}  {'type':<{twidth}}  {'count':>7}  offered qos")
    for t in s.topics:
        lines.append(f"{t.name:<{width}}  {', '.join(t.types):<{twidth}}  {t.count:>7}  {t.qos}")
    records = learning_records(s.stats)
    if records:
        last = records[-1]
        wins = sum(1 for r in records if r.get("success"))
        what = ", ".join(f"{k} {last[k]}" for k in ("algorithm", "world", "seed") if last.get(k) is not None)
        lines.append(f"episodes on {STATS_TOPIC}: {len(records)}{f' ({what})' if what else ''}; {wins} reached "
                     "the goal; "
                     f"last: steps {last.get('steps')}, return {last.get('return')}")
    else:
        lines.append(f"episodes on {STATS_TOPIC}: none")
    if s.bad_stats:
        lines.append(f"skipped {s.bad_stats} {STATS_TOPIC} messages that are not episode JSON objects")
    return "\n".join(lines)


def plot_bag_curves(s: BagSummary, out: Path) -> Path:
    """The learning curve of the bag's ``/episode_stats`` into ``out``; ConfigError if there is none."""
    from .core.records.runlog import plot_curves

    records = learning_records(s.stats)
    if not records:
        raise ConfigError(f"bag {str(s.path)!r} has no {STATS_TOPIC} episodes: no learning curve to plot")
    missing = sorted({k for k in ("steps", "return", "epsilon") for r in records if k not in r})
    if missing:
        raise ConfigError(f"bag {str(s.path)!r}: {STATS_TOPIC} records lack {', '.join(missing)}")
    last = records[-1]
    title = " ".join(str(last[k]) for k in ("algorithm", "world") if last.get(k) is not None)
    if last.get("seed") is not None:
        title += f" seed {last['seed']}"
    plot_curves(records, out, title=f"{title} (from the bag)".strip())
    return out


# -------------------------------------------------------------------- CLI

def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``summary`` (and its options) to the ``bag`` parser."""
    sub = parser.add_subparsers(dest="bag_command", required=True, parser_class=type(parser))
    p = sub.add_parser("summary", help="print a bag's topics, types, counts and duration; re-plot its "
                                       "learning curve from /episode_stats")
    p.add_argument("bag", help="the bag folder (gridnav_launch --record DIR, ros2 bag record -o DIR)")
    p.add_argument("--out", help=f"the learning curve's PNG (default: BAG/{CURVE_FILE})")
    p.add_argument("--no-plot", dest="plot", action="store_false", help="print the summary only")


def run_cli(args: argparse.Namespace) -> int:
    """``gridnav bag summary``: the summary on stdout, and the learning curve written (a line says where)."""
    summary = read_bag(args.bag)
    print(format_summary(summary), flush=True)
    if args.plot and learning_records(summary.stats):
        base = summary.path if summary.path.is_dir() else summary.path.parent
        out = Path(args.out) if args.out else base / CURVE_FILE
        plot_bag_curves(summary, out)
        print(f"learning curve: {out}")
    return 0
