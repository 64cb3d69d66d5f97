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

"""``gridnav bag summary`` on bags written here with rosbags' writer; the record folder rules; the
launcher's --record and --rviz checks.  No rclpy, no DDS.
"""

from __future__ import annotations

import json
import os
import stat

import numpy as np
import pytest

pytest.importorskip("rosbags")

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime  # noqa: E402
from rosbags.rosbag2 import StoragePlugin, Writer  # noqa: E402

from gridnav_ros import cli, launcher  # noqa: E402
from gridnav_ros.bag import check_record_dir, parse_topics, read_bag, typestore_for  # noqa: E402
from gridnav_ros.core.training.config import load_config  # noqa: E402
from gridnav_ros.core.base.errors import ConfigError  # noqa: E402
from gridnav_ros.core.training.session import run_training  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"
NEVER = QosTime(9223372036, 854775807)


def qos(durability: QosDurability, depth: int = 1) -> Qos:
    return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE, durability, NEVER, NEVER,
               QosLiveliness.AUTOMATIC, NEVER, False)


def headless_records(episodes: int = 7) -> list[dict]:
    _, _, recs = run_training(load_config(None, {"world": "grid4", "algo": "q_learning", "seed": 3,
                                                 "episodes": episodes}), write=False)
    out = []
    for r in recs:
        d = r.to_dict()
        d.update(algorithm="q_learning", world="grid4", seed=3)
        out.append(d)
    return out


def write_bag(path, records, with_map=True, odom=3, distro="kilted"):
    """A bag as recorder_node writes one: MCAP, version 9, the stats as JSON strings."""
    ts = typestore_for(distro)
    T = ts.types
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        t = 1_000_000_000
        if with_map:
            c = w.add_connection("/map", "nav_msgs/msg/OccupancyGrid", typestore=ts,
                                 offered_qos_profiles=[qos(QosDurability.TRANSIENT_LOCAL)])
            zero = T["builtin_interfaces/msg/Time"](sec=0, nanosec=0)
            origin = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
                                                 orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0,
                                                                                               w=1.0))
            msg = T["nav_msgs/msg/OccupancyGrid"](
                header=T["std_msgs/msg/Header"](stamp=zero, frame_id="map"),
                info=T["nav_msgs/msg/MapMetaData"](map_load_time=zero, resolution=0.16, width=2, height=1,
                                                   origin=origin),
                data=np.array([0, 100], dtype=np.int8))
            w.write(c, t, ts.serialize_cdr(msg, "nav_msgs/msg/OccupancyGrid"))
        if odom:
            c = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ts,
                                 offered_qos_profiles=[qos(QosDurability.VOLATILE, 10)])
            for i in range(odom):
                w.write(c, t + i, ts.serialize_cdr(_odom(ts, i), "nav_msgs/msg/Odometry"))
        if records is not None:
            c = w.add_connection("/episode_stats", "std_msgs/msg/String", typestore=ts,
                                 offered_qos_profiles=[qos(QosDurability.TRANSIENT_LOCAL, 1000)])
            for i, r in enumerate(records):
                w.write(c, t + 10 + i, ts.serialize_cdr(T["std_msgs/msg/String"](data=json.dumps(r)),
                                                        "std_msgs/msg/String"))
    return path


def _odom(ts, i):
    T = ts.types
    time = T["builtin_interfaces/msg/Time"](sec=i, nanosec=0)
    pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=0.16 * i, y=0.0, z=0.0),
                                       orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))
    cov = np.zeros(36, dtype=np.float64)
    vec = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    return T["nav_msgs/msg/Odometry"](
        header=T["std_msgs/msg/Header"](stamp=time, frame_id="odom"), child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=cov),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=T["geometry_msgs/msg/Twist"](linear=vec, angular=vec),
                                                         covariance=cov))


