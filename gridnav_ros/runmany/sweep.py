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

A sweep file::

    base:                     # fixed options of every trial (any gridnav train option)
      world: grid20
      algo: q_learning
      episodes: 300
    space:                    # swept options: one kind each
      alpha: {grid: [0.05, 0.1, 0.5, 1.0]}
      gamma: {uniform: [0.8, 0.99]}
      epsilon: {loguniform: [0.01, 0.5]}
      planning_steps: {choice: [0, 5, 50]}
      seed: {grid: [1, 2, 3]}
    samples: 1                # draws of the random kinds per grid point
    metric: convergence_episode
    mode: min
    seed: 0                   # the seed of the draws

Option names are ``gridnav train``'s flags (``planning-steps`` or
``planning_steps``); values go through the same parser as the command line,
so a trial is exactly ``gridnav train`` with those flags.  The trials are the
Cartesian product of the ``grid`` values, ``samples`` times each, with the
``choice``/``uniform``/``loguniform`` values drawn from ``seed``.

Every trial is one :class:`~gridnav_ros.runmany.task.Task` of
:func:`train_trial`; its run folder ``SWEEP/trials/trial_NNN`` holds the files
of a ``gridnav train`` run folder.  :func:`write_report` writes
``results.csv``, ``results.md``, ``best.yaml`` (the best trial's settings:
``gridnav train --config SWEEP/best.yaml`` runs it again), ``best.json`` and
``plot.png`` (the metric against each swept option).
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

from ..core.base.errors import ConfigError, unknown_key_hint
from .task import Outcome, Task

KINDS = ("grid", "choice", "uniform", "loguniform")
TOP_KEYS = ("base", "space", "samples", "metric", "mode", "seed")
#: gridnav train options a sweep sets itself (or that make no sense per trial).
RESERVED = ("out", "resume", "overwrite", "json", "no_progress")
#: Summary figures a sweep may rank by; smaller is better for the first group.
LOWER_IS_BETTER = ("convergence_episode", "thesis_convergence_episode", "greedy_steps", "greedy_gap",
                   "total_steps", "collisions", "wall_time_s", "time_to_converge_s", "elapsed_s")
HIGHER_IS_BETTER = ("final_mean_return", "success_rate", "max_return")
METRIC_ALIASES = {"mean_return": "final_mean_return"}
#: The metrics an episode's record has a value of as training goes (what ASHA compares).
EPISODE_METRICS = {"final_mean_return": "mean_return", "success_rate": "success_rate",
                   "convergence_episode": "convergence_episode"}
TRIALS = "trials"


@dataclass(frozen=True)
class Param:
    """One swept option: its flag's dest, its kind and its values (grid, choice) or bounds."""

    name: str
    kind: str
    values: tuple[Any, ...] = ()
    low: float = 0.0
    high: float = 0.0


@dataclass
class Sweep:
    """A parsed sweep file."""

    path: str
    base: dict[str, Any]
    params: list[Param]
    samples: int = 1
    metric: str = "convergence_episode"
    mode: str = "min"
    seed: int = 0
    trials: list[dict[str, Any]] = field(default_factory=list)     # the swept values of each trial


# ------------------------------------------------------------------ options

class _OptionParser(argparse.ArgumentParser):
    """The ``gridnav train`` parser, raising ConfigError instead of exiting."""

    def error(self, message: str):  # noqa: D401 - argparse API
        raise ConfigError(message)


def train_parser() -> argparse.ArgumentParser:
    """The parser of ``gridnav train``'s options (the very same definitions)."""
    from ..cli import _train_args

    p = _OptionParser(prog="gridnav train", add_help=False)
    _train_args(p)
    return p


