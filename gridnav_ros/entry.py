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

"""The console scripts (setup.py's entry points), each importing its command inside a Ctrl-C guard.

A command imports seconds of modules on a busy machine (rclpy, numpy, torch); an interrupt then
ends it quietly with status 130, as a shell reports Ctrl-C, and a second one (``ros2 launch``
forwards the terminal's) is ignored on the way out.  Once imported, a command handles SIGINT itself
(a node stops cleanly and exits 0).  ``python -m gridnav_ros.entry NAME ARGS...`` runs the console
script NAME (how ``gridnav_launch`` starts the nodes).
"""

import signal
import sys

EXIT_INTERRUPTED = 130
COMMANDS = {"gridnav": "gridnav_ros.cli", "gridnav_launch": "gridnav_ros.launcher",
            "sim_node": "gridnav_ros.nodes.sim_node", "agent_node": "gridnav_ros.nodes.agent_node",
            "trainer_node": "gridnav_ros.nodes.trainer_node", "recorder_node": "gridnav_ros.nodes.recorder_node"}


def _interrupted(_signum, _frame):
    signal.signal(signal.SIGINT, signal.SIG_IGN)       # one interrupt: the process is on its way out
    raise KeyboardInterrupt


def run(name: str) -> int:
    """Console script ``name``: its module's ``main()`` (on ``sys.argv``); 130 if interrupted before it runs."""
    old = signal.signal(signal.SIGINT, _interrupted)
    try:
        from importlib import import_module

        main = import_module(COMMANDS[name]).main
        signal.signal(signal.SIGINT, old)
        return main()
    except KeyboardInterrupt:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        return EXIT_INTERRUPTED


def gridnav() -> int:
    return run("gridnav")


def gridnav_launch() -> int:
    return run("gridnav_launch")


def sim_node() -> int:
    return run("sim_node")


def agent_node() -> int:
    return run("agent_node")


def trainer_node() -> int:
    return run("trainer_node")


def recorder_node() -> int:
    return run("recorder_node")


if __name__ == "__main__":
    sys.argv = sys.argv[1:]
    sys.exit(run(sys.argv[0]))
