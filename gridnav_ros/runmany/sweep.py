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


"""``gridnav sweep``: a YAML search space over ``gridnav train`` options, its trials and its report.

A sweep file has ``base`` (the fixed settings of every trial), ``space`` (each swept option with one
kind: ``grid``, ``choice``, ``uniform`` or ``loguniform``), ``samples``, ``metric``, ``mode`` and
``seed``.  Option names are the training settings of the one schema
(:class:`~gridnav_ros.core.training.config.TrainConfig`, their aliases and flag names), ``dqn.lr``-style
options of a mapping, and the run options ``config`` and ``checkpoint_every``; every trial is made
into a TrainConfig and checked before any runs.  The trials are the product of the ``grid`` values,
``samples`` times each, the drawn kinds from ``seed``.  Each is a :class:`~gridnav_ros.runmany.task.Task`
of :func:`train_trial` (its swept values its ``params``: a Ray Tune trial's config) writing
``SWEEP/trials/trial_NNN``; :func:`write_report` writes ``results.csv``, ``results.md``, ``best.yaml``
(``gridnav train --config SWEEP/best.yaml`` runs the best again), ``best.json`` and ``plot.png``.
The file format and the engines: ``docs/sweeps.md``.
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
import math
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

from ..core.base.errors import ConfigError, unknown_key_hint
from ..core.base.files import atomic_open, atomic_write_text
from .task import Outcome, Task

KINDS = ("grid", "choice", "uniform", "loguniform")
TOP_KEYS = ("base", "space", "samples", "metric", "mode", "seed")
#: Options a sweep sets itself (each trial's own folder), or that make no sense per trial.
RESERVED = ("out", "run_dir", "resume", "overwrite", "json", "no_progress")
#: Options of a trial's run that are no training setting: its settings file and its checkpoints.
RUN_OPTIONS = ("config", "checkpoint_every")
#: Command-line spellings of a setting, or of one option of an option mapping.
FLAG_NAMES = {"envs": "num_envs", "dqn_preset": "dqn.preset", "pg_preset": "pg.preset"}
#: Summary figures a sweep may rank by; smaller is better for the first group.
LOWER_IS_BETTER = ("convergence_episode", "thesis_convergence_episode", "greedy_steps", "greedy_gap",
                   "total_steps", "collisions", "wall_time_s", "time_to_converge_s", "elapsed_s")
HIGHER_IS_BETTER = ("final_mean_return", "success_rate", "max_return")
METRIC_ALIASES = {"mean_return": "final_mean_return"}
#: The metrics an episode's record has a value of as training goes (what ASHA compares).
EPISODE_METRICS = {"final_mean_return": "mean_return", "success_rate": "success_rate",
                   "convergence_episode": "convergence_episode"}
TRIALS = "trials"
#: The most trials a sweep file may give (the grid's product times ``samples``): each one is a run.
MAX_TRIALS = 100_000


@dataclass(frozen=True)
class Param:
    """One swept option: its name as the file writes it, its kind and its values (grid, choice) or bounds."""

    name: str                           # as written (``planning-steps``, ``dqn.lr``): the results' column
    kind: str                           # grid | choice | uniform | loguniform
    values: tuple[Any, ...] = ()        # grid, choice: the values
    low: float = 0.0                    # uniform, loguniform: the bounds
    high: float = 0.0


@dataclass(frozen=True)
class Sweep:
    """A sweep file, checked: the fixed options, the search space and how trials are ranked."""

    path: str                           # the file (named in errors and in the report)
    base: dict[str, Any]                # the options every trial has, as written
    params: tuple[Param, ...]           # the search space
    samples: int = 1                    # draws of the random kinds per grid point
    metric: str = "convergence_episode"     # a summary figure (canonical_metric)
    mode: str = "min"                   # min | max: which end of the metric is better
    seed: int = 0                       # the seed of the draws
    trials: tuple[dict[str, Any], ...] = ()     # the swept values of each trial (draw_trials)


# ------------------------------------------------------------------ options

def option_key(where: str, key: Any) -> tuple[str, str | None]:
    """``(setting, option)`` of a sweep key: a TrainConfig setting (``option`` None), one option of an
    option mapping (``("dqn", "lr")`` for ``dqn.lr``), or a run option (:data:`RUN_OPTIONS`).
    ConfigError (naming the nearest) for anything else, or for an option the sweep sets itself.
    """
    from ..core.training.config import OPTION_MAPPINGS, SETTINGS, setting_name

    text = str(key).replace("-", "_")
    text = FLAG_NAMES.get(text, text)
    if text in RESERVED:
        raise ConfigError(f"{where}: option {key!r} is set by the sweep itself (each trial's own folder)")
    if text in RUN_OPTIONS:
        return text, None
    head, dot, option = text.partition(".")
    if dot:
        if head not in OPTION_MAPPINGS:
            raise ConfigError(f"{where}: {key!r}: only the options of {', '.join(OPTION_MAPPINGS)} are written "
                              "MAPPING.OPTION")
        return head, option
    try:
        return setting_name(text), None
    except ConfigError:
        known = sorted(set(SETTINGS) - set(RESERVED)) + list(RUN_OPTIONS) + list(FLAG_NAMES)
        raise ConfigError(f"{where}: unknown option {key!r}{unknown_key_hint(text, known)}") from None


def trial_settings(where: str, options: Mapping[str, Any]) -> tuple[dict[str, Any], str | None, int | None]:
    """``(settings, config file, checkpoint_every)`` of a trial's options (base and swept values): the
    settings a TrainConfig is made from (``dqn.lr: 0.001`` becomes ``dqn: {lr: 0.001}``).
    """
    from ..core.base.values import coerce

    settings: dict[str, Any] = {}
    run: dict[str, Any] = {}
    for key, value in options.items():
        name, option = option_key(where, key)
        if name in RUN_OPTIONS:
            run[name] = None if value is None else coerce(value, "str" if name == "config" else "int",
                                                          f"{where}: {name}")
        elif option is not None:
            settings.setdefault(name, {})[option] = value
        elif isinstance(value, Mapping) and isinstance(settings.get(name), dict):
            settings[name] = {**value, **settings[name]}
        else:
            settings[name] = value
    return settings, run.get("config"), run.get("checkpoint_every")


def make_trial_config(settings: Mapping[str, Any], config_file: str | None = None):
    """The TrainConfig of a trial (``gridnav train``'s: the ``config`` file, then the settings)."""
    from ..core.training.config import make_config
    from ..nodes.params import load_params_config

    return load_params_config(config_file, settings) if config_file else make_config(settings)


# ------------------------------------------------------------------ the file

def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{where}: {value!r} is not a finite number")
    return float(value)


def _param(where: str, name: str, spec: Any) -> Param:
    if not isinstance(spec, dict) or len(spec) != 1:
        raise ConfigError(f"{where}: give one of {', '.join(KINDS)} (e.g. {{grid: [0.1, 0.5]}}), got {spec!r}")
    (kind, values), = spec.items()
    if kind not in KINDS:
        raise ConfigError(f"{where}: unknown kind {kind!r}{unknown_key_hint(kind, KINDS)}")
    if kind in ("grid", "choice"):
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{where}: {kind} needs a non-empty list of values, got {values!r}")
        return Param(name, kind, tuple(values))
    if not isinstance(values, list) or len(values) != 2:
        raise ConfigError(f"{where}: {kind} needs [low, high], got {values!r}")
    low, high = (_number(where, v) for v in values)
    if not low < high:
        raise ConfigError(f"{where}: {kind} needs low < high, got [{low:g}, {high:g}]")
    if kind == "loguniform" and low <= 0:
        raise ConfigError(f"{where}: loguniform needs 0 < low, got [{low:g}, {high:g}]")
    return Param(name, kind, low=low, high=high)


def canonical_metric(metric: str) -> str:
    """The summary field ``metric`` names (``mean_return`` is the final moving mean return)."""
    name = METRIC_ALIASES.get(metric, metric)
    if name not in LOWER_IS_BETTER + HIGHER_IS_BETTER:
        raise ConfigError(f"metric {metric!r} is not a figure of a run's summary"
                          f"{unknown_key_hint(metric, LOWER_IS_BETTER + HIGHER_IS_BETTER + tuple(METRIC_ALIASES))}")
    return name


def default_mode(metric: str) -> str:
    """``min`` for the figures where less is better (episodes to converge, steps, time), else ``max``."""
    return "min" if canonical_metric(metric) in LOWER_IS_BETTER else "max"


def load_sweep(path: str | Path, samples: int | None = None, metric: str | None = None,
               mode: str | None = None, seed: int | None = None, check: bool = True) -> Sweep:
    """The sweep in the YAML file ``path`` (arguments given here win); ConfigError names a bad entry.

    ``check``: every trial's settings are checked here (else by :func:`checked_trials`, as it goes).
    """
    import yaml

    where = str(path)
    try:
        data = yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise ConfigError(f"sweep file {where!r} cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"sweep file {where!r} is not text (UTF-8)") from None
    except yaml.YAMLError as exc:
        line = getattr(getattr(exc, "problem_mark", None), "line", None)
        at = f" (line {line + 1})" if line is not None else ""
        raise ConfigError(f"sweep file {where!r} is not valid YAML{at}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: a sweep file is a mapping with base: and space:")
    for key in data:
        if key not in TOP_KEYS:
            raise ConfigError(f"{where}: unknown key {key!r}{unknown_key_hint(key, TOP_KEYS)}")
    base = data.get("base") or {}
    space = data.get("space")
    if not isinstance(base, dict):
        raise ConfigError(f"{where}: base must be a mapping of gridnav train options")
    if not isinstance(space, dict) or not space:
        raise ConfigError(f"{where}: space must be a mapping of at least one option to a kind")
    fixed = {option_key(f"{where}: base", key) for key in base}
    params = []
    for key, spec in space.items():
        name, option = option_key(f"{where}: space", key)
        if (name, option) in fixed:
            raise ConfigError(f"{where}: option {key!r} is both in base and in space")
        params.append(_param(f"{where}: space.{key}", str(key), spec))
    samples = data.get("samples", 1) if samples is None else samples
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ConfigError(f"{where}: samples={samples!r} must be a whole number of at least 1")
    metric = canonical_metric(str(metric or data.get("metric", "convergence_episode")))
    mode = mode or data.get("mode") or default_mode(metric)
    if mode not in ("min", "max"):
        raise ConfigError(f"{where}: mode={mode!r}: choose min or max")
    seed = data.get("seed", 0) if seed is None else seed
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"{where}: seed={seed!r} must be a whole number, not negative")
    if samples > 1 and all(p.kind == "grid" for p in params):
        raise ConfigError(f"{where}: samples={samples} would repeat identical trials: the space has only grid "
                          "kinds (sweep seed with a grid instead)")
    sizes = [len(p.values) for p in params if p.kind == "grid"] + [samples]
    if math.prod(sizes) > MAX_TRIALS:
        raise ConfigError(f"{where}: {' x '.join(map(str, sizes))} = {math.prod(sizes):,} trials, more than "
                          f"{MAX_TRIALS:,} (the most a sweep runs): split the space, or draw fewer samples")
    sweep = Sweep(where, dict(base), tuple(params), samples, metric, mode, seed)
    sweep = dataclasses.replace(sweep, trials=draw_trials(sweep))
    if check:
        for _ in checked_trials(sweep):         # every trial's settings are checked before any runs
            pass
    return sweep


def checked_trials(sweep: Sweep) -> Iterator[tuple[int, dict[str, Any]]]:
    """``(index, swept values)`` of each trial, its settings checked first (ConfigError naming the trial)."""
    for i, values in enumerate(sweep.trials):
        label = f"{sweep.path}: trial {i} ({describe(values)})"
        settings, config_file, _ = trial_settings(label, {**sweep.base, **values})
        try:
            make_trial_config(settings, config_file)
        except ConfigError as exc:
            raise ConfigError(f"{label}: {exc}") from None
        yield i, values


def draw_trials(sweep: Sweep) -> tuple[dict[str, Any], ...]:
    """The swept values of every trial: the grid's product, ``samples`` draws each (seeded by ``seed``)."""
    import numpy as np

    rng = np.random.default_rng([int(sweep.seed), 13])
    grid = [p for p in sweep.params if p.kind == "grid"]
    trials = []
    for point in itertools.product(*(p.values for p in grid)):
        fixed = dict(zip((p.name for p in grid), point))
        for _ in range(sweep.samples):
            values = {}
            for p in sweep.params:
                if p.kind == "grid":
                    values[p.name] = fixed[p.name]
                elif p.kind == "choice":
                    values[p.name] = p.values[int(rng.integers(len(p.values)))]
                elif p.kind == "uniform":
                    values[p.name] = float(rng.uniform(p.low, p.high))
                else:
                    values[p.name] = float(math.exp(rng.uniform(math.log(p.low), math.log(p.high))))
            trials.append(values)
    return tuple(trials)


def describe(values: dict[str, Any]) -> str:
    """``alpha=0.1 seed=2``: a trial's swept values in one short line."""
    def show(v):
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    return " ".join(f"{k}={show(v)}" for k, v in values.items())


def trial_key(index: int) -> str:
    """The name of trial ``index``'s folder."""
    return f"trial_{index:03d}"


def tasks_of(sweep: Sweep, out_dir: str | Path, report_every: int = 1) -> list[Task]:
    """One :func:`train_trial` task per trial, its run folder under ``out_dir/trials``, its swept values its
    ``params`` (what a Ray Tune trial shows as its config).
    """
    root = Path(out_dir).resolve() / TRIALS
    tasks = []
    for i, values in enumerate(sweep.trials):
        settings, config_file, every = trial_settings(sweep.path, {**sweep.base, **values})
        settings["run_dir"] = str(root / trial_key(i))
        if config_file:
            config_file = str(Path(config_file).resolve())
        tasks.append(Task(trial_key(i), "gridnav_ros.runmany.sweep:train_trial",
                          {"settings": settings, "config_file": config_file, "checkpoint_every": every,
                           "metric": sweep.metric, "report_every": report_every}, params=dict(values)))
    return tasks


# ------------------------------------------------------------------ one trial

def episode_metrics(rec: dict[str, Any], metric: str) -> dict[str, Any]:
    """What a trial reports to Tune after an episode: the record's numbers and ``metric``'s value so far.

    ``convergence_episode`` is the start of the current optimal streak, or while
    there is none ``episode + 1`` (the run has not converged yet, so it will not
    converge before the next episode): a lower bound, always a number.
    """
    out = {k: v for k, v in rec.items()
           if isinstance(v, (int, float)) and not isinstance(v, bool) and v == v}
    key = EPISODE_METRICS.get(metric)
    if key == "convergence_episode":
        conv = rec.get("convergence_episode")
        out[metric] = conv if conv is not None else rec["episode"] + 1
    elif key is not None and rec.get(key) is not None:
        out[metric] = rec[key]
    return out


def train_trial(settings: dict[str, Any], config_file: str | None = None, checkpoint_every: int | None = None,
                metric: str = "convergence_episode", report_every: int = 1,
                report: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """One trial: ``gridnav train`` with these settings into ``settings["run_dir"]``; returns its summary."""
    from ..core.training.session import CHECKPOINT_EVERY, run_training

    cfg = make_trial_config(settings, config_file)

    def to_tune(rec: dict[str, Any]) -> None:
        if rec["episode"] % report_every == 0 or rec["episode"] == cfg.episodes:
            report(episode_metrics(rec, metric))

    on_episode = to_tune if report is not None else None
    every = CHECKPOINT_EVERY if checkpoint_every is None else checkpoint_every
    summary, _, _ = run_training(cfg, on_episode=on_episode, overwrite=True, checkpoint_every=every,
                                 keep_records=False)
    return json.loads(json.dumps(summary, default=str))


# ------------------------------------------------------------------ the report

def metric_of(outcome: Outcome, metric: str) -> float | None:
    """The trial's ``metric`` (from its summary; a trial ASHA stopped: its last reported value)."""
    if outcome.result is not None:
        value = outcome.result.get(metric)
    elif outcome.last is not None:
        value = outcome.last.get(metric)
    else:
        value = None
    return None if value is None else float(value)


#: What ranks the trials that have no value of the sweep's metric (a run that never converged has no
#: ``convergence_episode``): their final mean return, highest first.
FALLBACK = ("final_mean_return", "max")


def ranked(outcomes: Sequence[Outcome], metric: str, mode: str) -> list[Outcome]:
    """Finished trials, best first: by ``metric``; those without a value of it after them, by :data:`FALLBACK`."""
    fallback, fallback_mode = FALLBACK

    def key(o):
        done = o.status == "done"
        v = metric_of(o, metric)
        if v is not None:
            return (0, not done, v if mode == "min" else -v, o.index)
        w = metric_of(o, fallback)
        if w is None:
            return (2, not done, 0.0, o.index)
        return (1, not done, w if fallback_mode == "min" else -w, o.index)

    return sorted(outcomes, key=key)


def ranking_metric(outcomes: Sequence[Outcome], metric: str) -> str:
    """``metric``, or :data:`FALLBACK`'s where no finished trial has a value of ``metric``."""
    done = [o for o in outcomes if o.status == "done"]
    if any(metric_of(o, metric) is not None for o in done):
        return metric
    return FALLBACK[0] if any(metric_of(o, FALLBACK[0]) is not None for o in done) else metric


SUMMARY_COLUMNS = ("convergence_episode", "final_mean_return", "success_rate", "greedy_gap", "max_return",
                   "wall_time_s")


def _cell(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def write_report(sweep: Sweep, out_dir: str | Path, outcomes: Sequence[Outcome], *, engine: str,
                 wall_s: float, interrupted: bool = False, plot: bool = True) -> dict[str, Any]:
    """Write results.csv/.md, best.yaml/.json and plot.png for the finished ``outcomes``; returns best.json's data."""
    import yaml

    out = Path(out_dir)
    names = [p.name for p in sweep.params]
    order = ranked(outcomes, sweep.metric, sweep.mode)
    columns = ["rank", "trial", "status", *names, sweep.metric,
               *(c for c in SUMMARY_COLUMNS if c != sweep.metric), "run_dir"]
    rows = []
    for rank, o in enumerate(order, 1):
        values = sweep.trials[o.index]
        summary = o.result or {}
        rows.append([rank, o.key, o.status, *(values[n] for n in names), metric_of(o, sweep.metric),
                     *(summary.get(c) for c in SUMMARY_COLUMNS if c != sweep.metric),
                     str(Path(TRIALS) / o.key)])
    with atomic_open(out / "results.csv", "w", newline="") as f:     # atomic: a link there is replaced
        w = csv.writer(f)
        w.writerow(columns)
        for row in rows:
            w.writerow(["" if v is None else v for v in row])
    done = [o for o in outcomes if o.status == "done"]
    by = ranking_metric(outcomes, sweep.metric)
    mode = sweep.mode if by == sweep.metric else FALLBACK[1]
    lines = [f"# Sweep `{Path(sweep.path).name}`", "",
             f"{len(outcomes)} of {len(sweep.trials)} trials finished"
             f"{' (interrupted)' if interrupted else ''} on engine `{engine}` in {wall_s:.1f} s; "
             f"ranked by `{by}` ({mode}); sampling seed {sweep.seed}.", "",
             "| " + " | ".join(columns[:-1]) + " |", "|" + "---|" * (len(columns) - 1)]
    lines += ["| " + " | ".join(_cell(v) for v in row[:-1]) + " |" for row in rows]
    errors = [o for o in outcomes if o.status == "error"]
    for o in errors:
        lines += ["", f"{o.key} failed: `{o.error.splitlines()[0]}`"]
    best = None
    ranked_done = [o for o in order if o.status == "done" and metric_of(o, by) is not None]
    if done and by != sweep.metric:
        lines += ["", f"No finished trial has a value of {sweep.metric}: they are ranked by {by} ({mode}) instead."]
    if ranked_done:
        b = ranked_done[0]
        config = json.loads((out / TRIALS / b.key / "config.json").read_text())
        config.pop("run_dir", None)
        config.pop("out", None)
        atomic_write_text(out / "best.yaml", f"# the best trial of {sweep.path} ({b.key}: {by} "
                          f"{_cell(metric_of(b, by))}); gridnav train --config best.yaml\n"
                          + yaml.safe_dump(config, sort_keys=False))
        best = {"trial": b.key, "metric": by, "mode": mode, "value": metric_of(b, by),
                "params": sweep.trials[b.index], "run_dir": str(out / TRIALS / b.key), "summary": b.result}
        if by != sweep.metric:
            best["no_value_of"] = sweep.metric
        atomic_write_text(out / "best.json", json.dumps(best, indent=2, default=str) + "\n")
        lines += ["", f"Best: **{b.key}** ({describe(sweep.trials[b.index])}): {by} = "
                      f"{_cell(metric_of(b, by))}; its settings are in `best.yaml`."]
    elif done:
        lines += ["", f"No finished trial has a value of {sweep.metric} or {FALLBACK[0]}."]
    if plot and outcomes:
        plot_metric(sweep, outcomes, out / "plot.png", by)
        lines += ["", f"![{by} against each swept option](plot.png)"]
    atomic_write_text(out / "results.md", "\n".join(lines) + "\n")
    return best or {}


def plot_metric(sweep: Sweep, outcomes: Sequence[Outcome], path: Path, metric: str | None = None) -> None:
    """One panel per swept option: each finished trial's ``metric`` (default the sweep's; :func:`ranking_metric`
    when none has it) against that option's value; the title counts the trials without a value.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from ..core.records.axes import integer_ticks, plain_log_axis

    metric = metric or sweep.metric
    n = len(sweep.params)
    fig = Figure(figsize=(4 * n, 3.2))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, n, squeeze=False)
    for ax, p in zip(axes[0], sweep.params):
        xs, ys, missing = [], [], []
        for o in outcomes:
            v = metric_of(o, metric)
            (missing if v is None else xs).append(sweep.trials[o.index][p.name])
            if v is not None:
                ys.append(v)
        numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs + missing)
        if numeric:
            ax.scatter(xs, ys, s=18, alpha=0.8)
            if p.kind == "loguniform":
                ax.set_xscale("log")
                plain_log_axis(ax.xaxis)
            elif all(isinstance(x, int) for x in xs + missing):
                integer_ticks(ax.xaxis)         # seeds, planning steps: whole numbers
        else:
            labels = sorted({str(x) for x in xs + missing})
            ax.scatter([labels.index(str(x)) for x in xs], ys, s=18, alpha=0.8)
            ax.set_xticks(range(len(labels)), labels)
        ax.set_xlabel(p.name)
        ax.set_ylabel(metric)
        if metric != sweep.metric:
            ax.set_title(f"no trial has a {sweep.metric}: {metric} shown", fontsize=8)
        elif missing:
            ax.set_title(f"{len(missing)} trial(s) without a value", fontsize=8)
        if not xs:
            ax.text(0.5, 0.5, f"no trial has a value of {metric}", ha="center", va="center",
                    transform=ax.transAxes)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=90)


def finished_outcomes(sweep: Sweep, out_dir: str | Path, outcomes: Sequence[Outcome]) -> list[Outcome]:
    """``outcomes`` and every trial whose folder holds its ``summary.json`` (written last: a whole run folder)
    but whose outcome never reached the sweep (Ctrl-C between its end and its report), by trial.
    """
    found = {o.key: o for o in outcomes}
    for i in range(len(sweep.trials)):
        summary = Path(out_dir) / TRIALS / trial_key(i) / "summary.json"
        if trial_key(i) not in found and summary.is_file():
            try:
                result = json.loads(summary.read_text())
            except (OSError, ValueError):
                continue
            found[trial_key(i)] = Outcome(i, trial_key(i), "done", result=result,
                                          elapsed_s=float(result.get("elapsed_s") or 0.0))
    return sorted(found.values(), key=lambda o: o.index)


def clear_unfinished(out_dir: str | Path, outcomes: Sequence[Outcome]) -> list[str]:
    """Remove the trial folders of trials that did not finish (after Ctrl-C); returns their names.

    A folder with its ``summary.json`` (a finished trial) is never removed.
    """
    keep = {o.key for o in outcomes}
    removed = []
    root = Path(out_dir) / TRIALS
    for folder in sorted(root.glob("trial_*")) if root.is_dir() else []:
        if folder.name not in keep and not (folder / "summary.json").exists():
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(folder.name)
    return removed