def _options(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    """Each option by name: its flag without dashes (``planning_steps``) and its dest."""
    out: dict[str, argparse.Action] = {}
    for action in parser._actions:
        for flag in action.option_strings:
            out[flag.lstrip("-").replace("-", "_")] = action
    for action in parser._actions:
        if action.option_strings:
            out.setdefault(action.dest, action)
    return out


def _flag_args(where: str, key: str, action: argparse.Action, value: Any) -> list[str]:
    """The command-line words of ``--flag value`` for one option."""
    import yaml

    flag = action.option_strings[-1]
    if action.nargs == 0:                      # store_true / store_false
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: {key}={value!r} must be true or false")
        wanted = isinstance(action, argparse._StoreTrueAction)
        return [flag] if value == wanted else []
    if isinstance(action, argparse._AppendAction):    # --dqn / --arena KEY=VALUE
        if isinstance(value, dict):
            items = [f"{k}={yaml.safe_dump(v, default_flow_style=True).strip().removesuffix('...').strip()}"
                     for k, v in value.items()]
        elif isinstance(value, (list, tuple)):
            items = [str(v) for v in value]
        else:
            items = [str(value)]
        return [w for item in items for w in (flag, item)]
    if isinstance(action.nargs, int):
        if not isinstance(value, (list, tuple)) or len(value) != action.nargs:
            raise ConfigError(f"{where}: {key}={value!r} must be a list of {action.nargs} values")
        return [flag, *(_word(v) for v in value)]
    if isinstance(value, (list, tuple, dict)):
        raise ConfigError(f"{where}: {key}={value!r} must be a single value")
    return [flag, _word(value)]


def _word(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def option_name(where: str, key: Any, options: dict[str, argparse.Action]) -> str:
    """The canonical name (the flag's dest) of the option ``key`` (ConfigError if there is none)."""
    name = str(key).replace("-", "_")
    if name not in options:
        known = sorted(k for k in options if k not in RESERVED)
        raise ConfigError(f"{where}: unknown option {key!r}{unknown_key_hint(name, known)}")
    dest = options[name].dest
    if dest in RESERVED or name in RESERVED:
        raise ConfigError(f"{where}: option {key!r} is set by the sweep itself (each trial's own folder)")
    return name


def trial_overrides(where: str, settings: dict[str, Any], parser=None) -> tuple[dict[str, Any], str | None, int | None]:
    """``(overrides, config file, checkpoint_every)`` of a trial's options, as ``gridnav train`` parses them."""
    from ..cli import _overrides

    parser = parser or train_parser()
    options = _options(parser)
    argv: list[str] = []
    for key, value in settings.items():
        name = option_name(where, key, options)
        argv += _flag_args(where, key, options[name], value)
    try:
        args = parser.parse_args(argv)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    return _overrides(args), args.config, args.checkpoint_every


def make_trial_config(overrides: dict[str, Any], config_file: str | None):
    """The TrainConfig of a trial (``gridnav train``'s, from ``--config`` and the flags)."""
    from ..core.training.config import make_config
    from ..nodes.params import load_params_config

    return load_params_config(config_file, overrides) if config_file else make_config(overrides)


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
               mode: str | None = None, seed: int | None = None) -> Sweep:
    """The sweep in the YAML file ``path`` (arguments given here win); ConfigError names a bad entry."""
    import yaml

    where = str(path)
    try:
        data = yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise ConfigError(f"sweep file {where!r} cannot be read: {exc.strerror or exc}") from None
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
    parser = train_parser()
    options = _options(parser)
    fixed = {options[option_name(f"{where}: base", key, options)].dest for key in base}
    params = []
    for key, spec in space.items():
        if options[option_name(f"{where}: space", key, options)].dest in fixed:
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
    sweep = Sweep(where, dict(base), params, samples, metric, mode, seed)
    sweep.trials = draw_trials(sweep)
    for i, values in enumerate(sweep.trials):      # every trial's settings are checked before any runs
        overrides, config_file, _ = trial_overrides(f"{where}: trial {i} ({describe(values)})",
                                                    {**base, **values}, parser)
        try:
            make_trial_config(overrides, config_file)
        except ConfigError as exc:
            raise ConfigError(f"{where}: trial {i} ({describe(values)}): {exc}") from None
    return sweep


def draw_trials(sweep: Sweep) -> list[dict[str, Any]]:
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
    return trials


def describe(values: dict[str, Any]) -> str:
    """``alpha=0.1 seed=2``: a trial's swept values in one short line."""
    def show(v):
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    return " ".join(f"{k}={show(v)}" for k, v in values.items())


def trial_key(index: int) -> str:
    """The name of trial ``index``'s folder."""
    return f"trial_{index:03d}"


def tasks_of(sweep: Sweep, out_dir: str | Path, report_every: int = 1) -> list[Task]:
    """One :func:`train_trial` task per trial, its run folder under ``out_dir/trials``."""
    root = Path(out_dir).resolve() / TRIALS
    tasks = []
    for i, values in enumerate(sweep.trials):
        settings = {**sweep.base, **values}
        overrides, config_file, every = trial_overrides(sweep.path, settings)
        overrides["run_dir"] = str(root / trial_key(i))
        if config_file:
            config_file = str(Path(config_file).resolve())
        tasks.append(Task(trial_key(i), "gridnav_ros.runmany.sweep:train_trial",
                          {"overrides": overrides, "config_file": config_file, "checkpoint_every": every,
                           "metric": sweep.metric, "report_every": report_every}))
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


def train_trial(overrides: dict[str, Any], config_file: str | None = None, checkpoint_every: int | None = None,
                metric: str = "convergence_episode", report_every: int = 1,
                report: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """One trial: ``gridnav train`` with these settings into ``overrides["run_dir"]``; returns its summary."""
    from ..core.training.session import CHECKPOINT_EVERY, run_training

    cfg = make_trial_config(overrides, config_file)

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


def ranked(outcomes: Sequence[Outcome], metric: str, mode: str) -> list[Outcome]:
    """Finished trials, best first (a trial without a value of the metric last)."""
    def key(o):
        v = metric_of(o, metric)
        done = o.status == "done"
        if v is None:
            return (1, not done, 0.0, o.index)
        return (0, not done, v if mode == "min" else -v, o.index)

    return sorted(outcomes, key=key)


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
    with open(out / "results.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for row in rows:
            w.writerow(["" if v is None else v for v in row])
    done = [o for o in outcomes if o.status == "done"]
    lines = [f"# Sweep `{Path(sweep.path).name}`", "",
             f"{len(outcomes)} of {len(sweep.trials)} trials finished"
             f"{' (interrupted)' if interrupted else ''} on engine `{engine}` in {wall_s:.1f} s; "
             f"ranked by `{sweep.metric}` ({sweep.mode}); sampling seed {sweep.seed}.", "",
             "| " + " | ".join(columns[:-1]) + " |", "|" + "---|" * (len(columns) - 1)]
    lines += ["| " + " | ".join(_cell(v) for v in row[:-1]) + " |" for row in rows]
    errors = [o for o in outcomes if o.status == "error"]
    for o in errors:
        lines += ["", f"{o.key} failed: `{o.error.splitlines()[0]}`"]
    best = None
    ranked_done = [o for o in order if o.status == "done" and metric_of(o, sweep.metric) is not None]
    if ranked_done:
        b = ranked_done[0]
        config = json.loads((out / TRIALS / b.key / "config.json").read_text())
        config.pop("run_dir", None)
        config.pop("out", None)
        (out / "best.yaml").write_text(f"# the best trial of {sweep.path} ({b.key}: {sweep.metric} "
                                       f"{_cell(metric_of(b, sweep.metric))}); gridnav train --config best.yaml\n"
                                       + yaml.safe_dump(config, sort_keys=False))
        best = {"trial": b.key, "metric": sweep.metric, "mode": sweep.mode, "value": metric_of(b, sweep.metric),
                "params": sweep.trials[b.index], "run_dir": str(out / TRIALS / b.key), "summary": b.result}
        (out / "best.json").write_text(json.dumps(best, indent=2, default=str) + "\n")
        lines += ["", f"Best: **{b.key}** ({describe(sweep.trials[b.index])}): {sweep.metric} = "
                      f"{_cell(metric_of(b, sweep.metric))}; its settings are in `best.yaml`."]
    elif done:
        lines += ["", f"No finished trial has a value of {sweep.metric}."]
    if plot and outcomes:
        plot_metric(sweep, outcomes, out / "plot.png")
        lines += ["", "![the metric against each swept option](plot.png)"]
    (out / "results.md").write_text("\n".join(lines) + "\n")
    return best or {}


def plot_metric(sweep: Sweep, outcomes: Sequence[Outcome], path: Path) -> None:
    """One panel per swept option: each finished trial's metric against that option's value."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(sweep.params)
    fig, axes = plt.subplots(1, n, figsize=(4 * n, 3.2), squeeze=False)
    for ax, p in zip(axes[0], sweep.params):
        xs, ys, missing = [], [], []
        for o in outcomes:
            v = metric_of(o, sweep.metric)
            (missing if v is None else xs).append(sweep.trials[o.index][p.name])
            if v is not None:
                ys.append(v)
        numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs + missing)
        if numeric:
            ax.scatter(xs, ys, s=18, alpha=0.8)
            if p.kind == "loguniform":
                ax.set_xscale("log")
        else:
            labels = sorted({str(x) for x in xs + missing})
            ax.scatter([labels.index(str(x)) for x in xs], ys, s=18, alpha=0.8)
            ax.set_xticks(range(len(labels)), labels)
        ax.set_xlabel(p.name)
        ax.set_ylabel(sweep.metric)
        if missing:
            ax.set_title(f"{len(missing)} trial(s) without a value", fontsize=8)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def clear_unfinished(out_dir: str | Path, outcomes: Sequence[Outcome]) -> list[str]:
    """Remove the trial folders of trials that did not finish (after Ctrl-C); returns their names."""
    keep = {o.key for o in outcomes}
    removed = []
    root = Path(out_dir) / TRIALS
    for folder in sorted(root.glob("trial_*")) if root.is_dir() else []:
        if folder.name not in keep:
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(folder.name)
    return removed
