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

"""Which ROS 2 distribution is running (no rclpy import: the launcher uses it too).

``$ROS_DISTRO`` on a sourced install; PyPI wheels do not set it, so
:func:`ros_distro` falls back to rclpy's version (7 → jazzy, 9 → kilted,
≥ 10 → rolling), read from its package metadata without importing it.
"""

from __future__ import annotations

import os
import re

#: Distributions in release order; cmd_vel is stamped by default from Kilted on (Nav2).
DISTROS = ("humble", "iron", "jazzy", "kilted", "lyrical", "rolling")
_RCLPY_MAJOR_DISTRO = {3: "humble", 4: "iron", 5: "iron", 7: "jazzy", 9: "kilted"}


def rclpy_version() -> tuple[int, ...]:
    """The version of rclpy as integers, from its package metadata or its package.xml; () if unknown."""
    text = ""
    try:
        from importlib.metadata import PackageNotFoundError, version

        try:
            text = version("rclpy")
        except PackageNotFoundError:
            text = ""
    except ImportError:  # pragma: no cover
        text = ""
    if not text:
        try:
            from ament_index_python.packages import get_package_share_directory

            xml = open(os.path.join(get_package_share_directory("rclpy"), "package.xml")).read()
            m = re.search(r"<version>([^<]+)</version>", xml)
            text = m.group(1) if m else ""
        except Exception:  # noqa: BLE001 - any failure means "unknown"
            text = ""
    return tuple(int(p) for p in re.findall(r"\d+", text)[:3])


def ros_distro() -> str:
    """The ROS 2 distribution: ``$ROS_DISTRO``, else guessed from rclpy's major version."""
    env = os.environ.get("ROS_DISTRO", "").strip().lower()
    if env:
        return env
    ver = rclpy_version()
    if not ver:
        return "unknown"
    major = ver[0]
    if major in _RCLPY_MAJOR_DISTRO:
        return _RCLPY_MAJOR_DISTRO[major]
    return "rolling" if major >= 10 else f"rclpy{major}"


def default_stamped_cmd_vel(distro: str | None = None) -> bool:
    """Nav2's default of ``enable_stamped_cmd_vel``: true from Kilted on, false before."""
    distro = distro or ros_distro()
    if distro in DISTROS:
        return DISTROS.index(distro) >= DISTROS.index("kilted")
    ver = rclpy_version()
    return bool(ver) and ver[0] >= 8


TWIST, TWIST_STAMPED = "geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped"


def choose_stamped(peer_types: set[str], preferred: bool) -> tuple[bool | None, bool]:
    """Which /cmd_vel type to use for peers of ``peer_types``: ``(stamped or None, ambiguous)``.

    One kind among the peers: that kind.  Both: ``preferred`` (the
    ``enable_stamped_cmd_vel`` parameter), and ``ambiguous`` is true.  None: None.
    """
    kinds = {t for t in peer_types if t in (TWIST, TWIST_STAMPED)}
    if not kinds:
        return None, False
    if len(kinds) == 2:
        return preferred, True
    return kinds == {TWIST_STAMPED}, False
