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

"""The trainer's logic as a pure controller (no rclpy): what ``trainer_node`` does, testable without DDS.

:class:`TrainerController` turns the agent's raw episode results into
``/episode_stats`` records (moving-window figures, the optimum of its own
copy of the world, the convergence episode -- all from
:class:`~gridnav_ros.core.records.metrics.RunSummary`, the same accumulator
``gridnav train`` uses), writes the run folder, asks the agent to finish
after ``episodes`` results and writes ``summary.json``.  Its node only turns
messages into calls and carries out what it asks through a
:class:`TrainerPort`.  Every timed call takes ``now`` (steady seconds), so
the idle and finish timeouts run in tests on a fake clock.

Ending (``exit_code`` once ``done``):

* ``episodes`` results, the agent confirmed saving (or ``finish_timeout``
  passed, with a warning): summary written, exit 0;
* a stop request (SIGINT / SIGTERM, e.g. Ctrl-C of ``ros2 launch``): the
  summary of the episodes so far (``interrupted: true``), with the policy the
  agent announced on ``agent/policy``; exit 0, since the stop was asked for
  and nothing was lost;
* ``idle_timeout`` seconds without a result: summary (``interrupted``), exit 1.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol


from ..core.training.arena import SurvivalTally
from ..core.base.files import atomic_copy
from ..core.base.errors import ConfigError, MissingEndpoint
from ..core.training.config import TrainConfig
from ..core.training.factory import build_world
from ..core.records.metrics import EpisodeRecord, RunSummary
from ..core.records.runlog import CSV_FIELDS, RunLogger, check_run_dir, default_run_dir, dumps, kept_records
from ..core.records.tensorboard import check_tensorboard_dir

EXIT_OK, EXIT_FAILURE = 0, 1

STATS_FIELDS = ("episode", "steps", "return", "success", "collisions", "epsilon", "wall_time_s",
                "sim_time_s", "success_rate", "mean_return", "optimal_steps", "convergence_episode",
                "greedy_steps", "greedy_optimal", "algorithm", "world", "seed", "time")
CSV_COLUMNS = tuple(CSV_FIELDS) + tuple(f for f in STATS_FIELDS if f not in CSV_FIELDS)


class TrainerPort(Protocol):
    """What the controller asks of its node (``trainer_node``, or a fake in tests)."""

    def publish_stats(self, line: str) -> None:
        """Publish one /episode_stats record (a JSON line)."""

    def request_finish(self) -> bool:
        """Call the agent's agent/finish asynchronously (answer: :meth:`on_finish_answer`);
        False if the service is not available.
        """

    def log(self, level: str, text: str, throttle: float = 0.0) -> None:
        """Log ``text`` at ``level`` (debug | info | warning | error)."""

    def print_line(self, line: str) -> None:
        """Write one line on stdout (the launcher streams it)."""

    def quiet_node(self) -> str:
        """Which node went quiet, in words, from the ROS graph (for the idle-timeout message)."""


@dataclass(frozen=True)
class TrainerSetup:
    """What the trainer needs before it starts: its run folder (created) and its copy of the world.

    ``config`` builds that world (:func:`~gridnav_ros.core.training.factory.build_world`, as the agent's
    model does, coarse cells included); ``world`` is None where its map names no start or goal (built
    from the first record's then) or where there is no world to copy (``config`` None).
    """

    run_dir: Path
    world: Any = None
    config: TrainConfig | None = None

    @property
    def optimal_steps(self) -> int | None:
        """The optimum from the world's own start (the summary's figure before any record)."""
        return self.world.optimal_steps() if self.world is not None else None


def trainer_setup(params: dict[str, Any]) -> TrainerSetup:
    """The trainer's :class:`TrainerSetup`; a ConfigError names a bad world or run folder."""
    from .params import train_config, world_family

    world = params["world"]
    cfg = train_config(params) if world and world_family(world) == "grid" else None
    try:
        world = build_world(cfg) if cfg is not None else None
    except MissingEndpoint:
        world = None            # each record names where it began and its goal
    except ConfigError as exc:
        if not (cfg.start or cfg.goal):
            raise
        raise ConfigError(f"{exc}: start and goal are cells of the grid the agent learns on (cell_size "
                          f"{cfg.cell_size or 0:g}): give trainer_node the agent's cell_size, robot_radius and "
                          "unknown_blocked (under /**)") from None
    run_dir = Path(params["run_dir"]) if params["run_dir"] else default_run_dir(
        params["out"], params["world"] or "map", params["algorithm"], params["seed"])
    if not (params["resume"] and params["run_dir"]):
        check_run_dir(run_dir)
    if params.get("tensorboard"):
        check_tensorboard_dir(params["tensorboard"])     # before the run folder is made
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create the run folder {str(run_dir)!r}: "
                          f"{exc.strerror or exc}") from None
    if not run_dir.is_dir():
        raise ConfigError(f"the run folder {str(run_dir)!r} is not a folder")
    return TrainerSetup(run_dir, world, cfg)


