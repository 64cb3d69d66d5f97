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

"""TensorBoard scalars of a run, under the tag names of Stable-Baselines3 and CleanRL.

:class:`TensorBoardLog` turns each episode record of a run (what ``episodes.jsonl`` holds) into one
TensorBoard event, written with the ``tensorboard`` package's own event-file writer as
``simple_value`` scalars, in a subfolder named like the run folder, so ``tensorboard --logdir DIR``
shows each run as one curve.  :class:`~gridnav_ros.core.records.runlog.RunLogger` owns it, so
``gridnav train`` and the ROS ``trainer_node`` log through the same code.  The tags over the global
step (the environment steps of the episodes finished so far): ``rollout/ep_rew_mean``,
``rollout/ep_len_mean``, ``rollout/success_rate`` (the last :data:`STATS_WINDOW` episodes),
``train/epsilon``, ``train/loss``, ``time/fps``, ``eval/greedy_steps`` and ``eval/optimality_gap``;
a point with no value is left out.  Their definitions: ``docs/tensorboard.md``.
"""

from __future__ import annotations

import math
import time
from collections import deque
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

from ..base.algorithms import uses_epsilon
from ..base.errors import ConfigError
from ..base.files import check_folder_path

#: The writer's package, as requirements.txt pins it (named in the message when it is missing).
PACKAGE = "tensorboard==2.21.0"
#: Episodes behind the ``rollout/`` means (SB3's ``stats_window_size``).
STATS_WINDOW = 100
#: Every tag written, in the order of the docs.
TAGS = ("rollout/ep_rew_mean", "rollout/ep_len_mean", "rollout/success_rate", "train/loss", "train/epsilon",
        "time/fps", "eval/greedy_steps", "eval/optimality_gap")
#: The file names of TensorBoard event files (what a rewrite of a run's subfolder replaces).
EVENT_FILES = "events.out.tfevents.*"
#: Seconds between the writer's flushes to disk (its thread flushes the first event at once).
FLUSH_SECS = 5


def training_loss(agent) -> float | None:
    """The loss of ``agent``'s last update: what an episode record carries as ``loss``.

    A DQN: the TD loss of its last gradient step (``last_loss``); a policy-gradient
    agent: ``policy_loss + vf_coef·value_loss − ent_coef·entropy`` of the last minibatch
    of its last update (``last_stats["loss"]``, SB3's ``train/loss``).  None before the
    first update, and for agents without a loss (tabular ones).
    """
    loss = getattr(agent, "last_loss", None)
    if loss is None:
        loss = (getattr(agent, "last_stats", None) or {}).get("loss")
    return _number(loss)


def has_loss(agent) -> bool:
    """Whether ``agent``'s records carry a ``loss`` (a DQN or a torch policy-gradient agent)."""
    return hasattr(agent, "last_loss") or isinstance(getattr(agent, "last_stats", None), dict)


def check_tensorboard_dir(path: str | Path) -> Path:
    """The TensorBoard folder ``path``, created; ConfigError (one line) if it cannot hold runs.

    A file, a folder below a file, a folder that cannot be created, or no ``tensorboard``
    package to write with.
    """
    import importlib.util

    path = Path(path)
    try:
        check_folder_path(path, "tensorboard folder")
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:          # e.g. a name too long, no permission, a read-only file system
        raise ConfigError(f"cannot create the tensorboard folder {str(path)!r}: {exc.strerror or exc}") from None
    try:
        found = importlib.util.find_spec("tensorboard") is not None
    except (ImportError, ValueError):
        found = False
    if not found:
        raise ConfigError(f"tensorboard folder {str(path)!r}: the tensorboard package is not installed "
                          f"(pip install {PACKAGE})")
    return path


def _number(value: Any) -> float | None:
    if value is None or isinstance(value, bool):
        return None
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


class ScalarStream:
    """The scalars of a run's records, one record at a time (everything but ``time/fps``).

    :meth:`add` takes a record (a dict as ``episodes.jsonl`` holds it) and returns
    ``(global_step, {tag: value})``; the definitions are the module docstring's.
    """

    def __init__(self, epsilon: bool = True, window: int = STATS_WINDOW) -> None:
        self.epsilon = epsilon
        self.steps = 0
        self.episodes = 0
        self._returns: deque[float] = deque(maxlen=window)
        self._lengths: deque[int] = deque(maxlen=window)
        self._success: deque[float] = deque(maxlen=window)

    def add(self, record: Mapping[str, Any]) -> tuple[int, dict[str, float]]:
        steps = int(record["steps"])
        self.steps += steps
        self.episodes += 1
        self._returns.append(float(record["return"]))
        self._lengths.append(steps)
        self._success.append(1.0 if record.get("success") else 0.0)
        out = {"rollout/ep_rew_mean": sum(self._returns) / len(self._returns),
               "rollout/ep_len_mean": sum(self._lengths) / len(self._lengths),
               "rollout/success_rate": sum(self._success) / len(self._success)}
        loss = _number(record.get("loss"))
        if loss is not None:
            out["train/loss"] = loss
        eps = _number(record.get("epsilon"))
        if self.epsilon and eps is not None:
            out["train/epsilon"] = eps
        greedy, optimal = record.get("greedy_steps"), record.get("optimal_steps")
        if greedy is not None:
            out["eval/greedy_steps"] = float(greedy)
            if optimal is not None:
                out["eval/optimality_gap"] = float(greedy) - float(optimal)
        return self.steps, out


