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
``<tmp>/gridnav_ros_domains/<id>.lock`` for the first free id, starting at an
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
    return fd


def lease_domain(preferred: int | None = None, low: int = DOMAIN_MIN, high: int = DOMAIN_MAX) -> DomainLease:
    """Lease ``preferred`` (if given: taken even when locked, since the user asked) or a free id."""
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
