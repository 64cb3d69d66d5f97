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

"""Drive a real robot with a trained policy: agent_node (eval, realtime) + trainer_node (logging).

    ros2 launch gridnav_ros robot.launch.py policy:=/path/to/q_table.npz
    ros2 launch gridnav_ros robot.launch.py policy:=q.npz config:=my_robot.yaml episodes:=3
    ros2 launch gridnav_ros robot.launch.py policy:=q.npz record:=runs/robot-bag use_rviz:=true

The robot (or its drivers) must provide a pose (/odom with TF, or pose_topic:=amcl_pose), /map and take
/cmd_vel; send goals on /goal_pose (e.g. RViz's "2D Goal Pose").  The launch ends when the trainer has logged
``episodes`` goals, or when agent_node exits first.  ``policy``, ``episodes``, ``mode``, ``robot``,
``pose_topic``, ``reset_mode`` and ``use_sim_time`` reach the nodes whatever the parameters file says (merged
by ``gridnav_ros.launcher``, as in train.launch.py).  ``record:=DIR`` records a rosbag2 bag (MCAP) of the
robot's run into the new folder DIR (``recorder_node``); ``use_rviz:=true`` starts RViz with the package's
``rviz/gridnav.rviz``.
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
    from gridnav_ros.launcher import launch_extras, launch_stops, merged_params_file

    shared = {"use_sim_time": _value(context, "use_sim_time")}
    if _value(context, "episodes") is not None:
        shared["episodes"] = _value(context, "episodes")
    agent = {"policy": LaunchConfiguration("policy").perform(context)}
    for name in ("mode", "robot", "pose_topic", "reset_mode"):
        if _value(context, name) is not None:
            agent[name] = _value(context, name)
    folder = tempfile.mkdtemp(prefix="gridnav_launch_")
    atexit.register(shutil.rmtree, folder, True)
    params = str(merged_params_file(LaunchConfiguration("config").perform(context), shared,
                                    {"agent_node": agent}, folder))
    agent_node = Node(package=PACKAGE, executable="agent_node", name="agent_node", output="screen",
                      parameters=[params])
    trainer = Node(package=PACKAGE, executable="trainer_node", name="trainer_node", output="screen",
                   parameters=[params])
    return [agent_node, trainer] + launch_stops(trainer, "all goals logged", agent_node) + launch_extras(
        LaunchConfiguration("record").perform(context), _value(context, "use_rviz"), _value(context, "use_sim_time"))


def generate_launch_description():
    default_config = os.path.join(get_package_share_directory(PACKAGE), "config", "robot.yaml")
    return LaunchDescription([
        DeclareLaunchArgument("config", default_value=default_config,
                              description="ROS parameters file for agent_node and trainer_node"),
        DeclareLaunchArgument("policy", description="the trained policy file (.npz / .pt)"),
        DeclareLaunchArgument("episodes", default_value="", description="goals to log ('': from the file)"),
        DeclareLaunchArgument("mode", default_value="", description="eval | train ('': from the file)"),
        DeclareLaunchArgument("robot", default_value="", description="holonomic | ssmr: the policy's robot model "
                              "('': from the file)"),
        DeclareLaunchArgument("pose_topic", default_value="", description="the robot's pose, e.g. amcl_pose "
                              "('': from the file)"),
        DeclareLaunchArgument("reset_mode", default_value="", description="wait_for_goal | drive_to_start "
                              "('': from the file)"),
        DeclareLaunchArgument("use_sim_time", default_value="false", choices=["true", "false"],
                              description="follow a /clock (a simulated robot)"),
        DeclareLaunchArgument("record", default_value="",
                              description="record a rosbag2 bag (MCAP) of the run into this new folder ('': none)"),
        DeclareLaunchArgument("use_rviz", default_value="false", choices=["true", "false"],
                              description="start RViz with the package's rviz/gridnav.rviz"),
        OpaqueFunction(function=_nodes),
    ])
