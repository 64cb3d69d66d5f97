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

"""A part a run can do without -- the RViz view, a TensorBoard writer: it fails alone.

:class:`OptionalPart` runs the part's calls; the first exception in one (a message package
that does not import, a publish or a write that fails) switches the part off with one warning,
and learning goes on.  A part whose package is missing at start is switched off the same way.
"""

from __future__ import annotations

from typing import Any, Callable


class OptionalPart:
    """``name``'s calls, contained: see the module docstring; ``warn`` says one line."""

    def __init__(self, name: str, warn: Callable[[str], None]) -> None:
        self.name, self.warn = name, warn
        self.off: str | None = None         # why it is off

    def switch_off(self, why: str) -> None:
        """Leave the part out from now on, saying ``why`` (once)."""
        if self.off is None:
            self.off = why
            self.warn(f"{self.name} is off ({why}); training goes on without it")

    def call(self, fn: Callable[..., Any], *args: Any) -> Any:
        """``fn(*args)`` while the part is on (None once it is off, or when it fails)."""
        if self.off is not None:
            return None
        try:
            return fn(*args)
        except Exception as exc:  # noqa: BLE001 - an optional part never stops learning
            text = " ".join(str(exc).split())[:300]
            self.switch_off(f"{type(exc).__name__}: {text}" if text else type(exc).__name__)
            return None


__all__ = ["OptionalPart"]
