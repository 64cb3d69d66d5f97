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

"""Train over ROS 2: sim_node + agent_node + trainer_node with one parameters file.

    ros2 launch gridnav_ros train.launch.py
    ros2 launch gridnav_ros train.launch.py world:=grid4 episodes:=50 algorithm:=q_learning seed:=3
    ros2 launch gridnav_ros train.launch.py config:=/path/to/my.yaml run_dir:=runs/try1
    ros2 launch gridnav_ros train.launch.py use_sim_time:=false
    ros2 launch gridnav_ros train.launch.py world:=grid4 episodes:=20 record:=runs/g4-bag use_rviz:=true

Arguments left empty keep the value of the parameters file (default: the
package's ``config/train.yaml``).  A given argument always reaches its node:
the file and the arguments are merged by ``gridnav_ros.launcher`` (the same
code as ``gridnav_launch``) into one parameters file in which the argument
replaces every entry of that key, the nodes' own sections included (in ROS 2 a
node's own entry would otherwise beat a ``/**`` one).  The shared arguments
(world, episodes, algorithm, seed, robot, stepping) go to all three nodes,
``run_dir`` to the trainer, ``use_sim_time`` (default true: sim_node publishes
``/clock``) to the agent.  sim_node is the clock, and trainer_node uses no ROS
time (its timeouts are steady-clock watchdogs, its records carry the agent's
times), so both stay on their own clocks: a trainer taking every /clock
message costs about a tenth of lock-step throughput for nothing
(``bench/bench_ros_loop.py``).  When the trainer exits (its episodes are done
and the agent has saved its policy, or Ctrl-C) the whole launch shuts down; so it does when sim_node or
agent_node exits first (a crash: the run cannot go on), as gridnav_launch stops.

``record:=DIR`` also starts ``recorder_node``, which records a rosbag2 bag
(MCAP) of /episode_stats, /odom, /cmd_vel, /map, /goal_pose and the
visualisation topics into the new folder DIR (``gridnav bag summary DIR``), the
agent waiting for it (as with ``gridnav_launch --record``: the whole run is in the bag);
``use_rviz:=true`` starts RViz with the package's ``rviz/gridnav.rviz``.
"""

import atexit
import os
import shutil
import tempfile

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = "gridnav_ros"
SHARED_ARGS = (
    ("world", "built-in world or map file"),
    ("episodes", "episodes to train"),
    ("algorithm", "q_learning | sarsa | dyna_q | dqn | random | reinforce | actor_critic | a2c | ppo"),
    ("seed", "seed of the world and the agent"),
    ("robot", "holonomic | ssmr"),
    ("stepping", "lockstep | realtime"),
)


def _value(context, name):
    """A launch argument read as YAML (``episodes:=50`` is an int), or None when empty."""
    import yaml

    text = LaunchConfiguration(name).perform(context)
    return None if text == "" else yaml.safe_load(text)


def _nodes(context, *args, **kwargs):
    from gridnav_ros.launcher import launch_extras, launch_stops, merged_params_file, recording_params

    shared = {name: _value(context, name) for name, _ in SHARED_ARGS}
    shared = {k: v for k, v in shared.items() if v is not None}
    record = LaunchConfiguration("record").perform(context)
    per_node = {"agent_node": {"use_sim_time": _value(context, "use_sim_time")}, "trainer_node": {}}
    for node, values in recording_params(record).items():
        per_node.setdefault(node, {}).update(values)
    run_dir = _value(context, "run_dir")
    if run_dir is not None:
        per_node["trainer_node"]["run_dir"] = str(run_dir)
    folder = tempfile.mkdtemp(prefix="gridnav_launch_")
    atexit.register(shutil.rmtree, folder, True)
    params = str(merged_params_file(LaunchConfiguration("config").perform(context), shared, per_node,
                                    folder))
    sim = Node(package=PACKAGE, executable="sim_node", name="sim_node", output="screen",
               parameters=[params])
    agent = Node(package=PACKAGE, executable="agent_node", name="agent_node", output="screen",
                 parameters=[params])
    trainer = Node(package=PACKAGE, executable="trainer_node", name="trainer_node", output="screen",
                   parameters=[params])
    extras = launch_extras(record, _value(context, "use_rviz"), _value(context, "use_sim_time"))
    return [sim, agent, trainer] + launch_stops(trainer, "training finished", sim, agent) + extras


def generate_launch_description():
    default_config = os.path.join(get_package_share_directory(PACKAGE), "config", "train.yaml")
    arguments = [
        DeclareLaunchArgument("config", default_value=default_config,
                              description="ROS parameters file for the three nodes"),
        DeclareLaunchArgument("run_dir", default_value="",
                              description="run folder ('': runs/<world>-<algo>-s<seed>-<time>)"),
        DeclareLaunchArgument("use_sim_time", default_value="true", choices=["true", "false"],
                              description="agent_node follows sim_node's /clock"),
        DeclareLaunchArgument("record", default_value="",
                              description="record a rosbag2 bag (MCAP) of the run into this new folder ('': none)"),
        DeclareLaunchArgument("use_rviz", default_value="false", choices=["true", "false"],
                              description="start RViz with the package's rviz/gridnav.rviz"),
    ]
    arguments += [DeclareLaunchArgument(name, default_value="", description=f"{text} ('': from the file)")
                  for name, text in SHARED_ARGS]
    return LaunchDescription(arguments + [OpaqueFunction(function=_nodes)])
