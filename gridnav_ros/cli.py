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

"""``gridnav``: train agents headless, list worlds, run the seeds' studies.

Examples::

    gridnav train --world maze25 --algo dyna_q --planning-steps 100 --episodes 1000 --seed 1
    gridnav train --world grid20 --algo sarsa --alpha 0.1 --gamma 0.95 --json
    gridnav train --config config/train.yaml --episodes 200
    gridnav worlds
    gridnav experiment list
    gridnav sweep config/sweeps/learning_rate.yaml --workers 2
    gridnav compare runs/sweeps/alpha --by alpha --metric steps
    gridnav bag summary runs/g4-bag

Bad input (an unknown world, α outside (0, 1], a ragged map, ...) prints one
line ``gridnav: error: ...`` naming the bad value and exits with status 2.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any, Sequence

from .core.base.errors import ConfigError

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and exit status 2."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


#: The --help groups of gridnav train's flags (a setting's ``group``), in order.
GROUPS = {"world": "world", "arena": "arena (--world arena | arena_random: seed 004's moving obstacles)",
          "agent": "agent", "output": "output"}
#: Flags that set one option of an option mapping: (flag, mapping, option).
PRESET_FLAGS = (("--dqn-preset", "dqn", "preset"), ("--pg-preset", "pg", "preset"))
#: The --help epilog of train and worlds (a delegated subcommand's module has its own EXAMPLES): commands that
#: work as shown (test/test_cli.py runs them at smoke size).
EXAMPLES = {
    "train": ("gridnav train --world maze25 --algo dyna_q --planning-steps 100 --episodes 300 --seed 1",
              "gridnav train --env CartPole-v1 --algo ppo --pg-preset cartpole --total-timesteps 100000",
              "gridnav train --config config/train.yaml --episodes 200 --no-plot"),
    "worlds": ("gridnav worlds", "gridnav train --world windy5 --algo sarsa --episodes 200"),
}


def _flag(name: str, info) -> list[str]:
    """The command-line spellings of setting ``name`` (none when its ``flag`` is "")."""
    if info.flag == "":
        return []
    flags = [info.flag or "--" + name.replace("_", "-")]
    return flags + ["--" + a.replace("_", "-") for a in info.aliases if a != "n_planning"]


def _help(text: str) -> str:
    return text.replace("%", "%%")          # argparse formats help with %


def _preset_help(mapping: str) -> str:
    from .core.agents.dqn.presets import DQNConfig
    from .core.agents.pg.presets import PGOptions
    from .core.base.schema import settings_of
    from .core.training.config import DEFAULT_PRESETS

    info = settings_of(DQNConfig if mapping == "dqn" else PGOptions)["preset"]
    what = "DQN" if mapping == "dqn" else "policy-gradient"
    outside, inside, pixels = DEFAULT_PRESETS[mapping]
    return f"{what} preset: {' | '.join(info.allowed())} (default: {outside}; the arena worlds: {inside}" + \
        (f", pixels {pixels})" if pixels != inside else ")")


def with_examples(p: argparse.ArgumentParser, commands: Sequence[str]) -> argparse.ArgumentParser:
    """``p`` with ``commands`` as its --help epilog (shown as written)."""
    p.epilog = "examples:\n" + "\n".join(f"  {c}" for c in commands)
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    return p


def _train_args(p: argparse.ArgumentParser, run: bool = True) -> None:
    """The flags of ``gridnav train``: one per TrainConfig setting (its help, choices and default from the schema),
    the preset flags, and the run's own (--config, --resume, --checkpoint-every, ...).  ``run=False`` (``gridnav
    play``): the world's and the agent's settings (no step budget) and --config only.
    """
    from .core.base.schema import describe
    from .core.training.config import SETTINGS, TrainConfig

    groups = {key: p.add_argument_group(title) for key, title in GROUPS.items() if run or key != "output"}
    for name, info in SETTINGS.items():
        flags = _flag(name, info)
        if not flags or info.group not in groups or not run and name == "total_timesteps":
            continue
        g = groups[info.group]
        kw: dict[str, Any] = {"dest": name, "help": _help(describe(TrainConfig, name))}
        if info.kind == "bool" and getattr(TrainConfig, name) is True:       # --no-plot: plot false
            kw.update(action="store_false", default=None, help=_help(f"{name} false (default true: {info.help})"))
        elif info.kind == "bool":
            kw.update(action="store_true", default=None)
        elif info.kind == "mapping":
            kw.update(action="append", default=[], metavar=info.metavar)
        elif info.kind == "cell":
            kw.update(nargs=2, metavar=info.metavar)
        elif info.metavar:
            kw.update(metavar=info.metavar)
        g.add_argument(*flags, **kw)
        for flag, mapping, option in PRESET_FLAGS:
            if mapping == name:
                g.add_argument(flag, dest=f"{mapping}_{option}", help=_help(_preset_help(mapping)))
    g = groups.get("output", p)
    g.add_argument("--config", help="YAML file of settings (flat keys or a ROS params file)")
    if not run:
        return
    g.add_argument("--overwrite", action="store_true",
                   help="reuse a run folder that holds an earlier run (its records are replaced)")
    g.add_argument("--resume", metavar="RUN_DIR",
                   help="continue the run in RUN_DIR from its last checkpoint (as configured; --episodes may grow)")
    g.add_argument("--checkpoint-every", type=int, metavar="N",
                   help="write a checkpoint every N episodes (default: every 10, at most once per 5 s; "
                        "0: never): checkpoint.npz of a tabular agent, checkpoint.pt of a torch one")
    g.add_argument("--json", action="store_true", help="print the summary as one JSON line on stdout")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")


def _key_values(items: list[str], flag: str) -> dict[str, Any]:
    """``KEY=VALUE`` items (values read as YAML) as a mapping; ConfigError naming a bad item."""
    if not items:
        return {}
    import yaml

    opts: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"{flag} {item!r} is not KEY=VALUE")
        try:
            opts[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise ConfigError(f"{flag} {item!r}: the value is not valid YAML") from None
    return opts


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The settings the command line gives (only those given): what :func:`make_config` layers last."""
    from .core.training.config import SETTINGS

    out: dict[str, Any] = {}
    for name, info in SETTINGS.items():
        flags = _flag(name, info)
        value = getattr(args, name, None) if flags else None
        if info.kind == "mapping":
            value = _key_values(value or [], flags[0] if flags else name) or None
        if value is not None:
            out[name] = value
    for _, mapping, option in PRESET_FLAGS:
        value = getattr(args, f"{mapping}_{option}", None)
        if value is not None:
            out[mapping] = {option: value, **out.get(mapping, {})}
    return out


