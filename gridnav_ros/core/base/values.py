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

"""The one value coercer: how a setting's value from YAML, a command line or a ROS
parameter becomes the type it must have.

Every reader of user settings -- the settings classes of
:mod:`gridnav_ros.core.base.schema` (:class:`~gridnav_ros.core.training.config.TrainConfig`:
``gridnav train``'s flags, flat YAML, sweep files, ``config.json``; the DQN, policy-gradient
and arena options), the node parameters (:class:`~gridnav_ros.nodes.params.ParamSpec`) and
the launcher's ``--set`` -- converts through :func:`coerce`, so a value means the same
everywhere:

* ``bool``: ``true``/``false``, or the strings ROS 2's YAML parser and YAML 1.1
  read as booleans (``true yes on y`` / ``false no off n``, any case).  Numbers
  are not booleans: ``random_start: 5`` is an error, not "true".
* ``int``: an integer, an integral float (``3.0``) or a string of one (``"3"``).
* ``float``: a number or a numeric string (``"5e-4"``: YAML 1.1 reads that as a
  string); never NaN or infinite.
* ``str``: a string.
* ``cell``: ``[row, col]`` of two non-negative integers (or integer strings: a command
  line's ``--start 2 3``); ``[]``, None and the YAML null spellings (``null``, ``~``,
  ``""`` -- what ``ros2 param dump`` writes for an unset value) mean unset (None).
* ``ints``: layer sizes, a tuple of positive integers: ``[64, 64]``, ``64`` (one layer)
  or the string ``"64,64"`` / ``"[64, 64]"`` (a command line or a ROS string).
* ``point``: ``(x, y)``, two numbers.

A bad value raises :class:`~gridnav_ros.core.base.errors.ConfigError` with one line
``<label>=<value> must be ...``.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

from .errors import ConfigError

TRUE_WORDS = frozenset({"true", "yes", "on", "y"})
FALSE_WORDS = frozenset({"false", "no", "off", "n"})
NULL_WORDS = frozenset({"", "null", "~", "none"})
KINDS = ("bool", "int", "float", "str", "cell", "ints", "point")


def coerce(value: Any, kind: str, label: str) -> Any:
    """``value`` as ``kind`` (see the module docstring); ConfigError naming ``label``."""
    if kind == "bool":
        return to_bool(value, label)
    if kind == "int":
        return to_int(value, label)
    if kind == "float":
        return to_float(value, label)
    if kind == "str":
        if isinstance(value, str):
            return value
        raise ConfigError(f"{label}={value!r} must be a string")
    if kind == "cell":
        return to_cell(value, label)
    if kind == "ints":
        return to_ints(value, label)
    if kind == "point":
        return to_point(value, label)
    raise ValueError(f"unknown value kind {kind!r} (one of {', '.join(KINDS)})")


def to_bool(value: Any, label: str) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, str):
        word = value.strip().lower()
        if word in TRUE_WORDS:
            return True
        if word in FALSE_WORDS:
            return False
    raise ConfigError(f"{label}={value!r} must be true or false")


def to_int(value: Any, label: str) -> int:
    if isinstance(value, str):
        try:
            value = float(value) if any(c in value for c in ".eE") else int(value.strip())
        except ValueError:
            raise ConfigError(f"{label}={value!r} must be an integer") from None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{label}={value!r} must be an integer")
    if not isinstance(value, numbers.Integral) and not (math.isfinite(value) and float(value).is_integer()):
        raise ConfigError(f"{label}={value!r} must be an integer")
    return int(value)


def to_float(value: Any, label: str) -> float:
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise ConfigError(f"{label}={value!r} must be a number") from None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{label}={value!r} must be a number")
    if not math.isfinite(value):
        raise ConfigError(f"{label}={value!r} must be finite")
    return float(value)


def is_null(value: Any) -> bool:
    """Whether ``value`` spells "unset": None, or a YAML null word as a string."""
    return value is None or (isinstance(value, str) and value.strip().lower() in NULL_WORDS)


def to_cell(value: Any, label: str) -> list[int] | None:
    if is_null(value):
        return None
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise ConfigError(f"{label}={value!r} must be a cell [row, col]")
    cell = list(value)
    if not cell:
        return None
    ints = [int(v) if isinstance(v, str) and v.strip().isdigit() else v for v in cell]
    if len(ints) != 2 or any(isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 0
                             for v in ints):
        raise ConfigError(f"{label}={cell!r} must be a cell [row, col] of two non-negative integers")
    return [int(ints[0]), int(ints[1])]


def to_ints(value: Any, label: str) -> tuple[int, ...]:
    """Layer sizes: a list of positive integers, one integer, or a string of them (``"64,64"``)."""
    if isinstance(value, str):
        value = [v for v in value.replace("[", "").replace("]", "").split(",") if v.strip()]
    elif isinstance(value, numbers.Integral) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, (list, tuple)) or not value:
        raise ConfigError(f"{label}={value!r} must be a list of layer sizes, e.g. [64, 64]")
    sizes = tuple(to_int(v, label) for v in value)
    if min(sizes) < 1:
        raise ConfigError(f"{label}={list(sizes)!r}: every layer needs at least 1 unit")
    return sizes


def to_point(value: Any, label: str) -> tuple[float, float]:
    """``(x, y)``: two numbers."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ConfigError(f"{label}={value!r} must be two numbers (x, y)")
    return (to_float(value[0], label), to_float(value[1], label))
