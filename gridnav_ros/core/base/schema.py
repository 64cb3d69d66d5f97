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

"""Settings classes: frozen dataclasses whose fields say, once, what each option is.

Every configuration a user writes -- the training run
(:class:`~gridnav_ros.core.training.config.TrainConfig`), the DQN, policy-gradient, arena
and ε options, a sweep's search space -- is a frozen dataclass whose fields are made by
:func:`setting`.  Each field's :class:`Setting` holds what every reader of the option
needs, so that the command line, YAML files, sweep files, the ROS parameter tables and
the docs all say the same:

* ``kind``: how a value from YAML, a command line or a ROS parameter becomes the field's
  type (:func:`~gridnav_ros.core.base.values.coerce`), or ``mapping`` (a field holding
  the options of a sub-config);
* ``help``: its meaning, one line;
* ``choices``: the allowed values, or a function returning them (a registry: the
  algorithms, the presets, the rewards); ``closed=False`` lists them in the help without
  refusing others (a world may also be a map file);
* ``unset``: what a None default means ("the world's own"); None is then a valid value;
* ``flag``, ``aliases``, ``group``, ``metavar``: the command line's spelling of it.

:func:`coerce_options` reads a mapping of options into field values once: a key that
names no field is a one-line :class:`~gridnav_ros.core.base.errors.ConfigError` naming
the nearest, every value goes through the one coercer with one label (``DQN option
lr=...``), and a value outside closed choices is refused.  Range checks that involve
several fields stay in each class's ``__post_init__``, so an instance is validated when
it is made, and only then.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

from .errors import ConfigError, unknown_key_hint
from .values import coerce, is_null

#: The key of a field's :class:`Setting` in its ``dataclasses.field`` metadata.
KEY = "gridnav.setting"


@dataclass(frozen=True)
class Setting:
    """What one option is: its kind, its meaning, its allowed values and its command-line spelling."""

    kind: str                   # a kind of the one coercer (bool int float str cell ints point) or "mapping"
    help: str                   # one line: the meaning, the unit, the range
    choices: tuple[str, ...] | Callable[[], Sequence[str]] = ()
    closed: bool = True         # refuse values outside choices (False: choices are only listed)
    unset: str = ""             # what None means (None is allowed when this is given or the default is None)
    flag: str | None = None     # the command-line flag; None: --name-with-dashes; "": none
    aliases: tuple[str, ...] = ()   # other names of the option (keys and flags)
    group: str = ""             # the --help group of the flag
    metavar: str | None = None
    noun: str = ""              # the option's name in "unknown <noun> 'x'" (default: the field's name)

    def allowed(self) -> tuple[str, ...]:
        """The choices (the registry's, when ``choices`` is a function)."""
        return tuple(self.choices() if callable(self.choices) else self.choices)


def setting(default: Any, kind: str, help: str, *, factory: Callable[[], Any] | None = None,
            **meta: Any) -> Any:
    """A dataclass field with its :class:`Setting` (``factory`` for a mutable default)."""
    info = Setting(kind, help, **meta)
    if factory is not None:
        return dataclasses.field(default_factory=factory, metadata={KEY: info})
    return dataclasses.field(default=default, metadata={KEY: info})


def settings_of(cls) -> dict[str, Setting]:
    """Every field of the settings class ``cls`` that is an option, with its :class:`Setting`."""
    return {f.name: f.metadata[KEY] for f in dataclasses.fields(cls) if KEY in f.metadata}


def defaults_of(cls) -> dict[str, Any]:
    """Each option's default (``factory`` ones called)."""
    out = {}
    for f in dataclasses.fields(cls):
        if KEY in f.metadata:
            out[f.name] = f.default_factory() if f.default is dataclasses.MISSING else f.default
    return out


def check_choice(label: str, value: Any, choices: Sequence[str]) -> None:
    """Refuse ``value`` unless it is one of ``choices``: ``unknown <label> 'x' (choose from ...)``."""
    if value not in choices:
        raise ConfigError(f"unknown {label} {value!r} (choose from {', '.join(map(str, choices))})")


def coerce_value(info: Setting, value: Any, label: str, default: Any = None, noun: str = "") -> Any:
    """``value`` as the option ``info`` describes (None where it may be unset), choices checked
    (``unknown <noun> 'x' (choose from ...)``; ``noun`` defaults to ``label``).
    """
    if info.kind == "mapping":
        if is_null(value) or value == {}:
            return {}
        if not isinstance(value, Mapping):
            raise ConfigError(f"{label}={value!r} must be a mapping of options")
        return dict(value)
    if (default is None or info.unset) and info.kind != "cell" and is_null(value):
        return None
    value = coerce(value, info.kind, label)
    if info.closed and value is not None and info.allowed():
        check_choice(noun or label, value, info.allowed())
    return value


def canonical_key(cls, key: Any, what: str, aliases: Mapping[str, str] | None = None) -> str:
    """The field of ``cls`` that ``key`` names (its name, an alias, or ``-`` for ``_``); ConfigError otherwise."""
    infos = settings_of(cls)
    names = dict(aliases or {})
    for name, info in infos.items():
        names.update({a: name for a in info.aliases})
    text = str(key)
    for candidate in (text, text.replace("-", "_")):
        if candidate in infos:
            return candidate
        if candidate in names:
            return names[candidate]
    raise ConfigError(f"unknown {what} {key!r}{unknown_key_hint(text, tuple(infos) + tuple(names))}")


def coerce_options(cls, options: Mapping[str, Any] | None, what: str, label: str = "",
                   aliases: Mapping[str, str] | None = None, noun: str = "") -> dict[str, Any]:
    """The options in ``options`` as field values of ``cls``: keys checked, values coerced (see the module docstring).

    ``what`` names the options in errors (``unknown DQN option 'lrr'``); ``label`` prefixes a
    bad value (``DQN option`` gives ``DQN option lr='x' must be a number``) and ``noun`` a
    value outside the choices (``DQN`` gives ``unknown DQN loss 'x' (choose from ...)``).
    """
    infos = settings_of(cls)
    defaults = defaults_of(cls)
    out: dict[str, Any] = {}
    for key, value in (options or {}).items():
        name = canonical_key(cls, key, what, aliases)
        info = infos[name]
        out[name] = coerce_value(info, value, f"{label} {name}".strip(), defaults[name],
                                 f"{noun} {info.noun or name}".strip())
    return out


def describe(cls, name: str) -> str:
    """``help (default: ...)``: an option's line in ``--help`` and the docs."""
    info = settings_of(cls)[name]
    default = defaults_of(cls)[name]
    text = info.help
    if info.allowed() and not any(c in text for c in info.allowed()[:1]):
        text += ": " + " | ".join(map(str, info.allowed()))
    if default is None:
        return f"{text} (default: {info.unset or 'unset'})"
    if default in ({}, ()):
        return text
    shown = str(default).lower() if isinstance(default, bool) else \
        ", ".join(map(str, default)) if isinstance(default, tuple) else str(default)
    return f"{text} (default: {shown})"