class TrainerController:
    """The referee and logger of a run (see the module docstring)."""

    def __init__(self, params: dict[str, Any], setup: TrainerSetup, port: TrainerPort, now: float) -> None:
        self.p = params
        self.port = port
        self.context = {"algorithm": params["algorithm"], "world": params["world"] or "map",
                        "seed": params["seed"]}
        self.config = setup.config
        self.optimal_steps = setup.optimal_steps
        self._worlds: dict[tuple[int, int] | None, Any] = {None: setup.world}     # by goal (None: the world's own)
        if setup.world is not None:
            self._worlds[tuple(setup.world.grid.goal)] = setup.world
        self._optimal: dict[tuple[Any, int], int | None] = {}      # (goal, start state) -> the optimum
        self._misfit_said = False
        self.run_dir = setup.run_dir
        self._open_log(math.inf if params["resume"] else None)
        if self.last_episode:
            port.log("info", f"resuming the run in {self.run_dir}: {self.last_episode} episodes recorded")
        self.last_result_at = now
        self.finishing_since: float | None = None
        self.policy_path: str | None = None
        self.announced: tuple[str, int] | None = None    # the agent's last agent/policy: (path, episode)
        self.done = False
        self.exit_code = EXIT_OK
        self.session: str | None = None      # the agent process whose results these are
        self.restarts: list[dict[str, int]] = []

    # -------------------------------------------------------------- results
    def on_result(self, text: str, now: float) -> dict[str, Any] | None:
        """One raw agent result (JSON): the /episode_stats record it made, or None (dropped)."""
        if self.finishing_since is not None or self.done:
            return None
        try:
            raw = json.loads(text)
            rec = EpisodeRecord.from_dict(raw)
        except (ValueError, TypeError, ConfigError) as exc:
            self.port.log("warning", f"ignoring a malformed episode result: {exc}", 5.0)
            return None
        session = raw.get("session")
        if session is not None and self.session is not None and session != self.session:
            self._agent_restarted(rec.episode)      # a new agent_node process (killed and started again)
        if session is not None:
            self.session = session
        if rec.episode <= self.last_episode:
            return None              # a repeat (transient-local history)
        self.last_episode = rec.episode
        self.last_result_at = now
        out = self.stats_record(rec)
        self.sim_time += float(out["sim_time_s"] or 0.0)
        line = dumps(out)
        self.port.publish_stats(line)
        try:
            self.logger.write(out)
        except ConfigError as exc:          # the run folder cannot be written (a full disk): the run ends
            self.port.log("error", str(exc))
            self.logger.close()
            self.done, self.exit_code = True, EXIT_FAILURE
            return None
        if self.p["print_stats"]:
            self.port.print_line(line)
        if self.stats.episodes >= self.p["episodes"]:
            self._request_finish(now)
        return out

    def _agent_restarted(self, episode: int) -> None:
        """A restarted agent sends ``episode`` next: the records from there on are replaced by its own.

        It resumed from a checkpoint (or started over, episode 1): the episodes
        it runs again are the ones its policy went through, so those are logged.
        """
        last = self.last_episode
        self.restarts.append({"at_episode": int(episode), "records_before": int(last)})
        if episode > last:
            if episode > last + 1:
                self.port.log("warning", f"agent_node restarted at episode {episode}: episodes {last + 1}.."
                                         f"{episode - 1} were never reported")
            return
        self.port.log("warning", f"agent_node restarted and goes on from episode {episode}: records "
                                 f"{episode}..{last} are replaced by its own")
        self.logger.close()
        self._open_log(episode - 1)

    def _open_log(self, last: float | None) -> None:
        """(Re)start the run folder's files, summary and counters from its records of episodes 1..``last``
        (streamed: any number; None: a new run).
        """
        def kept():
            return kept_records(self.run_dir / "episodes.jsonl", last) if last is not None else iter(())

        self.stats = RunSummary.of_records(kept(), self.p["window"])
        self.survival = SurvivalTally(self.p["window"])
        self.sim_time = 0.0
        self.last_optimal = None        # the summary's optimum: the last episode's
        self.last_goal: tuple[int, int] | None = None
        self.goals: dict[tuple[int, int], int] = {}       # the goals driven: episodes each
        for r in kept():
            if "mean_steps_window" in r:         # an arena episode (stats_record below)
                self.survival.add(int(r["steps"]))
            self.sim_time += float(r.get("sim_time_s") or 0.0)
            self.last_optimal = r.get("optimal_steps")
            self._count_goal(_cell(r.get("goal")))
        self.last_episode = self.stats.episodes
        self.logger = RunLogger(self.run_dir, config=run_config(self.p), csv_fields=CSV_COLUMNS,
                                keep=kept() if last is not None else None, curves=self.p["plot"])

    def _count_goal(self, goal: tuple[int, int] | None) -> None:
        self.last_goal = goal
        if goal is not None:
            self.goals[goal] = self.goals.get(goal, 0) + 1

    def stats_record(self, rec: EpisodeRecord) -> dict[str, Any]:
        """The /episode_stats object of one record (schema: docs/ros.md)."""
        for key in ("algorithm", "world", "seed"):
            if rec.extra.get(key) is not None:
                self.context[key] = rec.extra[key]
        d = rec.to_dict()
        out = {k: d[k] for k in ("episode", "steps", "return", "success", "collisions", "epsilon",
                                 "wall_time_s", "sim_time_s", "end", "start")}
        self._count_goal(_cell(rec.extra.get("goal")))
        if self.last_goal is not None:       # the goal the agent drove to (the user may alternate them)
            out["goal"] = list(self.last_goal)
        out.update(self.stats.add(rec))
        if "step_cap" in rec.extra:          # the arena: survival in steps is the headline
            out["mean_steps_window"] = self.survival.add(rec.steps)
            self.context.update(obs=rec.extra.get("obs"), step_cap=rec.extra["step_cap"])
        out["optimal_steps"] = self.last_optimal = self.optimal_from(rec)
        out["greedy_steps"], out["greedy_optimal"] = rec.greedy_steps, rec.greedy_optimal
        out.update({k: v for k, v in self.context.items() if k not in ("obs", "step_cap")})
        if rec.extra.get("resumed_from") is not None:
            out["resumed_from"] = rec.extra["resumed_from"]
        if "loss" in rec.extra:              # a DQN's or policy agent's last update (TensorBoard's train/loss)
            out["loss"] = rec.extra["loss"]
        out["time"] = rec.time
        return out

    def optimal_from(self, rec: EpisodeRecord) -> int | None:
        """The optimum from where ``rec``'s episode began to its goal, in the trainer's copy of the world.

        The agent's own figure where the trainer has no world, or the record's cells are not in it.
        """
        start = rec.start if isinstance(rec.start, dict) else {}
        cell = _cell(start.get("cell"))
        world = self.world_for(_cell(rec.extra.get("goal")), cell)
        if world is None or cell is None:
            return rec.extra.get("optimal_steps", self.optimal_steps)
        rows, cols = world.grid.shape
        try:
            if not (0 <= cell[0] < rows and 0 <= cell[1] < cols):
                raise IndexError(f"not a cell of its {rows}x{cols} grid")
            s = world.state_of(cell, int(start["heading"])) if "heading" in start else world.state_of(cell)
        except (TypeError, ValueError, IndexError) as exc:
            self._misfit(f"episode {rec.episode}'s start {start} ({exc})")
            return rec.extra.get("optimal_steps", self.optimal_steps)
        key = (tuple(world.grid.goal), s)
        if key not in self._optimal:
            self._optimal[key] = world.optimal_steps(s)
        return self._optimal[key]

    def world_for(self, goal: tuple[int, int] | None, start: tuple[int, int] | None):
        """The trainer's copy of the world with ``goal`` (None: the world's own), built as the agent's model is."""
        if goal in self._worlds:
            return self._worlds[goal]
        world, base = None, self._worlds[None]
        if self.config is not None:
            own = self.config.start or (base.grid.start if base is not None else None)
            own = tuple(own) if own is not None and tuple(own) != goal else start      # the world's, else rec's
            try:
                world = build_world(dataclasses.replace(self.config, start=own, goal=goal))
            except ConfigError as exc:
                self._misfit(f"the goal {goal} ({exc})")
        self._worlds[goal] = world
        return world

    def _misfit(self, what: str) -> None:
        """A record the trainer's copy of the world cannot place: its figure is the agent's (said once)."""
        if not self._misfit_said:
            self._misfit_said = True
            self.port.log("warning", f"the trainer's copy of world {self.context['world']} cannot place {what}: "
                                     "such records keep the agent's optimal_steps (do agent_node and trainer_node "
                                     "share world and cell_size?)")

    def on_policy(self, text: str) -> None:
        """The agent's agent/policy announcement ``{"path", "episode"}``."""
        try:
            d = json.loads(text)
            self.announced = (str(d["path"]), int(d["episode"]))
        except (ValueError, TypeError, KeyError) as exc:
            self.port.log("warning", f"ignoring a malformed agent/policy message: {exc}", 5.0)

    def policy_current(self) -> bool:
        """Whether the agent has announced a policy saved after the last result."""
        return self.announced is not None and self.announced[1] >= self.last_episode

    # ------------------------------------------------------------ finishing
    def _request_finish(self, now: float) -> None:
        self.finishing_since = now
        if not self.port.request_finish():
            self.port.log("warning", "agent/finish is not available: the policy may not be saved")
            self.write_summary()

    def on_finish_answer(self, success: bool, message: str) -> None:
        if self.done:
            return
        if success and message and not message.startswith("eval"):
            self.policy_path = self._collect_policy(Path(message))
        self.write_summary()

    def _collect_policy(self, path: Path) -> str:
        """The policy's path in the run folder: copied there if the agent saved it elsewhere."""
        if path.parent.resolve() == self.run_dir.resolve() or not path.is_file():
            return str(path)     # in the run folder already, or on another machine
        known = ("policy.pt", "q_table.npz", "actor_critic.npz")
        target = self.run_dir / (path.name if path.name in known else
                                 "policy.pt" if path.suffix == ".pt" else "q_table.npz")
        atomic_copy(path, target)
        self.port.log("info", f"copied the agent's policy {path} into the run folder")
        return str(target.resolve())

    def on_tick(self, now: float) -> None:
        """The steady-clock timer: finish and idle timeouts."""
        if self.done:
            return
        if self.finishing_since is not None:
            if now - self.finishing_since > self.p["finish_timeout"]:
                self.port.log("warning", "the agent did not confirm saving its policy")
                self.write_summary()
            return
        timeout = self.p["idle_timeout"]
        if timeout and now - self.last_result_at > timeout:
            self.port.log("error", f"no episode result from agent_node for {timeout:g} s "
                                   f"({self.port.quiet_node()}): giving up")
            self.write_summary(EXIT_FAILURE, interrupted=True)

    def stop(self) -> None:
        """Stop on request (SIGINT / SIGTERM): the summary so far, exit 0."""
        if self.done:
            return
        if self.announced is not None:
            self.policy_path = self._collect_policy(Path(self.announced[0]))
        self.write_summary(EXIT_OK, interrupted=True)

    def write_summary(self, code: int = EXIT_OK, interrupted: bool = False) -> dict[str, Any] | None:
        if self.done:
            return None
        self.done = True
        self.exit_code = code
        last = self.stats.last          # its greedy_steps and optimum: from where it began, to its goal
        summary = self.stats.result(optimal_steps=self.last_optimal if last else self.optimal_steps,
                                    final_greedy_steps=last.greedy_steps if last else None,
                                    world=self.context["world"], algo=self.context["algorithm"],
                                    seed=self.context["seed"])
        if self.last_goal is not None:
            summary["goal"] = list(self.last_goal)
        if len(self.goals) > 1:
            summary["goals"] = [{"goal": list(g), "episodes": n} for g, n in self.goals.items()]
        summary.update(transport="ros", sim_time_s=self.sim_time, run_dir=str(self.run_dir),
                       policy=self.policy_path, interrupted=interrupted)
        if self.restarts:
            summary["agent_restarts"] = self.restarts
        if self.survival.episodes:
            summary.update(obs=self.context.get("obs"), **self.survival.figures(self.context.get("step_cap")))
        plot = self.p["plot"] and _has_pillow()
        if self.p["plot"] and not plot:
            self.port.log("info", "Pillow is not installed: no curves.png")
        self.logger.finish(summary, plot=plot)
        self.port.log("info", f"{self.stats.episodes} episodes; summary in {self.run_dir / 'summary.json'}")
        return summary


def run_config(p: dict[str, Any]) -> dict[str, Any]:
    """The run folder's config.json: the trainer's parameters; in a nav world the settings of the headless run
    it stands for (its Gymnasium id), so that ``gridnav play RUN`` plays the policy.
    """
    from .nav import is_nav_world, nav_env_id

    if not is_nav_world(p["world"]):
        return dict(p)
    from ..core.training.config import make_config
    from .params import train_config

    return make_config(train_config(p).to_dict(), {"env": nav_env_id(p["world"])}).to_dict()


def _cell(value) -> tuple[int, int] | None:
    """``[row, col]`` of a record as a cell; None if it is not one."""
    if isinstance(value, (list, tuple)) and len(value) == 2 and all(type(v) is int for v in value):
        return int(value[0]), int(value[1])
    return None


def _has_pillow() -> bool:
    import importlib.util

    return importlib.util.find_spec("PIL") is not None
