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

"""Pick a ROS_DOMAIN_ID no other gridnav run on this machine is using (no rclpy).

DDS has no registry of domains in use, so runs on one host coordinate through
lock files: :func:`lease_domain` takes an exclusive ``flock`` on
``<tmp>/gridnav_ros_domains/<id>.lock`` (and writes its process id there) for the
id asked for, an exported ``ROS_DOMAIN_ID``, or the first free id, starting at an
offset derived from the process id, and holds it until the lease is released
(or the process exits).  The launcher, the tests and the benchmark all lease
their domains this way, and always set ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``
as well, so traffic never leaves the machine.

Ids stay within 1..101, the range whose DDS ports are safe on every platform.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..core.base.errors import ConfigError

DOMAIN_MIN, DOMAIN_MAX = 1, 101


class DomainLease:
    """A held ROS_DOMAIN_ID; ``env()`` gives the environment to run nodes in it."""

    def __init__(self, domain_id: int, fd: int | None) -> None:
        self.domain_id = domain_id
        self._fd = fd

    def env(self, base: dict[str, str] | None = None) -> dict[str, str]:
        """``base`` (default: os.environ) with this domain and localhost-only discovery."""
        env = dict(os.environ if base is None else base)
        env["ROS_DOMAIN_ID"] = str(self.domain_id)
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        env.pop("ROS_LOCALHOST_ONLY", None)     # deprecated; conflicts with the range on Jazzy+
        return env

    @property
    def pass_fds(self) -> tuple[int, ...]:
        """For ``Popen(pass_fds=...)`` of the processes run in the domain: they share the lock, so the id
        stays leased until the last of them exits (a node that outlives its launcher keeps it).
        """
        return () if self._fd is None else (self._fd,)

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)      # closing drops the flock
            self._fd = None

    def __enter__(self) -> "DomainLease":
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def _lock_dir() -> Path:
    path = Path(tempfile.gettempdir()) / "gridnav_ros_domains"
    path.mkdir(parents=True, exist_ok=True)
    return path


def _try_lock(domain_id: int) -> int | None:
    import fcntl

    fd = os.open(_lock_dir() / f"{domain_id}.lock", os.O_CREAT | os.O_RDWR, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return None
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())        # the holder: see _held_for_us
    return fd


def _held_for_us(domain_id: int) -> bool:
    """Whether the lease on ``domain_id`` is held by an ancestor of this process (a test harness that leased
    the id it exported to us), read from /proc (elsewhere: the parent only).
    """
    try:
        holder = int((_lock_dir() / f"{domain_id}.lock").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return False
    pid, seen = os.getppid(), set()
    while pid > 1 and pid not in seen:
        if pid == holder:
            return True
        seen.add(pid)
        try:
            pid = int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            return False
    return False


def lease_domain(preferred: int | None = None, low: int = DOMAIN_MIN, high: int = DOMAIN_MAX,
                 exported: str | None = None) -> DomainLease:
    """Lease ``preferred`` (if given: taken even when locked, since the user asked), else the ``exported``
    ROS_DOMAIN_ID (as ``ros2 launch`` would use it; refused while another gridnav run holds it), else a free id.
    """
    if preferred is None and exported:
        try:
            domain_id = int(exported)
        except ValueError:
            raise ConfigError(f"the exported ROS_DOMAIN_ID={exported!r} is not a number") from None
        if not 0 <= domain_id <= 232:
            raise ConfigError(f"the exported ROS_DOMAIN_ID={domain_id} is outside 0..232")
        fd = _try_lock(domain_id)
        if fd is None and not _held_for_us(domain_id):
            raise ConfigError(f"the exported ROS_DOMAIN_ID={domain_id} is in use by another gridnav run (unset it "
                              "for a free one, or give --domain-id)")
        return DomainLease(domain_id, fd)
    if preferred is not None:
        if not 0 <= preferred <= 232:
            raise ConfigError(f"ROS domain id {preferred} is outside 0..232")
        return DomainLease(preferred, _try_lock(preferred))
    span = high - low + 1
    first = os.getpid() % span
    for k in range(span):
        domain_id = low + (first + k) % span
        fd = _try_lock(domain_id)
        if fd is not None:
            return DomainLease(domain_id, fd)
    raise ConfigError(f"every ROS domain id in {low}..{high} is in use by another gridnav run")
