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
copied policies all go through here (videos through :func:`atomic_path`, for a writer that takes a name).
A link at the target is replaced, never written through (nor one at the temporary name): a run
folder never writes outside itself.  :class:`LineFile` is the file of records: each line written
whole or not at all.  :func:`check_folder_path` refuses a folder path that a file stands in the way of.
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
    tmp, fd = _new_temporary(path)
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


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A new temporary file beside ``path``, with its suffix, for a writer that takes a file name (a video
    encoder); on a clean exit it replaces ``path``, on an exception it is removed.
    """
    path = Path(path)
    tmp, fd = _new_temporary(path, suffix=path.suffix)
    os.close(fd)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _new_temporary(path: Path, flags: int = 0, suffix: str = "") -> tuple[Path, int]:
    """A new file beside ``path`` to rename over it: its name and an fd open for writing (never a link's)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp{suffix}")
    with contextlib.suppress(FileNotFoundError):
        os.unlink(tmp)          # a leftover of a killed process with this pid (or a link planted there)
    return tmp, os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | flags, 0o666)     # O_EXCL: no link followed


class LineFile:
    """A file of lines (records) in which each line is written whole or not at all.

    It starts as a new file beside ``path`` that :meth:`commit` renames over ``path`` (a link
    there is replaced, not written through): lines written before then (a resumed run's kept
    records) replace the old file only once all of them are on disk.  Each line is one
    ``os.write`` of its bytes; if that fails part-way (a full disk, a quota, an I/O error, a
    Ctrl-C), the file is cut back to its last whole line and the error raised.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._tmp, self._fd = _new_temporary(self.path, os.O_APPEND)
        self.size = 0

    def write(self, line: str) -> None:
        data = line.encode()
        try:
            n = os.write(self._fd, data)
            while n < len(data):            # a short write: the rest, or the error that cut it short
                n += os.write(self._fd, data[n:])
        except BaseException:
            with contextlib.suppress(OSError):
                os.ftruncate(self._fd, self.size)
            raise
        self.size += len(data)

    def commit(self) -> None:
        """Put the file in its place (``path``): what was written so far replaces what was there."""
        if self._tmp is not None:
            os.replace(self._tmp, self.path)
            self._tmp = None

    def close(self) -> None:
        """Close the file (one never committed is removed: ``path`` keeps what it held)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        if self._tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(self._tmp)
            self._tmp = None

    @property
    def closed(self) -> bool:
        return self._fd is None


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
