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


"""The core's compiled kernels: C files of this package, built with the system's C compiler at first use.

A :class:`Kernel` names a C file (plain C99, no Python headers) and what to call
it through ctypes.  At first use it is compiled (``$CC``, else ``cc``, with
:data:`CFLAGS`) into a cache folder (``$GRIDNAV_KERNEL_CACHE``, else
``$XDG_CACHE_HOME/gridnav_ros``, else ``~/.cache/gridnav_ros``, else a private folder
under the temporary directory), named by a hash of the source, the command and the
machine, and loaded: under a second once per machine, then about a millisecond per
process.  Parallel processes may build at once (the library is renamed into place).
Without a compiler (or with ``GRIDNAV_KERNEL=python`` in the environment) the kernel
is not available and its caller takes its numpy/Python path, which gives the same
results; a failed build says so once, on stderr.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Callable

import numpy as np

#: Environment variable that turns the compiled kernels off (``python``, ``off``, ``0``, ``no``).
ENV_SWITCH = "GRIDNAV_KERNEL"
#: Environment variable naming the folder of the compiled libraries.
CACHE_ENV = "GRIDNAV_KERNEL_CACHE"
#: The compiler's flags: no fused multiply-add and no fast math (they would round differently from numpy).
CFLAGS = ("-O2", "-std=gnu99", "-ffp-contract=off", "-fno-fast-math", "-shared", "-fPIC")


def switched_off() -> bool:
    """Whether ``GRIDNAV_KERNEL`` turns the compiled kernels off."""
    return os.environ.get(ENV_SWITCH, "").strip().lower() in ("python", "off", "0", "no", "false")


def cache_dirs() -> list[Path]:
    """Where the compiled libraries may live, first choice first."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return [Path(env)]
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return [Path(base) / "gridnav_ros", Path(tempfile.gettempdir()) / f"gridnav_ros-{os.getuid()}"]


def build(source: Path, cache: Path, name: str, command: list[str]) -> Path:
    """Compile ``source`` into ``cache/name`` unless it is there (atomically: parallel processes may build at once).

    The folder must be this user's and writable by no one else: a library found there is loaded.
    """
    cache.mkdir(mode=0o700, parents=True, exist_ok=True)
    st = cache.stat()
    if st.st_uid != os.getuid() or st.st_mode & 0o022:
        raise OSError(f"{cache} is not this user's private folder")
    target = cache / name
    if target.is_file():
        return target
    fd, tmp = tempfile.mkstemp(prefix=name + ".", suffix=".tmp", dir=cache)
    os.close(fd)
    try:
        out = subprocess.run(command + ["-o", tmp, str(source), "-lm"], capture_output=True, text=True,
                             timeout=120)
        if out.returncode != 0:
            lines = (out.stderr or out.stdout).strip().splitlines()
            raise OSError(f"{command[0]} exited with {out.returncode}" + (f": {lines[0]}" if lines else ""))
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return target


class Kernel:
    """One C file of the package: ``load()`` builds (once per machine) and loads it, or says why not (once).

    ``declare(lib)`` sets the functions' ``argtypes``/``restype``; ``what`` names the kernel and
    ``fallback`` what runs instead, in the one-line note of a failed build.
    """

    def __init__(self, source: Path, what: str, fallback: str, declare: Callable[[ctypes.CDLL], None]) -> None:
        self.source, self.what, self.fallback, self.declare = Path(source), what, fallback, declare
        self._lib: ctypes.CDLL | None = None
        self._tried = False

    def load(self) -> ctypes.CDLL | None:
        """The loaded library, or None where it cannot be built or loaded (switched off: None, no note)."""
        if switched_off():
            return None
        if self._tried:
            return self._lib
        self._tried = True
        command = shlex.split(os.environ.get("CC") or "cc") + list(CFLAGS)
        try:
            text = self.source.read_bytes()
        except OSError as exc:
            self._note(f"cannot read {self.source} ({exc.strerror})")
            return None
        key = hashlib.sha256(text + " ".join(command).encode() + platform.machine().encode()).hexdigest()[:16]
        name = f"{self.source.stem}-{key}.so"
        reason = "no cache folder"
        for cache in cache_dirs():
            try:
                lib = ctypes.CDLL(str(build(self.source, cache, name, command)))
                self.declare(lib)
                self._lib = lib
                return lib
            except FileNotFoundError as exc:
                reason = f"{exc.filename or command[0]}: not found"
                if exc.filename == command[0]:
                    break
            except (OSError, AttributeError, subprocess.SubprocessError) as exc:
                reason = str(exc)
        self._note(reason)
        return None

    def available(self) -> bool:
        """Whether the kernel can run here (built or loaded; not switched off)."""
        return self.load() is not None

    def _note(self, reason: str) -> None:
        print(f"gridnav: note: {self.what} is not available ({reason}); {self.fallback}", file=sys.stderr)


def address(a: np.ndarray) -> int:
    """The address of a C-contiguous array's first element, for a ``c_void_p`` argument."""
    return a.ctypes.data


_BLAS_SETTERS = ("scipy_openblas_set_num_threads64_", "openblas_set_num_threads64_", "openblas_set_num_threads")


def limit_blas_threads(threads: int) -> None:
    """Hold the OpenBLAS numpy loaded (Linux: found in ``/proc/self/maps``) to ``threads`` threads.

    Its default, a thread per core, makes a small matrix product (a policy's forward pass) up to 25x
    dearer on a busy machine; its matrix products split rows and columns, never a sum, so they do not change.
    """
    try:
        with open("/proc/self/maps") as fh:
            paths = {line.split(None, 5)[-1].strip() for line in fh if "openblas" in line.lower()}
    except OSError:
        return
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        setter = next((getattr(lib, n) for n in _BLAS_SETTERS if hasattr(lib, n)), None)
        if setter is not None:
            setter(ctypes.c_int(int(threads)))


__all__ = ["CACHE_ENV", "CFLAGS", "ENV_SWITCH", "Kernel", "address", "build", "cache_dirs", "limit_blas_threads",
           "switched_off"]