def one_error_line(capsys, prefix: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(prefix), err
    return err[0]


# ------------------------------------------------------------------ summary

def test_summary_prints_the_counts_and_replots_the_curve(tmp_path, capsys):
    records = headless_records(7)
    bag = write_bag(tmp_path / "bag", records)
    assert cli.main(["bag", "summary", str(bag)]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line.startswith("/")}
    assert rows["/episode_stats"][1:3] == ["std_msgs/msg/String", "7"]
    assert rows["/map"][1:3] == ["nav_msgs/msg/OccupancyGrid", "1"]
    assert rows["/odom"][1:3] == ["nav_msgs/msg/Odometry", "3"]
    assert "transient_local" in " ".join(rows["/map"]) and "volatile" in " ".join(rows["/odom"])
    assert "messages: 11 over" in out
    assert "episodes on /episode_stats: 7 (algorithm q_learning, world grid4, seed 3)" in out
    wins = sum(1 for r in records if r["success"])
    assert f"; {wins} reached the goal;" in out
    curve = bag / "curves.png"
    assert curve.read_bytes()[:8] == PNG and f"learning curve: {curve}" in out


def test_summary_reads_back_the_records(tmp_path):
    records = headless_records(5)
    shuffled = records[3:] + records[:3] + [records[1]]        # out of order, one sent twice
    summary = read_bag(write_bag(tmp_path / "bag", shuffled))
    assert summary.stats == shuffled
    from gridnav_ros.bag import learning_records

    assert learning_records(summary.stats) == records


def test_summary_out_and_no_plot(tmp_path, capsys):
    bag = write_bag(tmp_path / "bag", headless_records(3))
    out = tmp_path / "elsewhere.png"
    assert cli.main(["bag", "summary", str(bag), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == PNG and not (bag / "curves.png").exists()
    assert f"learning curve: {out}" in capsys.readouterr().out
    assert cli.main(["bag", "summary", str(bag), "--no-plot"]) == 0
    assert "learning curve" not in capsys.readouterr().out and not (bag / "curves.png").exists()


def test_summary_of_a_bag_without_stats(tmp_path, capsys):
    bag = write_bag(tmp_path / "bag", None)
    assert cli.main(["bag", "summary", str(bag)]) == 0
    out = capsys.readouterr().out
    assert "episodes on /episode_stats: none" in out and "/episode_stats" not in [
        line.split()[0] for line in out.splitlines() if line.startswith("/")]
    assert not (bag / "curves.png").exists()


def test_summary_skips_stats_that_are_not_episodes(tmp_path, capsys):
    records = headless_records(2)
    bag = write_bag(tmp_path / "bag", records + ["not an episode"])
    assert cli.main(["bag", "summary", str(bag), "--no-plot"]) == 0
    out = capsys.readouterr().out
    assert "episodes on /episode_stats: 2" in out and "skipped 1 /episode_stats messages" in out


def _garbage_metadata(p):
    p.mkdir()
    (p / "metadata.yaml").write_text("rosbag2_bagfile_information: [1, 2\n")


def _missing_storage(p):
    write_bag(p, headless_records(1))
    for f in p.glob("*.mcap"):
        f.unlink()


def _truncated_storage(p):
    write_bag(p, headless_records(1))
    f = next(p.glob("*.mcap"))
    f.write_bytes(f.read_bytes()[:40])


@pytest.mark.parametrize("make, message", [
    (lambda p: None, "does not exist"),
    (lambda p: p.mkdir(), "is not a rosbag2 bag"),
    (lambda p: (p.mkdir(), (p / "x.txt").write_text("x")), "is not a rosbag2 bag"),
    (_garbage_metadata, "unreadable metadata.yaml"),
    (lambda p: (p.mkdir(), (p / "metadata.yaml").write_bytes(bytes(range(128, 256)))), "(UnicodeDecodeError)"),
    (_missing_storage, "cannot be read"),
    (_truncated_storage, "cannot be read"),
])
def test_bad_bag_is_one_line_exit_2(tmp_path, capsys, make, message):
    p = tmp_path / "bag"
    make(p)
    capsys.readouterr()
    assert cli.main(["bag", "summary", str(p)]) == 2
    line = one_error_line(capsys, "gridnav: error: bag ")
    assert message in line and str(p) in line


# -------------------------------------------------------------- record folder

def test_record_folder_rules(tmp_path):
    assert check_record_dir(tmp_path / "new") == (tmp_path / "new").absolute()
    (tmp_path / "empty").mkdir()
    assert check_record_dir(tmp_path / "empty") == tmp_path / "empty"
    bag = write_bag(tmp_path / "bag", headless_records(1))
    (tmp_path / "file").write_text("x")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("x")
    for path, words in ((bag, "already holds a bag"), (tmp_path / "file", "is not a folder"),
                        (tmp_path / "full", "is not a bag and is not empty"),
                        (tmp_path / "file" / "sub", "is not a folder")):
        with pytest.raises(ConfigError, match=words):
            check_record_dir(path)


def test_parse_topics():
    assert parse_topics("/odom, cmd_vel /map,,/odom") == ("/odom", "/cmd_vel", "/map")
    assert parse_topics(" ") == ()


# -------------------------------------------------------------------- launcher

@pytest.mark.parametrize("kind", ["bag", "file", "full"])
def test_launcher_bad_record_folder_is_one_line_exit_2(tmp_path, capsys, kind):
    target = tmp_path / kind
    if kind == "bag":
        write_bag(target, headless_records(1))
    elif kind == "file":
        target.write_text("x")
    else:
        target.mkdir()
        (target / "notes.txt").write_text("x")
    assert launcher.main(["--world", "grid4", "--episodes", "2", "--record", str(target)]) == 2
    line = one_error_line(capsys, "gridnav_launch: error: record folder ")
    assert str(target) in line
    assert not (tmp_path / "runs").exists()


def test_launcher_rviz_needs_rviz2_on_path(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))          # no rviz2 here
    assert launcher.main(["--world", "grid4", "--rviz"]) == 2
    assert "rviz2 is not on PATH" in one_error_line(capsys, "gridnav_launch: error: --rviz: ")


def test_launcher_rviz_file_must_exist(tmp_path, capsys, monkeypatch):
    fake = tmp_path / "rviz2"
    fake.write_text("#!/bin/sh\nexit 0\n")
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setenv("PATH", str(tmp_path) + os.pathsep + os.environ.get("PATH", ""))
    missing = tmp_path / "missing.rviz"
    assert launcher.main(["--world", "grid4", "--rviz", str(missing)]) == 2
    assert "is not a file" in one_error_line(capsys, "gridnav_launch: error: --rviz: ")
    cmd = launcher.rviz_command("", True)
    assert cmd[:2] == [str(fake), "-d"] and cmd[2].endswith(os.path.join("rviz", "gridnav.rviz"))
    assert os.path.isfile(cmd[2]) and cmd[-1] == "use_sim_time:=true"