class Progress:
    """A one-line progress bar on stderr (a line every 10 % when stderr is not a terminal); with a step budget
    ``timesteps`` it runs to whichever bound is nearer (the records' ``timesteps``: the run's steps so far).
    """

    def __init__(self, total: int, enabled: bool = True, stream=sys.stderr, timesteps: int | None = None) -> None:
        self.total, self.enabled, self.stream, self.timesteps = total, enabled, stream, timesteps
        self.tty = stream.isatty()
        self.every = max(1, total // 10)
        self.open = False           # a terminal's bar line not ended yet

    def __call__(self, rec: dict[str, Any]) -> None:
        if not self.enabled:
            return
        n = rec["episode"]
        done, budget = n / self.total, ""
        if self.timesteps:
            done, budget = max(done, rec["timesteps"] / self.timesteps), f" ({rec['timesteps']}/{self.timesteps} " \
                "timesteps)"
        bar = "#" * int(24 * min(1.0, done)) + "." * (24 - int(24 * min(1.0, done)))
        conv = rec.get("convergence_episode")
        line = (f"[{bar}] {n}/{self.total}{budget}  steps {rec['steps']:>4}  return {rec['return']:9.2f}  "
                f"ε {rec['epsilon']:.3f}  success {rec['success_rate']:.0%}  "
                f"converged {'@' + str(conv) if conv else '-'}")
        if self.tty:
            self.open = n != self.total
            self.stream.write("\r" + line + ("" if self.open else "\n"))
            self.stream.flush()
        elif n % self.every == 0 or n == self.total:
            self.stream.write(line + "\n")
            self.stream.flush()

    def close(self) -> None:
        """End the bar's line where the run stopped before its last episode (a step budget)."""
        if self.open:
            self.stream.write("\n")
            self.open = False


def format_summary(s: dict[str, Any]) -> str:
    """The results table (seed 003's Table 4.3 measures and the gap to the optimum)."""
    def fmt(v):
        if v is None:
            return "-"
        if isinstance(v, float):
            return f"{v:.3f}"
        return str(v)

    rows = [
        ("world / algorithm / seed", f"{s.get('world')} / {s.get('algo')} / {s.get('seed')}"),
        ("episodes", fmt(s["episodes"])),
        ("maximum cumulative reward", fmt(s["max_return"])),
        ("convergence episode", fmt(s["convergence_episode"])),
        ("  (thesis's measure)", fmt(s["thesis_convergence_episode"])),
        ("success rate", f"{s['success_rate']:.1%}"),
        ("greedy path length", fmt(s["greedy_steps"])),
        ("optimal path length", fmt(s["optimal_steps"])),
        ("gap to optimum", fmt(s["greedy_gap"])),
        ("training time [s]", fmt(s["wall_time_s"])),
        ("time to converge [s]", fmt(s["time_to_converge_s"])),
    ]
    if s.get("stopped_by"):
        rows.insert(2, ("ended by", f"{s['stopped_by']} ({s['total_steps']} steps)"))
    if s.get("run_dir"):
        rows.append(("run folder", s["run_dir"]))
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


#: Settings that change only what a run writes, not what it learns: a resumed run may change them.
_OUTPUT_ONLY = ("tensorboard", "plot", "save_replay")
#: Where a run ends: a resumed run may go further.
_BOUNDS = ("episodes", "total_timesteps")


def _resume_config(run_dir: str, overrides: dict[str, Any], args: argparse.Namespace):
    """The config of the run in ``run_dir`` (its config.json); only where it ends (:data:`_BOUNDS`) and what the
    run writes (:data:`_OUTPUT_ONLY`, which does not change what is learned) may change.
    """
    from .core.records.runlog import read_run_config
    from .core.training.config import make_config

    try:
        saved = read_run_config(run_dir)
    except ConfigError as exc:
        raise ConfigError(f"--resume {exc}") from None
    changed = sorted(k for k in overrides if k not in _BOUNDS + ("run_dir",) + _OUTPUT_ONLY)
    if changed or args.config:
        what = ", ".join(changed + (["--config"] if args.config else []))
        raise ConfigError("--resume continues the run as it was configured; only --episodes and --total-timesteps "
                          f"may change (not {what})")
    saved.update({k: v for k, v in overrides.items() if k in _BOUNDS + _OUTPUT_ONLY})
    saved["run_dir"] = str(run_dir)
    return make_config(saved)


def cmd_train(args: argparse.Namespace) -> int:
    from .core.training.config import make_config
    from .core.training.session import run_training

    overrides = _overrides(args)
    if args.checkpoint_every is not None and args.checkpoint_every < 0:
        raise ConfigError(f"--checkpoint-every {args.checkpoint_every} must not be negative")
    if args.resume:
        cfg = _resume_config(args.resume, overrides, args)
    else:
        if args.config:
            from .nodes.params import load_params_config

            cfg = load_params_config(args.config, overrides)
        else:
            cfg = make_config(overrides)
    if cfg.tensorboard:
        from .core.records.tensorboard import check_tensorboard_dir

        check_tensorboard_dir(cfg.tensorboard)      # before any world or agent is built
    progress = Progress(cfg.episodes, enabled=not args.no_progress, timesteps=cfg.total_timesteps)
    from .core.arena.config import is_arena_world
    from .core.training.session import CHECKPOINT_EVERY, CHECKPOINT_MIN_S

    every = CHECKPOINT_EVERY if args.checkpoint_every is None else args.checkpoint_every
    min_s = CHECKPOINT_MIN_S if args.checkpoint_every is None else 0.0     # a given N: exactly every N
    try:
        summary, _, _ = run_training(cfg, on_episode=progress, overwrite=args.overwrite, resume=bool(args.resume),
                                     checkpoint_every=every, keep_records=False, checkpoint_min_s=min_s)
    finally:
        progress.close()
    if is_arena_world(cfg.world):
        from .core.training.arena import format_arena_summary as table
    else:
        table = format_summary
    if args.json:
        from .core.records.runlog import dumps

        print(dumps(summary))
    else:
        print(table(summary))
    return 0


def cmd_worlds(args: argparse.Namespace) -> int:
    from .core.worlds.registry import BUILTIN_WORLDS, make_world

    print(f"{'name':<13} {'size':>7} {'states':>6} {'acts':>4} {'optimal':>7}  {'source':<10} description")
    for name, spec in BUILTIN_WORLDS.items():
        w = make_world(name)
        size = f"{w.grid.rows}x{w.grid.cols}"
        print(f"{name:<13} {size:>7} {w.n_states:>6} {w.n_actions:>4} {str(w.optimal_steps()):>7}  "
              f"{spec.source.split(' (')[0]:<10} {spec.description}")
    from .core.arena.config import ARENA_WORLDS, ArenaConfig

    c = ArenaConfig()
    for name, variant in ARENA_WORLDS.items():
        what = "seed 004's moving obstacles" + (f", randomised ({', '.join(variant)})" if variant else "")
        print(f"{name:<13} {f'{c.size:g}px':>7} {'-':>6} {9:>4} {'-':>7}  {'seed 004':<10} {what}")
    return 0


def cmd_experiment(args: argparse.Namespace) -> int:
    from .experiments.cli import run_cli

    return run_cli(args)


#: Subcommands whose module gives ``add_arguments(parser)`` and ``run_cli(args)``: (name, module, help).
_DELEGATED = (
    ("sweep", ".runmany.cli", "train over a YAML search space of train options (local pool or Ray Tune)"),
    ("compare", ".compare", "compare run folders: learning curves with bootstrap bands and a table"),
    ("bag", ".bag", "rosbag2 bags of runs (gridnav_launch --record): summary"),
    ("play", ".play", "watch a trained policy: greedy episodes, their figures beside the optimum, a video"),
    ("eval", ".play", "the same as play"),
)


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The ``gridnav`` parser; given the command line, a delegated subcommand's module is imported only
    when that subcommand is asked for (or no known command is: help and errors list them all).
    """
    parser = _Parser(prog="gridnav", description=__doc__.split("\n")[0],
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    words = [a for a in (sys.argv[1:] if argv is None else argv) if not a.startswith("-")]
    command = words[0] if words else None
    known = {"train", "worlds", "experiment"} | {name for name, _, _ in _DELEGATED}
    p = with_examples(sub.add_parser("train", help="train an agent headless and write a run folder"),
                      EXAMPLES["train"])
    if command not in known or command == "train":
        _train_args(p)              # the config schema is imported for train (and for help and errors)
    p.set_defaults(func=cmd_train)
    p = with_examples(sub.add_parser("worlds", help="list the built-in worlds"), EXAMPLES["worlds"])
    p.set_defaults(func=cmd_worlds)
    try:
        from .experiments import cli as experiments
    except ImportError:
        experiments = None
    if experiments is not None:
        p = sub.add_parser("experiment", help="regenerate the seeds' studies (list | run NAME | run all)")
        if command not in known or command == "experiment":
            experiments.add_arguments(with_examples(p, experiments.EXAMPLES))
        p.set_defaults(func=cmd_experiment)
    import importlib

    for name, module, text in _DELEGATED:
        p = sub.add_parser(name, help=text)
        if command in known and command != name:
            continue        # not this run's subcommand: listed, not imported
        mod = importlib.import_module(module, __package__)
        mod.add_arguments(with_examples(p, mod.EXAMPLES))
        p.set_defaults(func=mod.run_cli)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ConfigError as exc:
        print(f"gridnav: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("gridnav: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:          # e.g. `gridnav worlds | head`
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
