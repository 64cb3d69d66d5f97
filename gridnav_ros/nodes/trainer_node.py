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

"""``trainer_node``: the referee and logger of a training run.

Run: ``ros2 run gridnav_ros trainer_node --ros-args --params-file config/train.yaml``
(or ``python -m gridnav_ros.nodes.trainer_node``).

It turns the agent's raw results (``agent/episode_result``) into episode records (moving-window
statistics, the optimum of its own copy of the world, the convergence episode), publishes each on
``/episode_stats``, prints it, appends it to the run folder (and TensorBoard), and after
``episodes`` episodes calls ``agent/finish``, writes ``summary.json`` and exits 0; SIGINT writes
the summary so far.  Topics, files and exit statuses: docs/ros.md.  The logic is
:class:`~gridnav_ros.nodes.trainer_control.TrainerController` (no rclpy).
"""

from __future__ import annotations

import time
from typing import Sequence

from rclpy.clock import Clock, ClockType
from std_msgs.msg import String
from std_srvs.srv import Trigger

from ..core.records.runlog import preload_plot
from . import qos
from .common import GridnavNode, run_node
from .params import trainer_specs
from .trainer_control import CSV_COLUMNS, STATS_FIELDS, TrainerController, trainer_setup

NODE_NAME = "trainer_node"
POLICY_WAIT_S = 2.0      # on a stop: how long to wait for the agent's last agent/policy


class TrainerNode(GridnavNode):
    """The trainer's ROS adapter (see the module docstring)."""

    NAME = NODE_NAME
    SPECS = staticmethod(trainer_specs)

    @classmethod
    def configure(cls, params):
        """The run folder (created) and the optimum, checked before ROS starts; the plot's modules loaded."""
        setup = trainer_setup(params)
        if params["plot"]:
            preload_plot()
        return setup

    def __init__(self, context, argv: Sequence[str] = (), preflight=None) -> None:
        super().__init__(context, argv, preflight)
        self.controller = TrainerController(self.params, self.setup, self, time.monotonic())
        self.stats_pub = self.create_publisher(String, "/episode_stats", qos.STATS)
        run_dir_pub = self.create_publisher(String, "trainer/run_dir", qos.LATCHED)
        run_dir_pub.publish(String(data=str(self.controller.run_dir.resolve())))
        sub = self.create_subscription(String, "agent/episode_result", self.guard(self._on_result), qos.RESULTS)
        self.result_topic = sub.topic_name
        self.policy_sub = self.create_subscription(String, "agent/policy", self.guard(self._on_policy),
                                                   qos.LATCHED)
        self.finish_client = self.create_client(Trigger, "agent/finish")
        self.create_timer(0.2, self.guard(self._on_tick), clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"run folder: {self.controller.run_dir}")

    def _on_result(self, msg: String) -> None:
        self.controller.on_result(msg.data, time.monotonic())
        self._check_done()

    def _on_policy(self, msg: String) -> None:
        self.controller.on_policy(msg.data)

    def _on_tick(self) -> None:
        self.controller.on_tick(time.monotonic())
        self._check_done()

    def _check_done(self) -> None:
        if self.controller.done and not self.finished:
            self.finish(self.controller.exit_code)

    # -------------------------------------------- TrainerPort (for the controller)
    def publish_stats(self, line: str) -> None:
        self.stats_pub.publish(String(data=line))

    def print_line(self, line: str) -> None:
        try:
            print(line, flush=True)
        except BrokenPipeError:      # nobody reads our stdout any more (the launcher died)
            self.params["print_stats"] = False

    def quiet_node(self) -> str:
        if self.count_publishers(self.result_topic) == 0:
            return "agent_node is gone: nothing publishes agent/episode_result"
        if self.count_publishers("/odom") == 0 and self.count_subscribers("/cmd_vel") == 0:
            return "agent_node is up, but no simulator or robot is: nothing on /odom or /cmd_vel"
        return "agent_node and a simulator or robot are up, but no episode ends"

    def request_finish(self) -> bool:
        if not self.finish_client.service_is_ready():
            return False
        self.finish_client.call_async(Trigger.Request()).add_done_callback(self.guard(self._on_finished))
        return True

    def _on_finished(self, future) -> None:
        try:
            res = future.result()
        except Exception as exc:  # noqa: BLE001 - report and go on
            self.get_logger().warning(f"agent/finish failed: {exc}")
            res = None
        self.controller.on_finish_answer(bool(res and res.success), res.message if res else "")
        self._check_done()

    # -------------------------------------------------------------- stopping
    def on_stop(self, signal_name: str | None) -> None:
        if not signal_name or self.controller.done:
            return
        if self.policy_sub.get_publisher_count() > 0:
            # the agent saves on the same Ctrl-C: wait briefly for its announcement
            self.spin_briefly(self.controller.policy_current, POLICY_WAIT_S)
        self.controller.stop()


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``trainer_node``."""
    return run_node(TrainerNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())


__all__ = ["CSV_COLUMNS", "STATS_FIELDS", "TrainerNode", "main"]