class TensorBoardLog:
    """Writes one run's scalars into ``root/<run_name>`` (see the module docstring).

    ``resume`` (the run goes on from records already logged: :meth:`replay` them
    first) rewrites that subfolder: its old event files are read alongside the
    kept records, one event at a time, for their ``time/fps`` points (memory does
    not grow with the run), then replaced.  A new run whose subfolder holds events
    replaces them with ``overwrite``, else takes ``<run_name>-2``, ``-3``, ...
    """

    def __init__(self, root: str | Path, run_name: str, *, algo: str | None = None,
                 resume: bool = False, overwrite: bool = False) -> None:
        from tensorboard.compat.proto import event_pb2, summary_pb2
        from tensorboard.summary.writer.event_file_writer import EventFileWriter

        self._event_pb2, self._summary_pb2 = event_pb2, summary_pb2
        root = Path(root)
        folder = root / run_name
        self._old: list[Path] = []          # a resume's earlier event files, removed once replayed
        self._earlier: Iterator[tuple[int, float, float]] = iter(())
        self._point: tuple[int, float, float] | None = None
        if resume:
            self._old = sorted(folder.glob(EVENT_FILES)) if folder.is_dir() else []
            self._earlier = _scalar_points(self._old, "time/fps")
        elif _has_events(folder):
            if overwrite:
                _remove_events(folder)
            else:
                n = 2
                while _has_events(root / f"{run_name}-{n}"):
                    n += 1
                folder = root / f"{run_name}-{n}"
        self.dir = folder
        self.algo = algo
        self.stream = ScalarStream(epsilon=uses_epsilon(algo))
        try:
            self._writer = EventFileWriter(str(folder), flush_secs=FLUSH_SECS)
        except OSError as exc:
            raise ConfigError(f"cannot write the tensorboard folder {str(folder)!r}: {exc.strerror or exc}") from None
        self._started = time.monotonic()
        self._start_step = 0
        self.closed = False

    def replay(self, record: Mapping[str, Any]) -> None:
        """Log a record of the run before this logger started (a resume): ``time/fps`` as it was written then."""
        self._start_step = self.stream.steps + int(record["steps"])
        step, scalars = self._scalars(record)
        wall = None
        while self._point is None or self._point[0] < step:     # the earlier points, in step order
            self._point = next(self._earlier, None)
            if self._point is None:
                break
        if self._point is not None and self._point[0] == step:
            wall, scalars["time/fps"] = self._point[1], self._point[2]
        self._emit(step, scalars, wall)

    def _drop_old(self) -> None:
        """Remove a resume's earlier event files (their points are replayed into this logger's file)."""
        if self._old:
            self._earlier, self._point = iter(()), None
            _remove_events(self._old)
            self._old = []

    def write(self, record: Mapping[str, Any]) -> None:
        """Log the record of an episode that just ended."""
        self._drop_old()
        step, scalars = self._scalars(record)
        elapsed = time.monotonic() - self._started
        if elapsed > 0 and step > self._start_step:
            scalars["time/fps"] = (step - self._start_step) / elapsed
        self._emit(step, scalars)

    def _scalars(self, record: Mapping[str, Any]) -> tuple[int, dict[str, float]]:
        if record.get("algorithm") and record.get("algorithm") != self.algo:
            self.algo = record["algorithm"]         # the agent's own report (a ROS run)
            self.stream.epsilon = uses_epsilon(self.algo)
        return self.stream.add(record)

    def _emit(self, step: int, scalars: dict[str, float], wall: float | None = None) -> None:
        values = [self._summary_pb2.Summary.Value(tag=tag, simple_value=scalars[tag]) for tag in TAGS
                  if tag in scalars]
        self._writer.add_event(self._event_pb2.Event(wall_time=time.time() if wall is None else wall, step=step,
                                                     summary=self._summary_pb2.Summary(value=values)))

    def flush(self) -> None:
        if not self.closed:
            self._writer.flush()

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self._writer.close()
            self._drop_old()


def _has_events(folder: Path) -> bool:
    return folder.is_dir() and any(folder.glob(EVENT_FILES))


def _remove_events(folder: Path | list[Path]) -> None:
    """Remove the event files of ``folder`` (or the files listed)."""
    paths = folder if isinstance(folder, list) else sorted(folder.glob(EVENT_FILES)) if folder.is_dir() else []
    for path in paths:
        try:
            path.unlink()
        except OSError as exc:
            raise ConfigError(f"cannot replace the event file {str(path)!r}: {exc.strerror or exc}") from None


def _scalar_points(paths: list[Path], tag: str) -> Iterator[tuple[int, float, float]]:
    """``(step, wall_time, value)`` of each ``tag`` point in the event files ``paths``, read one event at a
    time (a damaged file's tail ends it).
    """
    from tensorboard.backend.event_processing.event_file_loader import LegacyEventFileLoader

    for path in paths:
        try:
            for event in LegacyEventFileLoader(str(path)).Load():
                for value in event.summary.value:
                    if value.tag == tag:
                        yield int(event.step), float(event.wall_time), float(value.simple_value)
        except Exception:       # noqa: BLE001 - an unreadable earlier file: its points are not replayed
            continue


def read_scalars(folder: str | Path, tags: Iterable[str] | None = None) -> dict[str, list]:
    """``{tag: [ScalarEvent(wall_time, step, value), ...]}`` of a run's event files, read by TensorBoard's own
    ``EventAccumulator`` (every point kept), for the tags given (default: all).
    """
    from tensorboard.backend.event_processing.event_accumulator import SCALARS, EventAccumulator

    acc = EventAccumulator(str(folder), size_guidance={SCALARS: 0})
    acc.Reload()
    have = acc.Tags().get(SCALARS, [])
    return {tag: list(acc.Scalars(tag)) for tag in (have if tags is None else tags) if tag in have}
