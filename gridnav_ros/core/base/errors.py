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

"""The one exception type the core raises for bad user input.

Entry points (``gridnav`` and the ROS nodes) catch :class:`ConfigError`,
print its one-line message and exit with status 2, so a user never sees a
traceback for a typo in a map, a flag or a YAML file.
"""

import math
import os
from pathlib import Path


class ConfigError(ValueError):
    """Bad user input: the message names the bad value in one line."""


class MissingEndpoint(ConfigError):
    """A map that names no start or no goal cell, and none was given."""


def check_range(name: str, value: float, low: float, high: float,
                low_open: bool = False) -> float:
    """Return ``value`` if it lies in [low, high] (or (low, high]), else raise.

    >>> check_range("alpha", 0.5, 0.0, 1.0, low_open=True)
    0.5
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a number, got {value!r}") from None
    ok = (low < v if low_open else low <= v) and v <= high
    if not ok or v != v:
        bracket = "(" if low_open else "["
        raise ConfigError(f"{name}={value!r} is outside {bracket}{low}, {high}]")
    return v


def machine_memory() -> int:
    """Bytes of memory this process may use: the machine's physical memory, or its cgroup's limit where lower
    (0 where the system does not say).
    """
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        total = 0
    for limit in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            total = min(total or math.inf, int(Path(limit).read_text().strip()))
        except (OSError, ValueError):
            pass
    return int(total)


def check_memory(what: str, nbytes: float) -> None:
    """Refuse ``what`` (words naming the options that size it) when its arrays would need more than
    :func:`machine_memory`: checked before they are allocated, one line.
    """
    total = machine_memory()
    if total and not nbytes <= total:
        gib = nbytes / 2 ** 30
        need = "unbounded memory" if not math.isfinite(gib) else f"{gib:,.1f} GiB" if gib < 1e6 else f"{gib:.1e} GiB"
        raise ConfigError(f"{what} needs {need}, more than the {total / 2 ** 30:,.1f} GiB of memory this machine has")


#: The most torch threads an option may ask for (``torch.set_num_threads`` crashes the process at 100,000).
MAX_THREADS = 1024


def check_threads(label: str, value: int) -> None:
    """Refuse a thread count above :data:`MAX_THREADS` (``label``: the option's name as the user wrote it)."""
    if int(value) > MAX_THREADS:
        raise ConfigError(f"{label}={value!r} must be at most {MAX_THREADS:,} (torch threads; this machine has "
                          f"{os.cpu_count()} cores)")


def unknown_key_hint(key: str, known) -> str:
    """`` (did you mean 'alpha'?)`` for a near miss of ``known``, else the list of them."""
    import difflib

    known = sorted(str(k) for k in known)
    close = difflib.get_close_matches(str(key), known, n=1, cutoff=0.75)
    return f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(known)})"
