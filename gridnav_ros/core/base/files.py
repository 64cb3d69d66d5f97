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

"""The one way gridnav writes a file that must never be seen half-written.

:func:`atomic_open` writes to a temporary file in the target's folder, flushes
and fsyncs it, then renames it over the target (``os.replace``, atomic on
POSIX): a reader, a crash or a SIGKILL sees the old file or the new one,
never a mix.  The temporary file is created with mode ``0o666`` filtered by
the process umask, as ``open()`` would, so every run file -- summaries,
Q-tables, checkpoints -- gets the same permissions (0644 under the usual
umask 022).  Q-tables, DQN checkpoints, ``summary.json``/``config.json`` and
copied policies all go through here.  :func:`check_folder_path` refuses a folder path that
a file stands in the way of.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path
from typing import IO, Iterator

from .errors import ConfigError


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w", **kwargs) -> Iterator[IO]:
    """Open a temporary file for writing; on a clean exit it replaces ``path``.

    ``mode`` is ``"w"`` (text) or ``"wb"`` (binary); ``kwargs`` go to :func:`os.fdopen`.
    On an exception the temporary file is removed and ``path`` is left as it was.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open mode must be 'w' or 'wb', not {mode!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
    try:
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_open(path, "w") as fh:
        fh.write(text)


def atomic_copy(src: str | Path, dst: str | Path) -> None:
    """Copy the contents of ``src`` to ``dst`` atomically."""
    with open(src, "rb") as fin, atomic_open(dst, "wb") as fout:
        shutil.copyfileobj(fin, fout)


def check_folder_path(path: Path, what: str) -> None:
    """Refuse a folder ``path`` that is a file or lies below one (ConfigError, one line, naming ``what``).

    A path that cannot be looked at (a name too long) raises OSError, which the caller words.
    """
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{what} {str(path)!r} is a file")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ConfigError(f"{what} {str(path)!r} lies below the file {str(parent)!r}")
            break
