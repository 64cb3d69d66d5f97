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

"""TurtleBot3's laser goal navigation over ROS 2: sim_node (world nav_stage<stage>) + agent_node + trainer_node.

    ros2 launch gridnav_ros nav.launch.py stage:=4
    ros2 launch gridnav_ros nav.launch.py stage:=1 episodes:=400 seed:=3 run_dir:=runs/nav1-ros
    ros2 launch gridnav_ros nav.launch.py stage:=1 policy:=runs/nav1 episodes:=100 seed:=10001
    ros2 launch gridnav_ros nav.launch.py stage:=1 policy:=runs/nav1 stepping:=realtime

Without ``policy`` agent_node trains a DQN in lock-step (the parameters file's mode, default
``config/nav.yaml``: train), repeating ``gridnav train --env gridnav/NavStage<stage>-v0 --algo dqn`` with
the same seed episode for episode, to the same weights (docs/ros.md); the run folder (episodes.jsonl,
policy.pt) plays with ``gridnav play RUN``.  ``policy:=RUN`` (a run folder of that id, or its policy file)
evaluates it greedily instead (mode eval unless ``mode`` says otherwise), sim_node seeding episode i
``seed + i`` as ``gridnav play --seed`` does.  ``stepping:=realtime`` runs both nodes in real time (lock-step:
the default): sim_node as a robot that draws a new goal after each episode, agent_node driving it as a robot
(``reset_service`` '', mode eval unless ``mode`` says otherwise).  Arguments left empty
keep the file's values; given ones reach their nodes whatever the file says (merged by
``gridnav_ros.launcher``, as in train.launch.py).  The launch shuts down when the trainer exits (its
episodes are done and the agent has saved its policy, or Ctrl-C), or when sim_node or agent_node exits first.
``record:=DIR`` records a rosbag2 bag, ``use_rviz:=true`` starts RViz, as in train.launch.py.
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


def _value(context, name):
    import yaml

    text = LaunchConfiguration(name).perform(context)
    return None if text == "" else yaml.safe_load(text)


def _nodes(context, *args, **kwargs):
    from gridnav_ros.launcher import (launch_extras, launch_stops, merged_params_file, nav_agent_settings,
                                      recording_params)
    from gridnav_ros.nodes.nav import nav_world

    shared = {name: _value(context, name) for name in ("episodes", "seed", "stepping")}
    shared = {k: v for k, v in shared.items() if v is not None}
    if _value(context, "stage") is not None:
        shared["world"] = nav_world(_value(context, "stage"))
    record = LaunchConfiguration("record").perform(context)
    agent = {"use_sim_time": _value(context, "use_sim_time"),
             **nav_agent_settings(LaunchConfiguration("policy").perform(context), _value(context, "mode"),
                                  shared.get("stepping"))}
    per_node = {"agent_node": agent, "trainer_node": {}}
    for node, values in recording_params(record).items():
        per_node.setdefault(node, {}).update(values)
    if _value(context, "run_dir") is not None:
        per_node["trainer_node"]["run_dir"] = str(_value(context, "run_dir"))
    folder = tempfile.mkdtemp(prefix="gridnav_launch_")
    atexit.register(shutil.rmtree, folder, True)
    params = str(merged_params_file(LaunchConfiguration("config").perform(context), shared, per_node, folder))
    nodes = [Node(package=PACKAGE, executable=name, name=name, output="screen", parameters=[params])
             for name in ("sim_node", "agent_node", "trainer_node")]
    return nodes + launch_stops(nodes[2], "navigation run finished", *nodes[:2]) + launch_extras(
        record, _value(context, "use_rviz"), _value(context, "use_sim_time"))


def generate_launch_description():
    default_config = os.path.join(get_package_share_directory(PACKAGE), "config", "nav.yaml")
    return LaunchDescription([
        DeclareLaunchArgument("config", default_value=default_config,
                              description="ROS parameters file for the three nodes"),
        DeclareLaunchArgument("stage", default_value="", description="TB3 stage 1 .. 4: world nav_stage<stage> "
                              "('': the file's world)"),
        DeclareLaunchArgument("policy", default_value="", description="evaluate this run folder or policy file of "
                              "gridnav/NavStage<stage>-v0 ('': train a DQN)"),
        DeclareLaunchArgument("mode", default_value="", description="train | eval ('': eval with a policy, else "
                              "the file's)"),
        DeclareLaunchArgument("episodes", default_value="", description="episodes ('': from the file)"),
        DeclareLaunchArgument("seed", default_value="", description="seed of the world and the agent ('': from "
                              "the file)"),
        DeclareLaunchArgument("stepping", default_value="", description="lockstep | realtime (a robot: the agent in "
                              "mode eval, no reset service) ('': the file's, lockstep)"),
        DeclareLaunchArgument("run_dir", default_value="",
                              description="run folder ('': runs/<world>-<algo>-s<seed>-<time>)"),
        DeclareLaunchArgument("use_sim_time", default_value="true", choices=["true", "false"],
                              description="agent_node follows sim_node's /clock"),
        DeclareLaunchArgument("record", default_value="",
                              description="record a rosbag2 bag (MCAP) of the run into this new folder ('': none)"),
        DeclareLaunchArgument("use_rviz", default_value="false", choices=["true", "false"],
                              description="start RViz with the package's rviz/gridnav.rviz"),
        OpaqueFunction(function=_nodes),
    ])
