"""``trainer_node``: the referee and logger of a training run.

Run: ``ros2 run gridnav_ros trainer_node --ros-args --params-file config/train.yaml``
(or ``python -m gridnav_ros.nodes.trainer_node``).

It listens to the agent's raw results (``agent/episode_result``), adds the
moving-window statistics, the BFS optimum of its own copy of the world and the
convergence episode (:class:`~gridnav_ros.core.metrics.ConvergenceTracker`),
and for every finished episode

* publishes one compact JSON object on ``/episode_stats`` (std_msgs/String;
  schema in ``docs/ros.md``),
* prints the same line on stdout (``print_stats``),
* appends it to ``episodes.jsonl`` and ``episodes.csv`` in the run folder
  (flushed at once; :class:`~gridnav_ros.core.runlog.RunLogger`).

After ``episodes`` episodes it calls the agent's ``agent/finish`` service (the
agent stops, publishes a zero Twist and saves its policy), writes
``summary.json`` (:func:`~gridnav_ros.core.metrics.summarize`) and
``curves.png``, and exits 0; the launcher then stops the other nodes.  The run
folder is logged at start-up and announced on the latched topic
``trainer/run_dir``, where the agent saves its policy.  SIGINT writes the
summary of the episodes so far and exits 130; ``idle_timeout`` without results
exits 1.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
from pathlib import Path
from typing import Any, Sequence

from rclpy.clock import Clock, ClockType
from std_msgs.msg import String
from std_srvs.srv import Trigger

from ..core.atomic import atomic_copy
from ..core.metrics import ConvergenceTracker, EpisodeRecord, summarize
from ..core.runlog import CSV_FIELDS, RunLogger, default_run_dir, dumps
from . import qos
from .common import EXIT_FAILURE, EXIT_OK, GridnavNode, run_node
from .params import trainer_specs, train_config
from .robots import RobotKind
from ..core.factory import build_world

NODE_NAME = "trainer_node"
STATS_FIELDS = ("episode", "steps", "return", "success", "collisions", "epsilon", "wall_time_s",
                "sim_time_s", "success_rate", "mean_return", "optimal_steps", "convergence_episode",
                "greedy_steps", "greedy_optimal", "algorithm", "world", "seed", "time")
CSV_COLUMNS = tuple(CSV_FIELDS) + tuple(f for f in STATS_FIELDS if f not in CSV_FIELDS)


def stats_record(raw: dict[str, Any], tracker: ConvergenceTracker, optimal_steps: int | None,
                 context: dict[str, Any]) -> tuple[EpisodeRecord, dict[str, Any]]:
    """The /episode_stats object for one raw agent result (and its EpisodeRecord)."""
    rec = EpisodeRecord(int(raw["episode"]), int(raw["steps"]), float(raw["return"]),
                        bool(raw["success"]), int(raw["collisions"]), float(raw["epsilon"]),
                        float(raw["wall_time_s"]), raw.get("greedy_steps"), raw.get("greedy_optimal"))
    out = {k: rec.to_dict()[k] for k in ("episode", "steps", "return", "success", "collisions",
                                         "epsilon", "wall_time_s")}
    out["sim_time_s"] = raw.get("sim_time_s")
    out.update(tracker.update(rec))
    out["optimal_steps"] = optimal_steps if optimal_steps is not None else raw.get("optimal_steps")
    out["greedy_steps"], out["greedy_optimal"] = rec.greedy_steps, rec.greedy_optimal
    for key in ("algorithm", "world", "seed"):
        out[key] = raw.get(key, context.get(key))
    out["time"] = raw.get("time")
    return rec, out


class TrainerNode(GridnavNode):
    """The trainer (see the module docstring)."""

    def __init__(self, context) -> None:
        super().__init__(NODE_NAME, trainer_specs(), context)
        p = self.params
        self.context_info = {"algorithm": p["algorithm"], "world": p["world"], "seed": p["seed"]}
        self.optimal_steps = None
        if p["world"]:
            world = build_world(train_config(p))
            self.optimal_steps = world.optimal_steps()
        self.run_dir = Path(p["run_dir"]) if p["run_dir"] else default_run_dir(
            p["out"], p["world"] or "map", p["algorithm"], p["seed"])
        self.logger = RunLogger(self.run_dir, config=dict(p), csv_fields=CSV_COLUMNS)
        self.tracker = ConvergenceTracker(p["window"])
        self.records: list[EpisodeRecord] = []
        self.last_episode = 0
        self.sim_time = 0.0
        self.last_result_at = time.monotonic()
        self.finishing_since = None
        self.policy_path = None
        self.done = False
        self.stats_pub = self.create_publisher(String, "/episode_stats", qos.STATS)
        run_dir_pub = self.create_publisher(String, "trainer/run_dir", qos.LATCHED)
        run_dir_pub.publish(String(data=str(self.run_dir.resolve())))
        self.create_subscription(String, "agent/episode_result", self._on_result, qos.RESULTS)
        self.finish_client = self.create_client(Trigger, "agent/finish")
        self.create_timer(0.2, self._on_tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"run folder: {self.run_dir}")

    def _on_result(self, msg: String) -> None:
        if self.finishing_since is not None or self.done:
            return
        try:
            raw = json.loads(msg.data)
            episode = int(raw["episode"])
        except (ValueError, KeyError, TypeError) as exc:
            self.get_logger().warning(f"ignoring a malformed episode result: {exc}")
            return
        if episode <= self.last_episode:
            return              # a repeat (transient-local history)
        self.last_episode = episode
        self.last_result_at = time.monotonic()
        rec, out = stats_record(raw, self.tracker, self.optimal_steps, self.context_info)
        self.context_info.update({k: out[k] for k in ("algorithm", "world", "seed") if out[k] is not None})
        self.records.append(rec)
        self.sim_time += float(out["sim_time_s"] or 0.0)
        line = dumps(out)
        self.stats_pub.publish(String(data=line))
        self.logger.write(out)
        if self.params["print_stats"]:
            print(line, flush=True)
        if len(self.records) >= self.params["episodes"]:
            self._request_finish()

    def _request_finish(self) -> None:
        self.finishing_since = time.monotonic()
        if not self.finish_client.service_is_ready():
            self.get_logger().warning("agent/finish is not available: the policy may not be saved")
            self._write_summary()
            return
        future = self.finish_client.call_async(Trigger.Request())
        future.add_done_callback(self._on_finished)

    def _on_finished(self, future) -> None:
        try:
            res = future.result()
        except Exception as exc:  # noqa: BLE001 - report and go on
            res = None
            self.get_logger().warning(f"agent/finish failed: {exc}")
        if res is not None and res.success and res.message and not res.message.startswith("eval"):
            self.policy_path = self._collect_policy(Path(res.message))
        self._write_summary()

    def _collect_policy(self, path: Path) -> str:
        """The policy's path in the run folder: copied there if the agent saved it elsewhere."""
        if path.parent.resolve() == self.run_dir.resolve() or not path.is_file():
            return str(path)     # in the run folder already, or on another machine
        target = self.run_dir / ("policy.pt" if path.suffix == ".pt" else "q_table.npz")
        atomic_copy(path, target)
        self.get_logger().info(f"copied the agent's policy {path} into the run folder")
        return str(target.resolve())

    def _on_tick(self) -> None:
        now = time.monotonic()
        if self.finishing_since is not None and not self.done:
            if now - self.finishing_since > self.params["finish_timeout"]:
                self.get_logger().warning("the agent did not confirm saving its policy")
                self._write_summary()
            return
        timeout = self.params["idle_timeout"]
        if timeout and not self.done and now - self.last_result_at > timeout:
            print(f"{NODE_NAME}: error: no episode result for {timeout:g} s", file=sys.stderr, flush=True)
            self._write_summary(EXIT_FAILURE, interrupted=True)

    def _write_summary(self, code: int = EXIT_OK, interrupted: bool = False) -> None:
        if self.done:
            return
        self.done = True
        final_greedy = self.records[-1].greedy_steps if self.records else None
        summary = summarize(self.records, optimal_steps=self.optimal_steps, final_greedy_steps=final_greedy,
                            world=self.context_info["world"], algo=self.context_info["algorithm"],
                            seed=self.context_info["seed"])
        summary.update(transport="ros", sim_time_s=self.sim_time, run_dir=str(self.run_dir),
                       policy=self.policy_path, interrupted=interrupted)
        plot = self.params["plot"] and _has_matplotlib()
        if self.params["plot"] and not plot:
            self.get_logger().info("matplotlib is not installed: no curves.png")
        self.logger.finish(summary, plot=plot)
        self.get_logger().info(f"{len(self.records)} episodes; summary in {self.run_dir / 'summary.json'}")
        self.finish(code)

    def on_stop(self, signal_name: str | None) -> None:
        if signal_name and not self.done:
            self._write_summary(130, interrupted=True)


def _has_matplotlib() -> bool:
    import importlib.util

    return importlib.util.find_spec("matplotlib") is not None


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``trainer_node``."""
    return run_node(TrainerNode, NODE_NAME, argv)


if __name__ == "__main__":
    raise SystemExit(main())
